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
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.rewrite import RewriteResult, rewrite_mission
from quicknav_mav.rewriting.altitude import blocks
from quicknav_mav.rewriting.flight_why import WHY
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable
from quicknav_mav.rewriting.result import LegStatus
from tests.rewrite.flying import envelope_clearance, flown_margins, scenes, warned_and_named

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
        warned = warned_and_named(result)
        if result.frame is None or not result.zones:
            return
        _check_move_invariants(result, clearance)
        if any(leg is not None and leg.lever == "move" for leg in result.flight.legs):
            # the planner's own check finds every moved leg clear: a second rewrite inserts nothing
            assert rewrite_mission(result.mission, obstacles, clearance_m=clearance).inserted_count == 0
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
    from benchmarks.workloads import obstacles_on_legs

    plan = read_flight_plan(CHIAI)
    again = rewrite_mission(moved.mission, obstacles_on_legs(plan.mission), clearance_m=2.0)
    assert again.inserted_count == 0  # the moved detours are clear to the planner too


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


def test_the_cut_of_a_plane_corner_is_that_of_the_widest_tangent_arc() -> None:
    from quicknav_mav.flight import profile_of
    from quicknav_mav.flight.fixed_wing import WIDEST, turn_radius_m
    from quicknav_mav.rewriting.placement import corner_cut_m

    profile = profile_of(VehicleParams(Vehicle.PLANE))
    radius = WIDEST * turn_radius_m(profile, 12.0)  # type: ignore[arg-type]
    assert corner_cut_m(profile, math.radians(90), 12.0) == pytest.approx(radius * (math.sqrt(2) - 1))
    assert corner_cut_m(profile, 0.0, 12.0) == 0.0
    assert corner_cut_m(profile_of(VehicleParams(Vehicle.COPTER)), math.radians(90), 5.0) == 0.0


def _boxed_leg() -> tuple[Mission, ObstacleSet]:
    """A 200 m leg across a box 300 m north of home, four more boxes on its diagonals 20 m out."""
    from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
    from tests.rewrite.flying import FRAME, HOME
    from tests.rewrite.rows import home_item, wp

    mission = Mission(
        home=home_item(*HOME),
        items=(wp(*FRAME.to_geodetic(-100.0, 300.0), 10.0), wp(*FRAME.to_geodetic(100.0, 300.0), 10.0)),
    )
    centres = [(0.0, 300.0), (-20.0, 320.0), (20.0, 320.0), (-20.0, 280.0), (20.0, 280.0)]
    specs = tuple(
        ObstacleSpec(id=f"b{k}", shape=PointShape(*FRAME.to_geodetic(x, y)), half_size_m=5.0 if k == 0 else 3.0)
        for k, (x, y) in enumerate(centres)
    )
    return mission, ObstacleSet(obstacles=specs)


def test_a_move_that_would_cross_another_zone_is_refused_and_a_small_one_is_made() -> None:
    from quicknav_mav.flight import profile_of
    from quicknav_mav.rewriting.placement import leg_key, move_points

    mission, obstacles = _boxed_leg()
    result = rewrite_mission(mission, obstacles, clearance_m=1.0)
    leg = next(o for o in result.legs if o.status is LegStatus.REWRITTEN)
    profile = profile_of(VehicleParams(Vehicle.COPTER))
    far = move_points(result, {leg_key(leg): 20.0}, profile, 5.0)  # onto the diagonal box
    assert leg_key(leg) in far.refused and far.result.mission == result.mission
    near = move_points(result, {leg_key(leg): 1.0}, profile, 5.0)
    assert not near.refused and near.moved_m[leg_key(leg)] == pytest.approx(1.0, abs=0.02)
    moved = next(o for o in near.result.legs if o.status is LegStatus.REWRITTEN)
    assert [p.seq for p in moved.inserted] == [p.seq for p in leg.inserted]
    assert moved.length_m > leg.length_m
    assert _own_items(near.result) == _mission_points(mission)
    # the moved detour is still clear to the planner: rewriting it again inserts nothing
    assert rewrite_mission(near.result.mission, obstacles, clearance_m=1.0).inserted_count == 0
