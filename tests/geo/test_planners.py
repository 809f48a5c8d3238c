"""Planner examples: the paper's figures, the greedy traps, errors and result fields."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import NoPathError, PlannerLimitError, WaypointInObstacleError
from quicknav_mav.geo import PLANNERS, Box, Obstacle, Point2, make_planner, plan_route
from quicknav_mav.geo import bruteforce as bruteforce_module
from quicknav_mav.geo.boxes import GridIndex
from quicknav_mav.geo.quicknav import GreedyFailure, QuickNavPlanner

from .reference import path_enters_any

P = Point2


def sq(oid: str, x: float, y: float, p: float = 1.0) -> Obstacle:
    return Obstacle(oid, Box.around(P(x, y), p))


def xy(points: tuple[Point2, ...]) -> list[tuple[float, float]]:
    return [(p.x, p.y) for p in points]


# Figure 2: O1 blocks wp0-wp1 below its centre, O2 sits beside it and does not hinder.
FIG2 = [sq("O1", 5, 0.4), sq("O2", 5, 3.5)]
# Figure 4: wp1-wp2 crosses O1(f3) then O1(f4); wp2-wp3 crosses O2(f2), and the detour's next
# leg crosses O3(f3).
FIG4 = [sq("O1", 5, 0.4), sq("O2", 7.3, 1.6), sq("O3", 5.7, 7.2)]
FIG4_WPS = [P(0, 0), P(10, 0), P(0, 12)]


def test_figure_2_detour_passes_two_corners_of_the_blocking_box() -> None:
    route = plan_route([P(0, 0), P(10, 0)], FIG2)
    assert xy(route.path) == [(0, 0), (4, -0.6), (6, -0.6), (10, 0)]
    assert [(a.obstacle_ids, a.corner) for a in route.inserted] == [(("O1",), 3), (("O1",), 4)]
    assert route.detected == ("O1",)
    assert route.fallback_legs == ()
    assert route.unavoided_length_m == 10
    assert route.length_m == pytest.approx(2 * (16 + 0.36) ** 0.5 + 2)


def test_figure_4_several_obstacles_along_several_legs() -> None:
    route = plan_route(FIG4_WPS, FIG4)
    got = [(a.obstacle_ids[0], a.corner) for a in route.inserted]
    assert got == [("O1", 3), ("O1", 4), ("O2", 2), ("O3", 3)]  # wp1-O1(ap3)-O1(ap4)-wp2-O2(ap2)-O3(ap3)-wp3
    assert xy(route.path) == [(0, 0), (4, -0.6), (6, -0.6), (10, 0), (8.3, 2.6), (4.7, 6.2), (0, 12)]
    assert [leg.detected for leg in route.legs] == [("O1",), ("O2", "O3")]
    assert route.flight_time_s() == pytest.approx(route.length_m)
    assert route.flight_time_s(2.0) == pytest.approx(route.length_m / 2)


@pytest.mark.parametrize("name", PLANNERS)
def test_every_planner_clears_the_figures(name: str) -> None:
    for wps, obs in (([P(0, 0), P(10, 0)], FIG2), (FIG4_WPS, FIG4)):
        route = plan_route(wps, obs, planner=name)
        assert not path_enters_any(xy(route.path), [o.box.as_tuple() for o in obs])
        assert route.planner == name


def test_trap_corner_inside_a_neighbouring_square_is_prevented_by_merging() -> None:
    # O1's ap1 (6, 6) and ap3 (6, 5) lie inside O2: unmerged, they would be candidate waypoints.
    o1, o2 = Obstacle("O1", Box(6, 5, 10, 6)), Obstacle("O2", Box(5, 4, 7, 7))
    assert o2.box.contains_point(o1.box.corner(1)) and o2.box.contains_point(o1.box.corner(3))
    planner = make_planner([o1, o2])
    assert [(m.obstacle_ids, m.box) for m in planner.merged] == [(("O1", "O2"), Box(5, 4, 10, 7))]
    leg = planner.plan_leg(P(9.5, 10.5), P(5.5, -1.5))
    assert not leg.fallback
    assert all(a.obstacle_ids == ("O1", "O2") for a in leg.inserted)
    assert not path_enters_any(xy(leg.path), [o1.box.as_tuple(), o2.box.as_tuple()])
    # The same boxes unmerged send the greedy rule round in a loop, which it detects.
    raw = [o1.box.as_tuple(), o2.box.as_tuple()]
    with pytest.raises(GreedyFailure) as failure:
        QuickNavPlanner(raw, GridIndex(raw)).plan(9.5, 10.5, 5.5, -1.5)
    assert failure.value.reason == "loop"


def test_trap_detour_to_a_corner_crossing_another_square_is_caught_by_the_recheck() -> None:
    # The straight leg misses O2, but the leg to O1's ap3 (9, -0.8) crosses it (Lemma 2).
    o1, o2 = sq("O1", 10, 0.2), Obstacle("O2", Box(4.5, -1.5, 5.5, -0.3))
    leg = make_planner([o1, o2]).plan_leg(P(0, 0), P(20, 0))
    assert leg.detected == ("O1", "O2")
    assert ("O2",) in [a.obstacle_ids for a in leg.inserted]
    assert (9, -0.8) in xy(leg.path)
    assert not path_enters_any(xy(leg.path), [o1.box.as_tuple(), o2.box.as_tuple()])


def test_trap_refinement_that_would_loop_falls_back_to_shortest(monkeypatch: pytest.MonkeyPatch) -> None:
    # Overlapping boxes are merged, so make the greedy rule fail on purpose and check the
    # fallback: the leg is planned by shortest and marked.
    def fail(self: QuickNavPlanner, *args: float) -> None:
        raise GreedyFailure("loop", [0])

    monkeypatch.setattr(QuickNavPlanner, "plan", fail)
    route = plan_route([P(0, 0), P(10, 0)], FIG2)
    assert route.fallback_legs == (0,)
    assert route.legs[0].fallback_reason == "loop"
    assert route.length_m == pytest.approx(plan_route([P(0, 0), P(10, 0)], FIG2, planner="shortest").length_m)


def test_a_leg_ending_inside_a_merged_box_is_planned_by_shortest() -> None:
    # The L-shaped pair merges into Box(0, 0, 4, 4); (3.5, 3.5) is in no obstacle but in it.
    # The first leg enters no obstacle and stays straight (merging is a planning device, not a
    # new obstacle); the second must pass A, and QuickNav cannot start inside a merged box.
    obs = [Obstacle("A", Box(0, 0, 4, 2)), Obstacle("B", Box(0, 0, 2, 4))]
    route = plan_route([P(6, 6), P(3.5, 3.5), P(3.5, -1)], obs)
    assert route.legs[0].path == (P(6, 6), P(3.5, 3.5)) and not route.legs[0].fallback
    assert route.fallback_legs == (1,)
    assert route.legs[1].fallback_reason == "end inside merged box"
    assert route.legs[1].inserted
    assert not path_enters_any(xy(route.path), [o.box.as_tuple() for o in obs])


def test_a_leg_through_the_gap_between_merged_boxes_stays_straight() -> None:
    # C overlaps A and B, so all three merge into Box(0, 0, 5, 2); the leg passes between A and
    # B below C and enters no obstacle.
    obs = [
        Obstacle("A", Box(0, 0, 2, 2)),
        Obstacle("B", Box(3, 0, 5, 2)),
        Obstacle("C", Box(1.5, 1, 3.5, 1.5)),
    ]
    for name in ("quicknav", "bruteforce"):
        route = plan_route([P(2.5, -3), P(2.5, 0.5)], obs, planner=name)
        assert route.inserted == () and route.path == (P(2.5, -3), P(2.5, 0.5))


def test_waypoint_inside_a_box_names_the_index_and_the_obstacles() -> None:
    obs = [sq("O1", 5, 0), sq("O2", 5.5, 0), sq("O3", 20, 20)]
    with pytest.raises(WaypointInObstacleError) as err:
        plan_route([P(0, 0), P(5.2, 0.1), P(9, 9)], obs, planner="shortest")
    assert err.value.item == 1
    assert err.value.obstacle_ids == ("O1", "O2")
    assert "waypoint 1" in str(err.value) and "O1, O2" in str(err.value)
    with pytest.raises(WaypointInObstacleError) as err2:
        make_planner(obs).plan_leg(P(5, 0), P(9, 9))
    assert "leg start" in str(err2.value)


def test_waypoint_on_a_box_edge_is_allowed() -> None:
    route = plan_route([P(4, 0), P(4, 5)], [sq("O1", 5, 0)])
    assert xy(route.path) == [(4, 0), (4, 5)]


def test_clearance_grows_every_box_before_planning() -> None:
    obs = [sq("O1", 5, 2.0)]  # clear of y = 0 by 1 m
    assert plan_route([P(0, 0), P(10, 0)], obs).inserted == ()
    grown = make_planner(obs, clearance_m=1.5)
    assert grown.boxes[0].box == Box(2.5, -0.5, 7.5, 4.5)
    assert len(grown.plan_route([P(0, 0), P(10, 0)]).inserted) == 2
    with pytest.raises(ValueError):
        make_planner(obs, clearance_m=-1)


def test_degenerate_leg_and_zero_size_obstacles() -> None:
    planner = make_planner([sq("O1", 5, 0), Obstacle("dot", Box.around(P(1, 0), 0))])
    leg = planner.plan_leg(P(0, 0), P(0, 0))
    assert xy(leg.path) == [(0, 0), (0, 0)] and leg.length_m == 0
    assert planner.plan_route([P(0, 0), P(2, 0)]).inserted == ()  # the dot blocks nothing


def test_enclosed_waypoint_has_no_path() -> None:
    ring = [
        Obstacle("S", Box(-3, -3, 3, -1)),
        Obstacle("N", Box(-3, 1, 3, 3)),
        Obstacle("W", Box(-3, -3, -1, 3)),
        Obstacle("E", Box(1, -3, 3, 3)),
    ]
    with pytest.raises(NoPathError):
        plan_route([P(0, 0), P(10, 0)], ring, planner="shortest")


def test_bruteforce_refuses_large_inputs(monkeypatch: pytest.MonkeyPatch) -> None:
    many = [sq(f"O{i}", 3 * i, 50) for i in range(bruteforce_module.MAX_BOXES + 1)]
    with pytest.raises(PlannerLimitError, match="at most"):
        make_planner(many, planner="bruteforce")
    monkeypatch.setattr(bruteforce_module, "MAX_CANDIDATES", 3)
    with pytest.raises(PlannerLimitError, match="candidate corners"):
        plan_route([P(0, 0), P(10, 0)], FIG2, planner="bruteforce")


def test_unknown_planner_and_short_routes_are_rejected() -> None:
    with pytest.raises(ValueError, match="unknown planner"):
        make_planner([], planner="astar")
    with pytest.raises(ValueError, match="two waypoints"):
        make_planner([]).plan_route([P(0, 0)])


def test_injected_timer_measures_planner_time() -> None:
    ticks = iter([0.0, 0.25, 1.0, 1.5])
    route = plan_route([P(0, 0), P(10, 0)], FIG2, timer=lambda: next(ticks))
    assert route.prepare_time_s == 0.25
    assert route.planner_time_s == 0.5
    assert plan_route([P(0, 0), P(10, 0)], FIG2).planner_time_s is None
