"""A plane's envelope along a whole rewritten mission: held by the flown track, and local.

Rewritten missions put clusters of avoidance points metres apart on long legs. The envelope
must hold the test-side L1 and NPFG models' tracks over such paths (hypothesis), and it must
stay near the corner it bounds: an earlier model made every corner reached while the last one
was still being flown a loop as wide as the last loop plus three quarters of it again, so along
a ten-waypoint mission the loops grew to 500 m and every leg, however far from a zone, was
reported flying through its middle.
"""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.flight import PathPoint, Vehicle, VehicleParams, flight_envelope, profile_of
from quicknav_mav.flight.fixed_wing import ROLL_LAG_S, WIDEST, turn_radius_m
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.geo.shapes import Point2
from quicknav_mav.mission.legs import LegKind
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable

from .kinematic_fixed_wing import fly_fixed_wing
from .strategies import detour_paths, plane_params, polylines, px4_fw_params
from .test_envelope_contains_track import SETTINGS, _outside, _polyline_distance


def _fly(vehicle: Vehicle, params: dict, path: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The test-side model's track of ``path``: L1 with ArduPlane's names, NPFG with PX4's."""
    if vehicle is Vehicle.PLANE:
        names = ("AIRSPEED_CRUISE", "NAVL1_PERIOD", "NAVL1_DAMPING", "ROLL_LIMIT_DEG", "WP_RADIUS")
    else:
        names = ("FW_AIRSPD_TRIM", "NPFG_PERIOD", "NPFG_DAMPING", "FW_R_LIM", "NAV_ACC_RAD")
    speed, period, damping, roll, radius = (params[name] for name in names)
    law = "l1" if vehicle is Vehicle.PLANE else "npfg"
    return fly_fixed_wing(
        path, law=law, speed=speed, period=period, damping=damping, roll_limit_deg=roll, radius=radius
    )


def _speed(vehicle: Vehicle, params: dict) -> float:
    return float(params["AIRSPEED_CRUISE" if vehicle is Vehicle.PLANE else "FW_AIRSPD_TRIM"])


@SETTINGS
@given(data=st.data(), params=plane_params)
def test_plane_track_over_detours_stays_in_the_envelope(data: st.DataObject, params: dict) -> None:
    path = data.draw(detour_paths(speed_m_s=_speed(Vehicle.PLANE, params)))
    assert _outside(_fly(Vehicle.PLANE, params, path), path, Vehicle.PLANE, params) == []


@SETTINGS
@given(data=st.data(), params=px4_fw_params)
def test_px4_fixed_wing_track_over_detours_stays_in_the_envelope(data: st.DataObject, params: dict) -> None:
    path = data.draw(detour_paths(speed_m_s=_speed(Vehicle.PX4_FW, params)))
    assert _outside(_fly(Vehicle.PX4_FW, params, path), path, Vehicle.PX4_FW, params) == []


def _long_legs(speed: float) -> st.SearchStrategy[list[tuple[float, float]]]:
    """Legs of 8-60 s of flight: long enough for the return after a turn or a loop to die out
    (the band narrows to what is left at the next waypoint)."""
    return polylines(min_leg_m=8 * speed, max_leg_m=60 * speed, corners=4, max_turn_deg=175)


@SETTINGS
@given(data=st.data(), params=plane_params)
def test_plane_track_over_long_legs_stays_in_the_envelope(data: st.DataObject, params: dict) -> None:
    path = data.draw(_long_legs(_speed(Vehicle.PLANE, params)))
    assert _outside(_fly(Vehicle.PLANE, params, path), path, Vehicle.PLANE, params) == []


@SETTINGS
@given(data=st.data(), params=px4_fw_params)
def test_px4_fixed_wing_track_over_long_legs_stays_in_the_envelope(data: st.DataObject, params: dict) -> None:
    path = data.draw(_long_legs(_speed(Vehicle.PX4_FW, params)))
    assert _outside(_fly(Vehicle.PX4_FW, params, path), path, Vehicle.PX4_FW, params) == []


# A mission's worth of corners: a detour round a small box on every leg (8 m sides, 2-4 m
# off the line), legs of 60-150 m, mission corners of 20-120 degrees.
def _detour_mission() -> list[tuple[float, float]]:
    points = [(0.0, 0.0)]
    heading = 0.0
    for k in range(8):
        length = 60.0 + 12.0 * k
        x, y = points[-1]
        cos, sin = math.cos(heading), math.sin(heading)
        side = 2.0 + (k % 3)
        for forward, off in ((length / 2 - 4, side), (length / 2 + 4, side), (length, 0.0)):
            points.append((x + forward * cos - off * sin, y + forward * sin + off * cos))
        heading += math.radians(20 + 100 * ((k * 37) % 11) / 10)
    return points


def test_a_plane_envelope_stays_within_a_loop_of_its_path() -> None:
    """No piece reaches farther from the path than a few of the widest loops a corner can
    need (the switch distance, a full widest turning circle and the roll lag): loops next to
    each other join, they do not compound. Before the fix they grew along the mission to
    3.5-4.5 times that."""
    points = _detour_mission()
    for vehicle in (Vehicle.PLANE, Vehicle.PX4_FW):
        profile = profile_of(VehicleParams(vehicle=vehicle))
        speed = profile.airspeed_m_s
        loop = (
            profile.switch_distance_m(speed, math.pi, 0.0)
            + 2 * WIDEST * turn_radius_m(profile, speed)
            + speed * ROLL_LAG_S
        )
        envelope = flight_envelope([PathPoint(Point2(*p)) for p in points], profile)
        reach = max(
            _polyline_distance(vertex, points)
            for corner in envelope.corners
            for region in corner.regions
            for vertex in region.ring
        )
        assert reach <= 2.5 * loop, (vehicle, reach, loop)


def test_example_mission_clear_legs_are_not_reported_inside_a_far_zone() -> None:
    """``convert missions/example.plan --vehicle plane``: the legs the rewrite leaves alone
    after the hangar (5 -> 7 passes 87 m east of it; 11 -> 12 and 12 -> 13 fly 150 m and more
    south of it) are not reported inside the hangar; before the fix every leg was, by 12.00 m
    (the middle of its 24 m safe square)."""
    plan = read_flight_plan("missions/example.plan")
    obstacles = read_obstacles("missions/example-obstacles.yaml")
    for vehicle in (Vehicle.PLANE, Vehicle.PX4_FW):
        result = rewrite_flyable(plan, obstacles, flight=FlightOptions(params=VehicleParams(vehicle=vehicle)))
        assert result.flight is not None
        flown = {
            o.label: f
            for o, f in zip(result.legs, result.flight.legs, strict=True)
            if o.kind is LegKind.TRANSIT
        }
        for label in ("5 -> 7", "11 -> 12", "12 -> 13"):
            leg = flown[label]
            assert leg is not None and leg.min_clearance_m is not None
            assert leg.zone_id != "hangar" or leg.min_clearance_m > 0, (vehicle, label, leg)
