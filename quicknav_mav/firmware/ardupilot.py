"""What ArduPilot keeps of a mission item: the ``AP_Mission`` table and its two functions.

Layer: core (firmware). Standard library and the sibling ``numbers``/``item``/``vehicle``.

Read from ``libraries/AP_Mission/AP_Mission.cpp`` (``sanity_check_params``,
``mavlink_int_to_mission_cmd``, ``mission_cmd_to_mavlink_int``, ``stored_in_location``) and the
``Mission_Command``/``Content`` structs of ``AP_Mission.h``. ArduPilot packs every item into a
15-byte record: the command id, a 16-bit ``p1`` and 12 bytes of ``Content`` (a ``Location`` of
24-bit altitude in cm, degE7 lat/lng and flags, or a command-specific struct). What fits is
kept; every other param reads back as 0. ``stored`` returns the item a download returns;
``refusal`` the MAV_MISSION_RESULT the upload gets instead, with the field it names.

Each entry of ``COMMANDS`` says, per param, what the C++ does with it (``Keep``); the ``why``
of each kind is what the upload warnings say. Commands missing from the table are refused with
MAV_MISSION_UNSUPPORTED, as the ``default:`` of ``mavlink_int_to_mission_cmd`` does, except those
in ``NOT_READ`` (newer commands whose storage layout was not read: accepted and assumed kept).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from enum import Enum

from .item import WireItem
from .numbers import f32, to_signed, to_unsigned
from .vehicle import Vehicle

__all__ = [
    "COMMANDS",
    "LOCATION_ALT_MAX_M",
    "NOT_READ",
    "ApCommand",
    "Keep",
    "Refused",
    "kept_altitude_m",
    "refusal",
    "stored",
]

Version = tuple[int, int]

LOCATION_ALT_MAX_M = 83000.0
"""``Location.h``: a 24-bit altitude in cm holds +-83 km; ``mavlink_int_to_mission_cmd`` refuses
``fabsf(z) >= LOCATION_ALT_MAX_M`` with MAV_MISSION_INVALID_PARAM7."""

# MAV_MISSION_RESULT values the table uses (common.xml).
INVALID = 5
UNSUPPORTED = 3
UNSUPPORTED_FRAME = 2
INVALID_PARAM = (6, 7, 8, 9)  # INVALID_PARAM1..4
INVALID_PARAM5_X, INVALID_PARAM6_Y, INVALID_PARAM7 = 10, 11, 12

_ABSOLUTE_FRAMES = frozenset({0, 2, 5})  # GLOBAL, MISSION, GLOBAL_INT: relative_alt = 0
_RELATIVE_FRAMES = frozenset({3, 6})
_TERRAIN_FRAMES = frozenset({10, 11})
_STORED_FRAMES = _ABSOLUTE_FRAMES | _RELATIVE_FRAMES | _TERRAIN_FRAMES  # every frame a location keeps


class Keep(Enum):
    """What ``mavlink_int_to_mission_cmd`` does with one param; the value is the warning's why."""

    DROP = "is not stored"
    FLOAT = "is kept as a float32"
    U8 = "is stored as a whole number 0..255"
    U16 = "is stored as a whole number 0..65535"
    I8 = "is stored as a whole number -128..127"
    I16 = "is stored as a whole number -32768..32767"
    POSITIVE = "is stored as one bit (above 0 or not)"
    CCW_SIGN = "is stored as a direction bit (-1 or 1)"
    SIGNED_U16 = "is stored as a whole magnitude 0..65535 and a direction bit"
    U16_MAX255 = "is stored in 8 bits: whole metres, at most 255"
    CENTI_U16 = "is stored in hundredths, 16 bits"
    CENTI_U16_X = "is stored in hundredths, 16 bits (read back times 0.01f)"
    TURNS = "is stored in 8 bits: whole turns, at most 255 (1/256 below one turn from 4.6)"
    TURNS_RADIUS = "is stored in 8 bits: whole metres (tens of metres above 255 m from 4.3)"


@dataclass(frozen=True, slots=True)
class ApCommand:
    """How ArduPilot stores one MAV_CMD.

    Attributes:
        name: the command's MAVLink name without MAV_CMD_.
        params: what happens to param1..4.
        location: ``stored_in_location``: x/y/z are a checked, stored ``Location``.
        xyz: for other commands, what happens to x, y and z (all dropped but the DIGICAM ones).
        nan_ok: params (1..4) ``sanity_check_params`` lets be NaN; NaN anywhere else is refused.
        plane: ArduPlane's own param handling (``#if APM_BUILD_TYPE(APM_BUILD_ArduPlane)``).
        refused_on: vehicles whose build answers MAV_MISSION_UNSUPPORTED, from ``since`` on.
        since: the first ArduPilot version of ``refused_on``.
    """

    name: str
    params: tuple[Keep, Keep, Keep, Keep]
    location: bool = False
    xyz: tuple[Keep, Keep, Keep] = (Keep.DROP, Keep.DROP, Keep.DROP)
    nan_ok: frozenset[int] = frozenset()
    plane: tuple[Keep, Keep, Keep, Keep] | None = None
    refused_on: frozenset[Vehicle] = frozenset()
    since: Version = (0, 0)


_D, _F, _U8, _U16, _I8, _I16 = Keep.DROP, Keep.FLOAT, Keep.U8, Keep.U16, Keep.I8, Keep.I16
_P4 = frozenset({4})


def _cmd(name: str, *params: Keep, **extra: object) -> ApCommand:
    padded = (*params, *([_D] * (4 - len(params))))
    return ApCommand(name, (padded[0], padded[1], padded[2], padded[3]), **extra)  # type: ignore[arg-type]


COMMANDS: dict[int, ApCommand] = {
    16: _cmd(
        "NAV_WAYPOINT", _U16, location=True, nan_ok=_P4, plane=(_D, Keep.U16_MAX255, Keep.U16_MAX255, _D)
    ),
    17: _cmd("NAV_LOITER_UNLIM", _D, _D, Keep.SIGNED_U16, location=True),
    18: _cmd("NAV_LOITER_TURNS", Keep.TURNS, _D, Keep.TURNS_RADIUS, Keep.POSITIVE, location=True),
    19: _cmd("NAV_LOITER_TIME", _U16, _D, Keep.CCW_SIGN, Keep.POSITIVE, location=True),
    20: _cmd("NAV_RETURN_TO_LAUNCH"),
    21: _cmd("NAV_LAND", _U16, _D, _D, Keep.CCW_SIGN, location=True, nan_ok=_P4),
    22: _cmd("NAV_TAKEOFF", _U16, location=True, nan_ok=_P4),
    30: _cmd("NAV_CONTINUE_AND_CHANGE_ALT", _U16, location=True),
    31: _cmd("NAV_LOITER_TO_ALT", _D, Keep.SIGNED_U16, _D, Keep.POSITIVE, location=True),
    82: _cmd("NAV_SPLINE_WAYPOINT", _U16, location=True, refused_on=frozenset({Vehicle.PLANE}), since=(4, 2)),
    83: _cmd("NAV_ALTITUDE_WAIT", _F, _F, _U8),
    84: _cmd("NAV_VTOL_TAKEOFF", location=True, nan_ok=_P4),
    85: _cmd("NAV_VTOL_LAND", _U16, location=True, nan_ok=frozenset({3, 4})),
    92: _cmd("NAV_GUIDED_ENABLE", _U16, location=True),
    93: _cmd("NAV_DELAY", _F, _I8, _I8, _I8),
    94: _cmd("NAV_PAYLOAD_PLACE", Keep.CENTI_U16, location=True),
    112: _cmd("CONDITION_DELAY", _F),
    114: _cmd("CONDITION_DISTANCE", _F),
    115: _cmd("CONDITION_YAW", _F, _F, _I8, _U8),
    176: _cmd("DO_SET_MODE", _U16),
    177: _cmd("DO_JUMP", _U16, _I16),
    178: _cmd("DO_CHANGE_SPEED", _U8, _F, _F),
    179: _cmd("DO_SET_HOME", _U16, location=True),
    181: _cmd("DO_SET_RELAY", _U8, _U8),
    182: _cmd("DO_REPEAT_RELAY", _U8, _I16, _F),
    183: _cmd("DO_SET_SERVO", _U8, _U16),
    184: _cmd("DO_REPEAT_SERVO", _U8, _U16, _I16, _F),
    189: _cmd("DO_LAND_START", location=True),
    191: _cmd("DO_GO_AROUND", location=True),
    194: _cmd("DO_SET_REVERSE", _U16),
    201: _cmd("DO_SET_ROI", _U16, location=True),
    202: _cmd("DO_DIGICAM_CONFIGURE", _U8, _U16, _U8, _U16, xyz=(_U8, _U8, _F)),
    203: _cmd("DO_DIGICAM_CONTROL", _U8, _U8, _I8, _U8, xyz=(_U8, _U8, _D)),
    205: _cmd("DO_MOUNT_CONTROL", _F, _F, _F),
    206: _cmd("DO_SET_CAM_TRIGG_DIST", _F, _D, _U8),
    207: _cmd("DO_FENCE_ENABLE", _U16),
    208: _cmd("DO_PARACHUTE", _U16),
    210: _cmd("DO_INVERTED_FLIGHT", _U16),
    211: _cmd("DO_GRIPPER", _U8, _U8),
    212: _cmd("DO_AUTOTUNE_ENABLE", _U16),
    213: _cmd("NAV_SET_YAW_SPEED", _F, _F, _U8),
    215: _cmd("DO_SET_RESUME_REPEAT_DIST", _U16),
    216: _cmd("DO_SPRAYER", _U16),
    217: _cmd("DO_SEND_SCRIPT_MESSAGE", _U16, _F, _F, _F),
    218: _cmd("DO_AUX_FUNCTION", _U16, _U8),
    222: _cmd("DO_GUIDED_LIMITS", _U16, _F, _F, _F),
    223: _cmd("DO_ENGINE_CONTROL", Keep.POSITIVE, Keep.POSITIVE, Keep.CENTI_U16_X),
    3000: _cmd("DO_VTOL_TRANSITION", _U8),
    42600: _cmd("DO_WINCH", _U8, _U8, _F, _F),
}
"""Every MAV_CMD ``mavlink_int_to_mission_cmd`` converts, as read (see the module docstring)."""

NOT_READ: frozenset[int] = frozenset(
    {193, 600, 601, 1000, 2000, 2001, 2500, 2501, 531, 532, 534, 42702, 42703}
)
"""Commands newer ArduPilot takes in missions (DO_PAUSE_CONTINUE, JUMP_TAG, DO_JUMP_TAG,
GIMBAL_MANAGER_PITCHYAW, camera and video, NAV_SCRIPT_TIME, NAV_ATTITUDE_TIME) whose storage
layout was not read: the model accepts them and expects them back as sent (a difference then
fails verification, which is safe)."""


@dataclass(frozen=True, slots=True)
class Refused:
    """An item ArduPilot refuses: its MAV_MISSION_RESULT and the field at fault."""

    result: int
    field: str
    why: str


def _version_at_least(version: Version, since: Version) -> bool:
    return version >= since


def refusal(item: WireItem, vehicle: Vehicle, version: Version) -> Refused | None:
    """What ``mavlink_int_to_mission_cmd`` answers for ``item`` instead of storing it, if anything.

    The checks run in the firmware's order: NaN/inf params (``sanity_check_params``), command 0,
    unknown command, the command's own refusals, then the location (x, y, z, frame).
    """
    spec = COMMANDS.get(item.command)
    nan_ok = spec.nan_ok if spec is not None else frozenset()
    params = (item.param1, item.param2, item.param3, item.param4)
    # A finite sum means four finite params (an inf or NaN makes the sum inf or NaN): the
    # usual item skips the checks one by one.
    if not math.isfinite(sum(params)):
        for index, value in enumerate(params, start=1):
            if math.isinf(value) or (math.isnan(value) and index not in nan_ok):
                kind = "infinite" if math.isinf(value) else "NaN"
                return Refused(
                    INVALID_PARAM[index - 1], f"param{index}", f"{kind} is refused by sanity_check_params"
                )
    if item.command == 0:
        return Refused(INVALID, "command", "command 0 is reserved")
    if spec is None:
        if item.command in NOT_READ:
            return None
        return Refused(UNSUPPORTED, "command", "ArduPilot does not know this command in a mission")
    if vehicle in spec.refused_on and _version_at_least(version, spec.since):
        return Refused(UNSUPPORTED, "command", f"Ardu{vehicle.value.capitalize()} refuses it")
    if not spec.location:
        return None
    if abs(item.x) > 900_000_000:
        return Refused(INVALID_PARAM5_X, "x", "latitude beyond +-90 degrees (check_lat)")
    if abs(item.y) > 1_800_000_000:
        return Refused(INVALID_PARAM6_Y, "y", "longitude beyond +-180 degrees (check_lng)")
    if math.isnan(item.z) or abs(item.z) >= LOCATION_ALT_MAX_M:
        return Refused(INVALID_PARAM7, "z", "altitude NaN or beyond +-83 km (24-bit cm)")
    if item.frame not in _STORED_FRAMES:
        return Refused(UNSUPPORTED_FRAME, "frame", "only global frames (0, 2, 3, 5, 6, 10, 11) are stored")
    return None


def _turns(value: float, version: Version) -> tuple[int, float]:
    """NAV_LOITER_TURNS param1: the low byte of p1 and the value read back."""
    if version < (4, 3):
        low = to_unsigned(value, 16) & 0xFF  # (num_turns & 0x00FF): wraps before PR #20731
        return low, float(low)
    if version >= (4, 6) and 0.0 < value < 1.0:
        low = to_unsigned(value * 256.0, 8)  # PR #25873: fractional turns in 1/256
        return low, f32(low / 256.0)
    low = to_unsigned(min(255.0, value), 16)
    return low, float(low)


def _turns_radius(value: float, version: Version) -> float:
    """NAV_LOITER_TURNS param3: the signed radius read back (high byte of p1)."""
    magnitude = abs(value)
    if version < (4, 3):
        radius = float(to_unsigned(magnitude, 16) & 0xFF)  # (radius_m << 8) in a uint16: wraps
    elif magnitude <= 255.0:
        radius = float(to_unsigned(magnitude, 8))
    else:
        radius = float(to_unsigned(min(255.0, f32(magnitude * f32(0.1))), 8) * 10)  # PR #20735
    return -radius if value < 0 else radius


def _kept(kind: Keep, value: float, version: Version) -> float:
    if kind is Keep.DROP:
        return 0.0
    if kind is Keep.FLOAT:
        return value
    if kind is Keep.U8:
        return float(to_unsigned(value, 8))
    if kind is Keep.U16:
        return float(to_unsigned(value, 16))
    if kind is Keep.I8:
        return float(to_signed(value, 8))
    if kind is Keep.I16:
        return float(to_signed(value, 16))
    if kind is Keep.POSITIVE:
        return 1.0 if value > 0 else 0.0
    if kind is Keep.CCW_SIGN:
        return -1.0 if value < 0 else 1.0
    if kind is Keep.SIGNED_U16:
        magnitude = float(to_unsigned(abs(value), 16))
        return -magnitude if value < 0 else magnitude
    if kind is Keep.U16_MAX255:
        return float(min(0xFF, to_unsigned(value, 16)))
    if kind is Keep.CENTI_U16:  # NAV_PAYLOAD_PLACE: p1 = param1*100, back p1/100.0f
        return f32(to_unsigned(f32(value * 100.0), 16) / 100.0)
    if kind is Keep.CENTI_U16_X:  # DO_ENGINE_CONTROL: height_delay_cm*0.01f
        return f32(to_unsigned(f32(value * 100.0), 16) * f32(0.01))
    if kind is Keep.TURNS:
        return _turns(value, version)[1]
    return _turns_radius(value, version)


def _read_back_cm(centimetres: int, terrain: bool) -> float:
    # mission_cmd_to_mavlink_int: alt / 100.0f, or alt * 0.01f for terrain altitudes
    if terrain:
        return f32(centimetres * f32(0.01))
    return f32(centimetres / 100.0)


@functools.lru_cache(maxsize=4096)  # pure, and altitudes repeat through a mission
def stored_altitude_m(z: float, terrain: bool = False) -> float:
    """An altitude as ArduPilot reads it back: ``int32(z * 100.0f)`` cm, then ``/ 100.0f``.

    Terrain altitudes read back as ``alt * 0.01f`` (``mission_cmd_to_mavlink_int``), which can
    differ from ``/ 100.0f`` in the last bit.
    """
    return _read_back_cm(to_signed(f32(f32(z) * 100.0), 32), terrain)


def kept_altitude_m(z: float, terrain: bool = False) -> float:
    """The float32 nearest ``z`` that ArduPilot reads back exactly as sent.

    Every read-back altitude is ``cm / 100.0f`` for some whole ``cm``; it is kept exactly when
    ``int32(it * 100.0f)`` gives that ``cm`` again, which fails for a few ``cm`` (the product
    lands a hair under it and truncates). Those take the neighbouring centimetre.
    """
    target = round(f32(z) * 100.0)
    for centimetres in (target, target + 1, target - 1, target + 2, target - 2):
        candidate = _read_back_cm(centimetres, terrain)
        if stored_altitude_m(candidate, terrain) == candidate:
            return candidate
    return stored_altitude_m(z, terrain)  # pragma: no cover - two neighbours always hold one


def stored(item: WireItem, vehicle: Vehicle, version: Version) -> WireItem:
    """What a download returns for an accepted ``item`` (``refusal`` is None for it).

    ``current`` reads back 0 (no mission running) and ``autocontinue`` 1, as
    ``MissionItemProtocol_Waypoints::get_item`` sets them.
    """
    spec = COMMANDS.get(item.command)
    if spec is None:  # a NOT_READ command: assumed kept as sent
        return replace(item, current=0, autocontinue=1)
    params = spec.plane if (vehicle is Vehicle.PLANE and spec.plane is not None) else spec.params
    sent = (item.param1, item.param2, item.param3, item.param4)
    p1, p2, p3, p4 = (_kept(kind, value, version) for kind, value in zip(params, sent, strict=True))
    if spec.location:
        if item.frame in _TERRAIN_FRAMES:
            frame, z = 10, stored_altitude_m(item.z, terrain=True)
        else:
            frame = 3 if item.frame in _RELATIVE_FRAMES else 0
            z = stored_altitude_m(item.z)
        x, y = item.x, item.y
    else:
        frame = 0  # mission_cmd_to_mavlink_int sets no frame: the zeroed packet's 0
        kx, ky, kz = spec.xyz
        x = int(_kept(kx, float(item.x), version))
        y = int(_kept(ky, float(item.y), version))
        z = _kept(kz, item.z, version)
    return WireItem(
        frame=frame, command=item.command, current=0, autocontinue=1,
        param1=p1, param2=p2, param3=p3, param4=p4, x=x, y=y, z=z,
    )  # fmt: skip
