"""How long ``rewrite_mission`` takes, and how it grows (``make bench``).

Run: ``.venv/bin/python -m benchmarks --only rewrite`` (add ``--quick`` for the small sizes).

End to end: validation, legs, projection, safe zones, preparing the planners, planning,
inserting, the self-check and geodesic lengths (and the fence check, in the fenced row).
Times are medians of repeated runs, wall ms with CPU ms beside them; the machine line says
how loaded the (shared) machine was.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

from quicknav_mav.errors import QuicknavError
from quicknav_mav.formats import fence_obstacles, read_flight_plan, read_obstacles
from quicknav_mav.mission.model import FlightPlan, Mission
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.rewrite import RewriteResult, rewrite_mission

from .workloads import (
    CORPUS,
    KINGAROY,
    ROOT,
    lawnmower,
    machine,
    measure,
    obstacles_on_legs,
    scattered_obstacles,
)

Case = tuple[str, Mission | FlightPlan, ObstacleSet, int]  # label, mission, obstacles, repeats


def _cases(quick: bool) -> list[Case]:
    example = read_flight_plan(ROOT / "missions/example.plan")
    kingaroy = read_flight_plan(KINGAROY)
    px4 = read_flight_plan(CORPUS / "fence/px4__test-mavsdk_tests-multicopter_mission_geofence_avoid.plan")
    cases: list[Case] = [
        (
            "missions/example.plan, 13 items",
            example,
            read_obstacles(ROOT / "missions/example-obstacles.yaml"),
            20,
        ),
        ("corpus Kingaroy-vlarge, 529 items", kingaroy, obstacles_on_legs(kingaroy.mission), 5),
        (
            "corpus PX4 geofence plan + its fence",
            px4,
            obstacles_on_legs(px4.mission).merged_with(fence_obstacles(px4.fence)),
            20,
        ),
    ]
    sizes = (
        [(100, 100), (1_000, 1_000)]
        if quick
        else [(100, 100), (1_000, 1_000), (1_000, 10_000), (4_000, 4_000)]
    )
    for waypoints, count in sizes:
        mission = lawnmower(waypoints)
        cases.append(
            (f"synthetic lawnmower, {waypoints:,} waypoints", mission, scattered_obstacles(mission, count), 3)
        )
    return cases


def _row(
    label: str, source: Mission | FlightPlan, obstacles: ObstacleSet, planner: str, repeats: int
) -> tuple[str, int, float] | None:
    """The table row, and legs and CPU ms; None when the rewrite refuses the case."""

    def run() -> RewriteResult:
        return rewrite_mission(source, obstacles, planner=planner, clearance_m=2.0, fence_policy="warn")

    try:
        result = run()
    except QuicknavError as exc:
        print(f"| {label} | {len(obstacles.obstacles):,} | {planner} | refused: {type(exc).__name__} | | | |")
        return None
    timing = measure(run, repeats)
    legs = len(result.legs)
    line = (
        f"| {label} | {len(obstacles.obstacles):,} | {planner} | {timing.wall_ms:.1f} ({timing.cpu_ms:.1f}) "
        f"| {legs:,} | {result.inserted_count:,} | {1000 * timing.cpu_ms / max(legs, 1):.0f} |"
    )
    return line, legs, timing.cpu_ms


def main(argv: Sequence[str] | None = None) -> int:
    """Print the rewrite timing table (Markdown); returns 0."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only rewrite")
    parser.add_argument("--quick", action="store_true", help="the small sizes only")
    args, _ = parser.parse_known_args(list(argv) if argv is not None else None)
    print(machine())
    print("\n### rewrite_mission end to end (clearance 2 m), median wall ms (CPU ms)\n")
    print("| mission | obstacles | planner | time ms | legs | inserted | CPU us per leg |")
    print("|---|---|---|---|---|---|---|")
    synthetic: dict[tuple[int, int, str], float] = {}  # (waypoints, obstacles, planner) -> CPU ms
    for label, source, obstacles, repeats in _cases(args.quick):
        for planner in ("quicknav", "shortest"):
            row = _row(label, source, obstacles, planner, repeats)
            if row is None:
                continue
            print(row[0], flush=True)
            if label.startswith("synthetic"):
                synthetic[(row[1], len(obstacles.obstacles), planner)] = row[2]
    print("\nGrowth (exponent e of CPU time ~ size^e; 1 = linear):\n")
    for planner in ("quicknav", "shortest"):
        dense = sorted((w, t) for (w, o, p), t in synthetic.items() if p == planner and w == o)
        steps = [f"{_exponent(a, b)} ({a[0]:,} -> {b[0]:,})" for a, b in zip(dense, dense[1:], strict=False)]
        fixed = sorted((o, t) for (w, o, p), t in synthetic.items() if p == planner and w == 1_000)
        more = [f"{_exponent(a, b)} ({a[0]:,} -> {b[0]:,})" for a, b in zip(fixed, fixed[1:], strict=False)]
        print(
            f"- {planner}: against legs, one obstacle per leg: {', '.join(steps) or '-'}; "
            f"against obstacles, 1,000 legs: {', '.join(more) or '-'}"
        )
    return 0


def _exponent(a: tuple[int, float], b: tuple[int, float]) -> str:
    return f"{math.log(b[1] / a[1]) / math.log(b[0] / a[0]):.2f}"
