"""In flight: obstacle reported to mission updated on the vehicle, over loopback UDP.

Run: ``python -m benchmarks --only inflight``: missions of 10, 100 and 700 items (ArduPilot's
usual capacity), 0 % and 10 % loss, 50 trials each, ArduPilot Copter (about 10-15 minutes on a
2-core machine, most of it the 700-item uploads at 10 % loss). ``--quick``: 5 trials each.
A row's item count is the re-planned list's on the wire, home included (ArduPilot's capacity
counts it); the vehicle flies three items fewer before.
Narrow or widen with ``--items 10,100``, ``--loss 0,0.1``, ``--trials N``, ``--vehicle
copter|plane|px4-mc``, ``--timeout S``.

One vehicle: a ``MockAutopilot`` flying its mission (``--fly``, 0.2 m/s, so that even an hour's
run flies under 800 m of its line) in a thread of this process, and the daemon (``daemon --in-flight``
with its live obstacle feed on ``udp:127.0.0.1:0``) in another, on their defaults except the
step timeouts (``--timeout``, default 50 ms, as ``bench_transfer``). The mission is a straight
line of waypoints 30 m apart; a trial reports, through the feed socket, a 10 m obstacle on the
leg that starts two waypoints after the one the vehicle flies to (well ahead of it, wherever it
is by then; on the 10-item line, at most its last leg), then removes it and waits for
the daemon to take its detour back (untimed) before the next trial. Trials start once the
vehicle has climbed through its takeoff and the daemon has seen it fly to the next item (during
the climb a re-plan rightly waits: that was every row's first, ~3 s, trial). At a loss level the vehicle
drops that fraction of the frames on the companion's port, each direction (seeded
``FaultyLink``).

What is timed (``time.perf_counter``), per trial, from just before the feed datagram is sent:

* **on vehicle**: until the vehicle accepted the re-planned list (its final MISSION_ACK sent:
  the vehicle flies the new list from then on);
* **verified**: until the daemon has read the list back and compared it (the re-plan's end;
  the ``inflight_replan`` log event's ``latency_s`` is this, measured inside the daemon).

Reported: successes, the median and the worst of each. Target: under 1 s median "on vehicle" for
100 items at 0 % loss. Both threads share the GIL: the numbers include the mock's own work.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import multiprocessing
import os
import socket
import statistics
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from quicknav_mav.daemon.config import DaemonSettings
from quicknav_mav.daemon.feed_socket import FeedSocket
from quicknav_mav.daemon.lifecycle import StopRequest
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.mavlink.link import Link, RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mission.model import Frame, Mission, MissionItem
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_flight import FlightSettings
from quicknav_mav.testing.autopilot_runner import AutopilotThread
from quicknav_mav.testing.faults import Faults, FaultyLink

HOME_LAT, HOME_LON = -35.363262, 149.165237
M_LAT = 1 / 111_000  # about one metre of latitude, degrees
SPACING_M = 30.0
FAR_FIRST_LEG_M = 20_000.0
SPEED_M_S = 0.2
"""Slow, so that a run of an hour flies under 800 m: the obstacle always has legs ahead to go on."""
ALT_M = 20.0


def first_leg_for(loss: float) -> float:
    """The first leg's length, m: 30 (as every leg) on a loss-free link; with loss 20 km, so that
    the vehicle (at 0.2 m/s) flies to the same far target all run long and the upload's worst
    case at the default risk (``daemon.inflight_bound``: about 16 s for 10 items, 90 s for 100,
    520 s for 700 at 10 % loss, at the 1 m/s floor of the timing speed) always fits before it:
    the daemon uploads at once instead of waiting for the vehicle to pass its target. The
    line stays well inside the 100 km one local frame covers."""
    return SPACING_M if loss <= 0 else FAR_FIRST_LEG_M


def north_m(k: int, first_leg_m: float = SPACING_M) -> float:
    """How far north of home the line's waypoint ``k`` is (waypoint 0 is over home)."""
    return 0.0 if k == 0 else first_leg_m + (k - 1) * SPACING_M


def line_mission(items: int, *, px4: bool, first_leg_m: float = SPACING_M) -> Mission:
    """Take off, then waypoints north (``north_m``): ``items`` items in all."""
    takeoff = MissionItem(command=22, frame=Frame.GLOBAL_RELATIVE_ALT, x=HOME_LAT, y=HOME_LON, z=ALT_M)
    points = tuple(
        MissionItem(command=16, frame=Frame.GLOBAL_RELATIVE_ALT, x=HOME_LAT + north_m(k, first_leg_m) * M_LAT, y=HOME_LON, z=ALT_M)
        for k in range(items - 1)
    )
    home = None if px4 else MissionItem(command=16, frame=Frame.GLOBAL, x=HOME_LAT, y=HOME_LON, z=584.0)
    return Mission(items=(takeoff, *points), home=home)


@dataclass
class Trials:
    on_vehicle_s: list[float]
    verified_s: list[float]
    failed: int


def _wait(condition: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.perf_counter() + timeout_s
    while not condition():
        if time.perf_counter() > deadline:
            return False
        time.sleep(0.0005)
    return True


def _more(counter: Callable[[], int], than: int) -> Callable[[], bool]:
    return lambda: counter() > than


def run_config(
    vehicle: str, items: int, loss: float, trials: int, timeout_s: float, seed: int = 1, first_leg_m: float | None = None
) -> Trials:
    clock = RealClock()
    px4 = vehicle.startswith("px4")
    companion_udp = UdpLink.listen("127.0.0.1", 0)
    companion: Link = companion_udp
    if loss:
        drop = Faults(drop=loss)
        companion = FaultyLink(companion_udp, clock, outbound=drop, inbound=drop, seed=seed)
    flight = FlightSettings(speed_m_s=SPEED_M_S, climb_m_s=5.0, fly=True)
    # ``items`` is the re-planned list's size on the wire, home included (ArduPilot's capacity
    # counts it): two avoidance points more than the vehicle flies, so the 700 row fits 700.
    first_leg = first_leg_for(loss) if first_leg_m is None else first_leg_m
    mission = line_mission(items - 3, px4=px4, first_leg_m=first_leg)
    mock = MockAutopilot([companion], clock, vehicle=vehicle, mission=mission, flight=flight)
    port = companion_udp.local_address[1]
    feed = FeedSocket("udp:127.0.0.1:0")
    address = feed.address
    assert isinstance(address, tuple)
    settings = DaemonSettings(
        connect=f"udpout:127.0.0.1:{port}", obstacles=("feed",), in_flight=True, clearance=2.0,
        poll_interval=30.0, idle=0.02, timeout=timeout_s, item_timeout=timeout_s, retries=8,
    )  # fmt: skip
    daemon = Daemon(
        settings,
        ObstacleSet(),
        open_link=lambda: UdpLink.connect("127.0.0.1", port),
        clock=clock,
        stop=StopRequest(),
        feed=feed,
    )
    runner = AutopilotThread(mock).start()
    thread = threading.Thread(target=daemon.run, name="daemon", daemon=True)
    thread.start()
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.settimeout(5.0)
    result = Trials([], [], 0)
    points = items - 4  # the waypoints of the line (takeoff, home and two avoidance points aside)
    flying = mock.flight
    assert flying is not None

    def obstacle_lat() -> float:
        # Waypoint k is seq k + 2: the leg from two waypoints after the vehicle's target (well
        # ahead of it, never a leg it has flown, however long the run), or the last leg.
        k = min(flying.current_wire_seq(), points - 2)
        return HOME_LAT + (north_m(k, first_leg) + north_m(k + 1, first_leg)) / 2 * M_LAT

    def send(message: dict[str, object]) -> None:
        sender.sendto(json.dumps(message).encode(), address)
        sender.recv(65536)

    def accepted() -> int:
        return sum(1 for _, peer, r in mock.completed if peer.compid == 191 and r == 0)

    def verified() -> int:
        return sum(1 for o in daemon.stats.outcomes if o.outcome.value == "uploaded")

    try:
        ready = _wait(lambda: daemon.vehicle is not None and daemon.vehicle.flying_mission and daemon.vehicle.fix is not None, 30.0)
        # Past its takeoff: until the climb completes the vehicle flies to the takeoff item, which
        # it is at, and a re-plan rightly waits for it to move on (the first trial took ~3 s).
        ready = ready and _wait(lambda: flying.current_wire_seq() >= 3 and daemon.vehicle is not None
                                and daemon.vehicle.wire_seq == flying.current_wire_seq(), 30.0)  # fmt: skip
        if not ready:
            raise RuntimeError("the daemon never saw the vehicle fly its mission")
        limit = 60.0 + items * 0.5
        # The daemon answers the feed from its loop, after any transfer under way (a 700-item
        # list at 10 % loss takes a while): wait for the answer as long as for the re-plan.
        sender.settimeout(limit)
        for trial in range(trials):
            before_ack, before_ok = accepted(), verified()
            lat = obstacle_lat()
            started = time.perf_counter()
            send({"op": "add", "obstacle": {"id": "bench", "lat": lat, "lon": HOME_LON, "half_size_m": 10}})
            on_vehicle_s = None
            if not _wait(_more(accepted, before_ack), limit):
                result.failed += 1
            else:
                on_vehicle_s = time.perf_counter() - started
                result.on_vehicle_s.append(on_vehicle_s)
                if _wait(_more(verified, before_ok), limit):
                    result.verified_s.append(time.perf_counter() - started)
            said = "failed" if on_vehicle_s is None else f"on vehicle {on_vehicle_s * 1000:.0f} ms"
            print(f"# seed {seed} trial {trial + 1}: {said}", file=sys.stderr, flush=True)  # progress of a long row
            before_ok = verified()
            send({"op": "remove", "id": "bench"})
            _wait(_more(verified, before_ok), limit)  # the detour taken back, untimed
    finally:
        sender.close()
        daemon.stop.request("benchmark over")
        thread.join(timeout=30)
        runner.stop()
    return result


def _stats(values: list[float]) -> str:
    if not values:
        return "-"
    return f"{statistics.median(values) * 1000:7.0f} / {max(values) * 1000:7.0f}"


def run_row(
    vehicle: str, items: int, loss: float, trials: int, timeout_s: float, *, jobs: int = 1, first_leg_m: float | None = None
) -> Trials:
    """``trials`` trials of one row, ``jobs`` at a time: each job its own process, vehicle, daemon,
    ports (chosen by the system) and loss seed (1, 2, ...), its share of the trials in turn; the
    results merged. The time of a lossy trial is the firmware's re-request waits, not CPU, so
    jobs in parallel measure the same thing (see docs/inflight.md)."""
    if jobs <= 1:
        return run_config(vehicle, items, loss, trials, timeout_s, first_leg_m=first_leg_m)
    shares = [trials // jobs + (1 if j < trials % jobs else 0) for j in range(jobs)]
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = [
            pool.submit(run_config, vehicle, items, loss, share, timeout_s, j + 1, first_leg_m)
            for j, share in enumerate(shares)
            if share
        ]
        parts = [future.result() for future in futures]
    return Trials(
        [t for p in parts for t in p.on_vehicle_s], [t for p in parts for t in p.verified_s], sum(p.failed for p in parts)
    )


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only inflight")
    parser.add_argument("--items", default="10,100,700")
    parser.add_argument("--loss", default="0,0.1")
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--quick", action="store_true", help="5 trials per configuration")
    parser.add_argument("--vehicle", default="copter")
    parser.add_argument("--timeout", type=float, default=0.05, help="step timeout, s")
    parser.add_argument("--jobs", type=int, default=1, help="trials at a time, each job its own process and seed")
    parser.add_argument("--first-leg", type=float, default=None, help="first leg, m (default: 30; 20 km with loss)")
    args = parser.parse_args(argv)
    trials = 5 if args.quick else args.trials
    print(f"# vehicle {args.vehicle}, {trials} trials each, {args.jobs} at a time")
    print("items | loss | ok | on vehicle ms (median / worst) | verified ms (median / worst) | load average (1/5/15 min) start - end")
    print("---|---|---|---|---|---")
    for items in (int(v) for v in args.items.split(",")):
        for loss in (float(v) for v in args.loss.split(",")):
            load = _load()
            got = run_row(args.vehicle, items, loss, trials, args.timeout, jobs=args.jobs, first_leg_m=args.first_leg)
            ok = len(got.on_vehicle_s)
            print(f"{items} | {loss:.0%} | {ok}/{trials} | {_stats(got.on_vehicle_s)} | {_stats(got.verified_s)} | {load} - {_load()}", flush=True)
    return 0
