"""Same answers: a digest of what the flight model decides, to compare two builds.

Run: ``.venv/bin/python -m benchmarks.flight_digest`` (``--scenes example,table1-1`` for some
scenes, ``--vehicles copter,plane`` for some vehicle types, ``-v`` for one line per scene).

For every scene and vehicle type ``rewrite_flyable`` (firmware defaults, the default lever) is
run and hashed (SHA-256) over every rewritten item (all its fields, exactly as ``repr`` writes
them), every leg's flown clearance, zone, corners cut, lever and growth, and every warning; a
refusal hashes its error type and message. A speed-up of the flight model or the planner that
changes no answer leaves every digest as it was; ``tests/rewrite/test_same_answers.py`` pins a
few. Scenes: the example mission, the paper's Table 1 rows, the seven corpus missions of
``bench_flight`` and the onboard workload (``workloads.lawnmower(699)`` among
``scattered_obstacles(..., 1000)``, ArduCopter's daemon options: altitude ``leg``).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Callable, Iterator, Sequence

from quicknav_mav.errors import QuicknavError
from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.rewrite import RewriteResult
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable

from .bench_flight import CORPUS_MISSIONS, TABLE1, Scene, _corpus_scene, _example_scene, _table1_scene
from .workloads import lawnmower, scattered_obstacles

VEHICLES = (Vehicle.COPTER, Vehicle.PX4_MC, Vehicle.PLANE, Vehicle.PX4_FW)


def _onboard_scene() -> Scene:
    mission = lawnmower(699)
    return Scene("onboard 700 items, 1000 obstacles", mission, scattered_obstacles(mission, 1000), 0.0)


def scenes() -> dict[str, Callable[[], Scene]]:
    """Every scene by its short name (``example``, ``table1-1`` .. ``table1-5``, ``corpus-1`` ..
    ``corpus-7``, ``onboard``)."""
    out: dict[str, Callable[[], Scene]] = {"example": _example_scene}
    for row in range(len(TABLE1)):
        out[f"table1-{row + 1}"] = lambda row=row: _table1_scene(row, 1)
    for k, name in enumerate(CORPUS_MISSIONS, 1):
        out[f"corpus-{k}"] = lambda name=name: _corpus_scene(name)
    out["onboard"] = _onboard_scene
    return out


def _lines(result: RewriteResult) -> Iterator[str]:
    for item in result.mission.items:
        yield repr(item)
    flight = result.flight
    for outcome, leg in zip(result.legs, flight.legs if flight is not None else (), strict=False):
        yield f"{outcome.from_seq} {outcome.to_seq} {outcome.kind.value} {outcome.status.value} {leg!r}"
    for warning in result.warnings:
        yield f"{warning.code} {warning.seq} {warning.obstacle_ids} {warning.message}"


def scene_digest(scene: Scene, vehicle: Vehicle) -> str:
    """The SHA-256 of what ``rewrite_flyable`` answers for ``scene`` flown by ``vehicle``."""
    options: dict[str, object] = {"clearance_m": scene.clearance_m}
    if scene.label.startswith("onboard"):
        options["altitude"] = "leg"
    digest = hashlib.sha256()
    try:
        result = rewrite_flyable(
            scene.source, scene.obstacles, flight=FlightOptions(params=VehicleParams(vehicle)), **options
        )
        lines: Iterator[str] = _lines(result)
    except QuicknavError as exc:
        lines = iter([f"refused {type(exc).__name__}: {exc}"])
    for line in lines:
        digest.update(line.encode())
        digest.update(b"\n")
    return digest.hexdigest()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.flight_digest")
    parser.add_argument("--scenes", default="", help="comma-separated scene names (default: all)")
    parser.add_argument("--vehicles", default="", help="comma-separated vehicle types (default: 4)")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args(argv)
    table = scenes()
    names = [n for n in args.scenes.split(",") if n] or list(table)
    vehicles = [Vehicle(v) for v in args.vehicles.split(",") if v] or list(VEHICLES)
    total = hashlib.sha256()
    for name in names:
        scene = table[name]()
        for vehicle in vehicles:
            value = scene_digest(scene, vehicle)
            total.update(f"{name} {vehicle.value} {value}\n".encode())
            if args.verbose:
                print(f"{name:10} {vehicle.value:7} {value}", flush=True)
    print(f"all {len(names)} scenes x {len(vehicles)} vehicles: {total.hexdigest()}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
