"""The paper's Table 1, side by side, and how planner time grows (``make bench``).

Run: ``python -m benchmarks --only planner`` (add ``--quick`` for fewer repetitions).

Scenarios come from a seeded generator (:func:`generate`): a random-walk route of the given
number of waypoints, scaled to the row's un-avoided distance, and obstacles of half-size p = 1:
about 45 % are dropped onto the route (so they block it, as the paper's "detected" counts
suggest: 9 of 20, 17 of 27, 18 of 44) and the rest beside it, within a few metres. Obstacles
may overlap (QuickNav merges them). No obstacle contains a waypoint.

Times are medians of repeated runs of ``make_planner`` + ``plan_route`` (preparation included),
measured here with ``time.perf_counter``. Targets (issue 2): Table 1 rows quicknav <= 1 ms and
shortest <= 2 ms per mission; 1,000 waypoints / 10,000 obstacles quicknav <= 300 ms and
shortest <= 500 ms; time about linear in route length at constant density.
"""

from __future__ import annotations

import argparse
import bisect
import gc
import math
import random
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass

from quicknav_mav.errors import NoPathError, PlannerLimitError
from quicknav_mav.formats.scenario import Scenario
from quicknav_mav.geo import Box, Obstacle, Point2, RoutePlan, make_planner


@dataclass(frozen=True)
class PaperRow:
    density: str
    waypoints: int
    obstacles: int
    unavoided_m: float
    bruteforce_m: float
    quicknav_m: float
    quicknav_s: float


# Table 1 of Debnath et al., Drones 2023 (MATLAB).
TABLE1 = (
    PaperRow("low", 10, 20, 153, 159, 155, 2.58),
    PaperRow("low", 13, 25, 195, 211, 197, 9.29),
    PaperRow("medium", 13, 27, 285, 330, 321, 44.70),
    PaperRow("high", 20, 38, 439, 486, 477, 189.10),
    PaperRow("high", 25, 44, 405, 445, 414, 90.50),
)
SCALING = ((10, 100), (100, 1_000), (1_000, 10_000))
ROUTE_M_PER_OBSTACLE = 10.0
BLOCKING_FRACTION = 0.45


def _inside_any(p: Point2, boxes: Sequence[Box], margin: float) -> bool:
    return any(
        b.xmin - margin < p.x < b.xmax + margin and b.ymin - margin < p.y < b.ymax + margin for b in boxes
    )


def generate(n_waypoints: int, n_obstacles: int, route_m: float, *, seed: int, p: float = 1.0) -> Scenario:
    """A seeded scenario: ``n_waypoints`` whose straight route is ``route_m`` long, ``n_obstacles``.

    Args:
        n_waypoints: at least 2.
        n_obstacles: squares of half-size ``p``; ~45 % on the route, the rest beside it.
        route_m: the un-avoided distance, metres (exact up to rounding).
        seed: the random seed; the same arguments give the same scenario.
    """
    rng = random.Random(seed)
    legs = n_waypoints - 1
    lengths = [rng.uniform(0.6, 1.4) for _ in range(legs)]
    scale = route_m / sum(lengths)
    heading = rng.uniform(0, 2 * math.pi)
    pts = [Point2(0.0, 0.0)]
    for length in lengths:
        heading += rng.uniform(-math.pi / 2, math.pi / 2)
        last = pts[-1]
        pts.append(
            Point2(last.x + scale * length * math.cos(heading), last.y + scale * length * math.sin(heading))
        )
    cumulative = [0.0]
    for a, b in zip(pts, pts[1:], strict=False):
        cumulative.append(cumulative[-1] + a.distance_to(b))
    # Waypoints hashed into 4 m cells so that each candidate box checks only its neighbours.
    near: dict[tuple[int, int], list[Point2]] = {}
    for w in pts:
        near.setdefault((math.floor(w.x / 4), math.floor(w.y / 4)), []).append(w)
    boxes: list[Box] = []
    attempts = 0
    while len(boxes) < n_obstacles and attempts < 100 * n_obstacles:
        attempts += 1
        s = rng.uniform(0, cumulative[-1])
        i = max(0, min(legs - 1, bisect.bisect_left(cumulative, s) - 1))
        a, b = pts[i], pts[i + 1]
        t = (s - cumulative[i]) / max(cumulative[i + 1] - cumulative[i], 1e-12)
        ux, uy = (b.x - a.x), (b.y - a.y)
        norm = math.hypot(ux, uy) or 1.0
        nx, ny = -uy / norm, ux / norm
        if len(boxes) < BLOCKING_FRACTION * n_obstacles:
            offset = rng.uniform(-0.9, 0.9) * p
        else:
            offset = rng.choice((-1, 1)) * rng.uniform(1.2, 6.0) * p
        center = Point2(a.x + t * ux + offset * nx, a.y + t * uy + offset * ny)
        box = Box.around(center, p)
        cx, cy = math.floor(center.x / 4), math.floor(center.y / 4)
        close = [w for di in (-1, 0, 1) for dj in (-1, 0, 1) for w in near.get((cx + di, cy + dj), ())]
        if any(_inside_any(w, [box], 0.05) for w in close):
            continue
        boxes.append(box)
    rng.shuffle(boxes)
    obstacles = tuple(Obstacle(f"O{i + 1}", box) for i, box in enumerate(boxes))
    return Scenario(
        waypoints=tuple(pts),
        obstacles=obstacles,
        p=p,
        name=f"generated {n_waypoints}/{n_obstacles} seed {seed}",
    )


class Timing:
    """Median wall and CPU milliseconds of repeated runs; prints as "wall (cpu)"."""

    def __init__(self, wall_ms: list[float], cpu_ms: list[float]) -> None:
        self.wall_ms = statistics.median(wall_ms)
        self.cpu_ms = statistics.median(cpu_ms)

    def __format__(self, spec: str) -> str:
        return f"{format(self.wall_ms, spec)} ({format(self.cpu_ms, spec)})"


def _time(scenario: Scenario, planner: str, repeats: int) -> tuple[RoutePlan, Timing]:
    """The route and the median time of make_planner + plan_route.

    Wall time is what a user waits; CPU time (``process_time``) is shown beside it because the
    shared 2-core machine is often busy with other work, which inflates wall time only.
    """
    wall: list[float] = []
    cpu: list[float] = []
    route: RoutePlan | None = None
    for _ in range(repeats):
        gc.collect()  # start each run from a clean heap (the collector stays on while timed)
        t0 = time.perf_counter()
        c0 = time.process_time()
        route = make_planner(scenario.obstacles, planner=planner).plan_route(scenario.waypoints)
        cpu.append((time.process_time() - c0) * 1000.0)
        wall.append((time.perf_counter() - t0) * 1000.0)
    assert route is not None
    return route, Timing(wall, cpu)


def _pct(value: float, base: float) -> str:
    return f"{100.0 * (value - base) / base:5.1f}"


def _table1(repeats: int, seed: int) -> None:
    print("### Table 1 rows (p = 1 m), ours beside the paper's; times are median wall ms (CPU ms)\n")
    print(
        "| row | wp/obst | detected | merged | un-avoided m (paper) | quicknav m (+%) | shortest m (+%) | bruteforce m (+%) "
        "| paper quicknav m (+%) | paper bruteforce m (+%) | quicknav ms | shortest ms | bruteforce ms | paper s | fallback legs |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n, row in enumerate(TABLE1, start=1):
        scenario = generate(row.waypoints, row.obstacles, row.unavoided_m, seed=seed + n)
        qn, qn_ms = _time(scenario, "quicknav", repeats)
        sp, sp_ms = _time(scenario, "shortest", repeats)
        try:
            bf, bf_ms = _time(scenario, "bruteforce", max(3, repeats // 4))
            bf_txt = f"{bf.length_m:.1f} ({_pct(bf.length_m, bf.unavoided_length_m)})"
            bf_ms_txt = f"{bf_ms:.2f}"
        except PlannerLimitError as exc:
            bf_txt, bf_ms_txt = "refused", str(exc)[:40]
        u = qn.unavoided_length_m
        print(
            f"| {n} {row.density} | {row.waypoints}/{row.obstacles} | {len(qn.detected)} | {len(qn.merged)} "
            f"| {u:.1f} ({row.unavoided_m:.0f}) | {qn.length_m:.1f} ({_pct(qn.length_m, u)}) "
            f"| {sp.length_m:.1f} ({_pct(sp.length_m, u)}) | {bf_txt} "
            f"| {row.quicknav_m:.0f} ({_pct(row.quicknav_m, row.unavoided_m)}) "
            f"| {row.bruteforce_m:.0f} ({_pct(row.bruteforce_m, row.unavoided_m)}) "
            f"| {qn_ms:.3f} | {sp_ms:.3f} | {bf_ms_txt} | {row.quicknav_s:.2f} | {len(qn.fallback_legs)} |"
        )
        assert sp.length_m <= qn.length_m + 1e-9


def _scaling(repeats: int, seed: int, largest: int) -> None:
    print("\n### Scaling at constant density (10 m of route per obstacle, p = 1 m); wall ms (CPU ms)\n")
    print(
        "| wp/obst | route km | detected | quicknav ms | shortest ms | quicknav CPU us/m | shortest CPU us/m | quicknav +% | shortest +% | fallback legs |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n_wp, n_obs in SCALING:
        if n_obs > largest:
            continue
        scenario = generate(n_wp, n_obs, n_obs * ROUTE_M_PER_OBSTACLE, seed=seed + n_obs)
        reps = max(3, repeats if n_obs <= 1_000 else repeats // 2)
        qn, qn_ms = _time(scenario, "quicknav", reps)
        sp, sp_ms = _time(scenario, "shortest", reps)
        u = qn.unavoided_length_m
        print(
            f"| {n_wp}/{n_obs} | {u / 1000:.2f} | {len(qn.detected)} | {qn_ms:.1f} | {sp_ms:.1f} "
            f"| {1000 * qn_ms.cpu_ms / u:.2f} | {1000 * sp_ms.cpu_ms / u:.2f} | {_pct(qn.length_m, u)} | {_pct(sp.length_m, u)} "
            f"| {len(qn.fallback_legs)} |"
        )
    print("\n### Growth with obstacles at a fixed route (100 waypoints, 1 km)\n")
    print("| obstacles | per km of route | quicknav ms | shortest ms |")
    print("|---|---|---|---|")
    for n_obs in (100, 200, 500, 1_000):
        scenario = generate(100, n_obs, 1_000.0, seed=seed + 7 * n_obs)
        try:
            _, qn_ms = _time(scenario, "quicknav", max(1, repeats // 2))
            _, sp_ms = _time(scenario, "shortest", max(1, repeats // 2))
        except NoPathError:
            print(f"| {n_obs} | {n_obs} | no path (a waypoint is walled in) | - |")
            continue
        print(f"| {n_obs} | {n_obs} | {qn_ms:.1f} | {sp_ms:.1f} |")


def main(argv: Sequence[str] | None = None) -> int:
    """Print the benchmark tables (Markdown); returns 0."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only planner")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, skip the largest case")
    parser.add_argument("--seed", type=int, default=2023)
    args, _ = parser.parse_known_args(list(argv) if argv is not None else None)
    repeats = 5 if args.quick else 41
    _table1(repeats, args.seed)
    _scaling(3 if args.quick else 7, args.seed, 1_000 if args.quick else 10_000)
    return 0
