"""What the first-hour outputs cost: ``python -m benchmarks --only reports``.

* ``render_html_report`` (``convert --html``) for a rewritten mission of 10 to 1,000 legs, one
  mast on every leg (so every leg has a detour, an inset candidate and labels to place);
* ``drop_far_obstacles``: the check that leaves out obstacles beyond the local frame that no leg
  can reach, for 1,000 to 100,000 obstacles of which half lie 150-400 km away (one PROJ call for
  all their anchors), on a 100-leg mission.

Medians of ``--rounds`` (default 5), on this machine; record the load average with them.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.html_report import HtmlEntry, render_html_report
from quicknav_mav.mission.legs import find_legs
from quicknav_mav.mission.model import Frame, Mission, MissionItem
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewrite import rewrite_mission
from quicknav_mav.rewriting.far_obstacles import drop_far_obstacles

HOME = (-35.363261, 149.165230)
FRAME = LocalFrame(*HOME)


def _median_s(run: Callable[[], object], rounds: int) -> float:
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _mission(legs: int) -> tuple[Mission, ObstacleSet]:
    """A zig-zag of ``legs`` legs (200 m across, 50 m on) with a mast halfway along each."""
    items, masts = [], []
    for k in range(1, legs + 1):
        x, y = (k % 2) * 200.0, k * 50.0
        lat, lon = FRAME.to_geodetic(x, y)
        items.append(MissionItem(command=16, frame=3, x=round(lat, 7), y=round(lon, 7), z=10.0))
        px, py = ((k - 1) % 2 * 200.0 + x) / 2, (k - 0.5) * 50.0
        mlat, mlon = FRAME.to_geodetic(px, py)
        masts.append(ObstacleSpec(id=f"m{k}", shape=PointShape(mlat, mlon), half_size_m=3.0))
    home = MissionItem(command=16, frame=Frame.GLOBAL, x=HOME[0], y=HOME[1], z=584.0)
    return Mission(home=home, items=tuple(items)), ObstacleSet(obstacles=tuple(masts))


def _html(rounds: int) -> None:
    print("| legs | HTML bytes | render s |\n|---:|---:|---:|")
    for legs in (10, 100, 1000):
        mission, obstacles = _mission(legs)
        result = rewrite_mission(mission, obstacles)
        entry = HtmlEntry("bench", result)
        size = len(render_html_report([entry]))
        took = _median_s(lambda entry=entry: render_html_report([entry]), rounds)
        print(f"| {legs} | {size:,} | {took:.3f} |")


def _far(rounds: int) -> None:
    mission, _ = _mission(100)
    legs = find_legs(mission, home=mission.home_position).legs
    print("\n| obstacles | dropped | drop_far_obstacles s |\n|---:|---:|---:|")
    for count in (1_000, 10_000, 100_000):
        specs = []
        for k in range(count):
            distance = 150_000 + 250_000 * (k / count) if k % 2 else 2_000 * (k / count)
            bearing = 2 * math.pi * k / 97
            x, y = distance * math.sin(bearing), distance * math.cos(bearing)
            lat = HOME[0] + y / 111_320
            lon = HOME[1] + x / (111_320 * math.cos(math.radians(HOME[0])))
            specs.append(ObstacleSpec(id=f"o{k}", shape=PointShape(lat, lon)))
        obstacles = ObstacleSet(obstacles=tuple(specs))
        kept, _ = drop_far_obstacles(obstacles, FRAME, legs, 0.0)
        took = _median_s(lambda obstacles=obstacles: drop_far_obstacles(obstacles, FRAME, legs, 0.0), rounds)
        print(f"| {count:,} | {count - len(kept.obstacles):,} | {took:.3f} |")


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only reports")
    parser.add_argument("--rounds", type=int, default=5)
    args, _ = parser.parse_known_args(argv)
    _html(args.rounds)
    _far(args.rounds)
    return 0
