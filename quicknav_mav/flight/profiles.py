"""A vehicle's parameters, and the few numbers each firmware's guidance takes from them.

Layer: core (flight). Imports ``errors`` and the standard library only; no I/O.

:class:`VehicleParams` holds what was read (a parameter file, the vehicle itself) and falls
back to the firmware's default for anything missing, remembering which was which so the
report can say so. :func:`profile_of` turns it into the metres and seconds a corner model
needs: an S-curve profile (ArduCopter, ArduRover), PX4's multicopter trajectory limits, or a
fixed-wing lateral guidance profile (ArduPlane's L1, PX4's NPFG).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ..errors import ConfigError
from .vehicles import DEFAULTS, ParamDefault, Vehicle, vehicle_label

__all__ = [
    "GRAVITY_M_S2",
    "FixedWingProfile",
    "FlightProfile",
    "Px4McProfile",
    "SCurveProfile",
    "VehicleParams",
    "alias_names",
    "profile_of",
]

GRAVITY_M_S2 = 9.80665

# Older names the firmware used for the same quantity, with the factor to the current unit.
_ALIASES: dict[Vehicle, dict[str, tuple[str, float]]] = {
    # A newer ArduCopter names the radius in metres; WPNAV_RADIUS (cm) is what 4.x stores.
    Vehicle.COPTER: {"WP_RADIUS_M": ("WPNAV_RADIUS", 100.0)},
    Vehicle.PLANE: {"LIM_ROLL_CD": ("ROLL_LIMIT_DEG", 0.01), "TRIM_ARSPD_CM": ("AIRSPEED_CRUISE", 0.01)},
}


def alias_names(vehicle: Vehicle) -> dict[str, str]:
    """Older name -> the name the model reads, for ``vehicle`` (a firmware has one or the other)."""
    return {alias: target for alias, (target, _) in _ALIASES.get(vehicle, {}).items()}


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """The parameters of one vehicle, as read, over the firmware's defaults.

    Args:
        vehicle: the autopilot and vehicle type.
        values: parameter name -> value, as read (names upper case); extra names are kept but
            unused. Older aliases (``LIM_ROLL_CD``, ``TRIM_ARSPD_CM``, ``WP_RADIUS_M``) are
            converted to the name the model reads.
        source: where the values came from, for the report (``"P.param"``, ``"the vehicle"``,
            ``"firmware defaults"``).
    """

    vehicle: Vehicle
    values: tuple[tuple[str, float], ...] = ()
    source: str = "firmware defaults"

    @classmethod
    def from_mapping(cls, vehicle: Vehicle, values: Mapping[str, float], *, source: str) -> VehicleParams:
        """Build from a name -> value mapping, applying the aliases."""
        resolved: dict[str, float] = {}
        aliases = _ALIASES.get(vehicle, {})
        for name, value in values.items():
            key = name.strip().upper()
            if key in aliases:
                target, factor = aliases[key]
                if target not in values:
                    resolved[target] = float(value) * factor
                continue
            resolved[key] = float(value)
        return cls(vehicle=vehicle, values=tuple(sorted(resolved.items())), source=source)

    def _lookup(self) -> dict[str, float]:
        return dict(self.values)

    def value(self, name: str) -> float:
        """The value of ``name``: as read, else the firmware default.

        Raises:
            KeyError: ``name`` is neither read nor one of this vehicle's modelled parameters.
        """
        read = self._lookup()
        if name in read:
            return read[name]
        return _default(self.vehicle, name).value

    def given(self, name: str) -> bool:
        """True when ``name`` was read rather than defaulted."""
        return name in self._lookup()

    def used(self) -> tuple[tuple[ParamDefault, float, bool], ...]:
        """Every modelled parameter: (its row, the value used, True when read)."""
        read = self._lookup()
        return tuple((row, read.get(row.name, row.value), row.name in read) for row in DEFAULTS[self.vehicle])

    def describe(self) -> str:
        """One line: ``ArduCopter: WPNAV_RADIUS 200 cm (P.param), ... (firmware default)``."""
        parts = []
        for row, value, read in self.used():
            origin = self.source if read else "firmware default"
            unit = f" {row.unit}" if row.unit else ""
            parts.append(f"{row.name} {value:g}{unit} ({origin})")
        return f"{vehicle_label(self.vehicle)}: " + ", ".join(parts)


def _default(vehicle: Vehicle, name: str) -> ParamDefault:
    for row in DEFAULTS[vehicle]:
        if row.name == name:
            return row
    raise KeyError(f"{name} is not a parameter the {vehicle_label(vehicle)} flight model reads")


def _positive(params: VehicleParams, name: str, *, scale: float = 1.0, low: float = 0.0) -> float:
    value = params.value(name)
    if not (math.isfinite(value) and value > low):
        origin = params.source if params.given(name) else "the firmware default"
        raise ConfigError(
            f"{vehicle_label(params.vehicle)} parameter {name} = {value!r} (from {origin}) must be a finite number "
            f"above {low:g}; the flight model cannot size the turns without it",
            field=name,
        )
    return value * scale


@dataclass(frozen=True, slots=True)
class SCurveProfile:
    """ArduCopter's and ArduRover's S-curve waypoint navigation (``AP_Math/SCurve.cpp``).

    Attributes:
        radius_m: the blend's apex passes within this distance of the waypoint.
        speed_m_s: the speed between waypoints (the highest a leg may use).
        accel_m_s2: acceleration along a leg.
        jerk_m_s3: jerk of the profile.
        jerk_ramp_s: the time the raised-cosine jerk takes to build (snap limit), seconds.
        stops_on_hold: a NAV_WAYPOINT hold time > 0 makes the vehicle stop (both do).
    """

    vehicle: Vehicle
    radius_m: float
    speed_m_s: float
    accel_m_s2: float
    jerk_m_s3: float
    jerk_ramp_s: float

    def accel_distance_m(self, speed_m_s: float) -> float:
        """An upper bound on the distance the profile takes to reach ``speed_m_s`` from rest.

        The accelerating half of a rest-to-rest S-curve is symmetric in time, so its distance
        is speed * duration / 2 (the decelerating half is its mirror image). The acceleration
        rises and falls through raised-cosine jerk ramps of ``tj`` around constant jerk
        (``SCurve::calculate_path``, ``add_segments_jerk``): raising it to a peak P takes
        ramp(P) = tj + max(P/j, tj) (two ramps of tj at least, at a lower jerk when P/j < tj),
        and the phase lasts v/P + ramp(P). With the acceleration limit reached, P = a; short of
        it, P solves P ramp(P) = v and the phase lasts 2 ramp(P). (The firmware shortens tj
        for small speed changes, which only shortens the phase.)
        """
        v = max(speed_m_s, 0.0)
        a, j, tj = self.accel_m_s2, self.jerk_m_s3, self.jerk_ramp_s

        def ramp(peak: float) -> float:
            return tj + max(peak / j, tj)

        if a * ramp(a) <= v:
            duration = v / a + ramp(a)
        else:
            peak = j * (-tj + math.sqrt(tj * tj + 4 * v / j)) / 2  # P (P/j + tj) = v
            if peak / j < tj:
                peak = v / (2 * tj)  # P * 2 tj = v
            duration = 2 * ramp(peak)
        return 0.5 * v * duration


@dataclass(frozen=True, slots=True)
class Px4McProfile:
    """PX4 multicopter mission flight (``FlightTaskAuto``, ``PositionSmoothing``).

    Attributes:
        acceptance_radius_m: ``NAV_ACC_RAD``: where the navigator switches legs.
        cruise_m_s: ``MPC_XY_CRUISE``.
        accel_m_s2: ``MPC_ACC_HOR``.
        jerk_m_s3: ``MPC_JERK_AUTO``.
        traj_p: ``MPC_XY_TRAJ_P``, the corner's share of ``MPC_ACC_HOR``.
    """

    vehicle: Vehicle
    acceptance_radius_m: float
    cruise_m_s: float
    accel_m_s2: float
    jerk_m_s3: float
    traj_p: float

    def corner_speed_m_s(self, interior_rad: float, radius_m: float, speed_m_s: float) -> float:
        """PX4's speed at a corner (``TrajMath.hpp`` ``computeMaxSpeedInWaypoint``).

        The arc tangent to both legs where they cross the acceptance circle has radius
        r tan(alpha / 2); flying it at ``MPC_XY_TRAJ_P * MPC_ACC_HOR`` of centripetal
        acceleration gives v = sqrt(a r tan(alpha / 2)), capped by the leg's speed.
        """
        alpha = min(max(interior_rad, 0.0), math.pi - 1e-6)
        turn = math.sqrt(self.traj_p * self.accel_m_s2 * radius_m * math.tan(alpha / 2))
        return min(turn, speed_m_s)


@dataclass(frozen=True, slots=True)
class FixedWingProfile:
    """ArduPlane's L1 (``AP_L1_Control.cpp``) or PX4's NPFG (``npfg.cpp``) lateral guidance.

    Attributes:
        law: ``"l1"`` or ``"npfg"``.
        radius_m: ArduPlane ``WP_RADIUS`` or PX4 ``NAV_ACC_RAD``.
        period_s, damping: the guidance period and damping ratio.
        roll_limit_deg: the bank limit.
        airspeed_m_s: the cruise airspeed (taken as ground speed: no wind).
        switch_multiplier: NPFG's ``NPFG_SW_DST_MLT`` (unused by L1).
    """

    vehicle: Vehicle
    law: str
    radius_m: float
    period_s: float
    damping: float
    roll_limit_deg: float
    airspeed_m_s: float
    switch_multiplier: float = 0.0

    def turn_radius_m(self, speed_m_s: float) -> float:
        """The tightest level turn at the bank limit, V^2 / (g tan(limit)), metres."""
        return speed_m_s**2 / (GRAVITY_M_S2 * math.tan(math.radians(self.roll_limit_deg)))

    def guidance_distance_m(self, speed_m_s: float) -> float:
        """L1: damping * period * V / pi (``update_waypoint``); NPFG: V * period * damping
        (``trackErrorBound``), metres."""
        if self.law == "l1":
            return self.damping * self.period_s * speed_m_s / math.pi
        return speed_m_s * self.period_s * self.damping

    def switch_distance_m(self, speed_m_s: float, turn_rad: float, item_radius_m: float) -> float:
        """How far before a waypoint the vehicle starts the next leg, metres.

        ArduPlane (``Plane::verify_nav_wp``): the item's acceptance radius when set, else
        ``AP_L1_Control::turn_distance``: min(WP_RADIUS, L1 distance), scaled down linearly
        for turns under 90 degrees. PX4 (``Navigator::get_acceptance_radius``): the larger of
        ``NAV_ACC_RAD`` (or the item's radius) and NPFG's switch distance, min(500 m,
        multiplier * track error bound) (``NPFG::switchDistance``).
        """
        if self.law == "l1":
            if item_radius_m > 0:
                return item_radius_m
            distance_90 = min(self.radius_m, self.guidance_distance_m(speed_m_s))
            turn_deg = math.degrees(turn_rad)
            return distance_90 if turn_deg >= 90 else distance_90 * turn_deg / 90
        npfg = min(500.0, self.switch_multiplier * self.guidance_distance_m(speed_m_s))
        return max(item_radius_m if item_radius_m > 0 else self.radius_m, npfg)


FlightProfile = SCurveProfile | Px4McProfile | FixedWingProfile


def profile_of(params: VehicleParams) -> FlightProfile:
    """The guidance numbers for ``params.vehicle``, in metres and seconds.

    Raises:
        ConfigError: a parameter is not a finite positive number (names it and its source).
    """
    vehicle = params.vehicle
    if vehicle is Vehicle.COPTER:
        # The radius has a 5 cm floor (AC_WPNav::wp_and_spline_init). The raised-cosine jerk
        # ramp takes tj = jerk * pi / (2 * snap) with snap = jerk * pi / (2 * max(tc, 0.1)),
        # halved (AC_WPNav::calc_scurve_jerk_and_snap): tj = 2 * max(ATC_INPUT_TC, 0.1).
        return SCurveProfile(
            vehicle=vehicle,
            radius_m=max(_positive(params, "WPNAV_RADIUS", scale=0.01), 0.05),
            speed_m_s=_positive(params, "WPNAV_SPEED", scale=0.01),
            accel_m_s2=_positive(params, "WPNAV_ACCEL", scale=0.01),
            jerk_m_s3=_positive(params, "WPNAV_JERK"),
            jerk_ramp_s=2.0 * max(_positive(params, "ATC_INPUT_TC"), 0.1),
        )
    if vehicle is Vehicle.ROVER:
        accel = _positive(params, "WP_ACCEL")
        jerk = params.value("WP_JERK")
        jerk = jerk if math.isfinite(jerk) and jerk > 0 else accel  # AR_WPNav::init: 0 means = accel
        # AR_WPNAV_SNAP_MAX = 15 m/s^4; the ramp takes jerk * pi / (2 * snap).
        return SCurveProfile(
            vehicle=vehicle,
            radius_m=max(_positive(params, "WP_RADIUS"), params.value("TURN_RADIUS"), 0.0),
            speed_m_s=_positive(params, "WP_SPEED"),
            accel_m_s2=accel,
            jerk_m_s3=jerk,
            jerk_ramp_s=jerk * math.pi / (2 * 15.0),
        )
    if vehicle is Vehicle.PX4_MC:
        return Px4McProfile(
            vehicle=vehicle,
            acceptance_radius_m=_positive(params, "NAV_ACC_RAD"),
            cruise_m_s=_positive(params, "MPC_XY_CRUISE"),
            accel_m_s2=_positive(params, "MPC_ACC_HOR"),
            jerk_m_s3=_positive(params, "MPC_JERK_AUTO"),
            traj_p=_positive(params, "MPC_XY_TRAJ_P"),
        )
    if vehicle is Vehicle.PLANE:
        return FixedWingProfile(
            vehicle=vehicle,
            law="l1",
            radius_m=_positive(params, "WP_RADIUS"),
            period_s=_positive(params, "NAVL1_PERIOD"),
            damping=_positive(params, "NAVL1_DAMPING"),
            roll_limit_deg=min(_positive(params, "ROLL_LIMIT_DEG"), 89.0),
            airspeed_m_s=_positive(params, "AIRSPEED_CRUISE"),
        )
    return FixedWingProfile(
        vehicle=vehicle,
        law="npfg",
        radius_m=_positive(params, "NAV_ACC_RAD"),
        period_s=_positive(params, "NPFG_PERIOD"),
        damping=_positive(params, "NPFG_DAMPING"),
        roll_limit_deg=min(_positive(params, "FW_R_LIM"), 89.0),
        airspeed_m_s=_positive(params, "FW_AIRSPD_TRIM"),
        switch_multiplier=_positive(params, "NPFG_SW_DST_MLT"),
    )
