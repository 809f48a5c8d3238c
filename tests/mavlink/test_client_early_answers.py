"""Answers sent before decoding are the answers the protocol machines then confirm.

The client answers an item request (upload) or an item (download) from a peek at the frame,
before the message is decoded and handed to the machine (``MissionClient._run``). Each such
answer must be what the machine itself sends for that message: ``early_unconfirmed`` counts
the ones it did not, and must stay 0 through whole transfers, on a clean link and on one that
loses, duplicates and reorders frames, and the vehicle must end with the right mission. A tap
(a ``.tlog``) must still show each received frame before the answer to it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.messages import MissionItemInt, MissionRequest
from quicknav_mav.mavlink.tlog import TlogRecord, TlogWriter, iter_tlog_records
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.mission.model import Mission
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_items import Flavour
from quicknav_mav.testing.faults import Faults, FaultyLink
from quicknav_mav.testing.reliability import FIRMWARE_TIMING, make_mission

from .conftest import LinkRig, make_rig

FLAVOURS = ["ardupilot", "px4"]
OLD = make_mission(30, offset=900)
NEW = make_mission(60, offset=3)
MESSY = Faults(drop=0.1, duplicate=0.05, reorder=0.05)


def differences(mock: MockAutopilot, mission: Mission) -> list[str]:
    return [str(d) for d in compare_missions(mock.kept(mission), mock.mission(), VerifyPolicy.for_flavour(mock.flavour))]


def start(rig: LinkRig, flavour: str, **mock_options: object) -> MockAutopilot:
    return rig.autopilot(
        flavour=flavour,
        mission=OLD,
        timeouts=FIRMWARE_TIMING.autopilot(Flavour(flavour)),
        **mock_options,  # type: ignore[arg-type]
    )


def upload_and_download(client: MissionClient, mock: MockAutopilot) -> None:
    report = client.upload(NEW)
    assert report.verified
    assert differences(mock, NEW) == []
    downloaded = client.download()
    assert compare_missions(mock.kept(NEW), downloaded, VerifyPolicy.for_flavour(mock.flavour)) == []
    assert client.early_answers > len(NEW.items)  # the early path answered most of the traffic
    assert client.early_unconfirmed == 0


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("flavour", FLAVOURS)
def test_early_answers_are_all_confirmed_on_a_lossy_memory_link(flavour: str, seed: int) -> None:
    rig = make_rig("memory")
    try:
        mock = start(rig, flavour)
        faulty = FaultyLink(rig.ground, rig.clock, outbound=MESSY, inbound=MESSY, seed=seed)
        client = MissionClient(faulty, rig.clock, config=FIRMWARE_TIMING.client)
        upload_and_download(client, mock)
        counts = (faulty.outbound, faulty.inbound)
        assert all(c.dropped and c.duplicated and c.reordered for c in counts), counts  # faults hit
    finally:
        rig.close()


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_early_answers_are_all_confirmed_over_loopback_udp(flavour: str) -> None:
    rig = make_rig("udp")
    try:
        mock = start(rig, flavour, heartbeat_period_s=0.2)
        # The protocol's default timers: generous on a loaded machine, never reached when clean.
        client = MissionClient(rig.ground, rig.clock, heartbeat_timeout_s=10.0)
        upload_and_download(client, mock)
    finally:
        rig.close()


def test_early_answers_to_a_mavlink1_autopilot_are_confirmed(memory_rig: LinkRig) -> None:
    mock = start(memory_rig, "ardupilot", mavlink1=True)
    client = MissionClient(memory_rig.ground, memory_rig.clock)
    upload_and_download(client, mock)
    assert client.connection.mavlink1  # it was spoken to in MAVLink 1 (no mission_type on the wire)


def vehicle_frames(records: list[TlogRecord]) -> list[int]:
    return [i for i, r in enumerate(records) if r.message.src_system == 1]


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_a_tap_records_each_received_frame_before_the_answer_sent_early(
    memory_rig: LinkRig, tmp_path: Path, flavour: str
) -> None:
    mock = start(memory_rig, flavour)
    path = tmp_path / "transfer.tlog"
    with TlogWriter(path) as tap:
        client = MissionClient(memory_rig.ground, memory_rig.clock, tap=tap)
        client.upload(NEW, verify=False, original=OLD)
        client.download()
    assert client.early_answers > 0 and client.early_unconfirmed == 0
    assert differences(mock, NEW) == []
    records = list(iter_tlog_records(path))
    ours = [(i, r.message) for i, r in enumerate(records) if r.message.src_system == 255]
    items_sent = [(i, m) for i, m in ours if isinstance(m, MissionItemInt)]
    requests_sent = [(i, m) for i, m in ours if isinstance(m, MissionRequest)]
    assert len(items_sent) == len(mock.items())  # a clean link: each item once, as asked
    # Upload: each item we sent comes right after the vehicle's request for it in the log.
    for index, item in items_sent:
        before = records[index - 1].message
        assert isinstance(before, MissionRequest) and before.seq == item.seq, (index, before)
    # Download: each request after the first answers an item received just before it.
    answered = [(i, m) for i, m in requests_sent if m.seq > mock_window(flavour) - 1]
    assert answered
    for index, request in answered:
        before = records[index - 1].message
        assert isinstance(before, MissionItemInt) and before.src_system == 1, (index, before)
        assert before.seq == request.seq - mock_window(flavour), (index, before)
    # And every frame the vehicle sent was recorded once (the early path must not add a copy).
    received = [records[i].message for i in vehicle_frames(records)]
    requests_received = [m for m in received if isinstance(m, MissionRequest)]
    assert sorted(m.seq for m in requests_received) == list(range(len(mock.items())))


def mock_window(flavour: str) -> int:
    """The download window the client keeps for this flavour (``link_peer.DOWNLOAD_WINDOW``)."""
    return 5 if flavour == "ardupilot" else 1
