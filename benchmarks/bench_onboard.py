"""The rewrite on the vehicle, end to end: a ground station uploads a ``--items`` mission, the
daemon rewrites it around ``--obstacles`` nearby obstacles and uploads it back, verified.

``quicknav-mav mock-autopilot`` (ArduPilot Copter, a capacity of 4 x ``--items``, two UDP
ports: the daemon's and the ground station's) and ``quicknav-mav daemon`` (``-v --log-json``,
``--altitude leg``) run as child processes; this process is the ground station
(``MissionClient`` on the second port). Each round: the ground station uploads the operator's
lawnmower mission (``workloads.lawnmower``: a takeoff and ``--items - 1`` waypoints 100 m apart)
and its final ACK starts the clock; the clock stops at the daemon's ``uploaded`` log event
(which comes after its read-back matched). The ground station then downloads what the vehicle
holds and checks it is the rewritten list (more items than the operator's, the daemon's
read-back count). Reported per round: the end-to-end wall time, the daemon's own split from its
JSON log (``download_s``, ``plan_s``: obstacle loading and the rewrite, ``upload_s``,
``read_back_s``, ``total_s`` from the check's start) and the daemon's CPU time for the round,
with the load average.

The obstacles (``workloads.scattered_obstacles``) are 2 m points scattered over the mission's
area, clear of its waypoints: about one leg in fifteen crosses one.

Target (issue 14): 700 items with 1,000 nearby obstacles rewritten and re-uploaded verified in
under 1 s end to end on the 2-core VM.
Usage: ``python -m benchmarks --only onboard [--items 700] [--obstacles 1000] [--rounds 3]
[--flight-model vehicle|off] [--daemon-setting KEY=VALUE ...]`` (a daemon configuration key for
the run, e.g. ``mission_current_rate=5``).
"""

from __future__ import annotations

import argparse
import json
import logging
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.bench_idle import free_udp_port, obstacle_yaml
from benchmarks.footprint import cli, load, sample, stop
from benchmarks.workloads import lawnmower, scattered_obstacles
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.mission.model import Mission, MissionItem

_SPLIT = ("download_s", "plan_s", "upload_s", "read_back_s", "total_s")


def _events(path: Path, start: int) -> tuple[list[dict[str, Any]], int]:
    """JSON log records after byte ``start``, and the new end."""
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    records = []
    for line in data[start:end].splitlines():
        try:
            records.append(json.loads(line))
        except ValueError:
            continue
    return records, max(end, start)


def _wait_for(path: Path, start: int, event: str, timeout_s: float) -> tuple[dict[str, Any], int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        records, start_next = _events(path, start)
        for record in records:
            if record.get("event") == event:
                return record, start_next
            if record.get("level") in ("warning", "error", "critical") and record.get("event") in (
                "upload_failed", "rejected", "rewrite_impossible", "mission_state_unknown",
            ):  # fmt: skip
                raise RuntimeError(f"the daemon did not upload: {record.get('msg')}")
        time.sleep(0.005)
    raise TimeoutError(f"no {event!r} from the daemon in {timeout_s:g} s")


def _variant(mission: Mission, round_: int) -> Mission:
    """The operator's mission of round ``round_``: its takeoff altitude differs, so the daemon
    sees a new list each round (the route, and so the rewrite, is the same)."""
    first = mission.items[0]
    takeoff = MissionItem(command=first.command, frame=first.frame, x=first.x, y=first.y, z=10.0 + round_)
    return Mission(home=mission.home, items=(takeoff, *mission.items[1:]))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only onboard")
    parser.add_argument("--items", type=int, default=700)
    parser.add_argument("--obstacles", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--flight-model", choices=("vehicle", "off"), default="vehicle",
        help="the daemon's --flight-model: plan for the flown path (default) or straight legs",
    )  # fmt: skip
    parser.add_argument(
        "--daemon-setting", action="append", default=[], metavar="KEY=VALUE",
        help="a daemon configuration key for the run (e.g. mission_current_rate=5), written to its --config file",
    )  # fmt: skip
    args, _ = parser.parse_known_args(argv)
    logging.getLogger("quicknav_mav").setLevel(logging.ERROR)
    print(f"command: python -m benchmarks --only onboard --items {args.items} --obstacles {args.obstacles} "
          f"--rounds {args.rounds} --flight-model {args.flight_model}"
          + "".join(f" --daemon-setting {s}" for s in args.daemon_setting))  # fmt: skip
    operator = lawnmower(args.items - 1)
    rows = []
    with tempfile.TemporaryDirectory(prefix="qn-onboard-") as tmp:
        directory = Path(tmp)
        obstacles = directory / "obstacles.yaml"
        obstacles.write_text(obstacle_yaml(scattered_obstacles(operator, args.obstacles)))
        config = directory / "daemon.yaml"
        config.write_text("".join(f"{key.strip()}: {value.strip()}\n" for key, value in
                                  (setting.split("=", 1) for setting in args.daemon_setting)))  # fmt: skip
        daemon_port, gcs_port = free_udp_port(), free_udp_port()
        mock = subprocess.Popen(
            [*cli(), "mock-autopilot", "--listen", f"udpin:127.0.0.1:{daemon_port}",
             "--listen", f"udpin:127.0.0.1:{gcs_port}", "--capacity", str(4 * args.items)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        time.sleep(0.5)
        log_path = directory / "daemon.log"
        with log_path.open("wb") as log:
            daemon = subprocess.Popen(
                [*cli(), "daemon", "--connect", f"udpout:127.0.0.1:{daemon_port}", "--obstacles", str(obstacles),
                 "--state-dir", str(directory / "state"), "--altitude", "leg", "-v", "--log-json",
                 "--flight-model", args.flight_model, "--config", str(config)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log,
            )  # fmt: skip
        link = UdpLink.connect("127.0.0.1", gcs_port)
        gcs = MissionClient(link, RealClock(), flavour=Flavour.ARDUPILOT, source_system=255, source_component=190)
        try:
            gcs.wait_heartbeat()
            _, offset = _wait_for(log_path, 0, "fence_absent", 60.0)  # the daemon has read the vehicle once
            for round_ in range(args.rounds):
                time.sleep(1.0)  # the daemon is idle again
                before = load()
                uploaded_by_operator = _variant(operator, round_)
                gcs.upload(uploaded_by_operator, verify=False)
                cpu = sample(daemon.pid).cpu_s
                start = time.perf_counter()
                record, offset = _wait_for(log_path, offset, "uploaded", 120.0)
                elapsed = time.perf_counter() - start
                daemon_cpu = sample(daemon.pid).cpu_s - cpu
                held = gcs.download()
                if len(held.items) != record["items_after"] or len(held.items) <= len(uploaded_by_operator.items):
                    raise RuntimeError(f"the vehicle holds {len(held.items)} items, not the rewritten list")
                rows.append((elapsed, daemon_cpu, record, before, load()))
        finally:
            link.close()
            stop(daemon, mock)
    print("\n| round | end to end s | " + " | ".join(_SPLIT) + " | daemon CPU s | items before -> after | load before / after |")
    print("|---|---|" + "---|" * len(_SPLIT) + "---|---|---|")
    for round_, (elapsed, daemon_cpu, record, before, after) in enumerate(rows, 1):
        split = " | ".join(f"{record[key]:.3f}" for key in _SPLIT)
        print(
            f"| {round_} | {elapsed:.3f} | {split} | {daemon_cpu:.2f} | {record['items_before']} -> "
            f"{record['items_after']} | {before.removeprefix('load average ')} / {after.removeprefix('load average ')} |"
        )
    print(f"\nmedian end to end {statistics.median(r[0] for r in rows):.3f} s (target < 1 s); "
          "the vehicle held the rewritten list after every round (downloaded by the ground station)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
