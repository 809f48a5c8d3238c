"""Fly the in-flight cases: on a fake clock (memory links, deterministic, no sleeps) or over
loopback UDP on real time with the mock sped up and, optionally, frames lost on the companion's
link both ways.

Every run returns what the checks need: the mock (track, reached items, stored list), the daemon
(outcomes, STATUSTEXTs), when the obstacle appeared and where. Waits are bounded polls.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from quicknav_mav.daemon.feed_socket import FeedSocket
from quicknav_mav.daemon.lifecycle import StopRequest
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.mavlink.link import FakeClock, Link, RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mission.model import Mission
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_flight import FlightSettings
from quicknav_mav.testing.autopilot_runner import AutopilotThread
from quicknav_mav.testing.faults import Faults, FaultyLink

from ..daemon.helpers import at as at_point
from ..daemon.helpers import fake_rig, settings
from .flying import (
    CASES,
    CLEARANCE_M,
    HALF_M,
    SPEED_M_S,
    WAYPOINTS,
    add_obstacle,
    mission,
    near,
    reached_waypoints,
    vehicle_at,
    without_home,
)

FLIGHT_FAKE = FlightSettings(speed_m_s=SPEED_M_S, climb_m_s=5.0)
LOSSY_FIRST_LEG_M_S = 4.0
"""How fast the vehicle flies its first leg (until the DO_CHANGE_SPEED to 20 m/s) in the lossy
cases: an upload's worst case at the default risk over a link losing 10 % of its frames is about
15 s (the list) to 30 s (the vehicle turned by DO_SET_MISSION_CURRENT after a lost final ACK and
the read-back) on ArduPilot (``daemon.inflight_bound``), and the scenes must leave that much
warning: from the trigger to the target (a) 140 m, to the new zone (b) 136 m."""
UDP_DAEMON = dict(
    poll_interval=5.0, idle=0.1, timeout=0.25, item_timeout=0.05, retries=8, reconnect_after=5.0,
    # Straight legs: reading the vehicle's parameters over the lossy link would hold the daemon's
    # first check up; the flight model in flight is tested on the fake clock (test_flight_model).
    flight_model="off",
)


@dataclass
class FlightRun:
    """What one flown case left behind."""

    mock: MockAutopilot
    daemon: Daemon
    fired_at: float | None = None
    centre: tuple[float, float] | None = None
    answers: list[dict[str, Any]] = field(default_factory=list)
    lossy: FaultyLink | None = None
    dropped_at_fire: int = 0

    def dropped(self) -> int:
        lossy = self.lossy
        return 0 if lossy is None else lossy.outbound.dropped + lossy.inbound.dropped

    @property
    def lost_frames(self) -> int:
        """Frames the lossy link dropped from the obstacle's appearance on."""
        return self.dropped() - self.dropped_at_fire

    @property
    def texts(self) -> list[str]:
        return [t.text for t in self.daemon.stats.texts]

    @property
    def companion_uploads(self) -> int:
        return sum(1 for _, peer, result in self.mock.completed if peer.compid == 191 and result == 0)


def flavour_of(vehicle: str) -> str:
    return "px4" if vehicle.startswith("px4") else "ardupilot"


def mission_for(vehicle: str) -> Mission:
    return without_home(mission()) if flavour_of(vehicle) == "px4" else mission()


def _done(mock: MockAutopilot) -> bool:
    """The vehicle reached the last original waypoint (0, 200), or landed."""
    flight = mock.flight
    assert flight is not None
    if flight.sim_s > 5 and not flight.armed:
        return True
    return reached_waypoints(mock)[-1:] == [WAYPOINTS[-1]]


def fly_fake(
    vehicle: str,
    case: str,
    *,
    at: Callable[[Any], None] | None = None,
    vehicle_mission: Mission | None = None,
    loss: float = 0.0,
    seed: int = 1,
    record: Callable[[dict[str, object]], None] | None = None,
    speed_m_s: float = SPEED_M_S,
    wrap: Callable[[Link, FakeClock], Link] | None = None,
    **changes: Any,
) -> FlightRun:
    """One case on the fake clock; ``at(rig)`` runs when the trigger fires instead of the
    obstacle (for the tests that do something else at that moment). ``loss``: that share of
    the frames on the companion's link is dropped, both ways, the whole flight long (the
    re-upload included); ``wrap`` puts a link of the test's own around the companion's. ``record`` takes the flight record's lines (stamped with the rig's
    wall time)."""
    chosen = CASES[case]
    flight = replace(FLIGHT_FAKE, fly=True, speed_m_s=speed_m_s)
    with fake_rig(
        flavour_of(vehicle), vehicle_mission or mission_for(vehicle), vehicle=vehicle, flight=flight
    ) as rig:
        lossy: FaultyLink | None = None
        if loss:
            drop = Faults(drop=loss)
            lossy = FaultyLink(rig.companion_links[0], rig.clock, outbound=drop, inbound=drop, seed=seed)
            rig.companion_links[0] = lossy
        if wrap is not None:  # a fault of the test's own on the companion's link
            rig.companion_links[0] = wrap(rig.companion_links[0], rig.clock)
        options = {"in_flight": True, "clearance": CLEARANCE_M, "poll_interval": 5.0, **changes}
        daemon = rig.daemon(ObstacleSet(), **options)
        if record is not None:
            keep = record
            daemon.record = lambda event: keep({"t": round(daemon.wall_time(), 3), **event})
        run = FlightRun(rig.mock, daemon, lossy=lossy)

        def watch() -> None:
            if run.fired_at is None and near(rig.mock, *chosen.trigger):
                run.fired_at = rig.clock.monotonic()
                run.dropped_at_fire = run.dropped()
                if at is not None:
                    at(rig)
                else:
                    run.centre = chosen.obstacle or vehicle_at(rig.mock)
                    assert daemon.feed is not None
                    daemon.feed.apply(add_obstacle(*run.centre), rig.clock.monotonic())
            if _done(rig.mock):
                rig.stop.request("the vehicle is done")
                return
            rig.clock.call_later(0.05, watch)

        rig.clock.call_later(0.05, watch)
        rig.clock.call_later(300, lambda: rig.stop.request("timeout"))
        daemon.run()
        return run


def fly_udp(
    vehicle: str,
    case: str,
    *,
    loss: float = 0.0,
    speedup: float = 5.0,
    seed: int = 1,
    record: Callable[[dict[str, object]], None] | None = None,
    speed_m_s: float = SPEED_M_S,
    wrap: Callable[[Link, Any], Link] | None = None,
    **changes: Any,
) -> FlightRun:
    """One case over loopback UDP on real time (see the module docstring); ``record`` takes the
    daemon's flight record lines (``--flight-record``); ``speed_m_s``: the speed (simulated)
    until the mission's DO_CHANGE_SPEED, on the first leg; ``wrap`` puts a link of the test's
    own around the daemon's socket."""
    chosen = CASES[case]
    clock = RealClock()
    companion_udp = UdpLink.listen("127.0.0.1", 0)
    companion: Link = companion_udp
    if loss:
        companion = FaultyLink(
            companion_udp, clock, outbound=Faults(drop=loss), inbound=Faults(drop=loss), seed=seed
        )
    flight = FlightSettings(speed_m_s=speed_m_s, climb_m_s=5.0, speedup=speedup)
    mock = MockAutopilot([companion], clock, vehicle=vehicle, mission=mission_for(vehicle), flight=flight)
    feed = FeedSocket("udp:127.0.0.1:0")
    feed_address = feed.address
    assert isinstance(feed_address, tuple)
    port = companion_udp.local_address[1]
    daemon = Daemon(
        replace(
            settings(**UDP_DAEMON),
            connect=f"udpout:127.0.0.1:{port}",
            in_flight=True,
            clearance=CLEARANCE_M,
            **changes,
        ),
        ObstacleSet(),
        open_link=lambda: _wrapped(UdpLink.connect("127.0.0.1", port), clock, wrap),
        clock=clock,
        stop=StopRequest(),
        feed=feed,
        record=record,
    )
    errors: list[BaseException] = []

    def serve() -> None:
        try:
            daemon.run()
        except BaseException as exc:  # noqa: BLE001 - re-raised below
            errors.append(exc)

    runner = AutopilotThread(mock).start()
    thread = threading.Thread(target=serve, name="daemon", daemon=True)
    thread.start()
    run = FlightRun(mock, daemon, lossy=companion if isinstance(companion, FaultyLink) else None)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.settimeout(2.0)
    try:
        _wait(
            lambda: daemon.vehicle is not None and daemon.stats.checks >= 1,
            15.0,
            "the daemon to read the vehicle",
        )
        flying = mock.flight
        assert flying is not None

        def take_off() -> None:
            flying.arm(True)
            flying.start_mission()

        runner.call(take_off)
        deadline = time.monotonic() + 180.0
        while not _done(mock):
            assert time.monotonic() < deadline, "the flight did not end within 180 s"
            if run.fired_at is None and near(mock, *chosen.trigger) and _ready(daemon, clock.monotonic()):
                run.fired_at = clock.monotonic()
                run.dropped_at_fire = run.dropped()
                run.centre = chosen.obstacle or vehicle_at(mock)
                lat, lon = at_point(*run.centre)
                obstacle = {"id": "crane-1", "lat": lat, "lon": lon, "half_size_m": HALF_M}
                message = {"op": "add", "obstacle": obstacle}
                sender.sendto(json.dumps(message).encode(), feed_address)
                run.answers.append(json.loads(sender.recv(65536)))
            time.sleep(0.005)
    finally:
        sender.close()
        daemon.stop.request("test over")
        thread.join(timeout=15)
        runner.stop()
    assert not thread.is_alive(), "the daemon did not stop"
    if errors:
        raise errors[0]
    if runner.error is not None:
        raise runner.error
    return run


def _wrapped(link: Link, clock: Any, wrap: Callable[[Link, Any], Link] | None) -> Link:
    return link if wrap is None else wrap(link, clock)


def _ready(daemon: Daemon, now: float) -> bool:
    """The daemon knows the vehicle flies its mission, and where it is (the case's premise:
    over a lossy link the HEARTBEAT that armed it may come a second late)."""
    vehicle = daemon.vehicle
    return vehicle is not None and vehicle.flying_mission and vehicle.fresh(now, 1.0)


def _wait(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out after {timeout_s:g} s waiting for {what}"
        time.sleep(0.01)
