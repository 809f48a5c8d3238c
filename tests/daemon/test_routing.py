"""The daemon behind an autopilot that routes between its ports, as ArduPilot does.

What reaches the companion's port of a real ArduPilot when a ground station uploads on another
port: its HEARTBEAT (forwarded everywhere), but not its MISSION_COUNT and items (addressed to
the autopilot itself, which ``MAVLink_routing`` never forwards), and not the autopilot's requests
and final ACK (sent on the uploader's link only). So routing gives the daemon no "upload seen"
signal; it notices the upload by MISSION_CURRENT.total or by the periodic download.
"""

from __future__ import annotations

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.watcher import Reason
from quicknav_mav.mavlink.codec import MavCodec, mission_to_wire
from quicknav_mav.mavlink.link import Link
from quicknav_mav.mavlink.messages import (
    Heartbeat,
    MavAutopilot,
    Message,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    StatusText,
)
from quicknav_mav.mavlink.wire_items import Flavour

from .helpers import CLEAR, OTHER_CROSSING, fake_rig

GCS = (255, 190)


class Heard:
    """The daemon's link, recording every message that arrives on it."""

    def __init__(self, inner: Link) -> None:
        self.inner = inner
        self.messages: list[Message] = []
        self._codec = MavCodec(0, 0)

    @property
    def closed(self) -> bool:
        return self.inner.closed

    def send(self, data: bytes) -> None:
        self.inner.send(data)

    def recv(self, timeout_s: float) -> bytes:
        chunk = self.inner.recv(timeout_s)
        self.messages.extend(self._codec.feed(chunk))
        return chunk

    def close(self) -> None:
        self.inner.close()

    def from_gcs(self) -> list[Message]:
        return [m for m in self.messages if (m.src_system, m.src_component) == GCS]


class ScriptedGcs:
    """A ground station on the mock's first port that uploads a mission, answering requests."""

    def __init__(self, rig, flavour: Flavour) -> None:
        self.rig = rig
        self.codec = MavCodec(*GCS)
        self.wire: tuple[MissionItemInt, ...] = ()
        self.flavour = flavour
        self.texts: list[StatusText] = []
        self.heartbeats: list[Heartbeat] = []
        rig.gcs.set_receiver(self._receive)

    def _receive(self, data: bytes) -> None:
        for message in self.codec.feed(data):
            if isinstance(message, StatusText):
                self.texts.append(message)
            elif isinstance(message, Heartbeat):
                self.heartbeats.append(message)
            elif isinstance(message, MissionRequest) and message.seq < len(self.wire):
                self.rig.gcs.send(self.codec.encode(self.wire[message.seq]))

    def upload(self, mission) -> None:
        self.rig.gcs.send(
            self.codec.encode(Heartbeat(type=6, autopilot=MavAutopilot.INVALID, system_status=4))
        )
        self.wire = mission_to_wire(mission, self.flavour, target_system=1, target_component=1)
        self.rig.gcs.send(
            self.codec.encode(MissionCount(target_system=1, target_component=1, count=len(self.wire)))
        )


def test_behind_a_routing_ardupilot_the_ground_station_upload_is_not_seen_but_noticed() -> None:
    with fake_rig("ardupilot", mission=CLEAR) as rig:
        heard = Heard(rig.companion_links[0])
        rig.companion_links[0] = heard
        gcs = ScriptedGcs(rig, Flavour.ARDUPILOT)
        daemon = rig.daemon(poll_interval=60.0)  # no poll: only what the link shows
        rig.at_time(2.0, lambda: gcs.upload(OTHER_CROSSING))
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
        assert rig.mock.completed[0][1].compid == 190  # the ground station's upload went through
        from_gcs = heard.from_gcs()
        assert any(isinstance(m, Heartbeat) for m in from_gcs)  # routed: broadcast
        assert not [m for m in from_gcs if not isinstance(m, Heartbeat)]  # its upload: not routed
        assert Reason.UPLOAD_SEEN not in _reasons(daemon)
        assert Reason.TOTAL_CHANGED in _reasons(daemon)  # MISSION_CURRENT.total: 2 -> 3 items
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        # The ground station hears the daemon, as it would through a real vehicle.
        assert [t.text for t in gcs.texts if t.src_component == 191][0].startswith("QuickNav: ")
        assert any(h.src_component == 191 for h in gcs.heartbeats)


def test_without_routing_the_ground_station_hears_nothing_from_the_daemon() -> None:
    with fake_rig("ardupilot", mission=CLEAR, routing=False) as rig:
        gcs = ScriptedGcs(rig, Flavour.ARDUPILOT)
        daemon = rig.daemon(poll_interval=60.0)
        rig.at_time(2.0, lambda: gcs.upload(OTHER_CROSSING))
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
        assert daemon.stats.count(Outcome.UPLOADED) == 1 and daemon.stats.texts
        assert not [t for t in gcs.texts if t.src_component == 191]
        assert not [h for h in gcs.heartbeats if h.src_component == 191]


def _reasons(daemon) -> set[Reason]:
    return {reason for report in daemon.stats.outcomes for reason in report.reasons}
