"""The envelope holds the path each firmware's guidance flies (independent kinematic models).

Every sample of the test-side model's track (``kinematic_*``: written from the firmware's
rules, sharing no code with ``quicknav_mav.flight``) must lie on a leg or inside a corner piece
of the envelope, for random paths and parameter sets: ArduCopter with WPNAV_RADIUS 0.5-10 m,
PX4 multicopters with NAV_ACC_RAD 1-20 m, ArduPlane at 12-30 m/s, and ArduRover and PX4
fixed-wing around their defaults. The polyline alone (the old model) does not hold them: the
last test shows it.
"""

from __future__ import annotations

import math
import os

from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st

from quicknav_mav.flight import PathPoint, Vehicle, VehicleParams, flight_envelope, profile_of
from quicknav_mav.geo.shapes import Point2

from .kinematic_fixed_wing import fly_fixed_wing
from .kinematic_px4_mc import fly_px4_mc
from .kinematic_scurve import fly_scurve
from .strategies import copter_params, plane_params, polylines, px4_fw_params, px4_mc_params, rover_params

# No "explain" phase: its line tracing makes the models tens of times slower. A longer run:
# QUICKNAV_FLIGHT_EXAMPLES=300 (docs/flight.md).
SETTINGS = settings(
    max_examples=int(os.environ.get("QUICKNAV_FLIGHT_EXAMPLES", "25")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink],
)
TOL_M = 1e-3


def _outside(
    track: list[tuple[float, float]], path: list[tuple[float, float]], vehicle: Vehicle, params: dict
) -> list:
    profile = profile_of(VehicleParams.from_mapping(vehicle, params, source="test"))
    envelope = flight_envelope([PathPoint(Point2(*p)) for p in path], profile)
    return [p for p in track if not envelope.contains(Point2(*p), TOL_M)]


@SETTINGS
@given(path=polylines(min_leg_m=3, max_leg_m=80), params=copter_params)
def test_copter_scurve_track_stays_in_the_envelope(path: list, params: dict) -> None:
    track = fly_scurve(
        path,
        radius=params["WPNAV_RADIUS"] / 100,
        speed=params["WPNAV_SPEED"] / 100,
        accel=params["WPNAV_ACCEL"] / 100,
        jerk=params["WPNAV_JERK"],
        tj=2 * max(params["ATC_INPUT_TC"], 0.1),
    )
    assert _outside(track, path, Vehicle.COPTER, params) == []


@SETTINGS
@given(path=polylines(min_leg_m=2, max_leg_m=40), params=rover_params)
def test_rover_scurve_track_stays_in_the_envelope(path: list, params: dict) -> None:
    jerk = params["WP_JERK"] if params["WP_JERK"] > 0 else params["WP_ACCEL"]
    track = fly_scurve(
        path,
        radius=max(params["WP_RADIUS"], params["TURN_RADIUS"]),
        speed=params["WP_SPEED"],
        accel=params["WP_ACCEL"],
        jerk=jerk,
        tj=jerk * math.pi / 30,
        accel_corner=params["WP_ACCEL"],
    )
    assert _outside(track, path, Vehicle.ROVER, params) == []


@SETTINGS
@given(path=polylines(min_leg_m=3, max_leg_m=80, max_turn_deg=175), params=px4_mc_params)
# A 2 degree corner at 11 m/s (NAV_ACC_RAD 1 m, MPC_ACC_HOR 2): the model's track settled 0.223 m
# off the next leg, 1 mm beyond the band OVERSHOOT_FACTOR 1.75 gave (1.8 since).
@example(
    path=[(0.0, 0.0), (44.0, 0.0), (91.971, 1.675), (98.967, 1.919), (101.965, 2.024)],
    params={"NAV_ACC_RAD": 1.0, "MPC_XY_CRUISE": 11.0, "MPC_ACC_HOR": 2.0, "MPC_JERK_AUTO": 7.0, "MPC_XY_TRAJ_P": 0.5},
)
def test_px4_multicopter_track_stays_in_the_envelope(path: list, params: dict) -> None:
    track = fly_px4_mc(
        path,
        acceptance=params["NAV_ACC_RAD"],
        cruise=params["MPC_XY_CRUISE"],
        accel=params["MPC_ACC_HOR"],
        jerk=params["MPC_JERK_AUTO"],
        traj_p=params["MPC_XY_TRAJ_P"],
    )
    assert _outside(track, path, Vehicle.PX4_MC, params) == []


@SETTINGS
@given(data=st.data(), params=plane_params)
def test_plane_l1_track_stays_in_the_envelope(data: st.DataObject, params: dict) -> None:
    speed = params["AIRSPEED_CRUISE"]
    path = data.draw(polylines(min_leg_m=2 * speed, max_leg_m=12 * speed, max_turn_deg=175))
    track = fly_fixed_wing(
        path,
        law="l1",
        speed=speed,
        period=params["NAVL1_PERIOD"],
        damping=params["NAVL1_DAMPING"],
        roll_limit_deg=params["ROLL_LIMIT_DEG"],
        radius=params["WP_RADIUS"],
    )
    assert _outside(track, path, Vehicle.PLANE, params) == []


@SETTINGS
@given(data=st.data(), params=px4_fw_params)
def test_px4_fixed_wing_track_stays_in_the_envelope(data: st.DataObject, params: dict) -> None:
    speed = params["FW_AIRSPD_TRIM"]
    path = data.draw(polylines(min_leg_m=2 * speed, max_leg_m=12 * speed, max_turn_deg=175))
    track = fly_fixed_wing(
        path,
        law="npfg",
        speed=speed,
        period=params["NPFG_PERIOD"],
        damping=params["NPFG_DAMPING"],
        roll_limit_deg=params["FW_R_LIM"],
        radius=params["NAV_ACC_RAD"],
    )
    assert _outside(track, path, Vehicle.PX4_FW, params) == []


def test_the_polyline_alone_does_not_hold_the_track() -> None:
    """The check can fail: a 90-degree corner flown by each model leaves the polyline (what
    the product assumed before the flight model) by metres."""
    path = [(0.0, 0.0), (60.0, 0.0), (60.0, 60.0), (0.0, 60.0)]
    copter = fly_scurve(path, radius=2.0, speed=5.0, accel=2.5, jerk=1.0, tj=0.3)
    px4 = fly_px4_mc(path, acceptance=10.0, cruise=5.0, accel=3.0, jerk=4.0, traj_p=0.5)
    plane_path = [(0.0, 0.0), (400.0, 0.0), (400.0, 400.0), (0.0, 400.0)]
    plane = fly_fixed_wing(
        plane_path, law="l1", speed=20.0, period=20.0, damping=0.75, roll_limit_deg=45, radius=90
    )
    for track, route in ((copter, path), (px4, path), (plane, plane_path)):
        off = max(_polyline_distance(p, route) for p in track)
        assert off > 0.5, off


def _polyline_distance(p: tuple[float, float], route: list[tuple[float, float]]) -> float:
    best = math.inf
    for a, b in zip(route, route[1:], strict=False):
        dx, dy = b[0] - a[0], b[1] - a[1]
        t = max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)))
        best = min(best, math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy))
    return best
