"""Loopback UDP rig for the end-to-end tests: the mock autopilot with a ground-station port and
a companion port (like two telemetry radios), the daemon in a thread this rig owns and joins,
and MAVSDK (its C++ core through the ``mavsdk`` package) as the ground station.

Waits are polls with bounded deadlines, never fixed sleeps.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any

from quicknav_mav.daemon.lifecycle import StopRequest
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.mavlink.link import Link, RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.signing import SigningConfig
from quicknav_mav.mission.model import Mission
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_items import Timeouts
from quicknav_mav.testing.autopilot_runner import AutopilotThread
from quicknav_mav.testing.faults import Faults, FaultyLink

from .helpers import HOME_LAT, HOME_LON, OBSTACLES, settings

FAST = dict(poll_interval=0.3, idle=0.1, timeout=0.25, item_timeout=0.05, retries=6, reconnect_after=5.0)


def wait_for(condition: Callable[[], bool], timeout_s: float, what: str) -> float:
    """Poll ``condition`` until it holds; returns the seconds it took. Fails after ``timeout_s``."""
    start = time.monotonic()
    while not condition():
        if time.monotonic() - start > timeout_s:
            raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")
        time.sleep(0.01)
    return time.monotonic() - start


@dataclass
class E2ERig:
    mock: MockAutopilot
    gcs_port: int
    companion_port: int
    clock: RealClock
    daemons: list[tuple[Daemon, threading.Thread]] = field(default_factory=list)
    errors: list[BaseException] = field(default_factory=list)

    def start_daemon(
        self, *, loss: float = 0.0, signing: SigningConfig | None = None, **changes: Any
    ) -> Daemon:
        def open_link() -> Link:
            link: Link = UdpLink.connect("127.0.0.1", self.companion_port)
            if loss:
                faults = Faults(drop=loss)
                link = FaultyLink(link, self.clock, outbound=faults, inbound=faults, seed=7)
            return link

        daemon = Daemon(
            replace(settings(**FAST), connect=f"udpout:127.0.0.1:{self.companion_port}", **changes),
            OBSTACLES,
            open_link=open_link,
            clock=self.clock,
            signing=signing,
            stop=StopRequest(),
        )

        def run() -> None:
            try:
                daemon.run()
            except BaseException as exc:  # noqa: BLE001 - re-raised by the test through .errors
                self.errors.append(exc)

        thread = threading.Thread(target=run, name="daemon", daemon=True)
        thread.start()
        self.daemons.append((daemon, thread))
        return daemon

    def uploads_by_companion(self) -> int:
        return sum(1 for _, peer, result in self.mock.completed if peer.compid == 191 and result == 0)

    def stop_daemons(self) -> None:
        for daemon, _ in self.daemons:
            daemon.stop.request("test over")
        for _, thread in self.daemons:
            thread.join(timeout=10)
            assert not thread.is_alive(), "the daemon did not stop"
        self.daemons.clear()
        if self.errors:
            raise self.errors[0]


@contextmanager
def e2e_rig(
    flavour: str, *, loss: float = 0.0, mission: Mission | None = None, **mock_args: Any
) -> Iterator[E2ERig]:
    clock = RealClock()
    gcs = UdpLink.listen("127.0.0.1", 0)
    companion = UdpLink.listen("127.0.0.1", 0)
    links: list[Link] = [gcs, companion]
    if loss:
        links = [
            FaultyLink(link, clock, outbound=Faults(drop=loss), inbound=Faults(drop=loss), seed=index)
            for index, link in enumerate(links)
        ]
    # The firmware's own re-request timer (ArduPilot 1 s) scaled down like the daemon's timeouts,
    # so that a lost request costs a fraction of a second in these tests, not a whole attempt.
    mock_args.setdefault("timeouts", Timeouts(item_retry_s=0.2, upload_timeout_s=4.0))
    mock = MockAutopilot(links, clock, flavour=flavour, mission=mission, **mock_args)
    runner = AutopilotThread(mock).start()
    rig = E2ERig(mock, gcs.local_address[1], companion.local_address[1], clock)
    try:
        yield rig
    finally:
        try:
            rig.stop_daemons()
        finally:
            runner.stop()
            if runner.error is not None:
                raise runner.error


class Gcs:
    """MAVSDK as the ground station, on the mock's ground-station port."""

    def __init__(self, port: int, *, timeout_s: float = 5.0) -> None:
        from mavsdk import ComponentType, Configuration, Mavsdk
        from mavsdk.plugins.mission_raw import MissionRaw

        self._mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        self._mavsdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = self._mavsdk.first_autopilot(timeout_s)
        if system is None:
            raise AssertionError("MAVSDK found no autopilot")
        self.mission_raw = MissionRaw(system)

    def upload(self, mission: Mission, flavour: str) -> None:
        from mavsdk.plugins.mission_raw import MissionItem

        items = []
        wire = _wire(mission, flavour)
        for seq, w in enumerate(wire):
            items.append(
                MissionItem(
                    seq=seq, frame=w.frame, command=w.command, current=1 if seq == 0 else 0,
                    autocontinue=w.autocontinue, param1=w.param1, param2=w.param2, param3=w.param3,
                    param4=w.param4, x=w.x, y=w.y, z=w.z, mission_type=0,
                )
            )  # fmt: skip
        self.mission_raw.upload_mission(items)

    def download(self) -> list[Any]:
        return list(self.mission_raw.download_mission())

    def close(self) -> None:
        self._mavsdk.destroy()


def _wire(mission: Mission, flavour: str) -> tuple[Any, ...]:
    from quicknav_mav.mavlink.wire_items import Flavour, mission_to_wire
    from quicknav_mav.mission.model import Frame, MissionItem

    if flavour == "ardupilot" and mission.home is None:
        home = MissionItem(command=16, frame=Frame.GLOBAL, x=HOME_LAT, y=HOME_LON, z=584.0)
        mission = replace(mission, home=home)
    return mission_to_wire(mission, Flavour(flavour), target_system=1, target_component=1)


@contextmanager
def mavsdk_gcs(port: int) -> Iterator[Gcs]:
    gcs = Gcs(port)
    try:
        yield gcs
    finally:
        gcs.close()
