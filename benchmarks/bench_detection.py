"""How soon the daemon notices a ground station's upload, on a Copter that streams nothing unasked.

Run: ``python -m benchmarks --only detection`` (about a minute and a half). ``--runs N`` (default
10) per case; ``--vehicle NAME`` (default copter); ``--rate HZ`` the daemon's
``mission_current_rate`` (default its own, 2; 0 asks for nothing).

Three processes, as on a vehicle: ``quicknav-mav mock-autopilot --vehicle copter`` with two UDP
ports (ArduCopter's defaults: no MISSION_CURRENT on either until asked, ``SRn_EXT_STAT`` 0),
``quicknav-mav daemon`` on the second port with its default settings (``poll_interval`` 5 s,
``idle`` 0.5 s) and this process as the ground station on the first port (``MissionClient``,
``upload(..., verify=False)``, returning at the vehicle's MISSION_ACK). The missions are clear of
the obstacles, so the daemon only downloads and checks them (``event: clear``).

Timed, per upload: from the ground station's MISSION_ACK (``time.time()`` here) to the daemon's
``new_mission`` log line (its JSON ``ts``, the same wall clock, milliseconds): the daemon has by
then noticed the change *and downloaded the new list*. Two cases, ``--runs`` uploads each, a few
seconds apart (at a random phase of the daemon's poll):

* **another length**: every upload has a different item count from the list before it, so
  ``MISSION_CURRENT.total`` changes in the stream the daemon asked for. Target: median <= 2 s.
* **same length**: every upload has the same count, other coordinates: only the daemon's full
  poll (a download every ``full_poll_interval``, unset every third ``poll_interval``; the polls
  between read MISSION_COUNT only) finds it. Target: every one within the full poll interval
  (plus the download).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import random
import socket
import statistics
import subprocess
import sys
import threading
import time
from calendar import timegm
from pathlib import Path

from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.reliability import make_mission

ROOT = Path(__file__).resolve().parent.parent
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"  # far from make_mission's waypoints


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ts(text: str) -> float:
    """The JSON log's ``ts`` (``2026-12-21T14:50:52.123Z``) as seconds since the epoch."""
    whole, millis = text.rstrip("Z").split(".")
    return timegm(time.strptime(whole, "%Y-%m-%dT%H:%M:%S")) + int(millis) / 1000


class DaemonLog:
    """Reads the daemon's JSON log lines on a thread; keeps the ``new_mission`` ones."""

    def __init__(self, process: subprocess.Popen[str]) -> None:
        self.seen: list[tuple[float, int, str]] = []  # (ts, items, reasons)
        self.events: list[str] = []
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, args=(process,), daemon=True)
        self._thread.start()

    def _read(self, process: subprocess.Popen[str]) -> None:
        assert process.stderr is not None
        for line in process.stderr:
            try:
                entry = json.loads(line)
            except ValueError:
                continue
            with self._lock:
                self.events.append(f"{entry.get('event')}: {entry.get('msg')}")
                if entry.get("event") == "new_mission":
                    self.seen.append((_ts(entry["ts"]), int(entry["items"]), str(entry.get("reasons"))))

    def wait_for(self, after: float, items: int, timeout_s: float) -> tuple[float, str] | None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                for ts, count, reasons in self.seen:
                    if ts >= after - 0.002 and count == items:  # ts has millisecond resolution
                        return ts, reasons
            time.sleep(0.01)
        return None

    def stream_request(self) -> list[str]:
        with self._lock:
            return [e for e in self.events if e.startswith("stream_request")]


def _spawn(args: list[str]) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "quicknav_mav", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


def _case(
    client: MissionClient, log: DaemonLog, counts: list[int], offset: int, rng: random.Random
) -> list[tuple[float, str]]:
    out: list[tuple[float, str]] = []
    for k, count in enumerate(counts):
        time.sleep(rng.uniform(1.0, 6.0))  # a random phase of the daemon's 5 s poll
        client.upload(make_mission(count, offset=offset + k), verify=False)
        acked = time.time()
        found = log.wait_for(acked, count, timeout_s=25.0)  # the full poll: 15 s
        if found is None:
            out.append((float("inf"), "never"))
        else:
            out.append((found[0] - acked, found[1]))
        print(f"  {count} items: {out[-1][0]:.3f} s ({out[-1][1]})", flush=True)
    return out


def _row(name: str, results: list[tuple[float, str]], target: str) -> str:
    times = [t for t, _ in results]
    finite = [t for t in times if t != float("inf")]
    median = statistics.median(times)
    return (
        f"| {name} | {len(finite)}/{len(times)} | {median:.2f} | {min(times):.2f} | {max(times):.2f} "
        f"| {target} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only detection")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--vehicle", default="copter")
    parser.add_argument("--rate", type=float, default=None, help="daemon mission_current_rate, Hz")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    # the client's "keeps this differently" warning (Copter drops NAV_WAYPOINT param2) is not news
    logging.getLogger("quicknav_mav").setLevel(logging.ERROR)
    gcs_port, companion_port = _free_port(), _free_port()
    mock = _spawn(
        [
            "mock-autopilot",
            "--vehicle",
            args.vehicle,
            "--listen",
            f"udpin:127.0.0.1:{gcs_port}",
            "--listen",
            f"udpin:127.0.0.1:{companion_port}",
        ]
    )
    daemon_args = ["-v", "--log-json", "daemon", "--connect", f"udpout:127.0.0.1:{companion_port}"]
    daemon_args += ["--obstacles", str(OBSTACLES)]
    config = None
    if args.rate is not None:
        config = ROOT / f".bench-detection-{os.getpid()}.yaml"
        config.write_text(f"mission_current_rate: {args.rate}\n")
        daemon_args += ["--config", str(config)]
    time.sleep(1.0)
    daemon = _spawn(daemon_args)
    log = DaemonLog(daemon)
    link = UdpLink.connect("127.0.0.1", gcs_port)
    try:
        client = MissionClient(link, RealClock(), heartbeat_timeout_s=15.0)
        client.upload(make_mission(4, offset=900), verify=False)
        time.sleep(8.0)  # the daemon connects, asks for the stream and reads the first list
        print(f"daemon: {'; '.join(log.stream_request()) or 'no stream request logged'}")
        other = _case(client, log, [5 + k % 2 for k in range(args.runs)], 0, rng)
        same = _case(client, log, [6] * args.runs, 100, rng)
    finally:
        link.close()
        for process in (daemon, mock):
            process.terminate()
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
        if config is not None:
            config.unlink(missing_ok=True)
    load = os.getloadavg()
    print(f"\nvehicle {args.vehicle}, {args.runs} uploads per case, load average {load[0]:.1f} {load[1]:.1f}\n")
    print("| case | noticed | median s | min s | max s | target |")
    print("|---|---|---|---|---|---|")
    print(_row("another length", other, "median <= 2 s"))
    print(_row("same length", same, "each <= full poll interval 15 s + download"))
    ok = statistics.median(t for t, _ in other) <= 2.0 and max(t for t, _ in same) <= 15.5
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
