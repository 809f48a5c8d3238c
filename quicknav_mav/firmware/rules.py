"""The firmware table: every rule the model applies, with its source and an example.

Layer: core (firmware). Data only (and the sibling ``item``/``vehicle`` types).

Each ``Rule`` names the firmware source file and function it was read from, the versions it
holds for, and one example: an item as sent and what the firmware answers (the item a download
returns, or the MAV_MISSION_RESULT and field of a refusal). ``docs/firmware.md`` tables the
rules (``python -m tools.firmware_table`` prints that table), and ``tests/firmware`` runs every
example against the model and against the mock autopilot: a test per row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .item import WireItem
from .vehicle import Vehicle

__all__ = ["RULES", "Rule"]

NAN = math.nan
AP_MISSION = "libraries/AP_Mission/AP_Mission.cpp"
AP_PROTOCOL = "libraries/GCS_MAVLink/MissionItemProtocol_Waypoints.cpp"
AP_GCS = "libraries/GCS_MAVLink/GCS_Common.cpp"
PX4_MISSION = "src/modules/mavlink/mavlink_mission.cpp"
LAT, LON = -353632620, 1491652370


@dataclass(frozen=True, slots=True)
class Rule:
    """One row of the firmware table.

    Attributes:
        rule_id: a short stable name (``ap-wp-yaw``).
        vehicles: the vehicle builds it holds for.
        what: the rule, in one sentence.
        source: the firmware file.
        function: the function (or struct) that does it.
        versions: the releases it holds for, and where it changed.
        sent: the example item as uploaded.
        stored: what a download returns for it (None when it is refused).
        refused: (MAV_MISSION_RESULT, field) when the upload is refused instead.
        version: the release the example is for ((major, minor); None: the model's current).
    """

    rule_id: str
    vehicles: tuple[Vehicle, ...]
    what: str
    source: str
    function: str
    versions: str
    sent: WireItem
    stored: WireItem | None = None
    refused: tuple[int, str] | None = None
    version: tuple[int, int] | None = None


def _wp(**fields: object) -> WireItem:
    base: dict[str, object] = {"frame": 3, "command": 16, "x": LAT, "y": LON, "z": 10.0}
    base.update(fields)
    return WireItem(**base)  # type: ignore[arg-type]


def _do(command: int, *params: float, frame: int = 2) -> WireItem:
    p = (*params, 0.0, 0.0, 0.0, 0.0)
    return WireItem(frame=frame, command=command, param1=p[0], param2=p[1], param3=p[2], param4=p[3])


_AP = (Vehicle.COPTER, Vehicle.PLANE, Vehicle.ROVER)
_CR = (Vehicle.COPTER, Vehicle.ROVER)
_PX4 = (Vehicle.PX4_MC, Vehicle.PX4_FW)
_ALL_AP = "all read (4.0 to 4.6); NaN checks since 3.6 (PR #8245)"

RULES: tuple[Rule, ...] = (
    # ---- ArduPilot: what AP_Mission keeps -----------------------------------------------------
    Rule("ap-wp-hold", _CR, "NAV_WAYPOINT keeps only param1 (hold time) in p1, as a whole number of seconds",
         AP_MISSION, "mavlink_int_to_mission_cmd / mission_cmd_to_mavlink_int", _ALL_AP,
         _wp(param1=2.5, param2=5.0, param3=3.0), _wp(param1=2.0, frame=3)),
    Rule("ap-wp-plane", (Vehicle.PLANE,), "ArduPlane's NAV_WAYPOINT keeps param2 (acceptance radius) and param3 "
         "(pass-by) in the two bytes of p1, each truncated and limited to 255 m; param1 is dropped",
         AP_MISSION, "mavlink_int_to_mission_cmd (#if APM_BUILD_ArduPlane)", _ALL_AP,
         _wp(param1=2.0, param2=5.7, param3=300.0), _wp(param2=5.0, param3=255.0)),
    Rule("ap-wp-yaw", _AP, "NAV_WAYPOINT param4 (yaw) may be NaN but is never stored: it reads back as 0",
         AP_MISSION, "sanity_check_params (nan_mask) / mission_cmd_to_mavlink_int", _ALL_AP,
         _wp(param4=NAN), _wp()),
    Rule("ap-alt-cm", _AP, "altitudes are stored as int32(z * 100.0f) centimetres (truncated) and read back as "
         "cm / 100.0f", AP_MISSION, "mavlink_int_to_mission_cmd / mission_cmd_to_mavlink_int (Location alt:24)",
         _ALL_AP, _wp(z=12.347), _wp(z=12.34000015258789)),
    Rule("ap-alt-range", _AP, "an altitude that is NaN or at least 83 km is refused with INVALID_PARAM7 (24-bit cm)",
         AP_MISSION, "mavlink_int_to_mission_cmd (LOCATION_ALT_MAX_M)", _ALL_AP,
         _wp(z=90000.0), refused=(12, "z")),
    Rule("ap-lat", _AP, "a latitude beyond +-90 deg is refused with INVALID_PARAM5_X", AP_MISSION,
         "mavlink_int_to_mission_cmd (check_lat)", _ALL_AP, _wp(x=900_000_001), refused=(10, "x")),
    Rule("ap-frames", _AP, "positions read back in frame 0 (absolute: sent 0, 2 or 5), 3 (relative: 3, 6) or "
         "10 (terrain: 10, 11)", AP_MISSION, "mavlink_int_to_mission_cmd / mission_cmd_to_mavlink_int", _ALL_AP,
         _wp(frame=6), _wp(frame=3)),
    Rule("ap-frame-local", _AP, "a local frame for a position command is refused with UNSUPPORTED_FRAME",
         AP_MISSION, "mavlink_int_to_mission_cmd", _ALL_AP, _wp(frame=1, x=0, y=0), refused=(2, "frame")),
    Rule("ap-do-frame", _AP, "a command without a position (DO_CHANGE_SPEED...) reads back in frame 0 with x, y, z "
         "0, whatever was sent", AP_MISSION, "mission_cmd_to_mavlink_int (no frame set; the packet is zeroed)",
         _ALL_AP, _do(178, 1.0, 6.0, -1.0), WireItem(frame=0, command=178, param1=1.0, param2=6.0, param3=-1.0)),
    Rule("ap-speed", _AP, "DO_CHANGE_SPEED keeps speed_type (uint8), speed and throttle (floats); param4 is dropped",
         AP_MISSION, "mavlink_int_to_mission_cmd (Change_Speed_Command)", _ALL_AP,
         _do(178, 1.9, 6.5, 50.0, 7.0), WireItem(frame=0, command=178, param1=1.0, param2=6.5, param3=50.0)),
    Rule("ap-nan", _AP, "NaN outside a command's NaN mask (here DO_CHANGE_SPEED param4) is refused with "
         "INVALID_PARAMn", AP_MISSION, "sanity_check_params", _ALL_AP, _do(178, 1.0, 5.0, 0.0, NAN),
         refused=(9, "param4")),
    Rule("ap-loiter-unlim-nan", _AP, "NAV_LOITER_UNLIM with NaN param4 (QGroundControl's default) is refused "
         "with INVALID_PARAM4 (PR #27482, open)", AP_MISSION, "sanity_check_params", _ALL_AP,
         _wp(command=17, param3=30.0, param4=NAN), refused=(9, "param4")),
    Rule("ap-rtl-nan", _AP, "NAV_RETURN_TO_LAUNCH with NaN params (MAVSDK's) is refused with INVALID_PARAM1 "
         "(issue #31650, PR #31658 open)", AP_MISSION, "sanity_check_params", _ALL_AP,
         WireItem(frame=2, command=20, param1=NAN), refused=(6, "param1")),
    Rule("ap-rtl", _AP, "NAV_RETURN_TO_LAUNCH stores nothing: it reads back with every param and position 0",
         AP_MISSION, "mavlink_int_to_mission_cmd", _ALL_AP, WireItem(frame=3, command=20, x=LAT, y=LON, z=30.0),
         WireItem(frame=0, command=20)),
    Rule("ap-jump", _AP, "DO_JUMP keeps its target as uint16 and its repeat count as int16", AP_MISSION,
         "mavlink_int_to_mission_cmd (Jump_Command)", _ALL_AP, _do(177, 1.9, -1.0),
         WireItem(frame=0, command=177, param1=1.0, param2=-1.0)),
    Rule("ap-jump-target", _AP, "a DO_JUMP to 0, or past both the stored list and the upload, ends the upload "
         "with ERROR", AP_PROTOCOL, "append_item / replace_item", "all read", _do(177, 0.0, 1.0),
         refused=(1, "param1")),
    Rule("ap-land", _AP, "NAV_LAND keeps param1 (abort altitude) and only the sign of param4: NaN reads back as 1",
         AP_MISSION, "mavlink_int_to_mission_cmd (loiter_ccw) / mission_cmd_to_mavlink_int", _ALL_AP,
         _wp(command=21, param1=30.0, param4=NAN), _wp(command=21, param1=30.0, param4=1.0)),
    Rule("ap-loiter-time", _AP, "NAV_LOITER_TIME keeps its time (uint16), the sign of param3 (reads back -1 or 1) "
         "and param4 > 0 (xtrack)", AP_MISSION, "mavlink_int_to_mission_cmd", _ALL_AP,
         _wp(command=19, param1=12.6, param3=-40.0, param4=0.5), _wp(command=19, param1=12.0, param3=-1.0, param4=1.0)),
    Rule("ap-loiter-turns-42", _AP, "NAV_LOITER_TURNS before 4.3: turns and radius each wrap into one byte of p1",
         AP_MISSION, "mavlink_int_to_mission_cmd (num_turns & 0x00FF, radius_m << 8)", "up to 4.2",
         _wp(command=18, param1=300.0, param3=300.0), _wp(command=18, param1=44.0, param3=44.0), version=(4, 2)),
    Rule("ap-loiter-turns", _AP, "NAV_LOITER_TURNS from 4.3: turns limited to 255; a radius above 255 m kept in "
         "tens of metres (PRs #20731, #20735, May 2022)", AP_MISSION, "mavlink_int_to_mission_cmd "
         "(type_specific_bits)", "4.3 and later", _wp(command=18, param1=300.0, param3=-1234.0),
         _wp(command=18, param1=255.0, param3=-1230.0)),
    Rule("ap-loiter-turns-fraction", _AP, "NAV_LOITER_TURNS below one turn kept in 1/256 turns (PR #25873, "
         "January 2024; the model applies it from 4.6)", AP_MISSION, "mavlink_int_to_mission_cmd "
         "(type_specific_bit_1)", "4.6 and later", _wp(command=18, param1=0.3), _wp(command=18, param1=0.296875)),
    Rule("ap-spline-plane", (Vehicle.PLANE,), "ArduPlane refuses NAV_SPLINE_WAYPOINT with UNSUPPORTED (PR #19298, "
         "November 2021)", AP_MISSION, "mavlink_int_to_mission_cmd (#if APM_BUILD_ArduPlane)", "4.2 and later",
         _wp(command=82), refused=(3, "command")),
    Rule("ap-spline", _CR, "NAV_SPLINE_WAYPOINT keeps its delay (uint16) on Copter and Rover", AP_MISSION,
         "mavlink_int_to_mission_cmd", _ALL_AP, _wp(command=82, param1=3.0), _wp(command=82, param1=3.0)),
    Rule("ap-unknown", _AP, "a command AP_Mission does not convert (a fence vertex in a mission...) is refused "
         "with UNSUPPORTED", AP_MISSION, "mavlink_int_to_mission_cmd (default:)", _ALL_AP,
         _wp(command=5001, param1=4.0), refused=(3, "command")),
    Rule("ap-cam-dist", _AP, "DO_SET_CAM_TRIGG_DIST keeps distance (float) and param3 'trigger now' (uint8)",
         AP_MISSION, "mavlink_int_to_mission_cmd (Cam_Trigg_Distance)", _ALL_AP, _do(206, 15.5, 1.0, 1.0),
         WireItem(frame=0, command=206, param1=15.5, param3=1.0)),
    Rule("ap-current", _AP, "a download reports autocontinue 1 and current 0 (no mission running) for every item",
         AP_PROTOCOL, "get_item", "all read", _wp(autocontinue=0, current=1), _wp()),
    # ---- PX4: parse_mavlink_mission_item and format_mavlink_mission_item ------------------------
    Rule("px4-wp", _PX4, "NAV_WAYPOINT keeps hold time, acceptance radius and yaw; param3 (pass radius) is "
         "dropped", PX4_MISSION, "parse_mavlink_mission_item / format_mavlink_mission_item", "1.14, 1.15 read",
         _wp(param1=2.5, param2=5.0, param3=3.0, param4=NAN), _wp(frame=6, param1=2.5, param2=5.0, param4=NAN)),
    Rule("px4-yaw", _PX4, "yaw is stored in radians wrapped to [0, 2 pi): -90 reads back as 270, NaN stays NaN",
         PX4_MISSION, "parse_mavlink_mission_item (wrap_2pi(math::radians))", "1.14, 1.15 read",
         _wp(param4=-90.0), _wp(frame=6, param4=270.0)),
    Rule("px4-frames", _PX4, "a global item reads back in its _INT frame: 0 as 5, 3 as 6", PX4_MISSION,
         "format_mavlink_mission_item (int mode)", "1.14, 1.15 read", _wp(frame=0), _wp(frame=5)),
    Rule("px4-terrain", _PX4, "terrain and local frames are refused with UNSUPPORTED_FRAME", PX4_MISSION,
         "parse_mavlink_mission_item", "1.14, 1.15 read", _wp(frame=10), refused=(2, "frame")),
    Rule("px4-land-start", _PX4, "DO_LAND_START with a position (frame 3, as ArduPilot plans carry it) is refused "
         "with UNSUPPORTED: PX4 takes it only in frame 2 (QGroundControl PR #4665)", PX4_MISSION,
         "parse_mavlink_mission_item", "1.14, 1.15 read", _wp(command=189), refused=(3, "command")),
    Rule("px4-do", _PX4, "a MAV_FRAME_MISSION item keeps all seven params as floats", PX4_MISSION,
         "parse_mavlink_mission_item / format_mavlink_mission_item (params[7])", "1.14, 1.15 read",
         _do(178, 1.0, 6.5, -1.0, NAN), _do(178, 1.0, 6.5, -1.0, NAN)),
    Rule("px4-jump", _PX4, "DO_JUMP keeps its target as int16 and its repeat count as uint16", PX4_MISSION,
         "parse_mavlink_mission_item (do_jump_mission_index)", "1.14, 1.15 read", _do(177, 2.7, 3.0),
         _do(177, 2.0, 3.0)),
    Rule("px4-roi", _PX4, "DO_SET_ROI with a position takes only ROI_LOCATION or ROI_NONE; WPNEXT is "
         "INVALID_PARAM1", PX4_MISSION, "parse_mavlink_mission_item", "1.14, 1.15 read",
         _wp(command=201, param1=1.0), refused=(6, "param1")),
    Rule("px4-roi-unset", _PX4, "an ROI mode left unset (NaN) or infinite: PX4's (int) cast of param1 is undefined "
         "in C (0 on ARM, INT_MIN on x86 SITL), so the model takes it as refused", PX4_MISSION,
         "parse_mavlink_mission_item", "1.14, 1.15 read", _wp(command=201, param1=math.nan), refused=(6, "param1")),
    Rule("px4-rtl-global", _PX4, "NAV_RETURN_TO_LAUNCH is taken only in frame 2: with a position it is UNSUPPORTED",
         PX4_MISSION, "parse_mavlink_mission_item", "1.14, 1.15 read", _wp(command=20), refused=(3, "command")),
    Rule("px4-autocontinue", _PX4, "autocontinue is a one-bit field: 2 reads back as 0", PX4_MISSION,
         "parse_mavlink_mission_item (mission_item_s bit field)", "1.14, 1.15 read", _wp(autocontinue=2),
         _wp(frame=6, autocontinue=0)),
)  # fmt: skip
