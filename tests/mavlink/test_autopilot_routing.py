"""The mock autopilot as a flight controller with several ports: routing, arming, MAVLink 1
ports and signing per port, on memory links and a fake clock (deterministic, no sleeps)."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import MissionResultError, UploadRejected
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.messages import (
    Heartbeat,
    MavAutopilot,
    Message,
    MissionCount,
    MissionRequestList,
    MissionResult,
    OtherMessage,
    StatusText,
)
from quicknav_mav.mavlink.signing import LinkSigning, SigningConfig, SigningKey
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.mission.model import Mission, MissionType
from quicknav_mav.testing.autopilot_routing import Router
from quicknav_mav.testing.reliability import make_mission

from .conftest import LinkRig
from .test_autopilot_links import Ground

GCS, COMPANION = (255, 190), (1, 191)
MAV_MODE_FLAG_SAFETY_ARMED = 128
NOW = 1_750_000_000.0


class Recorder:
    """A packet tap that keeps what we sent."""

    def __init__(self) -> None:
        self.frames: list[bytes] = []

    def record(self, frame: bytes, *, outgoing: bool) -> None:
        if outgoing:
            self.frames.append(frame)

    def messages(self) -> list[Message]:
        codec = MavCodec(0, 0)
        return [m for frame in self.frames for m in codec.feed(frame)]


def companion_heartbeat() -> Heartbeat:
    return Heartbeat(type=18, autopilot=MavAutopilot.INVALID, system_status=4)


def heard(ground: Ground, wait_s: float = 2.5) -> list[Message]:
    """Everything ``ground`` receives within ``wait_s`` of fake time."""
    try:
        ground.expect(lambda m: False, wait_s)
    except AssertionError:
        pass
    return ground.seen


def from_(messages: list[Message], ids: tuple[int, int]) -> list[Message]:
    return [m for m in messages if (m.src_system, m.src_component) == ids]


@pytest.fixture
def two_ports(memory_rig: LinkRig) -> tuple[LinkRig, Ground, Ground]:
    companion_link = memory_rig.add_port()
    return (
        memory_rig,
        Ground(memory_rig, memory_rig.ground, *GCS),
        Ground(memory_rig, companion_link, *COMPANION),
    )


def test_the_ground_station_hears_the_companion_heartbeat_and_statustext(two_ports) -> None:
    rig, gcs, companion = two_ports
    ap = rig.autopilot(flavour="ardupilot")
    gcs.send(Heartbeat(type=6, autopilot=MavAutopilot.INVALID, system_status=4))  # the route back to it
    companion.send(companion_heartbeat())
    companion.send(StatusText(severity=6, text="QuickNav: 2 avoidance points, +7 m"))
    got = from_(heard(gcs), COMPANION)
    assert any(isinstance(m, Heartbeat) and m.type == 18 for m in got)
    assert [m.text for m in got if isinstance(m, StatusText)] == ["QuickNav: 2 avoidance points, +7 m"]
    # ... and the companion hears the ground station's HEARTBEAT, never its own traffic back.
    back = heard(companion)
    assert any(isinstance(m, Heartbeat) for m in from_(back, GCS))
    assert from_(back, COMPANION) == []
    assert ap.router is not None and ap.router.forwarded >= 3


def test_messages_for_the_autopilot_itself_are_not_forwarded(two_ports) -> None:
    rig, gcs, companion = two_ports
    rig.autopilot(flavour="ardupilot", mission=make_mission(3))
    companion.send(companion_heartbeat())
    gcs.send(MissionRequestList(target_system=1, target_component=1))  # a download by the GCS
    gcs.send(MissionCount(target_system=1, target_component=1, count=2))  # and an upload
    got = from_(heard(companion), GCS)
    assert not [m for m in got if isinstance(m, MissionRequestList | MissionCount)]
    # The autopilot's answers go only to the link the request came on.
    answers = [m for m in heard(companion) if isinstance(m, MissionCount) and m.src_component == 1]
    assert answers == []


def test_a_message_for_the_companion_goes_to_its_port_only(two_ports, memory_rig: LinkRig) -> None:
    rig, gcs, companion = two_ports
    third_link = rig.add_port()
    third = Ground(rig, third_link, 255, 191)
    rig.autopilot(flavour="px4")
    companion.send(companion_heartbeat())
    third.send(Heartbeat(type=6, autopilot=MavAutopilot.INVALID, system_status=4))
    heard(gcs, 1.5)
    for_companion = OtherMessage(
        name="COMMAND_LONG",
        fields=tuple({"target_system": 1, "target_component": 191, "command": 31000, "confirmation": 0,
                      **{f"param{i}": 0.0 for i in range(1, 8)}}.items()),
    )  # fmt: skip
    gcs.send(for_companion)
    assert [m for m in from_(heard(companion), GCS) if getattr(m, "command", None) == 31000]
    assert not [m for m in from_(heard(third), GCS) if getattr(m, "command", None) == 31000]


def test_routing_can_be_turned_off(two_ports) -> None:
    rig, gcs, companion = two_ports
    ap = rig.autopilot(flavour="ardupilot", routing=False)
    gcs.send(Heartbeat(type=6, autopilot=MavAutopilot.INVALID, system_status=4))
    companion.send(companion_heartbeat())
    companion.send(StatusText(severity=6, text="QuickNav: hello"))
    assert from_(heard(gcs), COMPANION) == []
    assert ap.router is None


def test_router_rules_as_ardupilot() -> None:
    router = Router(1, 1, ports=3)
    gcs_beat = Heartbeat(type=6, autopilot=0, system_status=4, src_system=255, src_component=190)
    assert router.forward_to(0, gcs_beat) == [1, 2]  # heartbeats go everywhere else
    companion = Heartbeat(type=18, autopilot=0, system_status=4, src_system=1, src_component=191)
    assert router.forward_to(1, companion) == [0, 2]
    text = StatusText(severity=6, text="x", src_system=1, src_component=191)
    assert router.forward_to(1, text) == [0]  # a broadcast: to the ports with a known route
    to_gcs = MissionCount(target_system=255, target_component=190, count=0, src_system=1, src_component=191)
    assert router.forward_to(1, to_gcs) == [0]
    to_us = MissionCount(target_system=1, target_component=1, count=0, src_system=255, src_component=190)
    assert router.forward_to(0, to_us) == []
    to_our_components = MissionCount(
        target_system=1, target_component=0, count=0, src_system=255, src_component=190
    )
    assert router.forward_to(0, to_our_components) == [1]  # to every port where a component of ours lives
    radio = OtherMessage(name="RADIO_STATUS", fields=(), src_system=51, src_component=68)
    assert router.forward_to(2, radio) == []
    echo = StatusText(severity=6, text="x", src_system=1, src_component=1)
    assert router.forward_to(0, echo) == []


def test_armed_is_in_the_heartbeat_until_disarmed(memory_rig: LinkRig) -> None:
    ap = memory_rig.autopilot(flavour="px4", armed=True)
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(Heartbeat(type=6, autopilot=MavAutopilot.INVALID, system_status=4))
    beat = gcs.expect(lambda m: isinstance(m, Heartbeat) and m.src_component == 1)
    assert isinstance(beat, Heartbeat) and beat.base_mode & MAV_MODE_FLAG_SAFETY_ARMED
    assert ap.armed
    ap.disarm()
    beat = gcs.expect(lambda m: isinstance(m, Heartbeat) and not m.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
    assert not ap.armed
    ap.arm()
    assert gcs.expect(lambda m: isinstance(m, Heartbeat) and bool(m.base_mode & MAV_MODE_FLAG_SAFETY_ARMED))


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_the_client_answers_a_mavlink1_autopilot_in_mavlink1(memory_rig: LinkRig, flavour: str) -> None:
    ap = memory_rig.autopilot(flavour=flavour, mavlink1=True)
    client = MissionClient(memory_rig.ground, memory_rig.clock)  # no version forced
    mission = make_mission(6)
    report = client.upload(mission)
    assert report.verified and report.flavour is Flavour(flavour)
    assert client.connection.mavlink1
    assert client.heartbeat is not None and client.heartbeat.mavlink_version == 1
    assert [peer.compid for peer in ap.ports.mavlink1_peers] == [190]
    assert len(ap.mission().items) == len(mission.items)


def test_over_mavlink1_fence_transfers_are_refused_before_anything_is_sent(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(flavour="ardupilot", mavlink1=True)
    sent = Recorder()
    client = MissionClient(memory_rig.ground, memory_rig.clock, tap=sent)
    fence = Mission(items=(), mission_type=MissionType.FENCE)
    with pytest.raises(MissionResultError) as download:
        client.download(MissionType.FENCE)
    with pytest.raises(UploadRejected) as upload:
        client.upload(fence)
    for caught in (download.value, upload.value):
        assert caught.result == MissionResult.UNSUPPORTED
        assert "speaks MAVLink 1" in str(caught) and "Need mavlink2 for item transfer" in str(caught)
    assert {type(m).__name__ for m in sent.messages()} == {"Heartbeat"}  # nothing but our HEARTBEAT


def test_mavlink2_can_be_forced_against_a_mavlink1_autopilot(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(flavour="px4", mavlink1=True)
    client = MissionClient(memory_rig.ground, memory_rig.clock, mavlink1=False)
    assert len(client.download().items) == 0
    assert not client.connection.mavlink1


def test_each_port_signs_with_its_own_link_id(two_ports) -> None:
    rig, gcs, companion = two_ports
    key = SigningKey.from_passphrase("fleet")
    ap = rig.autopilot(
        flavour="px4",
        signing=SigningConfig(key=key, link_id=4, require_signing=True),
        unix_time_s=lambda: NOW,
    )
    assert [state.config.link_id for state in ap.signing] == [4, 5]
    signed = MissionClient(
        rig.ground, rig.clock, signing=LinkSigning(SigningConfig(key=key, link_id=9), unix_time_s=NOW)
    )
    assert signed.download().items == ()
    assert ap.signing[0].counters.good > 0 and ap.signing[0].counters.rejected == 0
    companion.send(MissionRequestList(target_system=1, target_component=1))  # unsigned: dropped
    assert not [m for m in heard(companion) if isinstance(m, MissionCount)]
    assert ap.signing[1].counters.rejected >= 1
