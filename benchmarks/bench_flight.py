"""What planning for the flown path costs: flyable detours against the polyline optimum.

Run: ``.venv/bin/python -m benchmarks --only flight`` (add ``--quick`` for two Table 1 rows
and two corpus missions).

For every scene and every vehicle type (the firmware defaults of ArduCopter, ArduRover, a PX4
multicopter, ArduPlane and a PX4 fixed-wing), the mission is rewritten twice (the clearance is
0 on the Table 1 scenes, whose boxes come within 5 cm of waypoints, as in the paper, and 2 m on
the corpus missions):

* **polyline**: the rewrite as before (``--flight-lever none``: the detours the planner finds
  for straight legs, then measured as the firmware flies them);
* **flyable**: ``rewrite_flyable`` with the default lever (grow the detour's zones, then the
  item fields the firmware honours, then move the avoidance points of what is still too close).

A last table counts, per vehicle type, why the flyable rewrite's legs are still too close
(``LegFlight.why``: a mission waypoint's turn, a leg of the mission's own, a blocked leg, no
placement found) and how many legs the move lever cleared.

The table gives the flown distance of both (the mission's legs, metres), the cost of the
flyable one over the polyline optimum (per cent of the polyline distance), how many legs fly
closer than the clearance in each, and the flyable rewrite's time (median wall ms, CPU ms
beside it). Scenes: ``missions/example.plan`` with its obstacles, the paper's Table 1 rows (``bench_planner.generate``: p = 1 m boxes, the
rows' own waypoint and obstacle counts and lengths, starting at home, flown at 10 m), and corpus
missions with an obstacle across the middle of every leg longer than 30 m
(``workloads.obstacles_on_legs``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass, field

from quicknav_mav.errors import QuicknavError
from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import Command, FlightPlan, Frame, Mission, MissionItem
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewrite import RewriteResult
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable

from .bench_planner import TABLE1, generate
from .workloads import CORPUS, HOME, ROOT, machine, measure, obstacles_on_legs

CLEARANCE_M = 2.0
VEHICLES = (Vehicle.COPTER, Vehicle.ROVER, Vehicle.PX4_MC, Vehicle.PLANE, Vehicle.PX4_FW)
CORPUS_MISSIONS = (
    "waypoints/ardupilot__ArduCopter_Tests-CopterMission-copter_mission_CHIAI.txt",
    "waypoints/dronekit-python__examples-mission_import_export-mpmission.txt",
    "waypoints/ardupilot__ArduRover_Tests-CameraMission-rover-camera-mission.txt",
    "plan/qgc__test-SITL-MAVLink-resources-simple_square.plan",
    "plan/mavsdk__test_plans-qgroundcontrol_sample.plan",
    "waypoints/mavproxy__fieldcheck-cmac-foamy-mission-ccw.txt",
    "waypoints/ardupilot__ArduPlane-Missions-CMAC-VTOL-ccw.txt",
)


@dataclass(frozen=True, slots=True)
class Scene:
    label: str
    source: Mission | FlightPlan
    obstacles: ObstacleSet
    clearance_m: float


def _table1_scene(row_index: int, seed: int) -> Scene:
    row = TABLE1[row_index]
    scenario = generate(row.waypoints, row.obstacles, row.unavoided_m, seed=seed + row_index)
    frame = LocalFrame(*HOME)
    home = MissionItem(command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL, x=HOME[0], y=HOME[1], z=0.0)
    items = []
    for point in scenario.waypoints:
        lat, lon = frame.to_geodetic(point.x, point.y)
        items.append(
            MissionItem(command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL_RELATIVE_ALT, x=lat, y=lon, z=10.0)
        )
    specs = []
    for obstacle in scenario.obstacles:
        centre = obstacle.box.center
        lat, lon = frame.to_geodetic(centre.x, centre.y)
        specs.append(ObstacleSpec(id=obstacle.id, shape=PointShape(lat, lon), half_size_m=scenario.p))
    label = (
        f"Table 1 row {row_index + 1} ({row.waypoints} wp, {row.obstacles} obstacles, {row.unavoided_m} m)"
    )
    obstacles = ObstacleSet(obstacles=tuple(specs), safe_margin_m=0.0)
    return Scene(label, Mission(home=home, items=tuple(items)), obstacles, 0.0)


def _example_scene() -> Scene:
    plan = read_flight_plan(ROOT / "missions/example.plan")
    obstacles = read_obstacles(ROOT / "missions/example-obstacles.yaml")
    return Scene("missions/example.plan", plan, obstacles, CLEARANCE_M)


def _corpus_scene(name: str) -> Scene:
    plan = read_flight_plan(CORPUS / name)
    return Scene(f"corpus {name.split('/')[-1][:44]}", plan, obstacles_on_legs(plan.mission), CLEARANCE_M)


def _distance(result: RewriteResult) -> float:
    return sum(leg.length_m for leg in result.legs)


def _too_close(result: RewriteResult) -> int:
    return 0 if result.flight is None else result.flight.violations


@dataclass
class _Totals:
    polyline_m: float = 0.0
    flyable_m: float = 0.0
    before: int = 0
    after: int = 0
    scenes: int = 0
    why: dict[str, int] = field(default_factory=dict)  # flyable legs still too close, by reason
    moved: int = 0  # legs the move lever cleared


def _row(scene: Scene, vehicle: Vehicle, repeats: int, totals: _Totals) -> str:
    params = VehicleParams(vehicle)

    def flyable() -> RewriteResult:
        return rewrite_flyable(
            scene.source, scene.obstacles, flight=FlightOptions(params=params), clearance_m=scene.clearance_m
        )

    try:
        polyline = rewrite_flyable(
            scene.source,
            scene.obstacles,
            flight=FlightOptions(params=params, lever="none"),
            clearance_m=scene.clearance_m,
        )
        result = flyable()
    except QuicknavError as exc:
        return f"| {scene.label} | {vehicle.value} | refused: {type(exc).__name__} | | | | | |"
    timing = measure(flyable, repeats)
    base, flown = _distance(polyline), _distance(result)
    totals.polyline_m += base
    totals.flyable_m += flown
    totals.before += _too_close(polyline)
    totals.after += _too_close(result)
    totals.scenes += 1
    for leg in result.flight.legs if result.flight is not None else ():
        if leg is not None and leg.lever == "move":
            totals.moved += 1
        if leg is not None and not leg.ok:
            reason = leg.why or "unexplained"
            totals.why[reason] = totals.why.get(reason, 0) + 1
    cost = 100.0 * (flown - base) / base if base > 0 else 0.0
    return (
        f"| {scene.label} | {vehicle.value} | {base:,.1f} | {flown:,.1f} | {cost:+.1f} | "
        f"{_too_close(polyline)} | {_too_close(result)} | {timing.wall_ms:,.0f} ({timing.cpu_ms:,.0f}) |"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Print the flown-path cost table (Markdown); returns 0."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only flight")
    parser.add_argument("--quick", action="store_true", help="two Table 1 rows and two corpus missions")
    parser.add_argument("--seed", type=int, default=1, help="the Table 1 scenes' seed (default 1)")
    parser.add_argument(
        "--vehicles",
        default=",".join(v.value for v in VEHICLES),
        help="comma-separated vehicle types (default all: copter,rover,px4-mc,plane,px4-fw)",
    )
    parser.add_argument(
        "--repeats", type=int, default=None, help="timing runs per row (default 3; 1 with --quick)"
    )
    args, _ = parser.parse_known_args(list(argv) if argv is not None else None)
    rows = (0, 3) if args.quick else range(len(TABLE1))
    names = CORPUS_MISSIONS[:2] if args.quick else CORPUS_MISSIONS
    scenes = (
        [_example_scene()] + [_table1_scene(i, args.seed) for i in rows] + [_corpus_scene(n) for n in names]
    )
    print(machine())
    print(
        "\n### Flyable detours against the polyline optimum (firmware defaults; clearance 0 on Table 1, "
        f"{CLEARANCE_M:g} m on the corpus); distances in m, cost in % of the polyline's, legs flown closer "
        "than the clearance, "
        "rewrite_flyable median wall ms (CPU ms)\n"
    )
    print(
        "| scene | vehicle | polyline m | flyable m | cost % | too close (polyline) | too close (flyable) | ms |"
    )
    print("|---|---|---|---|---|---|---|---|")
    vehicles = [Vehicle(name.strip()) for name in args.vehicles.split(",") if name.strip()]
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    totals = {vehicle: _Totals() for vehicle in vehicles}
    for scene in scenes:
        for vehicle in vehicles:
            print(_row(scene, vehicle, repeats, totals[vehicle]), flush=True)
    print("\nPer vehicle type, over every scene:\n")
    print(
        "| vehicle | scenes | polyline m | flyable m | cost % | too close (polyline) | too close (flyable) |"
    )
    print("|---|---|---|---|---|---|---|")
    for vehicle, total in totals.items():
        cost = 100.0 * (total.flyable_m - total.polyline_m) / total.polyline_m if total.polyline_m else 0.0
        print(
            f"| {vehicle.value} | {total.scenes} | {total.polyline_m:,.1f} | {total.flyable_m:,.1f} | "
            f"{cost:+.1f} | {total.before} | {total.after} |"
        )
    print(
        "\nWhy the flyable rewrite's legs are still too close (`flight.why`), and legs the move lever cleared:\n"
    )
    print("| vehicle | waypoint | mission-leg | blocked | no-placement | moved |")
    print("|---|---|---|---|---|---|")
    for vehicle, total in totals.items():
        counts = " | ".join(
            str(total.why.get(k, 0)) for k in ("waypoint", "mission-leg", "blocked", "no-placement")
        )
        print(f"| {vehicle.value} | {counts} | {total.moved} |")
    return 0
