"""Demo: the companion daemon rewriting a ground station's upload, all on loopback UDP.

Usage: ``.venv/bin/python tools/demo_daemon.py`` (``make demo`` calls it). Takes a few seconds,
exits 0, and leaves no process or socket behind.

``--latency N [--flavour px4] [--poll-interval S]`` measures instead: N ground-station uploads
(alternating between the example mission and a shifted copy), and for each the time from the
ground station's accepted upload to the daemon's verified rewrite; prints min / median / max.

1. The mock autopilot (ArduPilot flavour) serves two telemetry ports: one for the ground
   station, one for the companion computer.
2. The daemon runs on the companion port (in a thread this script owns and joins), watching.
3. A ground station uploads ``missions/example.plan`` on its port.
4. The daemon notices (ArduPilot sends the upload's ACK only to the uploader and does not
   forward messages addressed to itself, so it sees the MISSION_CURRENT total change, or its
   periodic download), rewrites the mission around ``missions/example-obstacles.yaml``,
   uploads it back and verifies it, and sends a STATUSTEXT.
5. The autopilot routes that STATUSTEXT to the ground station's port, as ArduPilot does. The
   ground station reads the mission back; the script prints a summary and the STATUSTEXT as
   the ground station received it.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

from quicknav_mav.daemon.config import DaemonSettings
from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.lifecycle import StopRequest
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.messages import StatusText
from quicknav_mav.mission.model import Mission
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "missions" / "example.plan"
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"
DEADLINE_S = 10.0


class GroundTexts:
    """The ground station's packet tap: keeps every STATUSTEXT it receives from the companion.

    The autopilot routes the daemon's STATUSTEXT from the companion port to the ground station's
    port, as ArduPilot does; the ground station's client reads it along with its own traffic.
    """

    def __init__(self, companion: tuple[int, int]) -> None:
        self.companion = companion
        self._codec = MavCodec(0, 0)
        self.texts: list[StatusText] = []

    def record(self, frame: bytes, *, outgoing: bool) -> None:
        if outgoing:
            return
        for message in self._codec.feed(frame):
            if (
                isinstance(message, StatusText)
                and (message.src_system, message.src_component) == self.companion
            ):
                self.texts.append(message)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="the quicknav-mav daemon on loopback UDP")
    parser.add_argument("--latency", type=int, metavar="N", help="measure N uploads instead of the demo")
    parser.add_argument("--flavour", choices=("ardupilot", "px4"), default="ardupilot")
    parser.add_argument("--poll-interval", type=float, default=0.5, metavar="S")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR, format="%(levelname)s %(name)s: %(message)s")
    start = time.monotonic()
    clock = RealClock()
    plan = read_flight_plan(PLAN)
    gcs_port = UdpLink.listen("127.0.0.1", 0)
    companion_port = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([gcs_port, companion_port], clock, flavour=args.flavour)  # routes, as ArduPilot
    companion_address = companion_port.local_address
    settings = DaemonSettings(
        connect=f"udpout:127.0.0.1:{companion_address[1]}",
        obstacles=(str(OBSTACLES),),
        clearance=2.0,
        poll_interval=args.poll_interval,
        idle=0.2,
    )
    stop = StopRequest()
    daemon = Daemon(
        settings,
        read_obstacles(OBSTACLES),
        open_link=lambda: UdpLink.connect(*companion_address),
        clock=clock,
        stop=stop,
    )
    thread = threading.Thread(target=daemon.run, name="quicknav-daemon")
    gcs: MissionClient | None = None
    status = 1
    with AutopilotThread(mock):
        thread.start()
        try:
            heard = GroundTexts((settings.sysid, settings.compid))
            gcs = MissionClient(UdpLink.connect(*gcs_port.local_address), clock, tap=heard)
            if args.latency:
                # Let the daemon read the vehicle and learn the MISSION_CURRENT baseline (1 Hz)
                # first: an upload before that is noticed only by the poll (docs/daemon.md, Limits).
                while daemon.stats.checks < 1 and time.monotonic() - start < DEADLINE_S:
                    time.sleep(0.02)
                time.sleep(1.2)
                status = _measure(gcs, daemon, plan.mission, args.latency)
                return status
            original = plan.mission
            print(f"ground station: uploading {PLAN.relative_to(ROOT)} ({len(original.items)} items)")
            gcs.upload(original)
            uploaded_at = time.monotonic()
            while daemon.stats.count(Outcome.UPLOADED) < 1:
                if time.monotonic() - start > DEADLINE_S:
                    raise SystemExit("the daemon did not rewrite the mission in time")
                time.sleep(0.02)
            latency = time.monotonic() - uploaded_at
            rewritten = gcs.download()  # the ground station reads the STATUSTEXT waiting for it too
            status = _summary(original, rewritten, daemon, heard.texts, latency)
        finally:
            stop.request("demo over")
            thread.join(timeout=10)
            if gcs is not None:
                gcs.connection.close()
    print(f"done in {time.monotonic() - start:.1f} s")
    return 0 if status == 0 and not thread.is_alive() else 1


def _shifted(mission: Mission, north_deg: float) -> Mission:
    items = tuple(
        item.with_changes(x=round(item.x + north_deg, 7)) if item.x and item.has_location else item
        for item in mission.items
    )
    return mission.with_items(items)


def _measure(gcs: MissionClient, daemon: Daemon, mission: Mission, count: int) -> int:
    latencies = []
    for k in range(count):
        done = daemon.stats.count(Outcome.UPLOADED)
        gcs.upload(_shifted(mission, 1e-5 * (k % 2)))  # ~1 m north every other time: a new mission
        uploaded_at = time.monotonic()
        while daemon.stats.count(Outcome.UPLOADED) <= done:
            if time.monotonic() - uploaded_at > DEADLINE_S:
                raise SystemExit(f"upload {k + 1}: not rewritten within {DEADLINE_S:g} s")
            time.sleep(0.005)
        latencies.append(time.monotonic() - uploaded_at)
    latencies.sort()
    median = statistics.median(latencies)
    print(
        f"{count} uploads, {daemon.settings.poll_interval:g} s poll: detection + rewrite + verified upload "
        f"min {latencies[0]:.2f} s, median {median:.2f} s, max {latencies[-1]:.2f} s"
    )
    return 0


def _summary(
    original: Mission, rewritten: Mission, daemon: Daemon, texts: list[StatusText], latency: float
) -> int:
    report = next(r for r in daemon.stats.outcomes if r.outcome is Outcome.UPLOADED)
    added = len(rewritten.items) - len(original.items)
    print(f"daemon: rewrote the new mission {latency:.2f} s after the upload ended")
    print(
        f"autopilot now holds {len(rewritten.items)} items (was {len(original.items)}): {added} avoidance points"
    )
    print(f"route: +{report.added_m:.0f} m")
    for text in texts:
        print(
            f"ground station received STATUSTEXT from {text.src_system}/{text.src_component} (the companion, "
            f"routed by the autopilot): {text.text!r} (severity {text.severity})"
        )
    inserted = [item for item in rewritten.items if replace(item, current=0) not in original.items]
    ok = added == report.inserted > 0 and len(inserted) >= added and bool(texts)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
