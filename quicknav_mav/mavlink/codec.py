"""MAVLink bytes <-> quicknav messages: the only mapping point between pymavlink and our types.

Layer: adapters (mavlink). Imports pymavlink's generated ``ardupilotmega`` dialect (a superset of
``common``), never ``mavutil``: each ``MavCodec`` owns one ``MAVLink(None)`` instance, so no
dialect, protocol version or sequence number is shared between links or processes.

* **Encoding** writes MAVLink 2 by default, MAVLink 1 when asked (extension fields dropped, as
  MAVLink 1 cannot carry them). pymavlink's shipped dialect predates the ``opaque_id`` and
  ``mission_id`` extensions of MISSION_COUNT, MISSION_ACK and MISSION_CURRENT; the codec packs
  and unpacks those extension fields itself (extensions never change a message's CRC_EXTRA).
* **Decoding** is our own frame scanner in front of pymavlink's ``decode()`` (which checks the
  CRC and unpacks): it understands MAVLink 1 and 2 frames, skips garbage between frames,
  abandons a frame whose length, flags or checksum is wrong (truncated or corrupted) by moving on
  one byte and scanning again, and counts all of it in ``ParseStats``. Bad bytes are never
  fatal. A frame still incomplete is abandoned early when a complete, valid frame starts inside
  it, so a cut-off frame never holds back the good one behind it.
* **Fast paths.** Unsigned frames of the transfer messages (``codec_messages.fast_encode`` and
  ``FAST_DECODERS``) are framed, checksummed and unpacked here without pymavlink objects; the
  bytes are identical to pymavlink's (MAVLink 2 payloads trimmed of trailing zeros, MAVLink 1
  without extensions) and so are the checks (a wrong CRC is a bad frame). The X.25 checksum
  (CRC-16/MCRF4XX) runs in C: it is the reflected form of ``binascii.crc_hqx``'s CRC-CCITT, so
  bit-reversing every input byte and the result gives it (``crc16_mcrf4xx``). While signing is
  on, and for signed frames, everything goes through pymavlink, which owns the signature.
* **Errors.** pymavlink's ``MAVError``/``struct.error`` on decode become a counted bad frame; on
  encode they become ``LocalProtocolError`` (we built a message the wire cannot carry).

The field-by-field mapping lives in ``codec_messages``; the mission item scaling and the
ArduPilot/PX4 numbering in ``wire_items`` (re-exported here).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as dialect

from ..errors import LocalProtocolError
from .codec_messages import FAST_DECODERS, V1_BASE_LEN, fast_encode, from_pymavlink, to_pymavlink
from .frames import V1_MARKER, V2_MARKER, FramePeek, crc16_mcrf4xx, find_marker, frame_length, peek_payload
from .link_loss import SequenceLoss
from .messages import Message
from .wire_items import (
    Flavour,
    f32,
    item_from_wire,
    item_to_wire,
    mission_from_wire,
    mission_to_wire,
    quantize_item,
    shortest_f32,
)

__all__ = [
    "Flavour",
    "FramePeek",
    "MavCodec",
    "crc16_mcrf4xx",
    "ParseStats",
    "f32",
    "find_marker",
    "frame_length",
    "item_from_wire",
    "item_to_wire",
    "mission_from_wire",
    "mission_to_wire",
    "quantize_item",
    "shortest_f32",
    "valid_frame_start",
]

_V1 = V1_MARKER
_V2 = V2_MARKER
_V2_HEADER = struct.Struct("<BBBBBBBHB")  # marker, len, incompat, compat, seq, sys, comp, msgid lo16, hi8
_V1_HEADER = struct.Struct("<BBBBBB")  # marker, len, seq, sys, comp, msgid
_CRC = struct.Struct("<H")
_NO_PEEK: tuple[FramePeek, int, bytes] = (FramePeek(Message, 0, 0, 0, 0, 0, 0), -1, b"")


@dataclass(slots=True)
class ParseStats:
    """What the frame scanner has seen on one link.

    Attributes:
        messages: frames decoded into messages.
        bad_frames: frame starts abandoned: wrong length or flags, bad CRC, truncated.
        skipped_bytes: bytes discarded (garbage between frames and abandoned frame starts).
        unknown: well-formed frames with a message id the dialect does not know (skipped).
    """

    messages: int = 0
    bad_frames: int = 0
    skipped_bytes: int = 0
    unknown: int = 0


class MavCodec:
    """Encoder and frame scanner for one link: our messages in and out as MAVLink bytes.

    Args:
        source_system: our system id, stamped on every frame we send.
        source_component: our component id.
        mavlink1: send MAVLink 1 frames (for peers that only speak version 1); settable later
            through ``mavlink1``: the frames' sequence number runs on across a switch.
    """

    def __init__(self, source_system: int, source_component: int, *, mavlink1: bool = False) -> None:
        self._mav = dialect.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
        self._mavlink1 = mavlink1
        self._buf = bytearray()
        # The next frame, encoded ahead (``prepare``): (message, frame seq, MAVLink 1?, bytes).
        self._ready: tuple[Message, int, bool, bytes] | None = None
        self._peeked: bytes | None = None  # the datagram ``peek`` last checked the CRC of
        self._peeked_payload: tuple[FramePeek, int, bytes] = _NO_PEEK  # what it read of it
        self.stats = ParseStats()
        self.loss = SequenceLoss()
        """Frames lost per sender, from the sequence numbers of the frames decoded here."""

    @property
    def mavlink1(self) -> bool:
        """True while frames are sent as MAVLink 1 (reading always understands both versions)."""
        return self._mavlink1

    @mavlink1.setter
    def mavlink1(self, value: bool) -> None:
        self._mavlink1 = bool(value)

    @property
    def source_system(self) -> int:
        return int(self._mav.srcSystem)

    @property
    def source_component(self) -> int:
        return int(self._mav.srcComponent)

    @property
    def mavlink_instance(self) -> Any:
        """The pymavlink ``MAVLink`` object, for ``mavlink/signing.py`` only (its ``signing``)."""
        return self._mav

    # -- encoding ------------------------------------------------------------------------

    def encode(self, message: Message) -> bytes:
        """One packed frame for ``message``.

        Raises:
            LocalProtocolError: a field does not fit its wire type, or the message is unknown.
        """
        mav = self._mav
        ready = self._ready
        if ready is not None and ready[0] is message and ready[1] == mav.seq and ready[2] == self._mavlink1:
            frame = ready[3]
        else:
            frame = self._encode(message)
        self._ready = None
        mav.seq = (mav.seq + 1) % 256
        return frame

    def prepare(self, message: Message) -> None:
        """Encode ``message`` now, as the next frame to send, so that sending it later is a lookup.

        ``encode`` returns these bytes if it is given this very object (identity) as the next
        message; anything else sent first (a HEARTBEAT) changes the frame sequence number, and
        the prepared frame is dropped. Nothing is prepared while signing is on (a signature
        holds the time it is made). A message that cannot be encoded is left for ``encode`` to
        refuse.
        """
        ready = self._ready
        if ready is not None and ready[0] is message and ready[1] == self._mav.seq and ready[2] == self._mavlink1:
            return  # encoded already (the driver asks again after a wait that timed out)
        if self._mav.signing.sign_outgoing:
            return
        try:
            frame = self._encode(message)
        except LocalProtocolError:
            return
        self._ready = (message, self._mav.seq, self._mavlink1, frame)

    def _encode(self, message: Message) -> bytes:
        try:
            fast = None if self._mav.signing.sign_outgoing else fast_encode(message)
            return self._pack(message) if fast is None else self._frame(*fast)
        except (struct.error, dialect.MAVError, TypeError, ValueError, OverflowError, AttributeError) as exc:
            raise LocalProtocolError(f"cannot encode {_describe(message)}: {exc}") from exc

    def _frame(self, msgid: int, crc_extra: int, payload: bytes, v1_length: int) -> bytes:
        """An unsigned frame around ``payload``, byte for byte what pymavlink would send."""
        mav = self._mav
        if self._mavlink1:
            body = payload[:v1_length]  # MAVLink 1 has no extensions and no trimming
            head = _V1_HEADER.pack(_V1, len(body), mav.seq, mav.srcSystem, mav.srcComponent, msgid)
        else:
            body = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 trims trailing zeros (keeps one)
            head = _V2_HEADER.pack(
                _V2, len(body), 0, 0, mav.seq, mav.srcSystem, mav.srcComponent, msgid & 0xFFFF, msgid >> 16
            )
        checked = head[1:] + body
        return head[:1] + checked + _CRC.pack(crc16_mcrf4xx(checked, crc_extra))

    def _pack(self, message: Message) -> bytes:
        built, payload = to_pymavlink(message)
        v1 = self._mavlink1
        if payload is None:
            frame: bytes = built.pack(self._mav, force_mavlink1=v1)
            payload = bytes(built._payload)
        else:
            frame = built._pack(self._mav, built.crc_extra, payload, force_mavlink1=v1)
        base = V1_BASE_LEN.get(built.msgname)
        if v1 and base is not None and len(payload) > base:
            frame = built._pack(self._mav, built.crc_extra, payload[:base], force_mavlink1=True)
        return frame

    # -- decoding ------------------------------------------------------------------------

    def peek(self, data: bytes) -> FramePeek | None:
        """Sender, target, seq and mission type of a datagram that is one good transfer frame.

        None for anything else, and always while signing is on (pymavlink must check the
        signature first). A peeked datagram decodes (``feed``) to exactly one message with
        these fields; ``frames.peek_frame`` says which messages qualify.
        """
        if self._mav.signing.secret_key is not None or self._buf:
            return None
        peeked = peek_payload(data)
        if peeked is None:
            self._peeked = None
            return None
        self._peeked = data  # ``feed`` need not check its CRC again
        self._peeked_payload = peeked
        return peeked[0]

    def decode_peeked(self, data: bytes) -> Message | None:
        """The message of a datagram ``peek`` has just read, from what the peek read (its checked
        CRC, its padded payload): the same message ``feed`` would return for these bytes, without
        reading them again. None unless ``data`` is the very object ``peek`` was last given and
        accepted (then decode with ``feed`` as usual)."""
        if data is not self._peeked or self._buf:
            return None
        self._peeked = None
        peek, msgid, payload = self._peeked_payload
        version = 2 if data[0] == _V2 else 1
        message: Message = FAST_DECODERS[msgid][2](payload, peek.src_system, peek.src_component, version)
        self.stats.messages += 1
        self.loss.note_frame(data)
        return message

    def feed(self, data: bytes) -> list[Message]:
        """Scan ``data`` (appended to what is left from earlier calls) for complete frames.

        Returns the decoded messages in arrival order; never raises for bad bytes.
        """
        return [message for message, _ in self.feed_frames(data)]

    def feed_frames(self, data: bytes) -> list[tuple[Message, bytes]]:
        """Like ``feed``, with each message's raw frame (for logging to a tlog)."""
        buf = self._buf
        if not buf:
            whole = self._whole_frame(data)
            if whole is not None:  # the usual datagram: exactly one good transfer frame
                self.stats.messages += 1
                self.loss.note_frame(data)
                return [(whole, bytes(data))]
        buf += data
        out: list[tuple[Message, bytes]] = []
        pos = 0
        while True:
            start = find_marker(buf, pos)
            if start < 0:
                self.stats.skipped_bytes += len(buf) - pos
                pos = len(buf)
                break
            self.stats.skipped_bytes += start - pos
            pos = start
            length = self._frame_length(buf, start)
            if length is None:  # header not complete yet
                break
            if length < 0:  # impossible header: not a frame start
                self._abandon(1)
                pos = start + 1
                continue
            if len(buf) - start < length:
                found = self._valid_frame_inside(buf, start, len(buf))
                if found is None:
                    break
                pos = self._take_found(found, start, buf, out)
                continue
            message = self._decode_frame(buf, start, length)
            if message is None:
                self._abandon(1)
                pos = start + 1
                continue
            if isinstance(message, _Unknown):
                # pymavlink cannot check the CRC of an id it does not know, so garbage often
                # looks like one. Trust its length only if no valid frame starts inside it and
                # another frame starts right after it; at the end of the data, wait and see.
                end = start + length
                found = self._valid_frame_inside(buf, start, len(buf), before=end)
                if found is not None:
                    pos = self._take_found(found, start, buf, out)
                    continue
                if end == len(buf):
                    break
                if buf[end] not in (_V1, _V2):
                    self._abandon(1)
                    pos = start + 1
                    continue
                self.stats.unknown += 1
                self.loss.note_frame(buf, start)  # numbered like any other frame
            else:
                self.stats.messages += 1
                out.append((message, bytes(buf[start : start + length])))
            pos = start + length
        del buf[:pos]
        for _, frame in out:
            self.loss.note_frame(frame)
        return out

    def _whole_frame(self, data: bytes) -> Message | None:
        """The message when ``data`` is exactly one valid, unsigned frame with a fast decoder.

        None for anything else (several frames, a partial one, garbage, a bad CRC, a signed
        frame, another message), which the scanner then handles byte by byte.
        """
        size = len(data)
        if size < 8:
            return None
        first = data[0]
        if first == _V2:
            if data[2] or size != 12 + data[1]:
                return None
            msgid = data[7] | (data[8] << 8) | (data[9] << 16)
        elif first == _V1:
            if size != 8 + data[1]:
                return None
            msgid = data[5]
        else:
            return None
        fast = FAST_DECODERS.get(msgid)
        if fast is None or self._mav.signing.secret_key is not None:
            return None
        checked = data is self._peeked  # these very bytes passed ``peek``'s CRC check
        self._peeked = None
        return self._decode_fast(data, 0, size, fast, checked=checked)

    def _abandon(self, skipped: int) -> None:
        self.stats.bad_frames += 1
        self.stats.skipped_bytes += skipped

    @staticmethod
    def _frame_length(buf: bytes | bytearray, start: int) -> int | None:
        return frame_length(buf, start)

    def decode_frame(self, frame: bytes | bytearray) -> Message | None:
        """Decode exactly one complete frame; None when it is not a valid, known message.

        Does not touch the scanner's buffer or counters (``tlog`` uses it to resynchronise).
        """
        length = frame_length(frame, 0)
        if length is None or length != len(frame) or frame[0] not in (_V1, _V2):
            return None
        message = self._decode_frame(bytearray(frame), 0, length)
        return None if message is None or isinstance(message, _Unknown) else message

    def _take_found(
        self, found: tuple[int, int, Message], start: int, buf: bytearray, out: list[tuple[Message, bytes]]
    ) -> int:
        """Abandon the frame at ``start`` for the valid one found inside it; returns the new position.

        The message the probe decoded is kept, never decoded again: with signing, a second
        decode of the same frame is refused as a replay.
        """
        ahead, length, message = found
        self._abandon(ahead - start)
        self.stats.messages += 1
        out.append((message, bytes(buf[ahead : ahead + length])))
        return ahead + length

    def _valid_frame_inside(
        self, buf: bytearray, start: int, end: int, *, before: int | None = None
    ) -> tuple[int, int, Message] | None:
        """(start, length, message) of a complete (within ``end``), valid, known frame that
        begins after ``start`` and before ``before`` (default ``end``), if any."""
        limit = end if before is None else before
        probe = start + 1
        while True:
            candidate = find_marker(buf, probe)
            if candidate < 0 or candidate >= limit:
                return None
            length = self._frame_length(buf, candidate)
            if length is not None and length > 0 and end - candidate >= length:
                found = self._decode_frame(buf, candidate, length)
                if found is not None and not isinstance(found, _Unknown):
                    return candidate, length, found
            probe = candidate + 1

    def _decode_frame(self, buf: bytearray, start: int, length: int) -> Message | None:
        if buf[start] == _V2:
            flags = buf[start + 2]
            msgid = buf[start + 7] | (buf[start + 8] << 8) | (buf[start + 9] << 16)
        else:
            flags = 0
            msgid = buf[start + 5]
        fast = FAST_DECODERS.get(msgid)
        if fast is not None and not flags and self._mav.signing.secret_key is None:
            return self._decode_fast(buf, start, length, fast)
        frame = bytearray(buf[start : start + length])
        try:
            raw = self._mav.decode(frame)
        except (dialect.MAVError, struct.error, ValueError, TypeError, IndexError):
            return None
        if isinstance(raw, dialect.MAVLink_unknown):
            return _UNKNOWN
        header = 6 if frame[0] == _V1 else 10
        payload = bytes(frame[header : header + frame[1]])
        try:
            message = from_pymavlink(raw, payload, 1 if frame[0] == _V1 else 2)
        except (ValueError, struct.error, UnicodeError):
            return None
        return message

    @staticmethod
    def _decode_fast(
        buf: bytes | bytearray, start: int, length: int, fast: tuple[int, int, Any], *, checked: bool = False
    ) -> Message | None:
        """An unsigned frame with a fast decoder: the CRC checked (unless ``checked``), unpacked."""
        crc_extra, size, build = fast
        end = start + length
        if not checked and crc16_mcrf4xx(buf[start + 1 : end - 2], crc_extra) != buf[end - 2] | (
            buf[end - 1] << 8
        ):
            return None
        if buf[start] == _V2:
            version, header, src_system, src_component = 2, 10, buf[start + 5], buf[start + 6]
        else:
            version, header, src_system, src_component = 1, 6, buf[start + 3], buf[start + 4]
        payload = bytes(buf[start + header : end - 2])
        if len(payload) < size:  # MAVLink 2 trims trailing zeros; MAVLink 1 has no extensions
            payload = payload.ljust(size, b"\0")
        try:
            message: Message = build(payload, src_system, src_component, version)
        except (ValueError, struct.error):  # pragma: no cover - a padded payload always unpacks
            return None
        return message


class _Unknown(Message):
    """Marker for a well-formed frame of an id the dialect does not know."""


_UNKNOWN = _Unknown()


def _describe(message: Message) -> str:
    seq = getattr(message, "seq", None)
    return type(message).__name__ + ("" if seq is None else f" seq {seq}")


def valid_frame_start(data: bytes) -> bool:
    """True when ``data`` starts with one complete MAVLink 1 or 2 frame of a known message
    whose checksum is right (signed or not: the signature is checked elsewhere, by who holds the
    key). Cheap enough to run on every datagram from an address not heard before
    (``link_udp``: only such a datagram makes its sender a peer)."""
    size = frame_length(data, 0) if data[:1] in (b"\xfd", b"\xfe") else None
    if size is None or size < 0 or size > len(data):
        return False
    if data[0] == _V1:
        msgid, header = data[5], 6
    else:
        msgid, header = data[7] | data[8] << 8 | data[9] << 16, 10
    known = dialect.mavlink_map.get(msgid)
    if known is None:
        return False
    end = header + data[1] + 2
    return crc16_mcrf4xx(data[1 : end - 2], known.crc_extra) == data[end - 2] | (data[end - 1] << 8)
