"""The move lever: avoidance points moved out for the turns, the mission's waypoints kept.

Property tests over random plane scenes (ArduPlane and PX4 fixed-wing at 12-30 m/s): every
rewritten leg's envelope keeps the clearance or is named, a move never makes a leg's polyline
cross a zone, never moves one of the mission's own waypoints, and every leg still flown too
close says why. Examples: a corpus mission growth leaves flown through its boxes that the move
clears, flown through the test-side models.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.flight.polygons import signed_segment_box_distance
from quicknav_mav.formats import read_flight_plan
from quicknav_mav.mission.model import Mission
from quicknav_mav.rewrite import RewriteResult
from quicknav_mav.rewriting.altitude import blocks
from quicknav_mav.rewriting.flight_why import WHY
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable
from quicknav_mav.rewriting.result import LegStatus
from tests.rewrite.flying import envelope_clearance, flown_margins, scenes

ROOT = Path(__file__).resolve().parents[2]
CORPUS = Path("/work/shared/corpus")
CHIAI = CORPUS / "waypoints/ardupilot__ArduCopter_Tests-CopterMission-copter_mission_CHIAI.txt"
TOL_M = 1e-6
# A plane scene is 2 km across and rewritten with up to six move rounds: a few seconds each.
EXAMPLES = int(os.environ.get("QUICKNAV_MOVE_EXAMPLES", "4"))
SPEED = {Vehicle.PLANE: "AIRSPEED_CRUISE", Vehicle.PX4_FW: "FW_AIRSPD_TRIM"}


def _mission_points(mission: Mission) -> list[tuple[int, float | None, float | None, float | None]]:
    return [(i.command, i.x, i.y, i.z) for i in mission.items]


def _own_items(result: RewriteResult) -> list[tuple[int, float | None, float | None, float | None]]:
    """The rewritten mission's items that are not avoidance points, in order."""
    inserted = {p.seq for o in result.legs for p in o.inserted}
    return [
        (i.command, i.x, i.y, i.z)
        for k, i in enumerate(result.mission.items)
        if Mission.seq_of(k) not in inserted
    ]


def _route_clearance(result: RewriteResult) -> dict[int, float]:
    """Per rewritten leg (by its index), how close its polyline comes to a zone blocking it."""
    assert result.frame is not None
    out = {}
    for k, outcome in enumerate(result.legs):
        if outcome.status is not LegStatus.REWRITTEN:
            continue
        points = [result.frame.to_local(lat, lon) for lat, lon in outcome.route]
        out[k] = min(
            (
                signed_segment_box_distance(a, b, z.box)
                for a, b in zip(points, points[1:], strict=False)
                for z in result.zones
                if blocks(z.height_m, outcome.altitude_m)
            ),
            default=math.inf,
        )
    return out


def _check_move_invariants(result: RewriteResult, clearance: float) -> None:
    assert result.flight is not None
    # The mission's own items are where they were, in the same order.
    assert _own_items(result) == _mission_points(result.original)
    routes = _route_clearance(result)
    for k, leg in enumerate(result.flight.legs):
        if leg is None:
            continue
        if leg.lever == "move":
            assert leg.ok and leg.moved_m > 0, leg
            # a moved leg's polyline keeps the clearance from every zone that blocks it
            assert routes[k] >= clearance - 1e-3, (result.legs[k].label, routes[k])
        if not leg.ok:
            assert leg.why in WHY, leg
            if leg.why == "waypoint":
                assert leg.why_seq is not None and leg.reach_m is not None and leg.reach_m > 0


@pytest.mark.timeout(900)
@pytest.mark.parametrize("vehicle", [Vehicle.PLANE, Vehicle.PX4_FW])
@pytest.mark.parametrize("lever", ["auto", "move"])
def test_moves_never_cross_a_zone_nor_move_a_mission_waypoint_and_the_envelope_clears_or_is_named(
    vehicle: Vehicle, lever: str
) -> None:
    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(data=scenes(2000.0), speed=st.floats(12.0, 30.0), clearance=st.sampled_from([0.0, 2.0]))
    def check(data, speed: float, clearance: float) -> None:  # type: ignore[no-untyped-def]
        mission, obstacles = data
        params = VehicleParams.from_mapping(vehicle, {SPEED[vehicle]: speed}, source="test")
        result = rewrite_flyable(
            mission, obstacles, flight=FlightOptions(params=params, lever=lever), clearance_m=clearance
        )
        assert result.flight is not None
        warned = {w.seq for w in result.warnings if w.code == "flown-clearance"}
        for outcome, leg in zip(result.legs, result.flight.legs, strict=True):
            if leg is not None and not leg.ok:
                assert outcome.to_seq in warned  # never falsely clear
        if result.frame is None or not result.zones:
            return
        _check_move_invariants(result, clearance)
        if not warned:
            distances = envelope_clearance(result, params)
            assert all(d >= clearance - TOL_M for d in distances), (distances, clearance)

    check()


def _chiai(vehicle: Vehicle, lever: str, values: dict[str, float] | None = None) -> tuple[VehicleParams, RewriteResult]:
    from benchmarks.workloads import obstacles_on_legs

    plan = read_flight_plan(CHIAI)
    params = VehicleParams.from_mapping(vehicle, values or {}, source="test")
    result = rewrite_flyable(
        plan, obstacles_on_legs(plan.mission), flight=FlightOptions(params=params, lever=lever), clearance_m=2.0
    )
    return params, result


@pytest.mark.parametrize("vehicle", [Vehicle.PLANE, Vehicle.PX4_FW])
def test_a_corpus_mission_growth_leaves_too_close_is_cleared_by_moving_the_points(vehicle: Vehicle) -> None:
    """ArduCopter's CHIAI test mission with a box across every long leg: grown zones still
    leave its detours flown through the boxes (the old levers); moving the points clears them
    and keeps the mission's own waypoints."""
    _, grown = _chiai(vehicle, "grow")
    _, moved = _chiai(vehicle, "auto")
    assert grown.flight is not None and moved.flight is not None
    assert grown.flight.violations > 0
    assert moved.flight.violations == 0
    assert any(leg is not None and leg.lever == "move" for leg in moved.flight.legs)
    assert not [w for w in moved.warnings if w.code == "flown-clearance"]
    _check_move_invariants(moved, 2.0)


@pytest.mark.parametrize(
    ("vehicle", "values"),
    [
        (Vehicle.PLANE, {}),
        (Vehicle.PLANE, {"ROLL_LIMIT_DEG": 55}),
        (Vehicle.PX4_FW, {}),
        (Vehicle.PX4_FW, {"FW_AIRSPD_TRIM": 12}),
        (Vehicle.PX4_FW, {"FW_AIRSPD_TRIM": 14}),
    ],
)
def test_flying_the_moved_detours_keeps_the_reported_clearance(vehicle: Vehicle, values: dict) -> None:
    """The moved detours flown through the test-side L1 and NPFG models (tests/flight): the
    recorded track keeps the clearance the report gives (at 12-15 m/s the moves fit within
    ``MAX_MOVE_M``; faster, they do not, and the legs are named)."""
    params, result = _chiai(vehicle, "auto", values)
    assert result.flight is not None
    assert any(leg is not None and leg.lever == "move" for leg in result.flight.legs)
    for closest, bound in flown_margins(result, vehicle, params):
        assert closest >= bound - 1e-3, (closest, bound)


def test_every_leg_still_too_close_says_why_in_the_warning() -> None:
    """The example mission for ArduPlane: the legs of the mission's own are named as such, a
    rewritten leg whose closest turn is at one of the mission's waypoints names it."""
    from quicknav_mav.formats import read_obstacles

    plan = read_flight_plan(ROOT / "missions/example.plan")
    obstacles = read_obstacles(ROOT / "missions/example-obstacles.yaml")
    params = VehicleParams(Vehicle.PLANE)
    result = rewrite_flyable(plan, obstacles, flight=FlightOptions(params=params), clearance_m=2.0)
    assert result.flight is not None
    named = [
        (o, leg)
        for o, leg in zip(result.legs, result.flight.legs, strict=True)
        if leg is not None and not leg.ok
    ]
    assert named
    messages = {w.seq: w.message for w in result.warnings if w.code == "flown-clearance"}
    for outcome, leg in named:
        assert leg.why in WHY
        assert "; why: " in messages[outcome.to_seq]
        if outcome.status is LegStatus.CLEAR:
            assert leg.why == "mission-leg"
        if leg.why == "waypoint":
            assert f"waypoint {leg.why_seq}" in messages[outcome.to_seq]
    assert {leg.why for _, leg in named} >= {"mission-leg", "waypoint"}
