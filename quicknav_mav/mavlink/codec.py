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
* **Errors.** pymavlink's ``MAVError``/``struct.error`` on decode become a counted bad frame; on
  encode they become ``LocalProtocolError`` (we built a message the wire cannot carry).

The mission item scaling and the ArduPilot/PX4 numbering live in ``wire_items`` and are
re-exported here.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as dialect

from ..errors import LocalProtocolError
from .messages import (
    AutopilotVersion,
    CommandAck,
    CommandLong,
    Heartbeat,
    Message,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionCurrent,
    MissionItemInt,
    MissionItemReached,
    MissionRequest,
    MissionRequestList,
    OtherMessage,
    StatusText,
)
from .wire_items import (
    Flavour,
    f32,
    float_to_wire_int,
    item_from_wire,
    item_to_wire,
    mission_from_wire,
    mission_to_wire,
    quantize_item,
    shortest_f32,
    wire_int_to_float,
)

__all__ = [
    "Flavour",
    "MavCodec",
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
]

_V1 = 0xFE
_V2 = 0xFD
_SIGNED = 0x01
_SIGNATURE_LEN = 13

# Extension layouts pymavlink's dialect does not know (wire order: base fields by size, then
# extensions in XML order). Payloads shorter than these are zero-padded, as MAVLink 2 trims.
_COUNT_EXT = struct.Struct("<HBBBI")  # count, target_system, target_component, mission_type, opaque_id
_ACK_EXT = struct.Struct("<BBBBI")  # target_system, target_component, type, mission_type, opaque_id
_CURRENT_EXT = struct.Struct("<HHBBIII")  # seq, total, state, mode, mission_id, fence_id, rally_id

# MAVLink 1 payload lengths without extensions, for the messages we send.
_V1_BASE_LEN = {
    "MISSION_ITEM_INT": 37,
    "MISSION_ITEM": 37,
    "MISSION_REQUEST_INT": 4,
    "MISSION_REQUEST": 4,
    "MISSION_REQUEST_LIST": 2,
    "MISSION_CLEAR_ALL": 2,
    "MISSION_COUNT": 4,
    "MISSION_ACK": 3,
    "MISSION_CURRENT": 2,
    "COMMAND_ACK": 3,
    "STATUSTEXT": 51,
    "AUTOPILOT_VERSION": 60,
}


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


def frame_length(buf: bytes | bytearray, start: int) -> int | None:
    """Total length of the frame whose marker is at ``buf[start]``, from its header.

    Returns None when the header is not complete yet, -1 when it is impossible (bad flags).
    """
    if len(buf) - start < 3:
        return None
    if buf[start] == _V1:
        return 6 + buf[start + 1] + 2
    flags = buf[start + 2]
    if flags & ~_SIGNED:
        return -1
    return 10 + buf[start + 1] + 2 + (_SIGNATURE_LEN if flags & _SIGNED else 0)


def find_marker(buf: bytes | bytearray, start: int) -> int:
    """Index of the next MAVLink 1 or 2 start marker at or after ``start``, or -1."""
    return _find_marker(buf, start)


def _find_marker(buf: bytes | bytearray, start: int) -> int:
    v1 = buf.find(_V1, start)
    v2 = buf.find(_V2, start)
    if v1 < 0:
        return v2
    if v2 < 0:
        return v1
    return min(v1, v2)


class MavCodec:
    """Encoder and frame scanner for one link: our messages in and out as MAVLink bytes.

    Args:
        source_system: our system id, stamped on every frame we send.
        source_component: our component id.
        mavlink1: send MAVLink 1 frames (for peers that only speak version 1).
    """

    def __init__(self, source_system: int, source_component: int, *, mavlink1: bool = False) -> None:
        self._mav = dialect.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
        self._mavlink1 = mavlink1
        self._buf = bytearray()
        self.stats = ParseStats()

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
        try:
            frame = self._pack(message)
        except (struct.error, dialect.MAVError, TypeError, ValueError, OverflowError, AttributeError) as exc:
            raise LocalProtocolError(f"cannot encode {_describe(message)}: {exc}") from exc
        self._mav.seq = (self._mav.seq + 1) % 256
        return frame

    def _pack(self, message: Message) -> bytes:
        built, payload = self._build(message)
        v1 = self._mavlink1
        if payload is None:
            frame: bytes = built.pack(self._mav, force_mavlink1=v1)
            payload = bytes(built._payload)
        else:
            frame = built._pack(self._mav, built.crc_extra, payload, force_mavlink1=v1)
        base = _V1_BASE_LEN.get(built.msgname)
        if v1 and base is not None and len(payload) > base:
            frame = built._pack(self._mav, built.crc_extra, payload[:base], force_mavlink1=True)
        return frame

    def _build(self, m: Message) -> tuple[Any, bytes | None]:  # noqa: PLR0911 - one case a type
        d = dialect
        if isinstance(m, MissionItemInt) and m.legacy:
            # The deprecated float MISSION_ITEM, for peers that ask for it (and for tests).
            return (
                d.MAVLink_mission_item_message(
                    m.target_system, m.target_component, m.seq, m.frame, m.command, m.current,
                    m.autocontinue, m.param1, m.param2, m.param3, m.param4,
                    wire_int_to_float(m.x, m.frame), wire_int_to_float(m.y, m.frame), m.z, m.mission_type,
                ),
                None,
            )  # fmt: skip
        if isinstance(m, MissionItemInt):
            return (
                d.MAVLink_mission_item_int_message(
                    m.target_system, m.target_component, m.seq, m.frame, m.command, m.current,
                    m.autocontinue, m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z,
                    m.mission_type,
                ),
                None,
            )  # fmt: skip
        if isinstance(m, MissionRequest):
            cls = d.MAVLink_mission_request_message if m.legacy else d.MAVLink_mission_request_int_message
            return cls(m.target_system, m.target_component, m.seq, m.mission_type), None
        if isinstance(m, MissionCount):
            built = d.MAVLink_mission_count_message(m.target_system, m.target_component, m.count)
            return built, _COUNT_EXT.pack(
                m.count, m.target_system, m.target_component, m.mission_type, m.opaque_id
            )
        if isinstance(m, MissionAck):
            built = d.MAVLink_mission_ack_message(m.target_system, m.target_component, m.result)
            return built, _ACK_EXT.pack(
                m.target_system, m.target_component, m.result, m.mission_type, m.opaque_id
            )
        if isinstance(m, MissionCurrent):
            built = d.MAVLink_mission_current_message(m.seq)
            return built, _CURRENT_EXT.pack(
                m.seq, m.total, m.mission_state, m.mission_mode, m.mission_id, m.fence_id,
                m.rally_points_id,
            )  # fmt: skip
        if isinstance(m, MissionRequestList):
            return d.MAVLink_mission_request_list_message(
                m.target_system, m.target_component, m.mission_type
            ), None
        if isinstance(m, MissionClearAll):
            return d.MAVLink_mission_clear_all_message(
                m.target_system, m.target_component, m.mission_type
            ), None
        if isinstance(m, Heartbeat):
            return (
                d.MAVLink_heartbeat_message(
                    m.type, m.autopilot, m.base_mode, m.custom_mode, m.system_status, m.mavlink_version_field
                ),
                None,
            )
        if isinstance(m, MissionItemReached):
            return d.MAVLink_mission_item_reached_message(m.seq), None
        if isinstance(m, CommandLong):
            return d.MAVLink_command_long_message(
                m.target_system, m.target_component, m.command, m.confirmation, *m.params
            ), None
        if isinstance(m, CommandAck):
            return (
                d.MAVLink_command_ack_message(
                    m.command, m.result, m.progress, m.result_param2, m.target_system, m.target_component
                ),
                None,
            )
        if isinstance(m, AutopilotVersion):
            return (
                d.MAVLink_autopilot_version_message(
                    m.capabilities, m.flight_sw_version, m.middleware_sw_version, m.os_sw_version,
                    m.board_version, [0] * 8, [0] * 8, [0] * 8, m.vendor_id, m.product_id, m.uid,
                ),
                None,
            )  # fmt: skip
        if isinstance(m, StatusText):
            return d.MAVLink_statustext_message(m.severity, m.text.encode("utf-8")[:50]), None
        if isinstance(m, OtherMessage):
            cls = getattr(d, f"MAVLink_{m.name.lower()}_message", None)
            if cls is None:
                raise ValueError(f"the dialect has no message named {m.name}")
            return cls(**dict(m.fields)), None
        raise TypeError(f"no encoding for {type(m).__name__}")

    # -- decoding ------------------------------------------------------------------------

    def feed(self, data: bytes) -> list[Message]:
        """Scan ``data`` (appended to what is left from earlier calls) for complete frames.

        Returns the decoded messages in arrival order; never raises for bad bytes.
        """
        return [message for message, _ in self.feed_frames(data)]

    def feed_frames(self, data: bytes) -> list[tuple[Message, bytes]]:
        """Like ``feed``, with each message's raw frame (for logging to a tlog)."""
        buf = self._buf
        buf += data
        out: list[tuple[Message, bytes]] = []
        pos = 0
        while True:
            start = _find_marker(buf, pos)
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
                ahead = self._valid_frame_inside(buf, start, len(buf))
                if ahead is None:
                    break
                self._abandon(ahead - start)
                pos = ahead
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
                ahead = self._valid_frame_inside(buf, start, len(buf), before=end)
                if ahead is not None:
                    self._abandon(ahead - start)
                    pos = ahead
                    continue
                if end == len(buf):
                    break
                if buf[end] not in (_V1, _V2):
                    self._abandon(1)
                    pos = start + 1
                    continue
                self.stats.unknown += 1
            else:
                self.stats.messages += 1
                out.append((message, bytes(buf[start : start + length])))
            pos = start + length
        del buf[:pos]
        return out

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

    def _valid_frame_inside(
        self, buf: bytearray, start: int, end: int, *, before: int | None = None
    ) -> int | None:
        """Start of a complete (within ``end``), valid, known frame that begins after ``start``
        and before ``before`` (default ``end``), if any."""
        limit = end if before is None else before
        probe = start + 1
        while True:
            candidate = _find_marker(buf, probe)
            if candidate < 0 or candidate >= limit:
                return None
            length = self._frame_length(buf, candidate)
            if length is not None and length > 0 and end - candidate >= length:
                found = self._decode_frame(buf, candidate, length)
                if found is not None and not isinstance(found, _Unknown):
                    return candidate
            probe = candidate + 1

    def _decode_frame(self, buf: bytearray, start: int, length: int) -> Message | None:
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
            message = _from_pymavlink(raw, payload, 1 if frame[0] == _V1 else 2)
        except (ValueError, struct.error, UnicodeError):
            return None
        return message


class _Unknown(Message):
    """Marker for a well-formed frame of an id the dialect does not know."""


_UNKNOWN = _Unknown()


def _padded(payload: bytes, layout: struct.Struct) -> tuple[Any, ...]:
    return layout.unpack(payload[: layout.size].ljust(layout.size, b"\0"))


def _from_pymavlink(raw: Any, payload: bytes, version: int) -> Message:  # noqa: PLR0911
    """One decoded pymavlink message as ours."""
    name = raw.get_type()
    head: dict[str, Any] = {
        "src_system": raw.get_srcSystem(),
        "src_component": raw.get_srcComponent(),
        "mavlink_version": version,
    }
    if name in ("MISSION_ITEM_INT", "MISSION_ITEM"):
        legacy = name == "MISSION_ITEM"
        x = float_to_wire_int(raw.x, raw.frame) if legacy else raw.x
        y = float_to_wire_int(raw.y, raw.frame) if legacy else raw.y
        return MissionItemInt(
            target_system=raw.target_system, target_component=raw.target_component, seq=raw.seq,
            frame=raw.frame, command=raw.command, current=raw.current, autocontinue=raw.autocontinue,
            param1=raw.param1, param2=raw.param2, param3=raw.param3, param4=raw.param4,
            x=x, y=y, z=raw.z, mission_type=raw.mission_type, legacy=legacy, **head,
        )  # fmt: skip
    if name in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        return MissionRequest(
            target_system=raw.target_system, target_component=raw.target_component, seq=raw.seq,
            mission_type=raw.mission_type, legacy=name == "MISSION_REQUEST", **head,
        )  # fmt: skip
    if name == "MISSION_COUNT":
        count, ts, tc, mission_type, opaque_id = _padded(payload, _COUNT_EXT)
        return MissionCount(
            target_system=ts, target_component=tc, count=count, mission_type=mission_type,
            opaque_id=opaque_id, **head,
        )  # fmt: skip
    if name == "MISSION_ACK":
        ts, tc, result, mission_type, opaque_id = _padded(payload, _ACK_EXT)
        return MissionAck(
            target_system=ts, target_component=tc, result=result, mission_type=mission_type,
            opaque_id=opaque_id, **head,
        )  # fmt: skip
    if name == "MISSION_CURRENT":
        seq, total, state, mode, mission_id, fence_id, rally_id = _padded(payload, _CURRENT_EXT)
        return MissionCurrent(
            seq=seq, total=total, mission_state=state, mission_mode=mode, mission_id=mission_id,
            fence_id=fence_id, rally_points_id=rally_id, **head,
        )  # fmt: skip
    if name == "HEARTBEAT":
        return Heartbeat(
            type=raw.type, autopilot=raw.autopilot, base_mode=raw.base_mode, custom_mode=raw.custom_mode,
            system_status=raw.system_status, mavlink_version_field=raw.mavlink_version, **head,
        )  # fmt: skip
    if name == "MISSION_REQUEST_LIST":
        return MissionRequestList(
            target_system=raw.target_system, target_component=raw.target_component,
            mission_type=raw.mission_type, **head,
        )  # fmt: skip
    if name == "MISSION_CLEAR_ALL":
        return MissionClearAll(
            target_system=raw.target_system, target_component=raw.target_component,
            mission_type=raw.mission_type, **head,
        )  # fmt: skip
    if name == "MISSION_ITEM_REACHED":
        return MissionItemReached(seq=raw.seq, **head)
    if name == "COMMAND_LONG":
        params = (raw.param1, raw.param2, raw.param3, raw.param4, raw.param5, raw.param6, raw.param7)
        return CommandLong(
            target_system=raw.target_system, target_component=raw.target_component, command=raw.command,
            confirmation=raw.confirmation, params=params, **head,
        )  # fmt: skip
    if name == "COMMAND_ACK":
        return CommandAck(
            command=raw.command, result=raw.result, progress=raw.progress, result_param2=raw.result_param2,
            target_system=raw.target_system, target_component=raw.target_component, **head,
        )  # fmt: skip
    if name == "AUTOPILOT_VERSION":
        return AutopilotVersion(
            capabilities=raw.capabilities, flight_sw_version=raw.flight_sw_version,
            middleware_sw_version=raw.middleware_sw_version, os_sw_version=raw.os_sw_version,
            board_version=raw.board_version, vendor_id=raw.vendor_id, product_id=raw.product_id,
            uid=raw.uid, **head,
        )  # fmt: skip
    if name == "STATUSTEXT":
        text = raw.text
        if isinstance(text, bytes):
            text = text.decode("utf-8", errors="replace")
        return StatusText(severity=raw.severity, text=text.rstrip("\0"), **head)
    fields = tuple((field, getattr(raw, field)) for field in raw.get_fieldnames())
    return OtherMessage(name=name, fields=fields, **head)


def _describe(message: Message) -> str:
    seq = getattr(message, "seq", None)
    return type(message).__name__ + ("" if seq is None else f" seq {seq}")
