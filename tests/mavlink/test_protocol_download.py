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
    RetryTimer,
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


# -- the request window and the adaptive timer --------------------------------------------------


def window_config(**changes) -> TransferConfig:
    return TransferConfig(download_window=5, min_item_timeout_s=0.01, item_timeout_s=0.25, **changes)


def seqs(step) -> list[int]:  # type: ignore[no-untyped-def]
    return [m.seq for m in step.send if isinstance(m, MissionRequest)]


def test_a_window_keeps_five_requests_out_and_takes_items_in_any_order() -> None:
    machine = DownloadMachine(0, config=window_config())
    machine.start(0.0)
    assert seqs(machine.handle(count(8), 0.001)) == [0, 1, 2, 3, 4]
    assert seqs(machine.handle(item(2), 0.002)) == [5]
    assert seqs(machine.handle(item(2), 0.002)) == []  # a duplicate
    assert seqs(machine.handle(item(7), 0.002)) == []  # never asked for: ignored
    for seq, expected in ((0, [6]), (1, [7]), (3, []), (4, []), (5, []), (6, [])):
        step = machine.handle(item(seq), 0.003)
        assert seqs(step) == expected and not step.done
    step = machine.handle(item(7), 0.004)
    assert step.done and step.error is None and step.progress == (8, 8)
    assert [i.seq for i in machine.items] == list(range(8))


def test_a_lost_request_in_a_window_is_repeated_on_its_own() -> None:
    machine = DownloadMachine(0, config=window_config(retries=2))
    machine.start(0.0)
    machine.handle(count(3), 0.002)  # a 2 ms round trip: the timer drops to its 10 ms floor
    machine.handle(item(0), 0.004)
    machine.handle(item(2), 0.004)
    step = machine.handle(TIMEOUT, 0.013)
    assert seqs(step) == [1] and step.deadline == pytest.approx(0.013 + 0.02)  # doubled for a retry
    assert seqs(machine.handle(TIMEOUT, 0.033)) == [1]
    step = machine.handle(TIMEOUT, 0.2)
    assert isinstance(step.error, TransferTimeout) and step.error.item == 1
    assert "item 1 of 3 never arrived (2 retries" in str(step.error)


def test_one_request_at_a_time_falls_back_to_the_fixed_timer_once_the_link_shows_copies() -> None:
    # A PX4 download ends when a repeated request overtakes the next one, which needs a link
    # that reorders; such a link gives itself away with late or double copies.
    machine = DownloadMachine(0, config=TransferConfig(min_item_timeout_s=0.01, item_timeout_s=0.25))
    machine.start(0.0)
    machine.handle(count(4), 0.001)
    step = machine.handle(item(0), 0.002)
    assert seqs(step) == [1] and step.deadline == pytest.approx(0.012)  # a fast, clean link
    assert not machine.link_reorders
    machine.handle(item(0), 0.003)  # a copy of an item we have: a late or duplicated packet
    assert machine.link_reorders
    step = machine.handle(item(1), 0.004)
    assert seqs(step) == [2] and step.deadline == pytest.approx(0.254)  # the devguide's timer now


def test_a_window_keeps_the_adaptive_timer_whatever_the_link_does() -> None:
    machine = DownloadMachine(0, config=window_config())
    machine.start(0.0)
    machine.handle(count(9), 0.001)
    machine.handle(item(0), 0.002)
    machine.handle(item(0), 0.003)
    step = machine.handle(item(1), 0.004)
    assert machine.link_reorders and step.deadline == pytest.approx(0.001 + 0.01)  # still adaptive


def test_the_retry_timer_follows_rfc_6298_within_its_bounds() -> None:
    timer = RetryTimer(0.02, 0.25)
    assert timer.timeout_s() == 0.25  # nothing measured yet: the devguide's item timeout
    timer.sample(0.1)
    assert timer.timeout_s() == 0.25  # srtt + 4 rttvar = 0.3 s is above the ceiling
    fast = RetryTimer(0.02, 0.25)
    for _ in range(20):
        fast.sample(0.001)
    assert fast.timeout_s() == pytest.approx(0.02)  # the floor
    assert fast.timeout_s(retry=2) == pytest.approx(0.08)  # doubled per retry
    assert fast.timeout_s(retry=10) == 0.25  # never beyond the ceiling
    mid = RetryTimer(0.001, 0.25)
    mid.sample(0.04)
    mid.sample(0.06)  # rttvar 0.75 * 0.02 + 0.25 * 0.02, srtt 0.0425
    assert mid.timeout_s() == pytest.approx(0.0425 + 4 * 0.02)
