"""MAVLink frame layout: the X.25 checksum, frame lengths, start markers, and a cheap peek.

Layer: adapters (mavlink). Imports the standard library and ``codec_messages`` (for the
message ids, CRC_EXTRA values and payload offsets of the transfer messages); ``codec`` builds
its scanner on these and re-exports them.

``peek_frame`` reads who sent a transfer frame, to whom, and which seq and mission type it
carries, from the bytes, after checking the CRC, without unpacking the payload or building a
message: the transfer client uses it to answer an item or a request before decoding it (see
``connection.MavConnection.recv``). It accepts exactly the datagrams that the codec's fast path
decodes as a whole (one complete, unsigned MAVLink 1 or 2 frame of MISSION_ITEM_INT,
MISSION_REQUEST_INT or MISSION_REQUEST with a good CRC), so a peeked frame always decodes to
a message with the same fields.
"""

from __future__ import annotations

import binascii
from typing import NamedTuple

from .codec_messages import PEEK_LAYOUTS
from .messages import Message

__all__ = [
    "FramePeek",
    "V1_MARKER",
    "V2_MARKER",
    "crc16_mcrf4xx",
    "find_marker",
    "frame_length",
    "peek_frame",
    "peek_payload",
]

V1_MARKER = 0xFE
V2_MARKER = 0xFD
_SIGNED = 0x01
_SIGNATURE_LEN = 13
_REVERSED = bytes(int(f"{i:08b}"[::-1], 2) for i in range(256))  # each byte's bits reversed


def _crc16_hqx(data: bytes | bytearray, crc_extra: int) -> int:
    # CRC-16/MCRF4XX is CRC-CCITT (``binascii.crc_hqx``, polynomial 0x1021) with reflected input
    # and output and initial value 0xFFFF (its own reflection): reversing the bits of every input
    # byte, and then of the 16-bit result, turns one into the other, at C speed.
    crc = binascii.crc_hqx(data.translate(_REVERSED) + _REVERSED[crc_extra : crc_extra + 1], 0xFFFF)
    return (_REVERSED[crc & 0xFF] << 8) | _REVERSED[crc >> 8]


try:  # pymavlink 2.4.41 and later install fastcrc (and use it for the same checksum)
    from fastcrc import crc16 as _fastcrc16
except ImportError:  # pragma: no cover - an older pymavlink without it
    _mcrf4xx = None
else:
    _mcrf4xx = _fastcrc16.mcrf4xx
_EXTRA = [bytes((value,)) for value in range(256)]


def crc16_mcrf4xx(data: bytes | bytearray, crc_extra: int) -> int:
    """MAVLink's X.25 checksum (CRC-16/MCRF4XX) of ``data`` followed by the CRC_EXTRA byte.

    fastcrc's table-driven C (a third of the time of the ``binascii`` route, which is the
    fallback: both give the same value, ``tests/mavlink/test_codec_fast.py``).
    """
    if _mcrf4xx is None:  # pragma: no cover - an older pymavlink without fastcrc
        return _crc16_hqx(data, crc_extra)
    # The register carries over (no final xor), so the CRC_EXTRA byte continues the data's
    # checksum: no copy of the frame to append one byte.
    crc: int = _mcrf4xx(_EXTRA[crc_extra], _mcrf4xx(data))
    return crc


def frame_length(buf: bytes | bytearray, start: int) -> int | None:
    """Total length of the frame whose marker is at ``buf[start]``, from its header.

    Returns None when the header is not complete yet, -1 when it is impossible (bad flags).
    """
    if len(buf) - start < 3:
        return None
    if buf[start] == V1_MARKER:
        return 6 + buf[start + 1] + 2
    flags = buf[start + 2]
    if flags & ~_SIGNED:
        return -1
    return 10 + buf[start + 1] + 2 + (_SIGNATURE_LEN if flags & _SIGNED else 0)


def find_marker(buf: bytes | bytearray, start: int) -> int:
    """Index of the next MAVLink 1 or 2 start marker at or after ``start``, or -1."""
    v1 = buf.find(V1_MARKER, start)
    v2 = buf.find(V2_MARKER, start)
    if v1 < 0:
        return v2
    if v2 < 0:
        return v1
    return min(v1, v2)


class FramePeek(NamedTuple):
    """What ``peek_frame`` read from a transfer frame.

    Attributes:
        kind: the message class the frame decodes to (``MissionItemInt`` or ``MissionRequest``).
        src_system: the sender's system id (frame header).
        src_component: the sender's component id.
        target_system: the payload's target system (0 = broadcast).
        target_component: the payload's target component.
        seq: the item's seq (the payload's, not the frame's sequence number).
        mission_type: MAV_MISSION_TYPE (0 when absent: MAVLink 1, or trimmed).
    """

    kind: type[Message]
    src_system: int
    src_component: int
    target_system: int
    target_component: int
    seq: int
    mission_type: int


def peek_frame(data: bytes) -> FramePeek | None:
    """The addressing and seq of ``data`` when it is exactly one good, unsigned transfer frame.

    None for anything else (several frames, a partial or corrupt one, a signed one, another
    message): the caller then simply decodes as usual.
    """
    peeked = peek_payload(data)
    return None if peeked is None else peeked[0]


def peek_payload(data: bytes) -> tuple[FramePeek, int, bytes] | None:
    """``peek_frame``'s peek, with the frame's message id and its payload zero-padded to the
    full length of the message (what the codec's fast decoder unpacks), for decoding the same
    bytes without reading them twice."""
    size = len(data)
    if size < 8:
        return None
    first = data[0]
    if first == V2_MARKER:
        if data[2] or size != 12 + data[1]:
            return None
        msgid = data[7] | (data[8] << 8) | (data[9] << 16)
        header, src_system, src_component = 10, data[5], data[6]
    elif first == V1_MARKER:
        if size != 8 + data[1]:
            return None
        msgid = data[5]
        header, src_system, src_component = 6, data[3], data[4]
    else:
        return None
    layout = PEEK_LAYOUTS.get(msgid)
    if layout is None:
        return None
    kind, crc_extra, seq_at, target_at, type_at, full = layout
    if crc16_mcrf4xx(data[1 : size - 2], crc_extra) != data[size - 2] | (data[size - 1] << 8):
        return None
    # MAVLink 2 trims trailing zero bytes and MAVLink 1 has no extensions: a missing byte is 0.
    payload = data[header : size - 2]
    if len(payload) < full:
        payload += bytes(full - len(payload))
    peek = FramePeek(
        kind,
        src_system,
        src_component,
        payload[target_at],
        payload[target_at + 1],
        payload[seq_at] | (payload[seq_at + 1] << 8),
        payload[type_at],
    )
    return peek, msgid, payload
