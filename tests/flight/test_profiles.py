"""Vehicle parameters over the firmware defaults, and the numbers each guidance law takes."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.errors import ConfigError
from quicknav_mav.flight import (
    DEFAULTS,
    MODELLED,
    FixedWingProfile,
    PathPoint,
    Px4McProfile,
    SCurveProfile,
    Vehicle,
    VehicleParams,
    flight_envelope,
    parse_vehicle,
    profile_of,
    vehicle_from_heartbeat,
)
from quicknav_mav.flight.fixed_wing import turn_radius_m
from quicknav_mav.geo.shapes import Box, Point2

from .kinematic_scurve import make_leg


def test_every_vehicle_has_cited_defaults_and_a_profile() -> None:
    assert set(DEFAULTS) == set(MODELLED)
    for vehicle in MODELLED:
        rows = DEFAULTS[vehicle]
        assert rows, vehicle
        for row in rows:
            assert row.source.startswith(("ArduPilot/ardupilot ", "PX4/PX4-Autopilot ")), row
            assert row.meaning
        profile = profile_of(VehicleParams(vehicle))
        assert profile.vehicle is vehicle


def test_copter_defaults_are_the_firmware_s() -> None:
    profile = profile_of(VehicleParams(Vehicle.COPTER))
    assert isinstance(profile, SCurveProfile)
    assert (profile.radius_m, profile.speed_m_s, profile.accel_m_s2, profile.jerk_m_s3) == (
        2.0,
        10.0,
        2.5,
        1.0,
    )


def test_params_read_override_defaults_and_say_where_from() -> None:
    params = VehicleParams.from_mapping(
        Vehicle.COPTER, {"wpnav_radius": 350, "RTL_ALT": 1500}, source="P.param"
    )
    assert params.value("WPNAV_RADIUS") == 350
    assert params.given("WPNAV_RADIUS") and not params.given("WPNAV_SPEED")
    text = params.describe()
    assert "WPNAV_RADIUS 350 cm (P.param)" in text
    assert "WPNAV_SPEED 1000 cm/s (firmware default)" in text
    with pytest.raises(KeyError):
        params.value("NOT_A_PARAM")


def test_older_and_newer_parameter_names_are_understood() -> None:
    copter = VehicleParams.from_mapping(Vehicle.COPTER, {"WP_RADIUS_M": 3.5}, source="new.param")
    assert profile_of(copter).radius_m == pytest.approx(3.5)  # type: ignore[union-attr]
    plane = VehicleParams.from_mapping(
        Vehicle.PLANE, {"LIM_ROLL_CD": 3000, "TRIM_ARSPD_CM": 2200}, source="old.param"
    )
    profile = profile_of(plane)
    assert isinstance(profile, FixedWingProfile)
    assert profile.roll_limit_deg == pytest.approx(30.0)
    assert profile.airspeed_m_s == pytest.approx(22.0)
    # when both names are present, the current one wins
    both = VehicleParams.from_mapping(Vehicle.PLANE, {"LIM_ROLL_CD": 3000, "ROLL_LIMIT_DEG": 50}, source="x")
    assert profile_of(both).roll_limit_deg == 50  # type: ignore[union-attr]


@pytest.mark.parametrize(
    ("vehicle", "name"),
    [(Vehicle.COPTER, "WPNAV_RADIUS"), (Vehicle.PX4_MC, "NAV_ACC_RAD"), (Vehicle.PLANE, "AIRSPEED_CRUISE")],
)
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_unusable_values_are_refused_naming_the_parameter(vehicle: Vehicle, name: str, value: float) -> None:
    params = VehicleParams.from_mapping(vehicle, {name: value}, source="bad.param")
    with pytest.raises(ConfigError) as caught:
        profile_of(params)
    assert caught.value.field == name
    assert "bad.param" in caught.value.message


def test_parse_vehicle() -> None:
    assert parse_vehicle(" PX4-MC ") is Vehicle.PX4_MC
    with pytest.raises(ValueError, match="copter, plane, rover, px4-mc, px4-fw"):
        parse_vehicle("helicopter")
    # The firmware model's GENERIC (neither ArduPilot nor PX4) has no corners to model.
    with pytest.raises(ValueError, match="no flight model"):
        parse_vehicle("generic")
    assert vehicle_from_heartbeat(0, 2) is None
    assert vehicle_from_heartbeat(12, 1) is Vehicle.PX4_FW


@settings(max_examples=60, deadline=None)
@given(
    speed=st.floats(0.5, 15),
    accel=st.floats(0.5, 5),
    jerk=st.floats(0.5, 5),
    tc=st.floats(0.05, 0.5),
)
def test_accel_distance_bounds_the_profile_the_kinematic_model_integrates(
    speed: float, accel: float, jerk: float, tc: float
) -> None:
    profile = SCurveProfile(Vehicle.COPTER, 2.0, speed, accel, jerk, 2 * max(tc, 0.1))
    leg = make_leg(
        (0.0, 0.0),
        (3 * profile.accel_distance_m(speed) + 1, 0.0),
        speed=speed,
        accel=accel,
        jerk=jerk,
        tj=profile.jerk_ramp_s,
    )
    integrated = leg.state(leg.accel_end)[0]
    bound = profile.accel_distance_m(speed)
    assert integrated <= bound * 1.001 + 1e-3
    assert integrated >= bound * 0.9  # the bound is tight, not a blanket


def test_px4_corner_speed_is_the_inscribed_arc_s() -> None:
    profile = profile_of(VehicleParams(Vehicle.PX4_MC))
    assert isinstance(profile, Px4McProfile)
    # 90 degree corner, r = 10 m: the arc tangent at the acceptance circle has radius 10 m;
    # at 0.5 * 3 m/s^2 of centripetal acceleration that is sqrt(15) m/s.
    assert profile.corner_speed_m_s(math.pi / 2, 10.0, 20.0) == pytest.approx(math.sqrt(15))
    assert profile.corner_speed_m_s(math.pi / 2, 10.0, 2.0) == 2.0


def test_plane_turn_radius_at_20_m_s_and_45_degrees() -> None:
    profile = profile_of(VehicleParams.from_mapping(Vehicle.PLANE, {"AIRSPEED_CRUISE": 20}, source="t"))
    assert isinstance(profile, FixedWingProfile)
    assert profile.turn_radius_m(20) == pytest.approx(40.8, abs=0.1)  # the "about 41 m"
    # L1 distance = damping * period * V / pi; at the default 20 s period it turns no tighter
    # than L1 / (4 zeta^2) lets it
    assert profile.guidance_distance_m(20) == pytest.approx(0.75 * 20 * 20 / math.pi)
    assert turn_radius_m(profile, 20) == pytest.approx(max(40.8, 0.75 * 20 * 20 / math.pi / 2.25), abs=0.1)
    # the turn starts min(WP_RADIUS, L1) before the waypoint, scaled under 90 degrees
    assert profile.switch_distance_m(20, math.pi / 2, 0.0) == pytest.approx(min(90, 0.75 * 20 * 20 / math.pi))
    assert profile.switch_distance_m(20, math.pi / 4, 0.0) == pytest.approx(
        min(90, 0.75 * 20 * 20 / math.pi) / 2
    )
    assert profile.switch_distance_m(20, math.pi / 2, 5.0) == 5.0  # the item's acceptance radius


def test_hold_time_makes_a_copter_corner_the_polyline() -> None:
    profile = profile_of(VehicleParams(Vehicle.COPTER))
    path = [Point2(0, 0), Point2(30, 0), Point2(30, 30)]
    cut = flight_envelope([PathPoint(p) for p in path], profile)
    held = flight_envelope([PathPoint(path[0]), PathPoint(path[1], hold_s=1), PathPoint(path[2])], profile)
    under_a_second = flight_envelope(
        [PathPoint(path[0]), PathPoint(path[1], hold_s=0.9), PathPoint(path[2])], profile
    )
    zone = Box(27.0, 1.0, 29.0, 3.0)  # 1 m inside the corner, off both legs
    assert held.corners[0].regions == ()
    assert held.distance_to_box(zone) == pytest.approx(1.0)
    assert cut.distance_to_box(zone) < 0  # the S-curve cuts into it
    assert under_a_second.distance_to_box(zone) < 0  # stored as 0 whole seconds: no stop
