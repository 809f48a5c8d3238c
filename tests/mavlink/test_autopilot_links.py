"""MockAutopilot over real MAVLink bytes: what it streams, what it answers, on which link."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from quicknav_mav.errors import LinkTimeout
from quicknav_mav.mavlink.connection import MavConnection
from quicknav_mav.mavlink.link import Link
from quicknav_mav.mavlink.messages import (
    AutopilotVersion,
    CommandAck,
    CommandLong,
    Heartbeat,
    Message,
    MissionAck,
    MissionCount,
    MissionCurrent,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    OtherMessage,
    StatusText,
)
from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.testing.autopilot import wire_item_of

from .conftest import LinkRig


class Ground:
    """A scripted ground station: send messages, wait for the one that matches."""

    def __init__(self, rig: LinkRig, link: Link, sysid: int = 255, compid: int = 190) -> None:
        self.conn = MavConnection(link, rig.clock, source_system=sysid, source_component=compid)
        self.clock = rig.clock
        self.seen: list[Message] = []
        self.wait_s = rig.timeouts(fake=5.0, udp=2.0)

    def send(self, message: Message) -> None:
        self.conn.send(message)

    def expect(self, match: Callable[[Message], bool], wait_s: float | None = None) -> Message:
        deadline = self.clock.monotonic() + (self.wait_s if wait_s is None else wait_s)
        while True:
            remaining = deadline - self.clock.monotonic()
            if remaining <= 0:
                raise AssertionError("no matching message in time")
            try:
                batch = self.conn.recv(remaining)
            except LinkTimeout:
                raise AssertionError("no matching message in time") from None
            for message in batch:
                self.seen.append(message)
                if match(message):
                    return message

    def upload(self, items: list[MissionItemInt], mission_type: int = 0) -> MissionAck:
        self.send(
            MissionCount(target_system=1, target_component=1, count=len(items), mission_type=mission_type)
        )
        while True:
            got = self.expect(lambda m: isinstance(m, MissionRequest | MissionAck))
            if isinstance(got, MissionAck):
                return got
            assert isinstance(got, MissionRequest)
            self.send(items[got.seq])


def item(seq: int, **changes: object) -> MissionItemInt:
    fields: dict[str, object] = dict(
        target_system=1, target_component=1, seq=seq, frame=6, command=16, current=int(seq == 0),
        x=473977420 + seq, y=85455940, z=10.0 + seq,
    )  # fmt: skip
    fields.update(changes)
    return MissionItemInt(**fields)  # type: ignore[arg-type]


def is_a(kind: type) -> Callable[[Message], bool]:
    return lambda m: isinstance(m, kind)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_streams_heartbeat_and_mission_current(link_pair: LinkRig, flavour: str) -> None:
    """HEARTBEAT always; MISSION_CURRENT unasked only where the firmware streams it (PX4 1 Hz;
    the ArduPilot default vehicle is a Copter, whose SRn_EXT_STAT default is 0)."""
    ap = link_pair.autopilot(flavour=flavour, vehicle="copter" if flavour == "ardupilot" else "px4-mc")
    gcs = Ground(link_pair, link_pair.ground)
    gcs.send(Heartbeat(type=6, autopilot=8))
    beat = gcs.expect(is_a(Heartbeat))
    assert isinstance(beat, Heartbeat)
    assert (beat.src_system, beat.src_component, beat.type) == (1, 1, 2)
    assert beat.autopilot == (3 if flavour == "ardupilot" else 12)
    if flavour == "ardupilot":
        gcs.expect(is_a(Heartbeat))
        gcs.expect(is_a(Heartbeat))  # two more seconds, and still no MISSION_CURRENT
        assert not any(isinstance(m, MissionCurrent) for m in gcs.seen)
        assert ap.streams.intervals_ms == [0]
    else:
        current = gcs.expect(is_a(MissionCurrent))
        assert isinstance(current, MissionCurrent)
        assert current.total == 0xFFFF and current.mission_state == 0  # PX4 fills no state
    gcs.send(MissionRequestList(target_system=1, target_component=1))
    gcs.expect(is_a(MissionCount))
    assert [(p.sysid, p.compid) for p in ap.peers] == [(255, 190)]


@pytest.mark.parametrize(("vehicle", "streams"), [("plane", True), ("rover", True), ("copter", False)])
def test_mission_current_unasked_follows_the_vehicles_default(
    link_pair: LinkRig, vehicle: str, streams: bool
) -> None:
    link_pair.autopilot(vehicle=vehicle)
    gcs = Ground(link_pair, link_pair.ground)
    gcs.send(Heartbeat(type=6, autopilot=8))
    beat = gcs.expect(is_a(Heartbeat))
    assert isinstance(beat, Heartbeat) and beat.type == {"plane": 1, "rover": 10, "copter": 2}[vehicle]
    if streams:
        current = gcs.expect(is_a(MissionCurrent))
        assert isinstance(current, MissionCurrent)
        assert (current.total, current.mission_state) == (0, 1)  # ArduPilot: no mission
    else:
        gcs.expect(is_a(Heartbeat))
        gcs.expect(is_a(Heartbeat))
        assert not any(isinstance(m, MissionCurrent) for m in gcs.seen)


def test_set_message_interval_starts_mission_current_on_that_port_only(link_pair: LinkRig) -> None:
    companion_link = link_pair.add_port()
    ap = link_pair.autopilot(vehicle="copter")
    gcs = Ground(link_pair, link_pair.ground)
    companion = Ground(link_pair, companion_link, sysid=1, compid=191)
    companion.send(
        CommandLong(command=511, params=(42.0, 200_000.0, 0, 0, 0, 0, 0), target_system=1, target_component=1)
    )
    ack = companion.expect(is_a(CommandAck))
    assert isinstance(ack, CommandAck) and (ack.command, ack.result) == (511, 0)
    companion.expect(is_a(MissionCurrent))
    companion.expect(is_a(MissionCurrent))
    assert ap.streams.intervals_ms == [0, 200]  # GCS_MAVLINK::set_message_interval, per channel
    gcs.send(Heartbeat(type=6, autopilot=8))
    gcs.expect(is_a(Heartbeat))
    assert not any(isinstance(m, MissionCurrent) for m in gcs.seen)
    companion.send(
        CommandLong(command=511, params=(42.0, -1.0, 0, 0, 0, 0, 0), target_system=1, target_component=1)
    )
    companion.expect(is_a(CommandAck))
    assert ap.streams.intervals_ms == [0, 0]  # -1 stops it


def test_request_data_stream_sets_the_extended_status_rate(link_pair: LinkRig) -> None:
    ap = link_pair.autopilot(vehicle="copter")
    gcs = Ground(link_pair, link_pair.ground)
    gcs.send(OtherMessage(name="REQUEST_DATA_STREAM", fields=(
        ("target_system", 1), ("target_component", 1), ("req_stream_id", 2), ("req_message_rate", 4),
        ("start_stop", 1),
    )))  # fmt: skip
    gcs.expect(is_a(MissionCurrent))
    assert ap.streams.intervals_ms == [250]


def test_px4_has_no_mission_current_interval_to_set(link_pair: LinkRig) -> None:
    ap = link_pair.autopilot(flavour="px4")
    gcs = Ground(link_pair, link_pair.ground)
    gcs.send(
        CommandLong(command=511, params=(42.0, 200_000.0, 0, 0, 0, 0, 0), target_system=1, target_component=1)
    )
    ack = gcs.expect(is_a(CommandAck))
    assert isinstance(ack, CommandAck) and ack.result == 4  # MAV_RESULT_FAILED: no such stream
    assert ap.streams.intervals_ms == [1000]


def test_answers_autopilot_version_with_mission_int(link_pair: LinkRig) -> None:
    link_pair.autopilot()
    gcs = Ground(link_pair, link_pair.ground)
    gcs.send(CommandLong(target_system=1, target_component=1, command=512, params=(148.0, 0, 0, 0, 0, 0, 0)))
    ack = gcs.expect(is_a(CommandAck))
    assert isinstance(ack, CommandAck) and (ack.command, ack.result) == (512, 0)
    version = gcs.expect(is_a(AutopilotVersion))
    assert isinstance(version, AutopilotVersion) and version.capabilities & 4  # MISSION_INT
    gcs.send(CommandLong(target_system=1, target_component=1, command=520, params=(1.0, 0, 0, 0, 0, 0, 0)))
    assert isinstance(gcs.expect(is_a(AutopilotVersion)), AutopilotVersion)
    gcs.send(CommandLong(target_system=1, target_component=1, command=400))  # ARM: not ours
    ack = gcs.expect(lambda m: isinstance(m, CommandAck) and m.command == 400)
    assert isinstance(ack, CommandAck) and ack.result == 3  # UNSUPPORTED


def test_px4_mission_current_carries_the_plan_id(memory_rig: LinkRig) -> None:
    ap = memory_rig.autopilot(flavour="px4")
    gcs = Ground(memory_rig, memory_rig.ground)
    ack = gcs.upload([item(i) for i in range(5)])
    assert ack.result == 0 and ack.opaque_id == ap.opaque_id() != 0
    current = gcs.expect(lambda m: isinstance(m, MissionCurrent) and m.total == 5)
    assert isinstance(current, MissionCurrent) and current.mission_id == ack.opaque_id


def test_ignores_messages_for_other_systems(memory_rig: LinkRig) -> None:
    ap = memory_rig.autopilot()
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(MissionRequestList(target_system=7, target_component=1))
    gcs.send(MissionCount(target_system=1, target_component=50, count=3))
    with pytest.raises(AssertionError):
        gcs.expect(is_a(MissionCount | MissionRequest), wait_s=1.5)
    assert not ap.busy()


def test_final_ack_goes_only_to_the_uploading_link(link_pair: LinkRig) -> None:
    companion_link = link_pair.add_port()
    link_pair.autopilot(flavour="ardupilot")
    gcs = Ground(link_pair, link_pair.ground)
    companion = Ground(link_pair, companion_link, sysid=1, compid=191)
    companion.send(Heartbeat(type=18, autopilot=8))
    companion.expect(is_a(Heartbeat))
    ack = gcs.upload([item(i) for i in range(4)])
    assert ack.result == 0
    assert any(isinstance(m, StatusText) and m.text == "Flight plan received" for m in gcs.seen)
    companion.expect(is_a(Heartbeat))  # the companion keeps hearing the vehicle...
    companion.expect(is_a(Heartbeat))
    assert not any(isinstance(m, MissionAck | StatusText) for m in companion.seen)  # ...not the ACK


def test_serves_two_peers_at_once(link_pair: LinkRig) -> None:
    companion_link = link_pair.add_port()
    ap = link_pair.autopilot(flavour="px4")
    ap.load(Mission(items=tuple(MissionItem(command=16, x=47.0 + i / 100, y=8.5, z=10.0) for i in range(6))))
    gcs = Ground(link_pair, link_pair.ground)
    companion = Ground(link_pair, companion_link, sysid=1, compid=191)
    for peer in (gcs, companion):
        peer.send(MissionRequestList(target_system=1, target_component=1))
    for peer in (gcs, companion):
        count = peer.expect(is_a(MissionCount))
        assert isinstance(count, MissionCount) and count.count == 6
    # Interleaved downloads: each link's transfer is its own.
    got: dict[int, list[MissionItemInt]] = {0: [], 1: []}
    for seq in range(6):
        for index, peer in enumerate((gcs, companion)):
            peer.send(MissionRequest(target_system=1, target_component=1, seq=seq))
            answer = peer.expect(is_a(MissionItemInt))
            assert isinstance(answer, MissionItemInt) and answer.seq == seq
            got[index].append(answer)
    assert [wire_item_of(m) for m in got[0]] == [wire_item_of(m) for m in got[1]] == list(ap.items())


def test_legacy_request_gets_a_float_mission_item(memory_rig: LinkRig) -> None:
    ap = memory_rig.autopilot(flavour="ardupilot")
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.upload([item(i) for i in range(3)])
    gcs.send(MissionRequest(target_system=1, target_component=1, seq=2, legacy=True))
    answer = gcs.expect(is_a(MissionItemInt))
    assert isinstance(answer, MissionItemInt) and answer.legacy
    # float32 degrees lose the last digits of degE7: the reason MISSION_ITEM_INT exists.
    assert abs(answer.x - ap.items()[2].x) < 50


def test_bad_bytes_are_counted_and_skipped(memory_rig: LinkRig) -> None:
    ap = memory_rig.autopilot()
    gcs = Ground(memory_rig, memory_rig.ground)
    memory_rig.ground.send(b"\xfd\x09garbage\xfe\x03\x00\x01")
    frame = gcs.conn.codec.encode(MissionRequestList(target_system=1, target_component=1))
    memory_rig.ground.send(frame[:-1] + bytes([frame[-1] ^ 0xFF]))  # wrong CRC
    memory_rig.ground.send(frame[:7])  # truncated
    gcs.send(MissionRequestList(target_system=1, target_component=1))
    assert isinstance(gcs.expect(is_a(MissionCount)), MissionCount)
    assert ap.stats[0].bad_frames >= 2 and ap.stats[0].skipped_bytes > 0


def test_mavlink1_peer_gets_mavlink1_answers(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(flavour="ardupilot")
    conn = MavConnection(memory_rig.ground, memory_rig.clock, mavlink1=True)
    conn.send(MissionRequestList(target_system=1, target_component=1))
    deadline = memory_rig.clock.monotonic() + 3
    counts: list[MissionCount] = []
    while not counts and memory_rig.clock.monotonic() < deadline:
        counts = [m for m in conn.recv(1.0) if isinstance(m, MissionCount)]
    assert counts and counts[0].mavlink_version == 1


def test_home_position_on_request(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(flavour="ardupilot")
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(CommandLong(target_system=1, target_component=1, command=410))
    home = gcs.expect(lambda m: isinstance(m, OtherMessage) and m.name == "HOME_POSITION")
    assert isinstance(home, OtherMessage) and home.get("latitude") == -353632620


def test_set_current_is_streamed(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(flavour="px4")
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.upload([item(i) for i in range(5)])
    gcs.send(CommandLong(target_system=1, target_component=1, command=224, params=(3.0, 0, 0, 0, 0, 0, 0)))
    current = gcs.expect(lambda m: isinstance(m, MissionCurrent) and m.seq == 3)
    assert isinstance(current, MissionCurrent)
