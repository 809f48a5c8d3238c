"""What each firmware does with a mission uploaded while it flies one: the facts both sides use.

Layer: core (firmware). The mission model and the standard library only; no I/O. The mock
autopilot flies by these rules (``testing.autopilot_flight*``) and the daemon's in-flight
re-planner times and flags its uploads by them (``daemon.inflight``); ``docs/firmware.md``
("In flight") tables each with its source.

ArduPilot (``libraries/AP_Mission/AP_Mission.cpp``, ``libraries/GCS_MAVLink/
MissionItemProtocol_Waypoints.cpp``):

* MISSION_COUNT truncates the stored list to the new count at once (``truncate``), and every
  item is written in place as it arrives (``replace_item``/``append_item`` ->
  ``write_cmd_to_storage``): while an upload runs, storage holds the new list's first items
  and the old list's after them. The ``current`` flag of an uploaded item is ignored.
* The running navigation command is a copy in memory (``_nav_cmd``); the index is kept. When
  it completes, the next command is read from storage as it stands (``advance_current_nav_cmd``
  -> ``get_next_cmd`` -> ``read_cmd_from_storage``); an index at or past the stored count ends
  the mission (``complete``).
* Copter, Rover and Blimp run ``AP_Mission_ChangeDetector::check_for_mission_change`` every
  loop: it compares the current navigation command and the next two (``mis_change_detect_cmd_max``
  = 3, found with ``get_next_nav_cmd``) with its copy, and when one changed at the same index
  the mode restarts the current command from storage (``restart_current_nav_cmd`` ->
  ``set_current_cmd``): "Auto mission changed, restarted command" (Copter and Rover only while
  flying to a waypoint, ``SubMode::WP``). Plane has no detector: it flies on to the command in
  memory.
* MAV_CMD_DO_SET_MISSION_CURRENT (``GCS_MAVLINK::handle_command_do_set_mission_current``) calls
  ``set_current_cmd(seq)``: while the mission runs the command at ``seq`` starts at once; jump
  counters stay unless seq is 0 or param2 is 1 (``reset_jump_counters``).
* Jump counters are kept per DO_JUMP *index* (``_jump_tracking[i].index``,
  ``get_jump_times_run``): a DO_JUMP that moves to another index starts counting again.

PX4 (``src/modules/mavlink/mavlink_mission.cpp``, ``src/modules/navigator/mission_base.cpp``):

* An upload goes into the inactive dataman buffer; only when the last item arrived, and only
  if the plan's CRC changed, the new list replaces the old one whole
  (``handle_mission_item`` -> ``update_active_mission``).
* The current item becomes the one uploaded with ``current = 1`` (``_transfer_current_seq``);
  with none flagged, -1 is published and the navigator keeps its old index, clamped to the new
  list (``MissionBase::updateMavlinkMission``). In Mission mode the navigator retargets at once
  (``onMissionUpdate`` -> ``set_mission_items``). Uploaded items carry fresh jump counters
  (``parse_mavlink_mission_item`` fills a zeroed ``mission_item_s``).
"""

from __future__ import annotations

from collections.abc import Sequence

from .vehicle import Firmware, Vehicle

__all__ = [
    "CHANGE_DETECTOR_COMMANDS",
    "change_detector_end",
    "has_change_detector",
    "is_nav_command",
    "takes_current_flag",
    "writes_in_place",
]

CHANGE_DETECTOR_COMMANDS = 3
"""``AP_Mission_ChangeDetector::mis_change_detect_cmd_max``: the current nav command and the next two."""

_NAV_LAST = 95  # MAV_CMD_NAV_LAST
_NAV_SET_YAW_SPEED = 213
_DO_JUMP = 177


def is_nav_command(command: int) -> bool:
    """``AP_Mission::is_nav_cmd``: below MAV_CMD_NAV_LAST, or NAV_SET_YAW_SPEED."""
    return command <= _NAV_LAST or command == _NAV_SET_YAW_SPEED


def writes_in_place(vehicle: Vehicle) -> bool:
    """True when an upload overwrites the flown list item by item (ArduPilot)."""
    return vehicle.firmware is Firmware.ARDUPILOT


def takes_current_flag(vehicle: Vehicle) -> bool:
    """True when the item uploaded with ``current = 1`` becomes the current one (PX4)."""
    return vehicle.firmware is Firmware.PX4


def has_change_detector(vehicle: Vehicle) -> bool:
    """True for the vehicles that restart their command when the mission ahead changes."""
    return vehicle in (Vehicle.COPTER, Vehicle.ROVER)


def change_detector_end(commands: Sequence[int], current_index: int) -> int:
    """The last index the change detector compares, from the current nav command's index.

    ``commands`` are the MAV_CMD of each stored item, index 0 first (ArduPilot's numbering,
    home at 0). A DO_JUMP on the way could lead anywhere (``get_next_nav_cmd`` follows it with
    the counters as they stand), so the detector's window then reaches the end of the list.
    """
    found = 0
    for index in range(current_index, len(commands)):
        command = commands[index]
        if command == _DO_JUMP:
            return len(commands) - 1
        if is_nav_command(command):
            found += 1
            if found == CHANGE_DETECTOR_COMMANDS:
                return index
    return len(commands) - 1
