"""Vehicle types and the firmware parameters that shape the path they fly, with defaults.

Layer: core (flight). Standard library only; no I/O.

Each parameter row names the firmware file (and table or function) its default comes from;
``docs/flight.md`` has the same table with the reasoning. Units are the firmware's own (the
names keep ArduPilot's ``cm``/``cm/s`` where the parameter is in centimetres);
``flight.profiles`` converts them to metres.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..firmware import Firmware, Vehicle

__all__ = [
    "DEFAULTS",
    "MODELLED",
    "ParamDefault",
    "Vehicle",
    "is_px4",
    "parse_vehicle",
    "vehicle_from_heartbeat",
    "vehicle_label",
]

# The vehicle type is the firmware model's (``firmware.Vehicle``: the ``--vehicle`` names); the
# flight model knows every build but GENERIC (an autopilot neither ArduPilot nor PX4).
MODELLED = tuple(v for v in Vehicle if v is not Vehicle.GENERIC)
"""The vehicles the flight model has corners for."""

_LABELS = {
    Vehicle.COPTER: "ArduCopter",
    Vehicle.PLANE: "ArduPlane",
    Vehicle.ROVER: "ArduRover",
    Vehicle.PX4_MC: "PX4 multicopter",
    Vehicle.PX4_FW: "PX4 fixed-wing",
    Vehicle.GENERIC: "a generic autopilot",
}


def vehicle_label(vehicle: Vehicle) -> str:
    """A human name: "ArduCopter", "PX4 multicopter", ..."""
    return _LABELS[vehicle]


def is_px4(vehicle: Vehicle) -> bool:
    return vehicle.firmware is Firmware.PX4


def parse_vehicle(text: str) -> Vehicle:
    """The vehicle named ``text`` (``copter``, ``plane``, ``rover``, ``px4-mc``, ``px4-fw``).

    Raises:
        ValueError: an unknown name, or one the flight model has no corners for; the message
            lists the known ones.
    """
    vehicle = Vehicle.parse(text)  # raises ValueError naming the known vehicles
    if vehicle not in MODELLED:
        names = ", ".join(v.value for v in MODELLED)
        raise ValueError(f"no flight model for vehicle {text!r}; choose one of {names}")
    return vehicle


def vehicle_from_heartbeat(autopilot: int, mav_type: int) -> Vehicle | None:
    """The vehicle a HEARTBEAT describes, or None for an autopilot the model does not know.

    A VTOL counts as its fixed-wing self (the wider turns: ``Vehicle.from_heartbeat``)."""
    vehicle = Vehicle.from_heartbeat(autopilot, mav_type)
    return vehicle if vehicle in MODELLED else None


@dataclass(frozen=True, slots=True)
class ParamDefault:
    """One firmware parameter the flight model reads, with its default.

    Attributes:
        name: the parameter's name as the firmware stores it (PARAM_VALUE.param_id).
        value: the firmware's default, in ``unit``.
        unit: the firmware's unit for it.
        meaning: what it does to the flown path.
        source: the firmware file and table or function the default is taken from.
    """

    name: str
    value: float
    unit: str
    meaning: str
    source: str


_AC = "ArduPilot/ardupilot "
_PX4 = "PX4/PX4-Autopilot "

DEFAULTS: dict[Vehicle, tuple[ParamDefault, ...]] = {
    Vehicle.COPTER: (
        ParamDefault(
            "WPNAV_RADIUS",
            200.0,
            "cm",
            "the S-curve turn's apex passes within this distance of the waypoint",
            _AC + "libraries/AC_WPNav/AC_WPNav.cpp var_info RADIUS (WPNAV_WP_RADIUS 200 cm, min 5 cm)",
        ),
        ParamDefault(
            "WPNAV_SPEED",
            1000.0,
            "cm/s",
            "horizontal speed between waypoints",
            _AC + "libraries/AC_WPNav/AC_WPNav.cpp var_info SPEED (WPNAV_WP_SPEED)",
        ),
        ParamDefault(
            "WPNAV_ACCEL",
            250.0,
            "cm/s/s",
            "horizontal acceleration along a leg",
            _AC + "libraries/AC_WPNav/AC_WPNav.h WPNAV_ACCELERATION",
        ),
        ParamDefault(
            "WPNAV_JERK",
            1.0,
            "m/s/s/s",
            "jerk of the S-curve profile",
            _AC + "libraries/AC_WPNav/AC_WPNav.cpp var_info JERK",
        ),
        ParamDefault(
            "ATC_INPUT_TC",
            0.15,
            "s",
            "attitude input time constant; sets the S-curve's snap",
            _AC + "libraries/AC_AttitudeControl/AC_AttitudeControl.cpp var_info INPUT_TC",
        ),
    ),
    Vehicle.ROVER: (
        ParamDefault(
            "WP_RADIUS",
            2.0,
            "m",
            "the S-curve turn's apex passes within max(WP_RADIUS, TURN_RADIUS)",
            _AC + "libraries/AR_WPNav/AR_WPNav.cpp var_info RADIUS (AR_WPNAV_RADIUS_DEFAULT)",
        ),
        ParamDefault(
            "TURN_RADIUS",
            0.9,
            "m",
            "the rover's turn radius (0 when it can pivot)",
            _AC + "Rover/Parameters.cpp TURN_RADIUS; AR_WPNav::set_turn_params",
        ),
        ParamDefault(
            "WP_SPEED",
            2.0,
            "m/s",
            "speed between waypoints",
            _AC + "libraries/AR_WPNav/AR_WPNav.cpp var_info SPEED (AR_WPNAV_SPEED_DEFAULT)",
        ),
        ParamDefault(
            "WP_ACCEL",
            1.0,
            "m/s/s",
            "acceleration along a leg (the firmware's 0 means ATC_ACCEL_MAX, 1 m/s/s)",
            _AC
            + "libraries/AR_WPNav/AR_WPNav.cpp AR_WPNav::init; AR_AttitudeControl.cpp AR_ATTCONTROL_THR_ACCEL_MAX",
        ),
        ParamDefault(
            "WP_JERK",
            0.0,
            "m/s/s/s",
            "jerk of the S-curve (0 means equal to the acceleration)",
            _AC + "libraries/AR_WPNav/AR_WPNav.cpp var_info JERK, AR_WPNav::init",
        ),
    ),
    Vehicle.PLANE: (
        ParamDefault(
            "WP_RADIUS",
            90.0,
            "m",
            "the turn starts up to min(WP_RADIUS, L1 distance) before the waypoint",
            _AC + "ArduPlane/Parameters.cpp WP_RADIUS (ArduPlane/config.h WP_RADIUS_DEFAULT 90)",
        ),
        ParamDefault(
            "NAVL1_PERIOD",
            20.0,
            "s",
            "L1 period: L1 distance = damping * period * ground speed / pi",
            _AC + "libraries/AP_L1_Control/AP_L1_Control.cpp var_info PERIOD (17 in older releases)",
        ),
        ParamDefault(
            "NAVL1_DAMPING",
            0.75,
            "",
            "L1 damping ratio",
            _AC + "libraries/AP_L1_Control/AP_L1_Control.cpp var_info DAMPING",
        ),
        ParamDefault(
            "ROLL_LIMIT_DEG",
            45.0,
            "deg",
            "bank limit: turn radius = V^2 / (g tan(limit))",
            _AC + "ArduPlane/Parameters.cpp ROLL_LIMIT_DEG (LIM_ROLL_CD 4500 cdeg before 4.6)",
        ),
        ParamDefault(
            "AIRSPEED_CRUISE",
            12.0,
            "m/s",
            "cruise airspeed (the model's ground speed: add the wind)",
            _AC + "ArduPlane/Parameters.cpp AIRSPEED_CRUISE (TRIM_ARSPD_CM 1200 cm/s before 4.6)",
        ),
    ),
    Vehicle.PX4_MC: (
        ParamDefault(
            "NAV_ACC_RAD",
            10.0,
            "m",
            "the navigator switches to the next leg within this radius",
            _PX4 + "src/modules/navigator/navigator_params.c NAV_ACC_RAD",
        ),
        ParamDefault(
            "MPC_XY_CRUISE",
            5.0,
            "m/s",
            "horizontal speed in missions",
            _PX4 + "src/modules/mc_pos_control/multicopter_autonomous_params.c MPC_XY_CRUISE",
        ),
        ParamDefault(
            "MPC_ACC_HOR",
            3.0,
            "m/s/s",
            "horizontal acceleration of the trajectory generator",
            _PX4 + "src/modules/mc_pos_control/multicopter_autonomous_params.c MPC_ACC_HOR",
        ),
        ParamDefault(
            "MPC_JERK_AUTO",
            4.0,
            "m/s/s/s",
            "jerk of the trajectory generator",
            _PX4 + "src/modules/mc_pos_control/multicopter_autonomous_params.c MPC_JERK_AUTO",
        ),
        ParamDefault(
            "MPC_XY_TRAJ_P",
            0.5,
            "",
            "corner speed = sqrt(TRAJ_P * ACC_HOR * r * tan(alpha / 2))",
            _PX4 + "src/modules/mc_pos_control/multicopter_autonomous_params.c MPC_XY_TRAJ_P",
        ),
    ),
    Vehicle.PX4_FW: (
        ParamDefault(
            "NAV_ACC_RAD",
            10.0,
            "m",
            "acceptance radius; the switch is at max(this, NPFG switch distance)",
            _PX4 + "src/modules/navigator/navigator_params.c NAV_ACC_RAD; Navigator::get_acceptance_radius",
        ),
        ParamDefault(
            "NPFG_PERIOD",
            10.0,
            "s",
            "NPFG period: track error bound = ground speed * period * damping",
            _PX4 + "src/modules/fw_pos_control/fw_path_navigation_params.c NPFG_PERIOD",
        ),
        ParamDefault(
            "NPFG_DAMPING",
            0.7,
            "",
            "NPFG damping ratio",
            _PX4 + "src/modules/fw_pos_control/fw_path_navigation_params.c NPFG_DAMPING",
        ),
        ParamDefault(
            "NPFG_SW_DST_MLT",
            0.32,
            "",
            "switch distance = multiplier * track error bound (NPFG::switchDistance)",
            _PX4 + "src/modules/fw_pos_control/fw_path_navigation_params.c NPFG_SW_DST_MLT",
        ),
        ParamDefault(
            "FW_R_LIM",
            50.0,
            "deg",
            "bank limit: turn radius = V^2 / (g tan(limit))",
            _PX4 + "src/modules/fw_pos_control/fw_path_navigation_params.c FW_R_LIM",
        ),
        ParamDefault(
            "FW_AIRSPD_TRIM",
            15.0,
            "m/s",
            "cruise airspeed (the model's ground speed: add the wind)",
            _PX4 + "FW_AIRSPD_TRIM, parameter group FW Performance (the fixed-wing performance model)",
        ),
    ),
}
