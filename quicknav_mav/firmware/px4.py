"""What PX4 keeps of a mission item: ``parse_mavlink_mission_item`` and its inverse, and the plan id.

Layer: core (firmware). Standard library and the sibling ``numbers``/``item``.

Read from ``src/modules/mavlink/mavlink_mission.cpp`` (``MavlinkMissionManager::
parse_mavlink_mission_item``, ``format_mavlink_mission_item``, ``crc32_for_mission_item``) and
``mission_item_s`` in ``src/modules/navigator/navigation.h``. PX4 turns each MISSION_ITEM_INT
into a ``mission_item_s`` (double lat/lon, float altitude and a union of named floats) and
back. Two kinds of item, by frame:

* **global frames** (0, 3 and, in MISSION_ITEM_INT's "int mode", 5, 6): a position plus the
  few params the command names (waypoint hold time and acceptance radius, yaw...). They read
  back in frame 5 or 6 with the other params 0, yaw wrapped into [0, 360).
* **MAV_FRAME_MISSION** (2): the seven params as floats, kept (DO_JUMP's as int16/uint16).

Any other frame (terrain, local) is MAV_MISSION_UNSUPPORTED_FRAME, and a command outside the
frame's list MAV_MISSION_UNSUPPORTED (so DO_LAND_START with a position, as ArduPilot plans
carry it, is refused: QGroundControl sends it in frame 2 to PX4, its PR #4665).

The plan id (``opaque_id``, MISSION_CURRENT.mission_id) is ``crc32part`` (NuttX: the reflected
CRC-32 table without the initial and final inversion) chained over each item as it was *sent*:
frame, command, autocontinue and the seven params, x and y as their int32 bits.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Iterable
from dataclasses import dataclass

from .item import WireItem
from .numbers import f32, to_signed, to_unsigned

__all__ = [
    "GLOBAL_COMMANDS",
    "MISSION_FRAME_COMMANDS",
    "Refused",
    "crc32part",
    "plan_id",
    "refusal",
    "stored",
    "yaw_read_back",
]

UNSUPPORTED_FRAME, UNSUPPORTED, INVALID_PARAM1, ERROR = 2, 3, 6, 1

_GLOBAL_FRAMES = frozenset({0, 3, 5, 6})
_RELATIVE_FRAMES = frozenset({3, 6})
_MISSION_FRAME = 2

GLOBAL_COMMANDS: frozenset[int] = frozenset(
    {16, 17, 19, 21, 22, 31, 80, 201, 195, 84, 85, 4501, 5000, 5001, 5002, 5003, 5004, 5100}
)
"""Commands ``parse_mavlink_mission_item`` takes with a global position: WAYPOINT, LOITER_UNLIM,
LOITER_TIME, LAND, TAKEOFF, LOITER_TO_ALT, NAV_ROI / DO_SET_ROI (ROI_LOCATION or ROI_NONE only),
DO_SET_ROI_LOCATION, VTOL_TAKEOFF, VTOL_LAND, CONDITION_GATE, the fence and rally commands."""

MISSION_FRAME_COMMANDS: frozenset[int] = frozenset(
    {177, 80, 201, 42600, 211, 178, 179, 189, 2003, 203, 204, 205, 1000, 532, 1001, 2000, 2001, 2500,
     2501, 200, 206, 260, 214, 530, 534, 3000, 93, 20, 196, 197, 112, 114, 187}
)  # fmt: skip
"""Commands it takes in MAV_FRAME_MISSION (DO_JUMP, ROI modes NONE/WPNEXT/WPINDEX, winch, gripper,
speed, home, land start, camera, gimbal, VTOL transition, NAV_DELAY, RTL, ROI offsets, delays,
DO_SET_ACTUATOR)."""

_NOT_IN_MISSION = frozenset({5001, 5002, 5003, 5004, 5100})
"""Fence and rally commands parse, but ``handle_mission_item`` answers a MISSION list holding one
with MAV_MISSION_ERROR (``check_failed``)."""

_MAV_ROI_NONE, _MAV_ROI_WPNEXT, _MAV_ROI_WPINDEX, _MAV_ROI_LOCATION = 0, 1, 2, 3
_NAV_ROI, _DO_SET_ROI = 80, 201


@dataclass(frozen=True, slots=True)
class Refused:
    """An item PX4 refuses: its MAV_MISSION_RESULT and the field at fault."""

    result: int
    field: str
    why: str


def _roi_mode(param1: float) -> int:
    """param1 as PX4's ``(int)`` cast reads an ROI mode; -1 (no mode) where C leaves it undefined."""
    return int(param1) if math.isfinite(param1) else -1


def refusal(item: WireItem, mission_type: int = 0) -> Refused | None:
    """What ``parse_mavlink_mission_item`` (and ``handle_mission_item``) answers instead of storing."""
    command = item.command
    if item.frame in _GLOBAL_FRAMES:
        if command not in GLOBAL_COMMANDS:
            return Refused(
                UNSUPPORTED,
                "command",
                f"PX4 takes this command only in frame 2 (MAV_FRAME_MISSION), not {item.frame}"
                if command in MISSION_FRAME_COMMANDS
                else "PX4 does not take this command with a position",
            )
        # PX4 casts param1 with ``(int)``: for NaN or an infinity that is undefined in C (0 on an
        # ARM flight controller, INT_MIN on x86 SITL), so an unset ROI mode is taken as refused.
        if command in (_NAV_ROI, _DO_SET_ROI) and _roi_mode(item.param1) not in (_MAV_ROI_LOCATION, _MAV_ROI_NONE):
            return Refused(
                INVALID_PARAM1, "param1", "with a position PX4 takes only ROI_LOCATION (3) or ROI_NONE (0)"
            )
    elif item.frame == _MISSION_FRAME:
        if command not in MISSION_FRAME_COMMANDS:
            return Refused(
                UNSUPPORTED,
                "command",
                "PX4 needs a global frame for this command"
                if command in GLOBAL_COMMANDS
                else "PX4 does not take this command in frame 2",
            )
        if command in (_NAV_ROI, _DO_SET_ROI):
            mode = _roi_mode(item.param1)
            if mode not in (_MAV_ROI_NONE, _MAV_ROI_WPNEXT, _MAV_ROI_WPINDEX):
                return Refused(INVALID_PARAM1, "param1", "in frame 2 PX4 takes only ROI modes 0, 1 and 2")
    else:
        return Refused(
            UNSUPPORTED_FRAME, "frame", "PX4 takes only frames 0, 2, 3, 5 and 6 (no terrain, no local)"
        )
    if mission_type == 0 and command in _NOT_IN_MISSION:
        return Refused(ERROR, "command", "fence and rally commands are refused in a mission")
    return None


_RADIANS = f32(f32(math.pi) / 180.0)
_DEGREES = f32(180.0 / f32(math.pi))
_TWO_PI = f32(2.0 * math.pi)
_INV_TWO_PI = f32(1.0 / _TWO_PI)


def yaw_read_back(degrees: float) -> float:
    """``math::degrees(wrap_2pi(math::radians(param4)))`` in float32, as PX4 stores and returns yaw.

    NaN stays NaN (every comparison in ``matrix::wrap`` is false for it); -90 reads back as
    about 270.
    """
    if not math.isfinite(degrees):
        return math.nan
    radians = f32(f32(degrees) * _RADIANS)
    if not (0.0 <= radians < _TWO_PI):
        wraps = math.floor(f32(radians * _INV_TWO_PI))
        radians = f32(radians - f32(_TWO_PI * wraps))
    return f32(radians * _DEGREES)


def _bool(value: float) -> float:
    return 1.0 if value > 0 else 0.0


def stored(item: WireItem) -> WireItem:
    """What a download returns for an accepted ``item``, in MISSION_ITEM_INT ("int mode").

    ``current`` is left as sent (PX4 marks the current seq on download; the caller sets it).
    """
    autocontinue = item.autocontinue & 1  # a one-bit field of mission_item_s
    command = _DO_SET_ROI if item.command == _NAV_ROI else item.command  # both become NAV_CMD_DO_SET_ROI
    if item.frame == _MISSION_FRAME:
        p1, p2 = item.param1, item.param2
        if command == 177:  # do_jump_mission_index (int16), do_jump_repeat_count (uint16)
            p1, p2 = float(to_signed(item.param1, 16)), float(to_unsigned(item.param2, 16))
        # params[4..5] = (double)x, a float32 field: integers beyond 2**24 lose bits.
        x, y = round(f32(float(item.x))), round(f32(float(item.y)))
        return WireItem(
            frame=_MISSION_FRAME, command=command, current=item.current, autocontinue=autocontinue,
            param1=p1, param2=p2, param3=item.param3, param4=item.param4, x=x, y=y, z=item.z,
        )  # fmt: skip
    p1 = p2 = p3 = p4 = 0.0
    if command == 16:
        p1, p2, p4 = item.param1, item.param2, yaw_read_back(item.param4)
    elif command == 17:
        p3, p4 = item.param3, yaw_read_back(item.param4)
    elif command == 19:
        p1, p2, p3, p4 = item.param1, _bool(item.param2), item.param3, _bool(item.param4)
    elif command == 21:
        p2, p4 = float(to_unsigned(item.param2, 16)), yaw_read_back(item.param4)
    elif command in (22, 84, 85):
        p4 = yaw_read_back(item.param4)
    elif command == 31:
        p1, p2, p4 = _bool(item.param1), item.param2, _bool(item.param4)
    elif command in (5001, 5002):
        p1 = float(to_unsigned(f32(item.param1 + 0.5), 16))  # vertex_count = (uint16_t)(param1 + 0.5f)
    elif command in (5003, 5004):
        p1 = item.param1
    frame = 6 if item.frame in _RELATIVE_FRAMES else 5
    return WireItem(
        frame=frame, command=command, current=item.current, autocontinue=autocontinue,
        param1=p1, param2=p2, param3=p3, param4=p4, x=item.x, y=item.y, z=item.z,
    )  # fmt: skip


_CRC_ITEM = struct.Struct("<BHB4fiif")
"""``CrcMissionItem_t`` as ``crc32_for_mission_item`` fills it: frame, command, autocontinue, then
params[0..6] as float32 (x and y are the int32 bits, copied through a float field). The struct's
definition was not in the sources read; packed is assumed (an unpacked one would hash padding)."""


def crc32part(data: bytes, crc: int = 0) -> int:
    """NuttX ``crc32part``: the reflected CRC-32 (0xEDB88320) with no inversion in or out."""
    return zlib.crc32(data, crc ^ 0xFFFFFFFF) ^ 0xFFFFFFFF


def plan_id(items: Iterable[WireItem]) -> int:
    """The plan id PX4 reports for items uploaded in this order (0 for none)."""
    crc = 0
    for item in items:
        packed = _CRC_ITEM.pack(
            item.frame & 0xFF, item.command & 0xFFFF, item.autocontinue & 0xFF,
            item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z,
        )  # fmt: skip
        crc = crc32part(packed, crc)
    return crc
