"""How long ``rewrite_mission`` takes, and how it grows (a measurement, not a test).

Run: ``.venv/bin/python -m tests.rewrite.timing`` (add ``--quick`` for the small sizes only).
Prints the median of several runs per case. Not collected by pytest: timing is never a
pass/fail test.
"""

from __future__ import annotations

import random
import statistics
import sys
import time
from pathlib import Path

from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewrite import rewrite_mission
from tests.rewrite.test_corpus import CORPUS, obstacles_on_legs

ROOT = Path(__file__).resolve().parents[2]
HOME = (-35.363261, 149.165230)


def synthetic(waypoints: int, obstacles: int, seed: int = 1) -> tuple[Mission, ObstacleSet]:
    """A lawnmower of ``waypoints`` points 100 m apart, obstacles scattered over its area."""
    rng = random.Random(seed)
    frame = LocalFrame(*HOME)
    side = max(int(waypoints**0.5), 2)
    points = [
        ((i % side) * 100.0 if (i // side) % 2 == 0 else (side - 1 - i % side) * 100.0, (i // side) * 100.0)
        for i in range(waypoints)
    ]
    items = [MissionItem(command=22, frame=3, x=0.0, y=0.0, z=10.0)]
    for x, y in points:
        lat, lon = frame.to_geodetic(x + 50.0, y + 50.0)
        items.append(MissionItem(command=16, frame=3, x=lat, y=lon, z=10.0))
    width = side * 100.0
    height = (waypoints // side + 1) * 100.0
    specs = []
    while len(specs) < obstacles:
        x, y = rng.uniform(0, width), rng.uniform(0, height)
        if abs(x % 100.0 - 50.0) < 8.0 and abs(y % 100.0 - 50.0) < 8.0:
            continue  # the waypoints sit on a 100 m lattice offset by 50 m: keep clear of them
        lat, lon = frame.to_geodetic(x, y)
        specs.append(ObstacleSpec(id=f"o{len(specs)}", shape=PointShape(lat, lon), half_size_m=1.0))
    home = MissionItem(command=16, frame=0, x=HOME[0], y=HOME[1], z=584.0)
    return Mission(home=home, items=tuple(items)), ObstacleSet(obstacles=tuple(specs))


def measure(label: str, mission: object, obstacles: ObstacleSet, planner: str, runs: int) -> None:
    times = []
    result = None
    for _ in range(runs):
        start = time.perf_counter()
        try:
            result = rewrite_mission(mission, obstacles, planner=planner)  # type: ignore[arg-type]
        except Exception as exc:  # a synthetic waypoint may fall inside an obstacle
            print(f"{label:<44} {planner:<9} skipped: {type(exc).__name__}: {str(exc)[:60]}")
            return
        times.append(time.perf_counter() - start)
    assert result is not None
    print(
        f"{label:<44} {planner:<9} {statistics.median(times) * 1000:9.1f} ms  "
        f"legs {len(result.legs):5d}  inserted {result.inserted_count:5d}"
    )


def main() -> None:
    quick = "--quick" in sys.argv
    example = read_flight_plan(ROOT / "missions/example.plan")
    example_obstacles = read_obstacles(ROOT / "missions/example-obstacles.yaml")
    kingaroy = read_flight_plan(
        CORPUS / "waypoints/ardupilot__ArduPlane_Tests-LargeMissions-Kingaroy-vlarge.txt"
    )
    cases: list[tuple[str, object, ObstacleSet, int]] = [
        ("example.plan (13 items, 5 obstacles)", example, example_obstacles, 20),
        ("Kingaroy-vlarge (529 items, 54 obstacles on legs)", kingaroy, obstacles_on_legs(kingaroy.mission), 5),
    ]
    sizes = [(100, 100), (1000, 1000)] if quick else [(100, 100), (1000, 1000), (1000, 10000), (4000, 4000)]
    for waypoints, count in sizes:
        mission, obstacles = synthetic(waypoints, count)
        cases.append((f"synthetic {waypoints} wp / {count} obstacles", mission, obstacles, 3))
    for label, mission, obstacles, runs in cases:
        for planner in ("quicknav", "shortest"):
            measure(label, mission, obstacles, planner, runs)


if __name__ == "__main__":
    main()
