"""Flight modes as each firmware names and numbers them: ``HEARTBEAT.custom_mode`` both ways.

Layer: core (firmware). Standard library only; no I/O. The mock autopilot reports its mode
with these numbers and the daemon reads them back (is the vehicle flying its mission? which
mode is "loiter" on this vehicle?), so both ask this one table.

* ArduPilot puts the vehicle's own mode number in ``custom_mode`` (``base_mode`` has
  MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) and takes the same number in MAV_CMD_DO_SET_MODE param2
  (``GCS_MAVLINK::handle_command_do_set_mode``, ``_set_mode_common``). The numbers are each
  vehicle's ``Mode::Number``: ``ArduCopter/mode.h``, ``ArduPlane/mode.h``, ``Rover/mode.h``.
* PX4 packs ``custom_mode`` as ``main_mode << 16 | sub_mode << 24``
  (``src/modules/commander/px4_custom_mode.h``, ``union px4_custom_mode``); the AUTO main mode
  has the sub modes READY, TAKEOFF, LOITER, MISSION, RTL, LAND. MAV_CMD_DO_SET_MODE takes the
  main mode in param2 and the sub mode in param3, unpacked (``Commander::handle_command``,
  VEHICLE_CMD_DO_SET_MODE).

The portable names used by quicknav-mav (``mode_number``): ``auto`` (flies the mission),
``guided``, ``loiter`` (holds position: Copter LOITER, Plane LOITER, Rover HOLD, PX4
AUTO.LOITER), ``rtl``, ``land``, ``takeoff``, ``manual``.
"""

from __future__ import annotations

from .vehicle import Firmware, Vehicle

__all__ = [
    "MAV_MODE_FLAG_CUSTOM_MODE_ENABLED",
    "MODE_NAMES",
    "is_mission_mode",
    "mode_name",
    "mode_number",
    "custom_mode_of_params",
    "set_mode_params",
]

MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1

MODE_NAMES = ("auto", "guided", "loiter", "rtl", "land", "takeoff", "manual")
"""The portable mode names, in the order the tables list them."""

_COPTER = {"manual": 0, "auto": 3, "guided": 4, "loiter": 5, "rtl": 6, "land": 9}
"""ArduCopter ``Mode::Number``: STABILIZE 0, AUTO 3, GUIDED 4, LOITER 5, RTL 6, LAND 9 (takeoff is
a submode of AUTO and GUIDED)."""
_PLANE = {"manual": 0, "auto": 10, "rtl": 11, "loiter": 12, "takeoff": 13, "guided": 15, "land": 20}
"""ArduPlane ``Mode::Number``: MANUAL 0, AUTO 10, RTL 11, LOITER 12, TAKEOFF 13, GUIDED 15, QLAND
20 (a fixed wing lands only from a mission or as a QuadPlane)."""
_ROVER = {"manual": 0, "loiter": 4, "auto": 10, "rtl": 11, "guided": 15}
"""ArduRover ``Mode::Number``: MANUAL 0, HOLD 4 (what "loiter" means for a ground vehicle; LOITER 5
circles a boat around a point), AUTO 10, RTL 11, GUIDED 15."""

_PX4_MAIN_AUTO = 4
_PX4_MAIN_MANUAL = 1
_PX4_MAIN_OFFBOARD = 6
_PX4_AUTO_SUB = {"takeoff": 2, "loiter": 3, "auto": 4, "rtl": 5, "land": 6}
"""PX4 ``PX4_CUSTOM_SUB_MODE_AUTO_*``: TAKEOFF 2, LOITER 3, MISSION 4, RTL 5, LAND 6."""


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


_PX4 = {name: _px4(_PX4_MAIN_AUTO, sub) for name, sub in _PX4_AUTO_SUB.items()}
_PX4["manual"] = _px4(_PX4_MAIN_MANUAL)
_PX4["guided"] = _px4(_PX4_MAIN_OFFBOARD)

_TABLES = {
    Vehicle.COPTER: _COPTER,
    Vehicle.PLANE: _PLANE,
    Vehicle.ROVER: _ROVER,
    Vehicle.PX4_MC: _PX4,
    Vehicle.PX4_FW: _PX4,
}


def _table(vehicle: Vehicle) -> dict[str, int]:
    table = _TABLES.get(vehicle)
    if table is None:
        raise ValueError(f"no flight modes are known for a {vehicle.value} autopilot")
    return table


def mode_number(vehicle: Vehicle, name: str) -> int:
    """``custom_mode`` of the portable mode ``name`` on ``vehicle``.

    Raises:
        ValueError: the vehicle has no such mode (Rover has no ``land``), or no table is known.
    """
    table = _table(vehicle)
    if name not in table:
        known = ", ".join(n for n in MODE_NAMES if n in table)
        raise ValueError(f"a {vehicle.value} has no {name!r} mode; it has {known}")
    return table[name]


def mode_name(vehicle: Vehicle, custom_mode: int) -> str | None:
    """The portable name of ``custom_mode`` on ``vehicle`` (None for a mode outside the table).

    PX4's sub mode counts only in its AUTO main mode (``px4_custom_mode``).
    """
    table = _TABLES.get(vehicle)
    if table is None:
        return None
    if vehicle.firmware is Firmware.PX4:
        main = (custom_mode >> 16) & 0xFF
        if main != _PX4_MAIN_AUTO:
            custom_mode &= 0x00FF0000
    for name, number in table.items():
        if number == custom_mode:
            return name
    return None


def is_mission_mode(vehicle: Vehicle, custom_mode: int) -> bool:
    """True when ``custom_mode`` flies the mission (ArduPilot AUTO, PX4 AUTO.MISSION)."""
    return mode_name(vehicle, custom_mode) == "auto"


def set_mode_params(vehicle: Vehicle, name: str) -> tuple[float, float, float]:
    """MAV_CMD_DO_SET_MODE params 1-3 that select the portable mode ``name`` on ``vehicle``.

    ArduPilot: (CUSTOM_MODE_ENABLED, mode number, 0); PX4: (CUSTOM_MODE_ENABLED, main mode,
    sub mode).

    Raises:
        ValueError: as ``mode_number``.
    """
    number = mode_number(vehicle, name)
    if vehicle.firmware is Firmware.PX4:
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float((number >> 16) & 0xFF), float(number >> 24)
    return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(number), 0.0


def custom_mode_of_params(vehicle: Vehicle, param2: float, param3: float) -> int:
    """The ``custom_mode`` a MAV_CMD_DO_SET_MODE with these params asks ``vehicle`` for."""
    if vehicle.firmware is Firmware.PX4:
        return (int(param2) & 0xFF) << 16 | (int(param3) & 0xFF) << 24
    return int(param2)
