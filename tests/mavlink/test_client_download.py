"""MissionClient.download/clear against a scripted autopilot, over memory (fake clock) and UDP."""

from __future__ import annotations

from dataclasses import replace

import pytest

from quicknav_mav.errors import LinkTimeout, MissionResultError, RemoteProtocolError, TransferTimeout
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.codec import Flavour, mission_to_wire
from quicknav_mav.mavlink.messages import (
    Heartbeat,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    MissionResult,
    OtherMessage,
    StatusText,
)
from quicknav_mav.mission.model import Command, Frame, Mission, MissionItem, MissionType

from .scripted_peer import ARDUPILOT, PX4, ScriptedPeer, serve

KINDS = ["memory", "udp"]


def waypoints(n: int) -> tuple[MissionItem, ...]:
    return tuple(
        MissionItem(
            command=Command.NAV_WAYPOINT,
            frame=Frame.GLOBAL_RELATIVE_ALT,
            x=round(47.39 + i * 1e-4, 7),
            y=8.54,
            z=10.0 + i,
        )
        for i in range(n)
    )


def stored(mission: Mission, flavour: Flavour) -> list[MissionItemInt]:
    return [
        replace(w, target_system=0, target_component=0)
        for w in mission_to_wire(mission, flavour, target_system=0, target_component=0)
    ]


HOME = MissionItem(command=16, frame=Frame.GLOBAL, x=47.39, y=8.54, z=488.0)
MISSION = Mission(
    home=HOME, items=waypoints(5) + (MissionItem(command=Command.DO_JUMP, frame=2, param1=2.0, param2=1.0),)
)


def client_for(link, clock, config, **kwargs) -> MissionClient:
    return MissionClient(link, clock, config=config, **kwargs)


@pytest.fixture(params=KINDS)
def kind(request) -> str:
    return request.param


@pytest.mark.parametrize("autopilot", [PX4, ARDUPILOT])
def test_download_learns_the_flavour_and_numbers_items_like_the_model(kind: str, autopilot: int) -> None:
    flavour = Flavour.from_autopilot(autopilot)
    peer = ScriptedPeer(autopilot=autopilot, lists={0: stored(MISSION, flavour)})
    with serve(kind, peer) as (link, clock, config):
        client = client_for(link, clock, config)
        mission = client.download()
    assert client.flavour is flavour
    assert [i.wire_fields() for i in mission.items] == [i.wire_fields() for i in MISSION.items]
    assert mission.items[-1].param1 == 2.0  # the DO_JUMP still targets model seq 2
    assert (mission.home is not None) == (flavour is Flavour.ARDUPILOT)
    assert any(isinstance(m, Heartbeat) for m in peer.received)  # we announced ourselves first


@pytest.mark.parametrize("mission_type", [MissionType.FENCE, MissionType.RALLY])
def test_download_fence_and_rally(kind: str, mission_type: MissionType) -> None:
    command = 5100 if mission_type == MissionType.RALLY else 5004
    items = tuple(
        MissionItem(
            command=command,
            frame=Frame.GLOBAL,
            param1=30.0,
            x=47.0 + i,
            y=8.0,
            z=0.0,
            mission_type=mission_type,
        )
        for i in range(3)
    )
    fence = Mission(items=items, mission_type=mission_type)
    peer = ScriptedPeer(autopilot=ARDUPILOT, lists={int(mission_type): stored(fence, Flavour.ARDUPILOT)})
    with serve(kind, peer) as (link, clock, config):
        got = client_for(link, clock, config, flavour=Flavour.ARDUPILOT).download(mission_type)
    assert got.mission_type == mission_type and got.home is None
    assert [i.wire_fields() for i in got.items] == [i.wire_fields() for i in items]


def test_empty_list_downloads_as_an_empty_mission(kind: str) -> None:
    peer = ScriptedPeer()
    with serve(kind, peer) as (link, clock, config):
        mission = client_for(link, clock, config, flavour=Flavour.PX4).download()
    assert mission == Mission()
    assert isinstance(peer.received[-1], MissionAck) and peer.received[-1].result == 0


def test_count_not_answered_is_retried_then_times_out(kind: str) -> None:
    peer = ScriptedPeer()
    peer.on_message = lambda m: [] if isinstance(m, MissionRequestList) else None
    with serve(kind, peer) as (link, clock, config):
        with pytest.raises(TransferTimeout, match="no MISSION_COUNT"):
            client_for(link, clock, config, flavour=Flavour.PX4, download_attempts=2).download()
    lists = [m for m in peer.received if isinstance(m, MissionRequestList)]
    assert len(lists) == 2 * (config.retries + 1)  # two whole attempts


def test_item_never_sent_is_re_requested_then_cancelled(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    peer.on_message = lambda m: [] if isinstance(m, MissionRequest) and m.seq == 2 else None
    with serve(kind, peer) as (link, clock, config):
        with pytest.raises(TransferTimeout, match="item 2 of 6 never arrived") as caught:
            client_for(link, clock, config, flavour=Flavour.PX4, download_attempts=1).download()
    assert caught.value.item == 2
    assert (
        len([m for m in peer.received if isinstance(m, MissionRequest) and m.seq == 2]) == config.retries + 1
    )
    assert peer.received[-1] == MissionAck(
        target_system=1, target_component=1, result=MissionResult.OPERATION_CANCELLED,
        src_system=255, src_component=190, mavlink_version=2,
    )  # fmt: skip


def test_a_failed_download_is_started_again(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    aborted = {"once": True}

    def abort_once(message):
        if isinstance(message, MissionRequest) and message.seq == 3 and aborted.pop("once", False):
            return [MissionAck(target_system=255, target_component=190, result=MissionResult.ERROR)]
        return None

    peer.on_message = abort_once
    with serve(kind, peer) as (link, clock, config):
        mission = client_for(link, clock, config, flavour=Flavour.PX4).download()
    assert [i.wire_fields() for i in mission.items] == [i.wire_fields() for i in MISSION.items]
    assert len([m for m in peer.received if isinstance(m, MissionRequestList)]) == 2


def test_duplicates_and_unrelated_traffic_do_not_disturb_a_download(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})

    def noisy(message):
        extra = [
            StatusText(severity=6, text="noise"),
            OtherMessage(name="SYSTEM_TIME", fields=(("time_unix_usec", 1), ("time_boot_ms", 2))),
            Heartbeat(autopilot=PX4),
        ]
        return [message, message, *extra] if isinstance(message, MissionItemInt | MissionCount) else [message]

    peer.on_send = noisy
    with serve(kind, peer) as (link, clock, config):
        client = client_for(link, clock, config, flavour=Flavour.PX4)
        mission = client.download()
    assert [i.wire_fields() for i in mission.items] == [i.wire_fields() for i in MISSION.items]
    requests = [m.seq for m in peer.received if isinstance(m, MissionRequest)]
    assert requests == list(range(6))  # duplicates never caused extra requests


def test_legacy_mission_items_are_accepted(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)}, legacy_items=True)
    with serve(kind, peer) as (link, clock, config):
        mission = client_for(link, clock, config, flavour=Flavour.PX4).download()
    assert all(m.legacy for m in peer.sent if isinstance(m, MissionItemInt))
    for got, sent in zip(mission.items, MISSION.items, strict=True):
        # MISSION_ITEM carries float32 degrees: about 1e-6 degrees of latitude is all it has.
        assert got.x == pytest.approx(sent.x, abs=1e-5) and got.y == pytest.approx(sent.y, abs=1e-5)
        assert got.wire_fields()[:6] == sent.wire_fields()[:6] and got.z == sent.z


def test_other_systems_and_components_are_ignored(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})

    def impostors(message):
        if isinstance(message, MissionCount):
            fake = replace(message, count=99)
            return [
                replace(fake, src_system=2, src_component=1),
                replace(fake, src_system=1, src_component=154),
                message,
            ]
        if isinstance(message, MissionItemInt):
            wrong = replace(message, x=0, y=0)
            other_gcs = replace(message, target_system=254)  # addressed to another ground station
            return [replace(wrong, src_system=7, src_component=1), replace(other_gcs, x=1), message]
        return [message]

    peer.on_send = impostors
    with serve(kind, peer) as (link, clock, config):
        client = client_for(link, clock, config, flavour=Flavour.PX4)
        mission = client.download()
    assert [i.wire_fields() for i in mission.items] == [i.wire_fields() for i in MISSION.items]
    assert client.ignored >= 2 + 2 * 6


def test_bad_bytes_are_skipped_and_counted(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    noise = iter(range(10**6))

    def garbage(message) -> bytes:
        n = next(noise)
        corrupt = bytearray(
            b"\xfd\x09\x00\x00\x07\x01\x01\x2c\x00\x00" + b"\x01" * 11
        )  # a COUNT with a bad CRC
        return [b"\x00\xff junk", bytes(corrupt), b"\xfe\x21" + b"\x00" * 5][n % 3]

    peer.garbage = garbage
    with serve(kind, peer) as (link, clock, config):
        client = client_for(link, clock, config, flavour=Flavour.PX4)
        mission = client.download()
    assert len(mission.items) == 6
    assert client.stats.bad_frames > 0 and client.stats.skipped_bytes > 0


def test_progress_is_reported(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    calls: list[tuple[str, int, int]] = []
    with serve(kind, peer) as (link, clock, config):
        client_for(link, clock, config, flavour=Flavour.PX4, progress=lambda *a: calls.append(a)).download()
    assert calls == [("download", k, 6) for k in range(7)]


def test_denied_download_is_a_mission_result_error(kind: str) -> None:
    peer = ScriptedPeer()
    peer.on_message = (
        lambda m: [MissionAck(target_system=255, target_component=190, result=MissionResult.DENIED)]
        if isinstance(m, MissionRequestList) else None
    )  # fmt: skip
    with serve(kind, peer) as (link, clock, config):
        with pytest.raises(MissionResultError, match="DENIED") as caught:
            client_for(link, clock, config, flavour=Flavour.PX4).download()
    assert caught.value.result == MissionResult.DENIED


def test_count_changing_mid_download_is_reported(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    peer.on_message = (
        lambda m: [MissionCount(target_system=255, target_component=190, count=9)]
        if isinstance(m, MissionRequest) and m.seq == 3 else None
    )  # fmt: skip
    with serve(kind, peer) as (link, clock, config):
        with pytest.raises(RemoteProtocolError, match="count changed from 6 to 9"):
            client_for(link, clock, config, flavour=Flavour.PX4).download()


def test_no_heartbeat_is_a_link_timeout_naming_the_target() -> None:
    peer = ScriptedPeer()
    peer.on_message = lambda m: [] if isinstance(m, Heartbeat) else None
    with serve("memory", peer) as (link, clock, config):
        client = client_for(link, clock, config, target_system=3, heartbeat_timeout_s=2.0)
        with pytest.raises(LinkTimeout, match="no HEARTBEAT from system 3 component 1 in 2 s"):
            client.download()
    assert len([m for m in peer.received if isinstance(m, Heartbeat)]) == 2  # ours, at 0 s and 1 s


def test_clear_sends_clear_all(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    with serve(kind, peer) as (link, clock, config):
        client_for(link, clock, config, flavour=Flavour.PX4).clear(MissionType.MISSION)
    assert peer.lists[0] == [] and any(isinstance(m, MissionClearAll) for m in peer.received)


def test_clear_refused(kind: str) -> None:
    peer = ScriptedPeer()
    peer.on_message = (
        lambda m: [MissionAck(target_system=255, target_component=190, result=MissionResult.DENIED)]
        if isinstance(m, MissionClearAll) else None
    )  # fmt: skip
    with serve(kind, peer) as (link, clock, config):
        with pytest.raises(MissionResultError, match="clear of the MISSION list refused: DENIED"):
            client_for(link, clock, config, flavour=Flavour.PX4).clear()


def test_mavlink1_client_speaks_version_1_frames(kind: str) -> None:
    peer = ScriptedPeer(lists={0: stored(MISSION, Flavour.PX4)})
    with serve(kind, peer) as (link, clock, config):
        mission = client_for(link, clock, config, flavour=Flavour.PX4, mavlink1=True).download()
    assert len(mission.items) == 6
    assert {m.mavlink_version for m in peer.received} == {1}


def test_a_heartbeat_already_seen_settles_the_flavour() -> None:
    peer = ScriptedPeer(autopilot=ARDUPILOT, lists={0: stored(MISSION, Flavour.ARDUPILOT)})
    with serve("memory", peer) as (link, clock, config):
        client = client_for(link, clock, config)
        client.wait_heartbeat()
        before = clock.monotonic()
        client.download()
    assert client.flavour is Flavour.ARDUPILOT
    assert clock.monotonic() == before  # no second wait for a heartbeat
