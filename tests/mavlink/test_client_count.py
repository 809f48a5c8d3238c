"""``MissionClient.count``: MISSION_COUNT without the items, against the mock (memory and UDP).

What the daemon's light poll relies on (``mavlink.probe``): the count and plan id are those a
download reports; no item is sent; and the download it opened is closed, so that on PX4 an
upload on the same link right after it is taken (a manager left in SENDLIST answers a
MISSION_COUNT with "IGN MISSION_COUNT: Busy" and MAV_MISSION_ERROR, and ends it with a CRITICAL
"Operation timeout" after the protocol timeout: ``mavlink_mission.cpp``).
"""

from __future__ import annotations

from typing import Any

import pytest

from quicknav_mav.errors import LinkTimeout, MissionResultError, TransferTimeout
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.messages import (
    MissionAck,
    MissionCount,
    MissionRequestList,
    MissionResult,
    StatusText,
)
from quicknav_mav.mavlink.probe import CountMachine, ListMark
from quicknav_mav.mavlink.protocol import TIMEOUT, TransferConfig
from quicknav_mav.mission.model import Command, Frame, Mission, MissionItem, MissionType

from .conftest import LinkRig


def mission(n: int, alt_m: float = 20.0) -> Mission:
    return Mission(
        items=tuple(
            MissionItem(command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL_RELATIVE_ALT, x=round(-35.3632 + i * 1e-4, 7),
                        y=149.1652, z=alt_m)
            for i in range(n)
        )
    )  # fmt: skip


def config(rig: LinkRig) -> TransferConfig:
    return TransferConfig() if rig.fake else TransferConfig(timeout_s=0.3, item_timeout_s=0.08)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_count_is_what_a_download_reports_without_the_items(link_pair: LinkRig, flavour: str) -> None:
    autopilot = link_pair.autopilot(flavour=flavour, mission=mission(4))
    client = MissionClient(link_pair.ground, link_pair.clock, config=config(link_pair))
    requested: list[int] = []
    original_send = client.connection.send

    def send(message: Any) -> None:
        if type(message).__name__ == "MissionRequest":
            requested.append(message.seq)
        original_send(message)

    client.connection.send = send  # type: ignore[method-assign]
    mark = client.count()
    assert requested == []  # not one item asked for
    assert mark == ListMark(len(autopilot.items()), autopilot.opaque_id())
    client.download()
    assert mark == ListMark(client.last_download_count, client.last_download_opaque_id)
    # ArduPilot: home at seq 0 and no plan id; PX4: no home, the CRC32 of the plan.
    assert (mark.count, mark.opaque_id != 0) == ((5, False) if flavour == "ardupilot" else (4, True))


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_the_count_closes_the_download_so_an_upload_on_that_link_is_taken(
    link_pair: LinkRig, flavour: str
) -> None:
    autopilot = link_pair.autopilot(flavour=flavour, mission=mission(4))
    client = MissionClient(link_pair.ground, link_pair.clock, config=config(link_pair), attempts=1)
    before = client.count()
    report = client.upload(mission(4, alt_m=30.0), verify=False)  # the same length, other items
    assert report.attempts == 1
    after = client.count()
    assert after.count == before.count
    if flavour == "px4":
        assert after.opaque_id == autopilot.opaque_id() != before.opaque_id  # a new plan, a new id


@pytest.mark.parametrize("closed", [True, False], ids=["closed", "left-open"])
def test_px4_says_nothing_after_a_closed_count(memory_rig: LinkRig, monkeypatch: Any, closed: bool) -> None:
    """No "Operation timeout" once the protocol timeout has passed: the count left PX4 idle.
    Without the closing ACK (``left-open``) the manager stays in SENDLIST and says so."""
    memory_rig.autopilot(flavour="px4", mission=mission(4))
    client = MissionClient(memory_rig.ground, memory_rig.clock)
    if not closed:
        monkeypatch.setattr(CountMachine, "_ack", lambda self, result: StatusText(severity=7, text="no ack"))
    texts: list[str] = []
    client.count()
    deadline = memory_rig.clock.monotonic() + 8.0
    while memory_rig.clock.monotonic() < deadline:
        try:
            batch = client.connection.recv(0.5)
        except LinkTimeout:
            continue
        texts.extend(m.text for m in batch if isinstance(m, StatusText))
    timeouts = [t for t in texts if "Operation timeout" in t]
    assert (timeouts == []) is closed, texts


# ---- the machine alone ---------------------------------------------------------------------------


def count_reply(count: int, opaque_id: int = 0) -> MissionCount:
    return MissionCount(target_system=255, target_component=190, count=count, opaque_id=opaque_id)


def test_the_machine_closes_with_cancelled_and_an_empty_list_with_accepted() -> None:
    machine = CountMachine(int(MissionType.MISSION))
    (request,) = machine.start(0.0).send
    assert isinstance(request, MissionRequestList)
    step = machine.handle(count_reply(7, 0xBEEF), 0.1)
    assert step.done and machine.mark == ListMark(7, 0xBEEF)
    (ack,) = step.send
    assert isinstance(ack, MissionAck) and ack.result == MissionResult.OPERATION_CANCELLED
    empty = CountMachine(int(MissionType.FENCE))
    empty.start(0.0)
    (ack,) = empty.handle(
        MissionCount(target_system=255, target_component=190, count=0, mission_type=int(MissionType.FENCE)),
        0.1,
    ).send
    assert ack.result == MissionResult.ACCEPTED and empty.mark == ListMark(0, 0)


def test_the_machine_asks_again_then_gives_up() -> None:
    machine = CountMachine(int(MissionType.MISSION), config=TransferConfig(timeout_s=1.0, retries=2))
    machine.start(0.0)
    assert isinstance(machine.handle(TIMEOUT, 1.0).send[0], MissionRequestList)
    assert isinstance(machine.handle(TIMEOUT, 2.0).send[0], MissionRequestList)
    step = machine.handle(TIMEOUT, 3.0)
    assert step.done and isinstance(step.error, TransferTimeout)
    assert step.send[0].result == MissionResult.OPERATION_CANCELLED  # type: ignore[attr-defined]


def test_denied_is_an_error_and_a_stale_accepted_ack_is_not() -> None:
    machine = CountMachine(int(MissionType.MISSION))
    machine.start(0.0)
    assert not machine.handle(
        MissionAck(target_system=255, target_component=190, result=MissionResult.ACCEPTED), 0.1
    ).done
    step = machine.handle(
        MissionAck(target_system=255, target_component=190, result=MissionResult.DENIED), 0.2
    )
    assert step.done and isinstance(step.error, MissionResultError)
