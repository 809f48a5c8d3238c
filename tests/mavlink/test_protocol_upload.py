"""UploadMachine, event by event, without any link or clock (the h11-style machine)."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import LocalProtocolError, RemoteProtocolError, TransferTimeout, UploadRejected
from quicknav_mav.mavlink.messages import (
    MissionAck,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionResult,
)
from quicknav_mav.mavlink.protocol import TIMEOUT, State, TransferConfig, UploadMachine

T = {"target_system": 255, "target_component": 190}


def items(n: int, mission_type: int = 0) -> list[MissionItemInt]:
    return [
        MissionItemInt(
            target_system=1, target_component=1, seq=i, frame=6, command=16, x=i, mission_type=mission_type
        )
        for i in range(n)
    ]


def request(seq: int, *, legacy: bool = False, mission_type: int = 0) -> MissionRequest:
    return MissionRequest(seq=seq, legacy=legacy, mission_type=mission_type, **T)


def ack(result: int = MissionResult.ACCEPTED, mission_type: int = 0, opaque_id: int = 0) -> MissionAck:
    return MissionAck(result=result, mission_type=mission_type, opaque_id=opaque_id, **T)


def test_happy_path_is_count_then_items_on_request_then_ack() -> None:
    machine = UploadMachine(items(3), 0)
    step = machine.start(0.0)
    assert isinstance(step.send[0], MissionCount) and step.send[0].count == 3
    assert step.deadline == 1.5 and machine.state is State.WAIT_FIRST_REQUEST
    for seq in range(3):
        step = machine.handle(request(seq), 0.1 * seq)
        assert [m.seq for m in step.send] == [seq]  # type: ignore[attr-defined]
        assert step.progress == (seq + 1, 3)
    assert machine.state is State.WAIT_ACK
    step = machine.handle(ack(opaque_id=42), 1.0)
    assert step.done and step.error is None and machine.opaque_id == 42


def test_legacy_request_is_answered_with_mission_item_int() -> None:
    machine = UploadMachine(items(1), 0)
    machine.start(0.0)
    step = machine.handle(request(0, legacy=True), 0.0)
    (sent,) = step.send
    assert isinstance(sent, MissionItemInt) and not sent.legacy


def test_count_is_resent_on_timeout_then_gives_up() -> None:
    machine = UploadMachine(items(2), 0, config=TransferConfig(retries=2))
    machine.start(0.0)
    sent = []
    now = 0.0
    step = None
    for _ in range(3):
        now += 1.5
        step = machine.handle(TIMEOUT, now)
        sent.extend(step.send)
    assert step is not None and step.done and isinstance(step.error, TransferTimeout)
    assert [type(m) for m in sent] == [MissionCount, MissionCount, MissionAck]
    assert sent[-1].result == MissionResult.OPERATION_CANCELLED  # the spec's cancel  # type: ignore[attr-defined]
    assert "no request for the first item" in str(step.error)


def test_early_timeout_call_changes_nothing() -> None:
    machine = UploadMachine(items(2), 0)
    machine.start(0.0)
    step = machine.handle(TIMEOUT, 1.0)  # deadline is 1.5
    assert step.send == () and not step.done and machine.retries_used == 0


def test_re_requests_are_answered_again_until_their_budget_is_spent() -> None:
    machine = UploadMachine(items(3), 0, config=TransferConfig(retries=2))  # budget 2 * 2
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    machine.handle(request(1), 0.0)
    assert [m.seq for m in machine.handle(request(1), 0.1).send] == [1]  # type: ignore[attr-defined]
    assert [m.seq for m in machine.handle(request(0), 0.2).send] == [0]  # type: ignore[attr-defined]
    assert machine.timeout_at == pytest.approx(1.7)  # a live vehicle moves the timeout
    assert machine.deadline == pytest.approx(0.22)  # the answer is repeated a round trip later
    for k in range(2):
        assert not machine.handle(request(1), 0.3 + k).done
    step = machine.handle(request(1), 0.5)
    assert step.done and isinstance(step.error, TransferTimeout)
    assert "seq 1 was requested again too often (5 times)" in str(step.error)
    assert isinstance(step.send[0], MissionAck) and step.send[0].result == MissionResult.OPERATION_CANCELLED


def test_lost_final_ack_is_asked_for_again_with_the_last_item() -> None:
    machine = UploadMachine(items(2), 0)
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    machine.handle(request(1), 0.0)
    step = machine.handle(TIMEOUT, 1.5)
    assert [m.seq for m in step.send] == [1] and not step.done  # type: ignore[attr-defined]
    assert machine.handle(ack(), 1.6).error is None


def test_retry_counter_restarts_with_each_new_item() -> None:
    machine = UploadMachine(items(4), 0, config=TransferConfig(retries=1))
    machine.start(0.0)
    for seq in range(4):
        machine.handle(request(seq), 0.0)
        step = machine.handle(request(seq), 0.0)  # one re-request per item is within budget
        assert not step.done
    assert machine.handle(ack(), 0.0).error is None


def test_request_ahead_is_ignored_and_beyond_count_is_an_error() -> None:
    machine = UploadMachine(items(3), 0)
    machine.start(0.0)
    assert machine.handle(request(2), 0.0).send == ()
    machine.handle(request(0), 0.0)
    step = machine.handle(request(3), 0.0)
    assert step.done and type(step.error) is RemoteProtocolError
    assert "requested seq 3, but the list has 3 items" in str(step.error)


def test_ack_before_the_last_item_is_a_protocol_error() -> None:
    machine = UploadMachine(items(3), 0)
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    step = machine.handle(ack(), 0.0)
    assert step.done and type(step.error) is RemoteProtocolError
    assert "ACCEPTED after 1 of 3 items" in str(step.error)


def test_empty_upload_is_count_zero_then_ack() -> None:
    machine = UploadMachine([], 0)
    assert machine.start(0.0).send[0].count == 0  # type: ignore[attr-defined]
    assert machine.handle(ack(), 0.1).error is None


@pytest.mark.parametrize("result", [r for r in MissionResult if r != MissionResult.ACCEPTED])
def test_every_nack_ends_the_upload_with_upload_rejected(result: MissionResult) -> None:
    machine = UploadMachine(items(2), 0)
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    step = machine.handle(ack(result), 0.0)
    assert step.done and isinstance(step.error, UploadRejected)
    assert step.error.result == result
    assert result.name in str(step.error) and "at seq 0" in str(step.error)


def test_invalid_sequence_is_noise_when_configured() -> None:
    machine = UploadMachine(items(2), 0, config=TransferConfig(ignore_invalid_sequence=True))
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    assert not machine.handle(ack(MissionResult.INVALID_SEQUENCE), 0.0).done
    machine.handle(request(1), 0.0)
    assert machine.handle(ack(), 0.0).error is None


def test_messages_of_another_mission_type_are_ignored() -> None:
    machine = UploadMachine(items(1, mission_type=1), 1)
    machine.start(0.0)
    assert machine.handle(request(0, mission_type=0), 0.0).send == ()
    assert machine.handle(ack(MissionResult.DENIED, mission_type=0), 0.0).error is None
    assert machine.handle(request(0, mission_type=1), 0.0).send


def test_silence_after_the_last_item_is_no_final_ack() -> None:
    machine = UploadMachine(items(1), 0, config=TransferConfig(retries=1))
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    machine.handle(TIMEOUT, 1.5)
    step = machine.handle(TIMEOUT, 3.0)
    assert isinstance(step.error, TransferTimeout) and "no final MISSION_ACK" in str(step.error)


def test_silence_mid_upload_names_how_far_it_got() -> None:
    machine = UploadMachine(items(5), 0, config=TransferConfig(retries=0))
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    step = machine.handle(TIMEOUT, 1.5)
    assert "stopped requesting items after 1 of 5" in str(step.error)


def test_misuse_is_a_local_protocol_error() -> None:
    with pytest.raises(LocalProtocolError):
        UploadMachine(items(2)[::-1], 0)
    machine = UploadMachine(items(1), 0)
    with pytest.raises(LocalProtocolError):
        machine.handle(request(0), 0.0)  # not started
    machine.start(0.0)
    with pytest.raises(LocalProtocolError):
        machine.start(0.0)
    machine.handle(request(0), 0.0)
    machine.handle(ack(), 0.0)
    with pytest.raises(LocalProtocolError):
        machine.handle(ack(), 0.0)  # finished


def test_ardupilot_config_never_pushes_an_unrequested_item() -> None:
    machine = UploadMachine(items(1), 0, config=TransferConfig(ask_ack_again=False))
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    step = machine.handle(TIMEOUT, 1.5)
    # ArduPilot sends its final ACK once: after one timeout the upload ends (the client reads
    # the list back) with the spec's cancel, never the last item again.
    assert [type(message).__name__ for message in step.send] == ["MissionAck"]
    assert "no final MISSION_ACK within 1.5 s (ArduPilot sends it once)" in str(step.error)


def test_denied_after_the_vehicle_asked_for_items_is_noise_when_configured() -> None:
    config = TransferConfig(ignore_denied_once_started=True)
    machine = UploadMachine(items(2), 0, config=config)
    machine.start(0.0)
    refused = machine.handle(ack(MissionResult.DENIED), 0.0)  # at MISSION_COUNT: a real refusal
    assert isinstance(refused.error, UploadRejected)
    machine = UploadMachine(items(2), 0, config=config)
    machine.start(0.0)
    machine.handle(request(0), 0.0)
    assert not machine.handle(ack(MissionResult.DENIED), 0.0).done
    machine.handle(request(1), 0.0)  # the vehicle goes on: the DENIED was for something else
    assert machine.handle(ack(), 0.0).error is None
    silent = UploadMachine(items(3), 0, config=config)
    silent.start(0.0)
    silent.handle(request(0), 0.0)
    silent.handle(ack(MissionResult.DENIED), 0.5)
    for k in range(1, 6):
        assert not silent.handle(TIMEOUT, 1.5 * k).done  # waits as long as for any silence
    step = silent.handle(TIMEOUT, 9.0)  # the vehicle stopped for good: the DENIED was meant
    assert isinstance(step.error, UploadRejected) and step.error.result == MissionResult.DENIED
    assert step.error.item == 0


# -- repeats of the answer on the adaptive timer ------------------------------------------------


def test_the_asked_for_item_is_repeated_a_round_trip_later_then_the_vehicle_is_waited_for() -> None:
    config = TransferConfig(item_resends=2, min_item_timeout_s=0.01, item_timeout_s=0.25)
    machine = UploadMachine(items(3), 0, config=config)
    machine.start(0.0)
    machine.handle(request(0), 0.004)  # COUNT -> request: a 4 ms round trip
    step = machine.handle(request(1), 0.008)  # item 0 -> request 1: another
    assert step.deadline == pytest.approx(0.008 + 0.01)  # srtt + 4 rttvar is below the 10 ms floor
    repeats = [machine.handle(TIMEOUT, t) for t in (0.0181, 0.039)]
    assert [[m.seq for m in r.send] for r in repeats] == [[1], [1]]  # type: ignore[attr-defined]
    assert machine.deadline == pytest.approx(1.508)  # two repeats spent: wait for the vehicle
    assert machine.resends == 2 and machine.retries_used == 0 and not repeats[-1].done
    step = machine.handle(request(2), 0.5)  # the vehicle asked again later: served, new repeats
    assert [m.seq for m in step.send] == [2] and step.deadline < 0.6  # type: ignore[attr-defined]
    assert machine.handle(ack(), 0.51).error is None


def test_a_new_request_cancels_the_repeat() -> None:
    machine = UploadMachine(items(3), 0, config=TransferConfig(min_item_timeout_s=0.01))
    machine.start(0.0)
    machine.handle(request(0), 0.001)
    machine.handle(request(1), 0.002)
    machine.handle(request(2), 0.003)  # before the repeat of 1 was due
    assert machine.handle(TIMEOUT, 0.0125).send == ()  # 1's old repeat time: nothing for 1
    step = machine.handle(TIMEOUT, 0.05)
    assert [m.seq for m in step.send] == [2]  # type: ignore[attr-defined]


def test_the_last_item_is_repeated_only_where_a_repeat_gets_the_ack_again() -> None:
    for ask_again, expected in ((True, [[1], [1]]), (False, [[], []])):
        config = TransferConfig(ask_ack_again=ask_again, min_item_timeout_s=0.01)
        machine = UploadMachine(items(2), 0, config=config)
        machine.start(0.0)
        machine.handle(request(0), 0.001)
        machine.handle(request(1), 0.002)
        sent = [[m.seq for m in machine.handle(TIMEOUT, t).send] for t in (0.05, 0.1)]  # type: ignore[attr-defined]
        assert sent == expected, ask_again


def test_repeats_off_is_the_pull_only_upload() -> None:
    machine = UploadMachine(items(3), 0, config=TransferConfig(item_resends=0))
    machine.start(0.0)
    step = machine.handle(request(0), 0.001)
    assert step.deadline == pytest.approx(1.501)
    assert machine.handle(TIMEOUT, 1.0).send == ()


def test_no_round_trip_is_measured_across_a_repeat() -> None:
    # Karn's rule: after a repeat, the next request may answer either sending.
    config = TransferConfig(min_item_timeout_s=0.001, item_timeout_s=0.25)
    machine = UploadMachine(items(3), 0, config=config)
    machine.start(0.0)
    machine.handle(request(0), 0.002)
    srtt = machine.timer.srtt_s
    machine.handle(TIMEOUT, 1.0)  # past every timer: a repeat or a protocol timeout
    machine.handle(request(1), 1.2)
    assert machine.timer.srtt_s == srtt
