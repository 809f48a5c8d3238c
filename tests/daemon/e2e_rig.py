"""Loopback UDP rig for the end-to-end tests: the mock autopilot with a ground-station port and
a companion port (like two telemetry radios), the daemon in a thread this rig owns and joins,
and MAVSDK (its C++ core through the ``mavsdk`` package) as the ground station.

The mock runs its firmware's own timers (ArduPilot re-requests an upload item after 1 s) and
routes between its ports as ArduPilot does, so the ground station hears the daemon's HEARTBEAT
and STATUSTEXT. With ``loss`` both of the mock's ports drop that fraction of the frames in each
direction: the daemon's link and the ground station's.

Waits are polls with bounded deadlines, never fixed sleeps.
"""

from __future__ import annotations

import json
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
from quicknav_mav.testing.autopilot_runner import AutopilotThread
from quicknav_mav.testing.faults import Faults, FaultyLink
from quicknav_mav.testing.mavsdk_peer import to_mavsdk

from .helpers import HOME_LAT, HOME_LON, OBSTACLES, settings

FAST = dict(
    poll_interval=0.3,
    full_poll_interval=0.9,
    idle=0.1,
    timeout=0.25,
    item_timeout=0.05,
    retries=6,
    reconnect_after=5.0,
)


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

    def start_daemon(self, *, signing: SigningConfig | None = None, **changes: Any) -> Daemon:
        def open_link() -> Link:
            return UdpLink.connect("127.0.0.1", self.companion_port)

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

    def rewritten_after_ground_station(self, daemon: Daemon) -> bool:
        """True once the vehicle's latest accepted upload is the daemon's, after the GCS's last,
        and the daemon has finished the check that made it.

        (A ground station that retries an upload whose final ACK it lost may overwrite a rewrite
        the daemon already made; the daemon then rewrites that upload again. The vehicle holds
        the daemon's upload before the daemon has read it back and counted it: a test that
        counted the daemon's uploads at that moment would count one too few.)
        """
        accepted = [peer.compid for _, peer, result in self.mock.completed if result == 0]
        landed = bool(accepted) and accepted[-1] == 191 and 190 in accepted
        # checks counts every check begun, outcomes every check ended (read after the landing)
        return landed and daemon.stats.checks == len(daemon.stats.outcomes)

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


@dataclass(frozen=True)
class ReceivedText:
    """A STATUSTEXT as MAVSDK received it."""

    system: int
    component: int
    severity: int
    text: str


class Gcs:
    """MAVSDK as the ground station, on the mock's ground-station port.

    It records every STATUSTEXT it receives, through MAVSDK's ``MavlinkDirect`` plugin, with the
    sender's ids (the daemon's come from component 191, routed by the autopilot).

    Args:
        port: the mock's ground-station port.
        attempts: upload attempts. On a lossy link ArduPilot's final MISSION_ACK is lost now and
            then, and ArduPilot cannot be asked for it again: MAVSDK then reports TIMEOUT, and a
            user presses Upload again. TIMEOUT, PROTOCOL_ERROR (PX4 busy with a download whose
            final ACK was lost) and DENIED after a first attempt are retried.
    """

    def __init__(self, port: int, *, timeout_s: float = 5.0, attempts: int = 1) -> None:
        from mavsdk import ComponentType, Configuration, Mavsdk
        from mavsdk.plugins.mavlink_direct import MavlinkDirect
        from mavsdk.plugins.mission_raw import MissionRaw

        self.attempts = attempts
        self.texts: list[ReceivedText] = []
        self._mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        self._mavsdk.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = self._mavsdk.first_autopilot(timeout_s)
        if system is None:
            raise AssertionError("MAVSDK found no autopilot")
        self.mission_raw = MissionRaw(system)
        self._direct = MavlinkDirect(system)
        self._direct.subscribe_message("STATUSTEXT", self._on_text)
        self._beating: set[int] = set()
        self._direct.subscribe_message("HEARTBEAT", lambda m, _u: self._beating.add(m.component_id))

    def heartbeat_components(self) -> set[int]:
        """The components of the vehicle's system that MAVSDK heard a HEARTBEAT from."""
        return set(self._beating)

    def _on_text(self, message: Any, _user_data: Any) -> None:
        fields = json.loads(message.fields_json)
        text = fields.get("text", "")
        self.texts.append(
            ReceivedText(message.system_id, message.component_id, int(fields.get("severity", 0)), text)
        )

    def texts_from(self, component: int) -> list[str]:
        return [t.text for t in list(self.texts) if t.component == component]

    def upload(self, mission: Mission, flavour: str) -> None:
        from mavsdk.plugins.mission_raw import MissionRawError

        items = to_mavsdk(_wire(mission, flavour))
        for attempt in range(1, self.attempts + 1):
            try:
                self.mission_raw.upload_mission(items)
                return
            except MissionRawError as exc:
                # TIMEOUT: a frame was lost. DENIED after a TIMEOUT: the lost frame was the final
                # ACK, the vehicle holds the mission, and the daemon is now transferring it
                # (ArduPilot denies a second party meanwhile); an operator tries again later.
                # PROTOCOL_ERROR: PX4 answered ERROR ("WPM: IGN MISSION_COUNT: Busy") because the
                # final ACK of this ground station's own download just before was lost, and it
                # waits for it up to 5 s; an operator presses Upload again a moment later. Which
                # frame the seeded loss drops depends on every frame sent before, so any change
                # in traffic may move the loss onto that ACK: the retry keeps the test about the
                # daemon, not about where the loss falls.
                name = exc.result.name
                retry = name in ("TIMEOUT", "PROTOCOL_ERROR") or (name == "DENIED" and attempt > 1)
                if not retry or attempt == self.attempts:
                    raise
                if name in ("DENIED", "PROTOCOL_ERROR"):
                    time.sleep(1.0)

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
def mavsdk_gcs(port: int, *, attempts: int = 1) -> Iterator[Gcs]:
    gcs = Gcs(port, attempts=attempts)
    try:
        yield gcs
    finally:
        gcs.close()
