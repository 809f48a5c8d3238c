"""The transfer client's own CPU per 1,000-item upload + download, against an instant vehicle.

Run: ``python -m benchmarks --only client_cpu`` (a few seconds). Options: ``--items N`` (1000),
``--runs N`` (21), ``--flavour px4,ardupilot``, ``--profile`` (cProfile of one more run, top 25
by own time), ``--split`` (the per-item parts that are not per frame, timed alone: the wire
conversion both ways and ``verify.preflight``, fastest of ``--runs``).

The same work as the transfer benchmark's "ours" row (``upload(mission, verify=False,
original=old)`` + ``download()``), but the vehicle is ``instant_vehicle.InstantVehicle``: it
answers each frame in the client's thread from frames encoded in advance, so there is no
socket, no wake-up and no other process. What is left is the client's Python work per message
(and the vehicle's few byte reads, the same for every version of the client). CPU time
(``time.process_time``) per run, median and fastest of ``--runs``, and per round trip.

For a count that does not depend on the machine's load, run one flavour under callgrind::

    valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.out \\
        .venv/bin/python -m benchmarks --only client_cpu --runs 3 --flavour px4
    callgrind_annotate /tmp/cg.out | head -30

(the total includes the interpreter's start-up and imports: compare two versions by the
difference between ``--runs 3`` and ``--runs 1``, which is two runs' worth).
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import logging
import pstats
import statistics
import sys
import time
from collections.abc import Callable, Sequence

from benchmarks.instant_vehicle import InstantVehicle
from quicknav_mav.firmware import Target, Vehicle
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.verify import preflight
from quicknav_mav.mavlink.wire_items import Flavour, mission_from_wire, mission_to_wire
from quicknav_mav.mission.model import Mission, MissionType
from quicknav_mav.testing.reliability import make_mission

from .bench_transfer import load, machine


def one_run(flavour: Flavour, new: Mission, old: Mission, vehicle: InstantVehicle) -> tuple[float, int]:
    """CPU seconds of one upload + download against ``vehicle`` (reset first), and its frames in."""
    vehicle.reset()
    client = MissionClient(
        vehicle, RealClock(), flavour=flavour, vehicle=Vehicle.default_for(flavour.value), attempts=1,
        download_attempts=1,
    )  # fmt: skip
    start = time.process_time()
    client.upload(new, verify=False, original=old)
    got = client.download()
    elapsed = time.process_time() - start
    if len(got.items) != len(new.items) or client.early_unconfirmed:
        raise RuntimeError("the instant vehicle's run went wrong")
    return elapsed, vehicle.frames_in


def fastest_ms(action: Callable[[], object], runs: int) -> float:
    """The fastest of ``runs`` CPU times of ``action``, in ms."""
    times = []
    for _ in range(runs):
        start = time.process_time()
        action()
        times.append(time.process_time() - start)
    return min(times) * 1000


def split(flavour: Flavour, new: Mission, runs: int) -> str:
    """A table row: ms per 1,000 items of the per-item work that is not per frame."""
    wire = mission_to_wire(new, flavour, target_system=1, target_component=1)
    target = Target(Vehicle.default_for(flavour.value))
    to_wire = fastest_ms(lambda: mission_to_wire(new, flavour, target_system=1, target_component=1), runs)
    checked = fastest_ms(lambda: preflight(wire, target, flavour, MissionType.MISSION), runs)
    from_wire = fastest_ms(lambda: mission_from_wire(wire, flavour, MissionType.MISSION), runs)
    return f"| {flavour.value} | {to_wire:.1f} | {checked:.1f} | {from_wire:.1f} |"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only client_cpu")
    parser.add_argument("--items", type=int, default=1000)
    parser.add_argument("--runs", type=int, default=21)
    parser.add_argument("--flavour", default="px4,ardupilot")
    parser.add_argument("--profile", action="store_true", help="cProfile one more run")
    parser.add_argument(
        "--split", action="store_true", help="time the per-item conversions and preflight alone"
    )
    args, _ = parser.parse_known_args(argv)
    logging.getLogger("quicknav_mav").setLevel(logging.ERROR)  # the firmware's per-upload notes
    new, old = make_mission(args.items), make_mission(args.items, offset=7)
    print(f"command: python -m benchmarks --only client_cpu {' '.join(argv or [])}".rstrip())
    print(f"machine: {machine()}; {load()}")
    print(
        f"upload (verify=False) + download of {args.items} items against an instant vehicle, {args.runs} runs"
    )
    print("\n| flavour | client CPU ms per run, median | fastest | frames sent | us per frame sent |")
    print("|---|---|---|---|---|")
    for name in args.flavour.split(","):
        flavour = Flavour(name)
        vehicle = InstantVehicle(mission_to_wire(new, flavour, target_system=255, target_component=190))
        one_run(flavour, new, old, vehicle)  # warm-up: caches, first-use imports
        gc.collect()
        gc.freeze()  # what exists now is never scanned again: collections in a run stay small
        runs = [one_run(flavour, new, old, vehicle) for _ in range(args.runs)]
        times = [cpu for cpu, _ in runs]
        frames = runs[0][1]
        median = statistics.median(times)
        print(
            f"| {name} | {median * 1000:.1f} | {min(times) * 1000:.1f} | {frames} "
            f"| {median / frames * 1e6:.1f} |"
        )
        if args.profile:
            profiler = cProfile.Profile()
            profiler.enable()
            one_run(flavour, new, old, vehicle)
            profiler.disable()
            out = io.StringIO()
            pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(25)
            print(out.getvalue())
    if args.split:
        print("\n| flavour | mission_to_wire ms | verify.preflight ms | mission_from_wire ms |")
        print("|---|---|---|---|")
        for name in args.flavour.split(","):
            print(split(Flavour(name), new, args.runs))
    print(f"\n{load()} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
