"""The flight model's speed-ups change no answer.

* The digest of every rewritten item, leg flight and warning (``benchmarks.flight_digest``) is
  pinned for a few scenes and vehicle types, as the build before the speed-ups gave it.
* A measurement that reuses an earlier one's entries (``FlownMemo``) says what a fresh one says,
  on random scenes and on a mission whose detours moved.
* The lower bound that lets a zone go unmeasured is never above the distance, and the leg
  distance with it is the one without it (hypothesis).
* Rewrites that share a ``RewriteReuse`` (the rounds of ``rewrite_flyable``) answer as fresh
  ones, also when the setting changes between them.
* A planner pool grown from another (``PlannerPool.grown_by``, sharing its index) answers as
  one built with the larger clearance (hypothesis).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks.flight_digest import scene_digest, scenes
from quicknav_mav.errors import QuicknavError
from quicknav_mav.flight import Vehicle, VehicleParams, profile_of
from quicknav_mav.flight.envelope import cruise_speed_m_s
from quicknav_mav.flight.leg_view import leg_view
from quicknav_mav.flight.polygons import ConvexPolygon, signed_box_distance, signed_segment_box_distance
from quicknav_mav.geo.shapes import Box, Point2
from quicknav_mav.rewrite import rewrite_mission
from quicknav_mav.rewriting.engine import LegKey
from quicknav_mav.rewriting.flown import FlownMemo
from quicknav_mav.rewriting.flyable import _measure as measure_flown
from quicknav_mav.rewriting.planning import PlannerPool
from quicknav_mav.rewriting.result import LegStatus, RewriteResult, SafeZone
from quicknav_mav.rewriting.reuse import RewriteReuse
from tests.rewrite.flying import scenes as random_scenes

# ``python -m benchmarks.flight_digest -v`` on main before the flight model's speed-ups (every
# scene and vehicle type there was identical after them); taken again when a change of answers
# landed on main (the move lever), and again identical with the speed-ups on top; the PX4
# multicopter rows again when its overshoot band grew (``px4_mc.OVERSHOOT_FACTOR`` 1.75 -> 1.8).
PINNED = {
    ("example", Vehicle.COPTER): "bf8378ab3f9d8f6c57de2e8ce129141561467ad82a34a6632fa436b01569b25c",
    ("example", Vehicle.PX4_MC): "344136af2c3502ac3a61b410db8fa703c3109a3f9c8ca7f714b85a86f4bea059",
    ("example", Vehicle.PLANE): "193cf6a835f36442488434d07282bb10e16729ba0727efafab139d71beb0ddcf",
    ("example", Vehicle.PX4_FW): "e49d0580d13d15078c479354a4e22c1b8625cc718995a08fe646ff0c5c118a19",
    ("table1-2", Vehicle.COPTER): "340bc75d1f31bcbf630bacfc4bd38bd1148befaa0f6ef7690e0ad73103395bc4",
    ("corpus-4", Vehicle.PLANE): "bf772c21bb146dfbec200bbf111ced1f646d5e5a6ef6391550655489744cc53c",
    ("corpus-6", Vehicle.PX4_MC): "a1406ae400a589af730ced4d2bf0c93fe23b53b1aafce16e382b00d8f383bc7b",
}


@pytest.mark.parametrize(("name", "vehicle"), sorted(PINNED, key=str), ids=lambda v: getattr(v, "value", v))
def test_the_flight_models_answers_are_those_of_before(name: str, vehicle: Vehicle) -> None:
    assert scene_digest(scenes()[name](), vehicle) == PINNED[(name, vehicle)]


def _measure(result: RewriteResult, vehicle: Vehicle, memo: FlownMemo | None) -> tuple[object, ...]:
    """The flown clearances as ``rewrite_flyable`` measures them; a fresh memo for None."""
    profile = profile_of(VehicleParams(vehicle))
    assert result.frame is not None
    return measure_flown(result, profile, cruise_speed_m_s(profile), memo or FlownMemo())


def _grown(result: RewriteResult, metres: float) -> dict[LegKey, float]:
    return {
        (o.from_seq, o.to_seq, o.kind.value): metres for o in result.legs if o.status is LegStatus.REWRITTEN
    }


@pytest.mark.parametrize("vehicle", [Vehicle.COPTER, Vehicle.PX4_MC, Vehicle.PLANE, Vehicle.PX4_FW])
def test_a_remeasured_mission_keeps_the_answers_of_a_fresh_measurement(vehicle: Vehicle) -> None:
    scene = scenes()["example"]()
    first = rewrite_mission(scene.source, scene.obstacles, clearance_m=scene.clearance_m)
    moved = rewrite_mission(
        scene.source, scene.obstacles, clearance_m=scene.clearance_m, leg_margins_m=_grown(first, 3.0)
    )
    assert moved.mission != first.mission  # the detours did move
    memo = FlownMemo()
    assert _measure(first, vehicle, memo) == _measure(first, vehicle, None)
    assert memo.views  # it holds entries, which the next measurement may reuse
    assert _measure(moved, vehicle, memo) == _measure(moved, vehicle, None)
    assert _measure(first, vehicle, memo) == _measure(first, vehicle, None)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=random_scenes(60.0), vehicle=st.sampled_from([Vehicle.COPTER, Vehicle.PX4_MC, Vehicle.PLANE]))
def test_reused_entries_say_what_measuring_says_on_random_scenes(data, vehicle: Vehicle) -> None:
    mission, obstacles = data
    try:
        first = rewrite_mission(mission, obstacles, clearance_m=2.0)
        moved = rewrite_mission(mission, obstacles, clearance_m=2.0, leg_margins_m=_grown(first, 1.5))
    except QuicknavError:  # a scene the rewriter refuses has nothing to measure
        return
    if first.frame is None or not first.zones:
        return
    memo = FlownMemo()
    _measure(first, vehicle, memo)
    assert _measure(moved, vehicle, memo) == _measure(moved, vehicle, None)


coord = st.floats(-60, 60)
rings = st.lists(st.tuples(coord, coord), min_size=1, max_size=7).map(ConvexPolygon.hull_of)
boxes = st.tuples(coord, coord, st.floats(0.1, 25), st.floats(0.1, 25)).map(
    lambda b: Box(b[0], b[1], b[0] + b[2], b[1] + b[3])
)


def _bounding_box_only(a, b, pieces: list[ConvexPolygon], box: Box) -> float:
    """The leg distance as it was computed before the lower bound (bounding boxes only)."""
    best = signed_segment_box_distance(a, b, box)
    deepest = -min(box.xmax - box.xmin, box.ymax - box.ymin) / 2
    for region in pieces:
        if best <= deepest:
            break
        xs = [x for x, _ in region.ring]
        ys = [y for _, y in region.ring]
        gap = math.hypot(
            max(box.xmin - max(xs), 0.0, min(xs) - box.xmax), max(box.ymin - max(ys), 0.0, min(ys) - box.ymax)
        )
        if gap < best:
            best = min(best, signed_box_distance(region.ring, box))
    return best


@settings(max_examples=300, deadline=None)
@given(a=st.tuples(coord, coord), b=st.tuples(coord, coord), pieces=st.lists(rings, max_size=4), box=boxes)
def test_the_lower_bound_leaves_the_leg_distance_as_it_was(a, b, pieces, box: Box) -> None:
    view = leg_view(a, b, tuple(pieces))
    exact = view.distance_to_box(box)
    assert exact == _bounding_box_only(a, b, pieces, box)
    # The bound is below the true (unsigned) distance to every part of the leg.
    nearest = min(
        [max(signed_segment_box_distance(a, b, box), 0.0)]
        + [max(signed_box_distance(p.ring, box), 0.0) for p in pieces]
    )
    assert view.lower_bound(box) <= nearest + 1e-9
    for piece in view.pieces:
        assert piece.lower_bound(box) <= max(signed_box_distance(piece.ring, box), 0.0) + 1e-9


zone_boxes = st.lists(
    st.tuples(coord, coord, st.sampled_from([0.0, 0.5, 2.0, 8.0]), st.one_of(st.none(), st.floats(5, 60))),
    min_size=1,
    max_size=12,
)


@settings(max_examples=100, deadline=None)
@given(
    specs=zone_boxes,
    clearance=st.sampled_from([0.0, 1.0]),
    margin=st.floats(0.1, 20),
    a=st.tuples(coord, coord),
    b=st.tuples(coord, coord),
)
def test_a_grown_pool_answers_as_one_built_grown(specs, clearance: float, margin: float, a, b) -> None:
    zones = tuple(
        SafeZone(id=f"z{k}", box=Box(x, y, x + size, y + size), ring=(), height_m=height, source=None)
        for k, (x, y, size, height) in enumerate(specs)
    )
    base = PlannerPool(zones, planner="quicknav", clearance_m=clearance)
    shared = base.grown_by(margin)
    built = PlannerPool(zones, planner="quicknav", clearance_m=clearance + margin)
    start, end = Point2(*a), Point2(*b)
    assert shared.containing(start) == built.containing(start)
    assert shared.containing(end) == built.containing(end)
    for rank in range(len(built._heights) + 1):
        assert shared.enters(start, end, rank, frozenset()) == built.enters(start, end, rank, frozenset())
    for index in range(len(zones)):
        assert shared.dips_into(index, start, end, 3.0, 40.0) == built.dips_into(index, start, end, 3.0, 40.0)


def _answer(result: RewriteResult) -> tuple[object, ...]:
    return (result.mission, result.legs, result.warnings, result.zones)


def test_rewrites_sharing_a_reuse_answer_as_fresh_ones() -> None:
    scene = scenes()["onboard"]()
    options: dict[str, object] = {"altitude": "leg"}
    first = rewrite_mission(scene.source, scene.obstacles, **options)
    margins = _grown(first, 2.0)
    reuse = RewriteReuse()
    for leg_margins, clearance in (({}, 0.0), (margins, 0.0), (margins, 1.0), ({}, 0.0), (margins, 0.0)):
        shared = rewrite_mission(
            scene.source,
            scene.obstacles,
            clearance_m=clearance,
            leg_margins_m=leg_margins,
            reuse=reuse,
            **options,
        )
        fresh = rewrite_mission(
            scene.source, scene.obstacles, clearance_m=clearance, leg_margins_m=leg_margins, **options
        )
        assert _answer(shared) == _answer(fresh)
    assert reuse.plans and reuse.grown  # it held plans and grown pools, which the rewrites reused
