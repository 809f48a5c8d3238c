"""Planner laws, by hypothesis, for all three planners."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quicknav_mav.errors import NoPathError, PlannerLimitError
from quicknav_mav.geo import PLANNERS, Obstacle, Point2, RoutePlan, plan_route

from .reference import path_enters_any
from .strategies import scenarios

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _plan(wps: list[Point2], obs: list[Obstacle], name: str) -> RoutePlan | None:
    try:
        return plan_route(wps, obs, planner=name)
    except (NoPathError, PlannerLimitError):
        return None


def _xy(points: tuple[Point2, ...]) -> list[tuple[float, float]]:
    return [(p.x, p.y) for p in points]


@pytest.mark.parametrize("name", PLANNERS)
@SETTINGS
@given(scenarios())
def test_route_keeps_waypoints_in_order_avoids_boxes_and_is_no_shorter(
    name: str, scenario: tuple[list[Point2], list[Obstacle]]
) -> None:
    wps, obs = scenario
    route = _plan(wps, obs, name)
    if route is None:
        return
    assert route.path[0] == wps[0] and route.path[-1] == wps[-1]
    assert [leg.start for leg in route.legs] == wps[:-1]
    assert [leg.goal for leg in route.legs] == wps[1:]
    assert not path_enters_any(_xy(route.path), [o.box.as_tuple() for o in obs])
    assert route.length_m >= route.unavoided_length_m - 1e-9
    assert route.length_m == pytest.approx(
        sum(a.distance_to(b) for a, b in zip(route.path, route.path[1:], strict=False))
    )
    for leg in route.legs:
        assert leg.path[1:-1] == tuple(a.point for a in leg.inserted)
        assert all(1 <= a.corner <= 4 for a in leg.inserted)


@pytest.mark.parametrize("name", PLANNERS)
@SETTINGS
@given(scenarios())
def test_unblocked_route_comes_back_unchanged(
    name: str, scenario: tuple[list[Point2], list[Obstacle]]
) -> None:
    wps, obs = scenario
    straight = _xy(tuple(wps))
    clear = [o for o in obs if not path_enters_any(straight, [o.box.as_tuple()], eps=0.0)]
    if name != "shortest":
        # Merging can join boxes that each miss the route into one that blocks it.
        clear = [o for o in clear if all(not o.box.overlaps(q.box) for q in clear if q is not o)]
    route = plan_route(wps, clear, planner=name)
    assert route.path == tuple(wps)
    assert route.inserted == () and route.detected == ()


@SETTINGS
@given(scenarios())
def test_shortest_is_never_longer_than_quicknav_or_bruteforce(
    scenario: tuple[list[Point2], list[Obstacle]],
) -> None:
    wps, obs = scenario
    best = _plan(wps, obs, "shortest")
    for name in ("quicknav", "bruteforce"):
        other = _plan(wps, obs, name)
        if best is not None and other is not None:
            assert best.length_m <= other.length_m + 1e-9
        if best is None and other is not None:
            pytest.fail(f"{name} found a path where shortest found none")


@pytest.mark.parametrize("name", PLANNERS)
@SETTINGS
@given(scenarios())
def test_planning_a_planned_path_inserts_nothing(
    name: str, scenario: tuple[list[Point2], list[Obstacle]]
) -> None:
    wps, obs = scenario
    route = _plan(wps, obs, name)
    if route is None:
        return
    again = plan_route(list(route.path), obs, planner=name)
    assert again.inserted == ()
    assert again.path == route.path


@pytest.mark.parametrize("name", PLANNERS)
@SETTINGS
@given(scenarios(), st.integers(-4000, 4000), st.integers(-4000, 4000))
def test_translation_changes_only_the_coordinates(
    name: str, scenario: tuple[list[Point2], list[Obstacle]], dx: int, dy: int
) -> None:
    wps, obs = scenario
    route = _plan(wps, obs, name)
    moved = _plan(
        [p.translated(dx, dy) for p in wps], [Obstacle(o.id, o.box.translated(dx, dy)) for o in obs], name
    )
    assert (route is None) == (moved is None)
    if route is None or moved is None:
        return
    assert moved.path == tuple(p.translated(dx, dy) for p in route.path)
    assert [(a.obstacle_ids, a.corner) for a in moved.inserted] == [
        (a.obstacle_ids, a.corner) for a in route.inserted
    ]
    assert moved.detected == route.detected and moved.fallback_legs == route.fallback_legs
    assert math.isclose(moved.length_m, route.length_m, rel_tol=1e-9)


@pytest.mark.parametrize("name", PLANNERS)
@settings(max_examples=60, deadline=None)
@given(scenarios())
def test_same_input_same_output(name: str, scenario: tuple[list[Point2], list[Obstacle]]) -> None:
    wps, obs = scenario
    first = _plan(wps, obs, name)
    second = _plan(list(wps), list(obs), name)
    assert first == second
