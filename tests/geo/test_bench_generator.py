"""The benchmark's scenario generator does what its table claims (not a timing test)."""

from __future__ import annotations

import pytest

from benchmarks.bench_planner import TABLE1, generate
from quicknav_mav.geo import make_planner


@pytest.mark.parametrize("row", TABLE1[:2])
def test_rows_match_the_paper_sizes_and_distances(row) -> None:  # type: ignore[no-untyped-def]
    scenario = generate(row.waypoints, row.obstacles, row.unavoided_m, seed=7)
    assert len(scenario.waypoints) == row.waypoints
    assert len(scenario.obstacles) == row.obstacles
    planner = make_planner(scenario.obstacles)
    assert not any(planner.obstacles_containing(w) for w in scenario.waypoints)
    route = planner.plan_route(scenario.waypoints)
    assert route.unavoided_length_m == pytest.approx(row.unavoided_m)
    assert 0.25 * row.obstacles <= len(route.detected) <= row.obstacles
    assert generate(row.waypoints, row.obstacles, row.unavoided_m, seed=7) == scenario
