"""The plan step of the rewrite on the vehicle, in process: ``rewrite_mission`` and
``rewrite_flyable`` on the onboard workload, and how it grows with the mission.

Run: ``python -m benchmarks --only onboard_plan`` (``--items 700 --obstacles 1000`` by default,
``--vehicles copter,px4-mc,plane,px4-fw``, ``--repeats 5``, ``--sizes 175,350,700`` for the
growth rows). The workload is ``bench_onboard``'s (``workloads.lawnmower(items - 1)`` among
``scattered_obstacles(..., obstacles)``, the daemon's ``--altitude leg``), at each firmware's
default parameters. Printed per row: the median and the best CPU time of ``repeats`` runs (CPU
time holds up under load better than wall time; the load average is printed too), the number
of ``rewrite_mission`` calls ``rewrite_flyable`` made, and the exponent of CPU time against the
item count since the previous size. The daemon's ``plan_s`` is this plus reading the obstacle
file and the straight rewrite ``rewriting.near`` does first.
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import statistics
import time
from collections.abc import Callable, Sequence

from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.rewrite import RewriteResult
from quicknav_mav.rewriting.engine import rewrite_mission
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable

from .workloads import lawnmower, machine, scattered_obstacles


def _cpu_s(run: Callable[[], object], repeats: int) -> tuple[float, float]:
    times = []
    for _ in range(repeats):
        gc.collect()
        start = time.process_time()
        run()
        times.append(time.process_time() - start)
    return statistics.median(times), min(times)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only onboard_plan")
    parser.add_argument("--items", type=int, default=700)
    parser.add_argument("--obstacles", type=int, default=1000)
    parser.add_argument("--vehicles", default="copter,px4-mc,plane,px4-fw")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", default="", help="comma-separated item counts for growth rows")
    args, _ = parser.parse_known_args(argv)
    print(machine())
    sizes = [int(s) for s in args.sizes.split(",") if s] or [args.items]
    print("\n| items | obstacles | rewrite | CPU s median | best | rewrites | growth | load average |")
    print("|---|---|---|---|---|---|---|---|")
    previous: dict[str, tuple[int, float]] = {}
    for items in sizes:
        mission = lawnmower(items - 1)
        obstacles = scattered_obstacles(mission, args.obstacles * items // args.items)
        rewrite_mission(mission, obstacles, altitude="leg")  # imports and PROJ warmed up
        rows: list[tuple[str, Callable[[], object], Callable[[], int]]] = [
            (
                "rewrite_mission",
                lambda m=mission, o=obstacles: rewrite_mission(m, o, altitude="leg"),
                lambda: 1,
            )
        ]
        for name in (v for v in args.vehicles.split(",") if v):
            calls: list[int] = []

            def counted(*a: object, calls: list[int] = calls, **k: object) -> RewriteResult:
                calls.append(1)
                return rewrite_mission(*a, **k)  # type: ignore[arg-type]

            params = VehicleParams(Vehicle(name))
            rows.append(
                (
                    f"rewrite_flyable {name}",
                    lambda m=mission, o=obstacles, p=params: rewrite_flyable(
                        m, o, flight=FlightOptions(params=p), altitude="leg"
                    ),
                    lambda m=mission, o=obstacles, p=params, c=calls, f=counted: (
                        c.clear(),
                        rewrite_flyable(m, o, flight=FlightOptions(params=p), rewrite=f, altitude="leg"),
                        len(c),
                    )[2],
                )
            )
        for label, run, rewrites in rows:
            median, best = _cpu_s(run, args.repeats)
            grew = ""
            if label in previous:
                n0, t0 = previous[label]
                grew = f"{math.log(median / t0) / math.log(items / n0):.2f}"
            previous[label] = (items, median)
            load = " ".join(f"{x:.1f}" for x in os.getloadavg())
            print(
                f"| {items} | {len(obstacles.obstacles)} | {label} | {median:.3f} | {best:.3f} | "
                f"{rewrites()} | {grew} | {load} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
