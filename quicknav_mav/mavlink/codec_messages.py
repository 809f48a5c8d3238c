"""pymavlink message objects <-> our message classes, both directions, one type at a time.

Layer: adapters (mavlink). With ``codec.py`` the only modules that import pymavlink (its
generated ``ardupilotmega`` dialect; never ``mavutil``). ``MavCodec`` does the framing and the
error mapping; this module only maps fields.

pymavlink's shipped dialect predates the ``opaque_id`` and ``mission_id`` extensions of
MISSION_COUNT, MISSION_ACK and MISSION_CURRENT, so those are packed and unpacked here with our
own layouts (extensions never change a message's CRC_EXTRA).
"""

from __future__ import annotations

import struct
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
)
from .wire_items import float_to_wire_int, wire_int_to_float

__all__ = ["V1_BASE_LEN", "from_pymavlink", "to_pymavlink"]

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
