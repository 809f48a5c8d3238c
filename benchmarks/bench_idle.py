"""The idle daemon: CPU, resident memory and wake-ups while no mission changes.

``quicknav-mav mock-autopilot`` (ArduPilot, a ``--items`` lawnmower mission already on it) and
``quicknav-mav daemon`` (``--obstacles`` 1,000 scattered points) run as child processes on
loopback UDP. After ``--warmup`` seconds (the daemon has connected, read the mission, rewritten
and uploaded it once, and has nothing left to do) the kernel's counters of the daemon process
(``/proc/PID``: user + system time, VmRSS, VmHWM, every thread's context switches) are read
twice, ``--seconds`` apart (60 by default). Reported: CPU as a share of one core, wake-ups per
second (voluntary context switches: each is a sleep that ended), resident and peak memory.

Targets (issue 14): under 1 % of one core, no busy polling (the wake-ups are the daemon's own
timers: its 1 Hz HEARTBEAT, the autopilot's 1 Hz HEARTBEAT and MISSION_CURRENT stream, the
fallback poll), under 60 MB resident.
Usage: ``python -m benchmarks --only idle [--seconds 60] [--warmup 15] [--items 700]``.
"""

from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from benchmarks.footprint import cli, load, sample, stop
from benchmarks.workloads import lawnmower, scattered_obstacles
from quicknav_mav.formats.waypoints import dump_waypoints
from quicknav_mav.mission.obstacles import ObstacleSet, PointShape


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


def obstacle_yaml(obstacles: ObstacleSet) -> str:
    """The obstacle YAML (``formats.obstacles``) of a set of point obstacles."""
    lines = ["obstacles:"]
    for spec in obstacles.obstacles:
        assert isinstance(spec.shape, PointShape)
        lines.append(
            f"  - {{id: {spec.id}, lat: {spec.shape.lat_deg!r}, lon: {spec.shape.lon_deg!r}, "
            f"half_size_m: {spec.half_size_m!r}}}"
        )
    return "\n".join(lines) + "\n"


def write_site(directory: Path, items: int, obstacles: int) -> tuple[Path, Path]:
    """A ``items``-waypoint .waypoints mission and ``obstacles`` scattered over it, as files."""
    mission = lawnmower(items - 1)  # a takeoff and the waypoints
    mission_path = directory / "mission.waypoints"
    mission_path.write_text(dump_waypoints(mission))
    obstacles_path = directory / "obstacles.yaml"
    obstacles_path.write_text(obstacle_yaml(scattered_obstacles(mission, obstacles)))
    return mission_path, obstacles_path


def start_pair(
    directory: Path, mission: Path | None, obstacles: Path, *, capacity: int, daemon_flags: Sequence[str] = ()
) -> tuple[subprocess.Popen[bytes], subprocess.Popen[bytes]]:
    """The mock autopilot and the daemon on one loopback UDP port; the daemon logs JSON lines to
    ``directory / "daemon.log"``."""
    port = free_udp_port()
    mock_command = [*cli(), "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}", "--capacity", str(capacity)]
    if mission is not None:
        mock_command += ["--mission", str(mission)]
    mock = subprocess.Popen(mock_command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(0.5)  # listening before the daemon's first datagram
    with (directory / "daemon.log").open("wb") as log:
        daemon = subprocess.Popen(
            [*cli(), "daemon", "--connect", f"udpout:127.0.0.1:{port}", "--obstacles", str(obstacles),
             "--state-dir", str(directory / "state"), "--altitude", "leg", "-v", "--log-json", *daemon_flags],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log,
        )  # fmt: skip
    return mock, daemon


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only idle")
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--warmup", type=float, default=15.0)
    parser.add_argument("--items", type=int, default=700, help="items of the mission on the vehicle")
    parser.add_argument("--obstacles", type=int, default=1000)
    parser.add_argument(
        "--poll-interval", type=float, default=None, metavar="S", help="the daemon's --poll-interval (default its own)"
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a daemon config key (repeatable)"
    )
    args, _ = parser.parse_known_args(argv)
    flags = [] if args.poll_interval is None else ["--poll-interval", f"{args.poll_interval:g}"]
    shown = flags + [f"--set {pair}" for pair in args.set]
    print(f"command: python -m benchmarks --only idle --seconds {args.seconds:g} --warmup {args.warmup:g} "
          f"--items {args.items} --obstacles {args.obstacles} {' '.join(shown)}".rstrip())  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="qn-idle-") as tmp:
        directory = Path(tmp)
        mission, obstacles = write_site(directory, args.items, args.obstacles)
        if args.set:
            config = directory / "daemon.yaml"
            config.write_text("".join(f"{pair.replace('=', ': ', 1)}\n" for pair in args.set))
            flags += ["--config", str(config)]
        mock, daemon = start_pair(directory, mission, obstacles, capacity=4 * args.items, daemon_flags=flags)
        try:
            time.sleep(args.warmup)
            if daemon.poll() is not None:
                print("the daemon exited:\n" + (directory / "daemon.log").read_text()[-2000:])
                return 1
            before_load = load()
            first, mock_first = sample(daemon.pid), sample(mock.pid)
            time.sleep(args.seconds)
            last, mock_last = sample(daemon.pid), sample(mock.pid)
            after_load = load()
        finally:
            stop(daemon, mock)
        events = [line for line in (directory / "daemon.log").read_text().splitlines() if '"event"' in line]
    cpu = (last.cpu_s - first.cpu_s) / args.seconds
    wakes = (last.voluntary_switches - first.voluntary_switches) / args.seconds
    preempted = (last.involuntary_switches - first.involuntary_switches) / args.seconds
    mock_cpu = (mock_last.cpu_s - mock_first.cpu_s) / args.seconds
    print(f"{before_load} before, {after_load} after")
    print("\n| daemon, idle | measured | target |")
    print("|---|---|---|")
    print(f"| CPU, share of one core | {cpu:.2%} | < 1 % |")
    print(f"| wake-ups per second (voluntary context switches) | {wakes:.1f} | stated; no busy polling |")
    print(f"| preemptions per second (involuntary) | {preempted:.1f} | |")
    print(f"| resident memory (VmRSS) | {last.rss_kb / 1024:.1f} MB | < 60 MB |")
    print(f"| peak resident memory (VmHWM, since start) | {last.peak_rss_kb / 1024:.1f} MB | |")
    print(f"\nthe mock autopilot meanwhile: {mock_cpu:.2%} of one core")
    print(f"the daemon's last log events (of {len(events)}):")
    for line in events[-3:]:
        print("  " + line[:300])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
