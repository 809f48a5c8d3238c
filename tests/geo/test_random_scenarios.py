"""Thousands of seeded random scenarios, sparse, dense and clustered: no path enters a box,
and ``shortest`` matches an independent exact solver."""

from __future__ import annotations

import random

import pytest

from quicknav_mav.errors import NoPathError, PlannerLimitError
from quicknav_mav.geo import PLANNERS, Box, Obstacle, Point2, make_planner

from .reference import path_enters_any, reference_shortest


def _scenario(rng: random.Random, kind: str) -> tuple[list[Point2], list[Obstacle]]:
    obs: list[Obstacle] = []
    if kind == "sparse":
        for i in range(rng.randint(1, 12)):
            obs.append(
                Obstacle(
                    f"O{i}", Box.around(Point2(rng.uniform(0, 40), rng.uniform(-10, 10)), rng.uniform(0.3, 2))
                )
            )
    elif kind == "dense":
        for i in range(rng.randint(10, 30)):
            x, y = rng.uniform(0, 20), rng.uniform(-6, 6)
            obs.append(Obstacle(f"O{i}", Box(x, y, x + rng.uniform(0.2, 3), y + rng.uniform(0.2, 3))))
    elif kind == "clustered":
        for c in range(rng.randint(1, 4)):
            cx, cy = rng.uniform(5, 35), rng.uniform(-5, 5)
            for i in range(rng.randint(2, 8)):
                obs.append(
                    Obstacle(
                        f"C{c}.{i}",
                        Box.around(
                            Point2(cx + rng.gauss(0, 1.5), cy + rng.gauss(0, 1.5)), rng.uniform(0.5, 1.5)
                        ),
                    )
                )
    else:  # lattice: touching and collinear cases
        for i in range(rng.randint(2, 14)):
            x, y = rng.randint(0, 20), rng.randint(-5, 5)
            obs.append(Obstacle(f"L{i}", Box(x, y, x + rng.randint(1, 3), y + rng.randint(1, 3))))
    wps: list[Point2] = []
    tries = 0
    while len(wps) < rng.randint(2, 5) and tries < 100:
        tries += 1
        p = (
            Point2(rng.randint(-8, 88) / 2, rng.randint(-24, 24) / 2)
            if kind == "lattice"
            else Point2(rng.uniform(-5, 45), rng.uniform(-12, 12))
        )
        if not any(o.box.contains_point(p, 0.0) for o in obs):
            wps.append(p)
    if len(wps) < 2:
        wps = [Point2(-5, -12), Point2(45, 12)]
    return wps, obs


@pytest.mark.parametrize("kind", ["sparse", "dense", "clustered", "lattice"])
def test_no_planner_ever_enters_a_box(kind: str) -> None:
    rng = random.Random(f"quicknav-{kind}")
    planned = 0
    for _ in range(750):
        wps, obs = _scenario(rng, kind)
        boxes = [o.box.as_tuple() for o in obs]
        lengths = {}
        for name in PLANNERS:
            try:
                planner = make_planner(obs, planner=name)
                if any(planner.obstacles_containing(p) for p in wps):
                    break
                route = planner.plan_route(wps)
            except (NoPathError, PlannerLimitError):
                continue
            assert not path_enters_any([(p.x, p.y) for p in route.path], boxes), (name, wps, obs)
            lengths[name] = route.length_m
            planned += 1
        if "shortest" in lengths:
            assert all(lengths["shortest"] <= v + 1e-9 for v in lengths.values())
    assert planned > 1500


def test_shortest_matches_an_independent_exact_solver() -> None:
    rng = random.Random("exact")
    compared = 0
    for i in range(300):
        wps, obs = _scenario(rng, ["sparse", "dense", "clustered", "lattice"][i % 4])
        obs = obs[:14]  # the reference is O(n^3) per leg
        if any(o.box.contains_point(p, 0.0) for o in obs for p in wps):
            continue
        planner = make_planner(obs, planner="shortest")
        if any(planner.obstacles_containing(p) for p in wps):
            continue
        boxes = [o.box.as_tuple() for o in obs]
        for a, b in zip(wps, wps[1:], strict=False):
            want = reference_shortest((a.x, a.y), (b.x, b.y), boxes)
            try:
                got = planner.plan_leg(a, b).length_m
            except NoPathError:
                got = float("inf")
            assert got == pytest.approx(want, abs=1e-6), (a, b, obs)
            compared += 1
    assert compared > 400
