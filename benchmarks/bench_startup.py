"""Start-up: ``quicknav-mav --help`` and the daemon's first HEARTBEAT, as child processes.

* ``--help``: wall and CPU time (the child's user + system) of the installed script, median of
  ``--repeat`` runs (the first run is a warm-up for the page cache and is not counted), and
  whether anything of matplotlib (or our plotting module) was imported on the way
  (``python -X importtime``, the interpreter's own list of every module it imported).
* The daemon: the time from starting ``quicknav-mav daemon --connect udpout:127.0.0.1:PORT``
  to its first HEARTBEAT arriving on a UDP socket this benchmark listens on (no autopilot
  answers: the daemon's heartbeat does not wait for one), median of ``--repeat`` runs, with
  the same import check.
* The slowest imports of ``--help`` (``-X importtime``, cumulative), so that what start-up
  costs can be seen, not guessed.

Targets (issue 14): ``--help`` under 0.5 s, the first HEARTBEAT under 1 s, no plotting import.
Usage: ``python -m benchmarks --only startup [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from benchmarks.footprint import cli, load

_PLOTTING = ("matplotlib", "quicknav_mav.plotting", "quicknav_mav.cli.plot")
_OBSTACLES = "obstacles:\n  - id: mast\n    lat: -35.3629\n    lon: 149.1651\n    half_size_m: 5\n"


def _child_cpu_s() -> float:
    times = os.times()
    return times.children_user + times.children_system


def _imports(stderr: str) -> list[tuple[int, str]]:
    """(cumulative us, module) from ``-X importtime`` output."""
    found = []
    for line in stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            _, cumulative, name = line.removeprefix("import time:").split("|")
            if cumulative.strip().isdigit():
                found.append((int(cumulative), name.strip()))
    return found


def _plotting(imports: list[tuple[int, str]]) -> list[str]:
    return sorted({name for _, name in imports if name.split(".")[0] == "matplotlib" or name in _PLOTTING})


def help_runs(repeat: int) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds of ``repeat`` runs of ``quicknav-mav --help``."""
    walls, cpus = [], []
    for run in range(repeat + 1):
        cpu = _child_cpu_s()
        start = time.perf_counter()
        subprocess.run([*cli(), "--help"], check=True, stdout=subprocess.DEVNULL)
        if run:  # the first one warms the page cache
            walls.append(time.perf_counter() - start)
            cpus.append(_child_cpu_s() - cpu)
    return walls, cpus


def first_heartbeat_s(directory: Path, *, importtime: bool = False) -> tuple[float, str]:
    """Seconds from starting the daemon to its first HEARTBEAT on our socket; its stderr."""
    obstacles = directory / "obstacles.yaml"
    obstacles.write_text(_OBSTACLES)
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(10.0)
    port = listener.getsockname()[1]
    prefix = [sys.executable, "-X", "importtime", *cli()[-1:]] if importtime and len(cli()) == 1 else cli()
    command = [*prefix, "daemon", "--connect", f"udpout:127.0.0.1:{port}", "--obstacles", str(obstacles),
               "--state-dir", str(directory / "state")]  # fmt: skip
    start = time.perf_counter()
    daemon = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        while True:
            data = listener.recv(512)
            # HEARTBEAT is message id 0: MAVLink 2 (0xFD) bytes 7-9, MAVLink 1 (0xFE) byte 5
            if (data[:1] == b"\xfd" and data[7:10] == b"\0\0\0") or (data[:1] == b"\xfe" and data[5] == 0):
                elapsed = time.perf_counter() - start
                break
    finally:
        daemon.terminate()
        _, stderr = daemon.communicate(timeout=10)
        listener.close()
    return elapsed, stderr.decode(errors="replace")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only startup")
    parser.add_argument("--repeat", type=int, default=5)
    args, _ = parser.parse_known_args(argv)
    print(f"command: python -m benchmarks --only startup --repeat {args.repeat}; {load()} before")
    walls, cpus = help_runs(args.repeat)
    help_imports = _imports(
        subprocess.run(
            [sys.executable, "-X", "importtime", cli()[-1], "--help"], capture_output=True, text=True, check=True
        ).stderr
    )
    with tempfile.TemporaryDirectory(prefix="qn-startup-") as tmp:
        beats = [first_heartbeat_s(Path(tmp))[0] for _ in range(args.repeat)]
        _, daemon_stderr = first_heartbeat_s(Path(tmp), importtime=True)
    daemon_imports = _imports(daemon_stderr)
    print("\n| what | median s | range s | CPU s (median) | plotting modules imported | target |")
    print("|---|---|---|---|---|---|")
    print(
        f"| `quicknav-mav --help` | {statistics.median(walls):.3f} | {min(walls):.3f}-{max(walls):.3f} "
        f"| {statistics.median(cpus):.3f} | {', '.join(_plotting(help_imports)) or 'none'} | < 0.5 s |"
    )
    print(
        f"| daemon start to first HEARTBEAT | {statistics.median(beats):.3f} | {min(beats):.3f}-{max(beats):.3f} "
        f"| | {', '.join(_plotting(daemon_imports)) or 'none'} | < 1 s |"
    )
    print(f"\n{load()} after")
    top = sorted((us, name) for us, name in help_imports if "." not in name)[-8:]
    print("\nslowest top-level imports of `--help` (cumulative, -X importtime, one run):")
    for us, name in reversed(top):
        print(f"- {name}: {us / 1000:.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
