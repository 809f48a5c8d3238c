"""DownloadMachine and ClearMachine, event by event, plus the MAV_MISSION_RESULT mapping."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import MissionResultError, RemoteProtocolError, TransferTimeout, UploadRejected
from quicknav_mav.mavlink.messages import (
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    MissionResult,
)
from quicknav_mav.mavlink.protocol import (
    RESULT_TEXT,
    TIMEOUT,
    ClearMachine,
    DownloadMachine,
    TransferConfig,
    mission_result_error,
)

T = {"target_system": 255, "target_component": 190}


def count(n: int, mission_type: int = 0) -> MissionCount:
    return MissionCount(count=n, mission_type=mission_type, opaque_id=7, **T)


def item(seq: int, *, legacy: bool = False, mission_type: int = 0) -> MissionItemInt:
    return MissionItemInt(seq=seq, frame=6, command=16, x=seq, legacy=legacy, mission_type=mission_type, **T)


def test_happy_path_requests_each_item_then_acks() -> None:
    machine = DownloadMachine(0)
    step = machine.start(0.0)
    assert isinstance(step.send[0], MissionRequestList)
    step = machine.handle(count(3), 0.1)
    assert isinstance(step.send[0], MissionRequest) and step.send[0].seq == 0 and not step.send[0].legacy
    assert step.deadline == pytest.approx(0.35)  # the item timeout
    for seq in range(3):
        step = machine.handle(item(seq), 0.2)
        assert step.progress == (seq + 1, 3)
    assert step.done and step.error is None
    assert isinstance(step.send[0], MissionAck) and step.send[0].result == MissionResult.ACCEPTED
    assert [i.seq for i in machine.items] == [0, 1, 2] and machine.opaque_id == 7


def test_empty_list_is_acked_at_once() -> None:
    machine = DownloadMachine(1)
    machine.start(0.0)
    step = machine.handle(count(0, mission_type=1), 0.0)
    assert step.done and step.error is None and machine.items == ()
    assert isinstance(step.send[0], MissionAck)


def test_duplicate_and_unrequested_items_are_ignored() -> None:
    machine = DownloadMachine(0)
    machine.start(0.0)
    machine.handle(count(3), 0.0)
    machine.handle(item(0), 0.0)
    assert machine.handle(item(0), 0.0).send == ()  # duplicate
    assert machine.handle(item(2), 0.0).send == ()  # not requested
    assert machine.handle(count(3), 0.0).send == ()  # repeated answer to a repeated list request
    machine.handle(item(1), 0.0)
    assert machine.handle(item(2), 0.0).done
    assert [i.seq for i in machine.items] == [0, 1, 2]


def test_legacy_items_are_accepted_and_counted() -> None:
    machine = DownloadMachine(0)
    machine.start(0.0)
    machine.handle(count(2), 0.0)
    machine.handle(item(0, legacy=True), 0.0)
    machine.handle(item(1), 0.0)
    assert machine.legacy_items == 1


def test_request_list_resent_then_timeout() -> None:
    machine = DownloadMachine(0, config=TransferConfig(retries=3))
    machine.start(0.0)
    sent = []
    step = None
    for k in range(1, 5):
        step = machine.handle(TIMEOUT, 1.5 * k)
        sent.extend(step.send)
    assert step is not None and isinstance(step.error, TransferTimeout)
    assert [type(m) for m in sent] == [MissionRequestList] * 3 + [MissionAck]
    assert sent[-1].result == MissionResult.OPERATION_CANCELLED  # type: ignore[attr-defined]


def test_item_re_requested_after_item_timeout_then_gives_up() -> None:
    machine = DownloadMachine(0, config=TransferConfig(retries=5))
    machine.start(0.0)
    machine.handle(count(2), 0.0)
    machine.handle(item(0), 0.0)
    now, requests = 0.0, []
    step = None
    for _ in range(6):
        now += 0.25
        step = machine.handle(TIMEOUT, now)
        requests.extend(m for m in step.send if isinstance(m, MissionRequest))
    assert [r.seq for r in requests] == [1] * 5
    assert step is not None and isinstance(step.error, TransferTimeout) and step.error.item == 1
    assert "item 1 of 2 never arrived" in str(step.error)


def test_count_changing_mid_download_is_an_error() -> None:
    machine = DownloadMachine(0)
    machine.start(0.0)
    machine.handle(count(3), 0.0)
    step = machine.handle(count(4), 0.0)
    assert step.done and type(step.error) is RemoteProtocolError and "changed from 3 to 4" in str(step.error)


def test_nack_during_download_is_a_mission_result_error_not_an_upload_rejection() -> None:
    machine = DownloadMachine(0)
    machine.start(0.0)
    step = machine.handle(MissionAck(result=MissionResult.DENIED, **T), 0.0)
    assert type(step.error) is MissionResultError and step.error.result == MissionResult.DENIED


def test_stray_accepted_ack_is_ignored() -> None:
    machine = DownloadMachine(0)
    machine.start(0.0)
    machine.handle(count(1), 0.0)
    assert not machine.handle(MissionAck(result=0, **T), 0.0).done


def test_clear_sends_clear_all_until_acked() -> None:
    machine = ClearMachine(2, config=TransferConfig(retries=1))
    assert isinstance(machine.start(0.0).send[0], MissionClearAll)
    assert isinstance(machine.handle(TIMEOUT, 1.5).send[0], MissionClearAll)
    assert machine.handle(MissionAck(result=0, mission_type=2, **T), 1.6).error is None
    failing = ClearMachine(0)
    failing.start(0.0)
    assert failing.handle(MissionAck(result=4, **T), 0.1).error.result == 4  # type: ignore[union-attr]
    silent = ClearMachine(0, config=TransferConfig(retries=0))
    silent.start(0.0)
    assert isinstance(silent.handle(TIMEOUT, 1.5).error, TransferTimeout)


@pytest.mark.parametrize("result", list(range(1, 16)))
@pytest.mark.parametrize("operation", ["upload", "download", "clear"])
def test_every_mav_mission_result_maps_to_a_typed_error(result: int, operation: str) -> None:
    error = mission_result_error(result, operation=operation, mission_type=1, seq=4)
    assert isinstance(error, MissionResultError) and error.result == result
    assert isinstance(error, UploadRejected) == (operation == "upload")
    name = MissionResult(result).name
    assert f"{operation} of the FENCE list refused at seq 4: {name} ({result}): {RESULT_TEXT[result]}" in str(
        error
    )
    assert error.exit_status == 3


def test_unknown_result_codes_still_map() -> None:
    error = mission_result_error(99, operation="upload", mission_type=0)
    assert error.result == 99 and "unknown MAV_MISSION_RESULT" in str(error)


def test_denied_is_distinguishable_for_back_off() -> None:
    assert mission_result_error(14, operation="upload", mission_type=0).result == MissionResult.DENIED
