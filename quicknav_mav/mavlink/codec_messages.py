"""pymavlink message objects <-> our message classes, both directions, one type at a time.

Layer: adapters (mavlink). With ``codec.py`` the only modules that import pymavlink (its
generated ``ardupilotmega`` dialect; never ``mavutil``). ``MavCodec`` does the framing and the
error mapping; this module only maps fields.

pymavlink's shipped dialect predates the ``opaque_id`` and ``mission_id`` extensions of
MISSION_COUNT, MISSION_ACK and MISSION_CURRENT, so those are packed and unpacked here with our
own layouts (extensions never change a message's CRC_EXTRA).

**Fast paths.** The messages a transfer exchanges once per item (MISSION_ITEM_INT, the item
requests) and the few around them (COUNT, ACK, REQUEST_LIST, CLEAR_ALL) are packed and unpacked
by ``fast_encode`` / ``FAST_DECODERS`` with precompiled ``struct.Struct`` layouts, straight to
and from our message classes: building a pymavlink message object and running its generic
``decode`` cost more than the whole rest of a round trip (measured: 25-35 us of a 1,000-item
download's ~60 us per item on both ends). The layouts and CRC_EXTRA values are pymavlink's own
(its ``unpacker.format`` and ``crc_extra``; ``tests/mavlink/test_codec_fast.py`` checks that
both paths give the same bytes and the same messages). Everything else, and every signed
frame, still goes through pymavlink.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as dialect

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
    positional_builder,
)
from .wire_items import float_to_wire_int, wire_int_to_float

__all__ = [
    "FAST_DECODERS",
    "FastDecoder",
    "PEEK_LAYOUTS",
    "V1_BASE_LEN",
    "fast_encode",
    "from_pymavlink",
    "to_pymavlink",
]

# Extension layouts pymavlink's dialect does not know (wire order: base fields by size, then
# extensions in XML order). Payloads shorter than these are zero-padded, as MAVLink 2 trims.
_COUNT_EXT = struct.Struct("<HBBBI")  # count, target_system, target_component, mission_type, opaque_id
_ACK_EXT = struct.Struct("<BBBBI")  # target_system, target_component, type, mission_type, opaque_id
_CURRENT_EXT = struct.Struct("<HHBBIII")  # seq, total, state, mode, mission_id, fence_id, rally_id

# MAVLink 1 payload lengths without extensions, for the messages we send.
V1_BASE_LEN = {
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


def to_pymavlink(m: Message) -> tuple[Any, bytes | None]:
    """The pymavlink message for ``m``, and our own payload when the dialect lacks its extensions."""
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
        return d.MAVLink_mission_clear_all_message(m.target_system, m.target_component, m.mission_type), None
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


def _padded(payload: bytes, layout: struct.Struct) -> tuple[Any, ...]:
    return layout.unpack(payload[: layout.size].ljust(layout.size, b"\0"))


def from_pymavlink(raw: Any, payload: bytes, version: int) -> Message:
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
    if name in ("MISSION_REQUEST_LIST", "MISSION_CLEAR_ALL"):  # the same three fields
        kind = MissionRequestList if name == "MISSION_REQUEST_LIST" else MissionClearAll
        return kind(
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


# -- fast paths ------------------------------------------------------------------------------

_ITEM_INT = dialect.MAVLink_mission_item_int_message.unpacker  # "<ffffiifHHBBBBBB", 38 bytes
_ITEM_FLOAT = dialect.MAVLink_mission_item_message.unpacker  # "<fffffffHHBBBBBB", 38 bytes
_REQUEST = dialect.MAVLink_mission_request_int_message.unpacker  # "<HBBB": seq, ts, tc, type
_TARGETS_TYPE = dialect.MAVLink_mission_request_list_message.unpacker  # "<BBB": ts, tc, type
_ID_ITEM_INT = dialect.MAVLink_mission_item_int_message.id
_ID_ITEM = dialect.MAVLink_mission_item_message.id
_ID_REQUEST_INT = dialect.MAVLink_mission_request_int_message.id
_ID_REQUEST = dialect.MAVLink_mission_request_message.id
_ID_COUNT = dialect.MAVLink_mission_count_message.id
_ID_ACK = dialect.MAVLink_mission_ack_message.id
_ID_LIST = dialect.MAVLink_mission_request_list_message.id
_ID_CLEAR = dialect.MAVLink_mission_clear_all_message.id


def _crc_extra(msgid: int) -> int:
    return int(dialect.mavlink_map[msgid].crc_extra)


def fast_encode(m: Message) -> tuple[int, int, bytes, int] | None:
    """(msgid, CRC_EXTRA, full payload, MAVLink 1 payload length) for a transfer message.

    None for every message without a fast path (the caller then uses pymavlink).

    Raises:
        struct.error, TypeError, OverflowError: a field does not fit its wire type.
    """
    if isinstance(m, MissionItemInt):
        if m.legacy:
            return None
        payload = _ITEM_INT.pack(
            m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z, m.seq, m.command,
            m.target_system, m.target_component, m.frame, m.current, m.autocontinue, m.mission_type,
        )  # fmt: skip
        return _ID_ITEM_INT, _CRC_ITEM_INT, payload, 37
    if isinstance(m, MissionRequest):
        payload = _REQUEST.pack(m.seq, m.target_system, m.target_component, m.mission_type)
        if m.legacy:
            return _ID_REQUEST, _CRC_REQUEST, payload, 4
        return _ID_REQUEST_INT, _CRC_REQUEST_INT, payload, 4
    if isinstance(m, MissionAck):
        payload = _ACK_EXT.pack(m.target_system, m.target_component, m.result, m.mission_type, m.opaque_id)
        return _ID_ACK, _CRC_ACK, payload, 3
    if isinstance(m, MissionCount):
        payload = _COUNT_EXT.pack(m.count, m.target_system, m.target_component, m.mission_type, m.opaque_id)
        return _ID_COUNT, _CRC_COUNT, payload, 4
    if isinstance(m, MissionRequestList):
        return _ID_LIST, _CRC_LIST, _TARGETS_TYPE.pack(m.target_system, m.target_component, m.mission_type), 2
    if isinstance(m, MissionClearAll):
        return (
            _ID_CLEAR,
            _CRC_CLEAR,
            _TARGETS_TYPE.pack(m.target_system, m.target_component, m.mission_type),
            2,
        )
    return None


_CRC_ITEM_INT = _crc_extra(_ID_ITEM_INT)
_CRC_REQUEST = _crc_extra(_ID_REQUEST)
_CRC_REQUEST_INT = _crc_extra(_ID_REQUEST_INT)
_CRC_ACK = _crc_extra(_ID_ACK)
_CRC_COUNT = _crc_extra(_ID_COUNT)
_CRC_LIST = _crc_extra(_ID_LIST)
_CRC_CLEAR = _crc_extra(_ID_CLEAR)


# Decoded messages are built positionally (``messages.positional_builder``): one per frame
# received, and a frozen dataclass's keyword ``__init__`` costs twice as much.
_BUILD_ITEM_INT = positional_builder(
    MissionItemInt,
    ("param1", "param2", "param3", "param4", "x", "y", "z", "seq", "command", "target_system",
     "target_component", "frame", "current", "autocontinue", "mission_type",  # _ITEM_INT's order
     "legacy", "src_system", "src_component", "mavlink_version"),
)  # fmt: skip
_BUILD_REQUEST = positional_builder(
    MissionRequest,
    ("seq", "target_system", "target_component", "mission_type",  # _REQUEST's order
     "legacy", "src_system", "src_component", "mavlink_version"),
)  # fmt: skip


def _item_int(p: bytes, src_system: int, src_component: int, version: int) -> Message:
    return _BUILD_ITEM_INT(*_ITEM_INT.unpack_from(p), False, src_system, src_component, version)


def _item_float(p: bytes, src_system: int, src_component: int, version: int) -> Message:
    p1, p2, p3, p4, x, y, z, seq, command, ts, tc, frame, current, auto, mt = _ITEM_FLOAT.unpack_from(p)
    return MissionItemInt(
        target_system=ts, target_component=tc, seq=seq, frame=frame, command=command, current=current,
        autocontinue=auto, param1=p1, param2=p2, param3=p3, param4=p4,
        x=float_to_wire_int(x, frame), y=float_to_wire_int(y, frame), z=z, mission_type=mt, legacy=True,
        src_system=src_system, src_component=src_component, mavlink_version=version,
    )  # fmt: skip


def _request(legacy: bool) -> Callable[[bytes, int, int, int], Message]:
    def build(p: bytes, src_system: int, src_component: int, version: int) -> Message:
        return _BUILD_REQUEST(*_REQUEST.unpack_from(p), legacy, src_system, src_component, version)

    return build


def _count(p: bytes, src_system: int, src_component: int, version: int) -> Message:
    count, ts, tc, mission_type, opaque_id = _COUNT_EXT.unpack_from(p)
    return MissionCount(
        target_system=ts, target_component=tc, count=count, mission_type=mission_type, opaque_id=opaque_id,
        src_system=src_system, src_component=src_component, mavlink_version=version,
    )  # fmt: skip


def _ack(p: bytes, src_system: int, src_component: int, version: int) -> Message:
    ts, tc, result, mission_type, opaque_id = _ACK_EXT.unpack_from(p)
    return MissionAck(
        target_system=ts, target_component=tc, result=result, mission_type=mission_type, opaque_id=opaque_id,
        src_system=src_system, src_component=src_component, mavlink_version=version,
    )  # fmt: skip


def _targets_type(
    cls: type[MissionRequestList] | type[MissionClearAll],
) -> Callable[[bytes, int, int, int], Message]:
    def build(p: bytes, src_system: int, src_component: int, version: int) -> Message:
        ts, tc, mission_type = _TARGETS_TYPE.unpack_from(p)
        return cls(
            target_system=ts, target_component=tc, mission_type=mission_type,
            src_system=src_system, src_component=src_component, mavlink_version=version,
        )  # fmt: skip

    return build


FastDecoder = tuple[int, int, Callable[[bytes, int, int, int], Message]]
"""(CRC_EXTRA, payload size with every extension, build(payload, src_system, src_component,
mavlink_version)); the payload given to ``build`` is zero-padded to at least that size."""

FAST_DECODERS: dict[int, FastDecoder] = {
    _ID_ITEM_INT: (_CRC_ITEM_INT, _ITEM_INT.size, _item_int),
    _ID_ITEM: (_crc_extra(_ID_ITEM), _ITEM_FLOAT.size, _item_float),
    _ID_REQUEST_INT: (_CRC_REQUEST_INT, _REQUEST.size, _request(False)),
    _ID_REQUEST: (_CRC_REQUEST, _REQUEST.size, _request(True)),
    _ID_COUNT: (_CRC_COUNT, _COUNT_EXT.size, _count),
    _ID_ACK: (_CRC_ACK, _ACK_EXT.size, _ack),
    _ID_LIST: (_CRC_LIST, _TARGETS_TYPE.size, _targets_type(MissionRequestList)),
    _ID_CLEAR: (_CRC_CLEAR, _TARGETS_TYPE.size, _targets_type(MissionClearAll)),
}
"""Fast decoders by message id, for unsigned frames (signed ones go through pymavlink)."""

PEEK_LAYOUTS: dict[int, tuple[type[Message], int, int, int, int, int]] = {
    _ID_ITEM_INT: (MissionItemInt, _CRC_ITEM_INT, 28, 32, 37, _ITEM_INT.size),
    _ID_REQUEST_INT: (MissionRequest, _CRC_REQUEST_INT, 0, 2, 4, _REQUEST.size),
    _ID_REQUEST: (MissionRequest, _CRC_REQUEST, 0, 2, 4, _REQUEST.size),
}
"""For ``frames.peek_frame``: message id -> (the class it decodes to, CRC_EXTRA, payload offsets
of seq (uint16), target_system (target_component follows) and mission_type, and the payload's
full length, extensions included, which the fast decoder unpacks). The legacy float
MISSION_ITEM is left out: its decode can refuse a value (``float_to_wire_int``), and a peeked
frame must always decode."""
