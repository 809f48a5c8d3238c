"""The daemon notices a ground station's upload on a Copter that streams nothing unasked.

ArduCopter's SRn_EXT_STAT defaults to 0 (``GCS_MAVLink_Parameters.cpp``): on the companion's
port no MISSION_CURRENT comes unless the companion asks. The daemon asks (SET_MESSAGE_INTERVAL,
2 Hz by default), so a list of another length changes MISSION_CURRENT.total within half a
second; a list of the same length is found by the full poll, within ``full_poll_interval``
(ArduPilot gives no plan id; PX4's MISSION_COUNT does, and every light poll compares it). On the fake
clock these are exact times, not timings: what is checked is when the daemon reacts.
"""

from __future__ import annotations

import logging
from typing import Any

import pytest

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.streams import StreamRequest
from quicknav_mav.daemon.watcher import Reason
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.messages import CommandAck, CommandLong, OtherMessage
from quicknav_mav.mission.model import MissionType

from .helpers import CLEAR, CROSSING, OTHER_CROSSING, fake_rig

DEFAULTS = {
    "poll_interval": 5.0,
    "full_poll_interval": 15.0,
    "idle": 0.5,
}  # the daemon's defaults (helpers.settings speeds them up)


def uploads_seen(daemon: object) -> list[tuple[float, frozenset[Reason]]]:
    return [(r.at, r.reasons) for r in daemon.stats.outcomes if r.outcome is Outcome.UPLOADED]  # type: ignore[attr-defined]


def test_a_list_of_another_length_is_noticed_within_two_seconds() -> None:
    with fake_rig(vehicle="copter", mission=CLEAR) as rig:
        daemon = rig.daemon(**DEFAULTS)
        loaded: list[float] = []

        def ground_station_upload() -> None:
            loaded.append(rig.clock.monotonic())
            rig.mock.load(OTHER_CROSSING)  # three items where there were two

        rig.at_time(7.3, ground_station_upload)
        rig.at_time(12.0, rig.stop.request)
        daemon.run()
        assert rig.mock.streams.intervals_ms == [0, 500]  # asked for, on the companion's port only
        (at, reasons), *_ = uploads_seen(daemon)
        assert Reason.TOTAL_CHANGED in reasons
        assert at - loaded[0] <= 2.0


def test_without_asking_only_the_poll_notices_it() -> None:
    """The same vehicle with ``mission_current_rate: 0``: nothing streams, the poll finds it."""
    with fake_rig(vehicle="copter", mission=CLEAR) as rig:
        daemon = rig.daemon(**DEFAULTS, mission_current_rate=0.0)
        loaded = rig.clock.monotonic() + 7.3
        rig.at_time(7.3, lambda: rig.mock.load(OTHER_CROSSING))
        rig.at_time(16.0, rig.stop.request)
        daemon.run()
        assert rig.mock.streams.intervals_ms == [0, 0]
        (at, reasons), *_ = uploads_seen(daemon)
        assert reasons == {Reason.POLL} and at - loaded > 2.0


def test_a_list_of_the_same_length_is_noticed_by_the_full_poll_on_ardupilot() -> None:
    """ArduPilot's MISSION_COUNT has no plan id: between full polls a list of the same length
    looks the same, so it is found by the next full poll, within ``full_poll_interval``."""
    assert len(CLEAR.items) == len(CROSSING.items)  # a clear list, then a crossing one as long
    with fake_rig(vehicle="copter", mission=CLEAR) as rig:
        daemon = rig.daemon(**DEFAULTS)
        loaded = rig.clock.monotonic() + 21.3
        rig.at_time(21.3, lambda: rig.mock.load(CROSSING))
        rig.at_time(40.0, rig.stop.request)
        daemon.run()
        seen = uploads_seen(daemon)
        later = [(at, reasons) for at, reasons in seen if at >= loaded]
        assert later, seen
        at, reasons = later[0]
        assert reasons == {Reason.POLL} and at - loaded <= DEFAULTS["full_poll_interval"]


def test_a_list_of_the_same_length_is_noticed_by_its_plan_id_on_px4() -> None:
    """PX4's MISSION_COUNT carries the plan's CRC32: every light poll can tell. MISSION_CURRENT
    (which carries it too) is stopped here so that only the poll can notice."""
    assert len(CLEAR.items) == len(CROSSING.items)
    with fake_rig("px4", mission=CLEAR) as rig:
        daemon = rig.daemon(**DEFAULTS)

        def silence() -> None:
            for port in range(len(rig.mock.ports)):
                rig.mock.streams.set_interval(port, 0, rig.clock.monotonic())

        rig.at_time(3.0, silence)
        loaded = rig.clock.monotonic() + 21.3
        rig.at_time(21.3, lambda: rig.mock.load(CROSSING))
        rig.at_time(30.0, rig.stop.request)
        daemon.run()
        later = [(at, reasons) for at, reasons in uploads_seen(daemon) if at >= loaded]
        assert later, uploads_seen(daemon)
        at, reasons = later[0]
        assert reasons == {Reason.POLL} and at - loaded <= DEFAULTS["poll_interval"]


@pytest.mark.parametrize(("flavour", "vehicle"), [("ardupilot", "copter"), ("px4", "px4-mc")])
def test_an_unchanged_vehicle_is_asked_for_its_count_and_read_only_by_the_full_poll(
    monkeypatch: pytest.MonkeyPatch, flavour: str, vehicle: str
) -> None:
    """60 s of polls every 5 s: ArduPilot's list is downloaded by the start-up check and the full
    poll every 15 s (and its fence with it the first time); PX4's only at the start, its plan id
    saying the rest."""
    reads: list[tuple[MissionType, str]] = []
    counts: list[MissionType] = []
    download, count = MissionClient.download, MissionClient.count

    def recording(self: MissionClient, mission_type: MissionType = MissionType.MISSION, **kwargs: Any) -> Any:
        reads.append((mission_type, kwargs.get("phase", "download")))
        return download(self, mission_type, **kwargs)

    def counting(self: MissionClient, mission_type: MissionType = MissionType.MISSION) -> Any:
        counts.append(mission_type)
        return count(self, mission_type)

    monkeypatch.setattr(MissionClient, "download", recording)
    monkeypatch.setattr(MissionClient, "count", counting)
    with fake_rig(flavour, vehicle=vehicle, mission=CLEAR) as rig:
        daemon = rig.daemon(**DEFAULTS)
        rig.at_time(62.0, rig.stop.request)
        daemon.run()
    missions = [r for r in reads if r[0] is MissionType.MISSION]
    assert len(missions) == (1 + 4 if flavour == "ardupilot" else 1), reads  # full at 15, 30, 45, 60 s
    assert counts.count(MissionType.MISSION) + len(missions) - 1 >= 11, counts  # a poll every 5 s
    assert all(outcome is Outcome.UNCHANGED for outcome in [r.outcome for r in daemon.stats.outcomes][1:])


# ---- the request itself --------------------------------------------------------------------------


def ack(result: int) -> CommandAck:
    message = CommandAck(command=511, result=result)
    object.__setattr__(message, "src_system", 1)
    object.__setattr__(message, "src_component", 1)
    return message


def test_an_accepted_interval_is_logged(caplog: pytest.LogCaptureFixture) -> None:
    request = StreamRequest((1, 1), rate_hz=2.0)
    (sent,) = request.start(0.0)
    assert isinstance(sent, CommandLong) and sent.command == 511 and sent.params[:2] == (42.0, 500_000.0)
    with caplog.at_level(logging.INFO, logger="quicknav_mav.daemon"):
        assert request.handle(ack(0)) == []
    assert request.outcome == "set_message_interval" and request.deadline() is None
    assert "MAV_CMD_SET_MESSAGE_INTERVAL: accepted" in caplog.text


def test_a_refused_interval_falls_back_to_request_data_stream(caplog: pytest.LogCaptureFixture) -> None:
    request = StreamRequest((1, 1), rate_hz=2.0)
    request.start(0.0)
    with caplog.at_level(logging.INFO, logger="quicknav_mav.daemon"):
        (fallback,) = request.handle(ack(4))  # PX4: FAILED, no such stream
    assert isinstance(fallback, OtherMessage) and fallback.name == "REQUEST_DATA_STREAM"
    assert dict(fallback.fields)["req_stream_id"] == 2 and dict(fallback.fields)["start_stop"] == 1
    assert request.outcome == "request_data_stream"
    assert "SET_MESSAGE_INTERVAL answered FAILED; asked with REQUEST_DATA_STREAM" in caplog.text


def test_no_ack_is_asked_again_then_falls_back() -> None:
    request = StreamRequest((1, 1), rate_hz=2.0, timeout_s=1.0, attempts=2)
    request.start(0.0)
    assert request.poll(0.5) == []
    (again,) = request.poll(1.0)
    assert isinstance(again, CommandLong) and again.confirmation == 1
    (fallback,) = request.poll(2.0)
    assert isinstance(fallback, OtherMessage) and request.outcome == "request_data_stream"
    assert request.handle(ack(0)) == []  # too late: the fallback stands


def test_another_systems_ack_is_not_ours() -> None:
    request = StreamRequest((1, 1))
    request.start(0.0)
    message = CommandAck(command=511, result=0)
    object.__setattr__(message, "src_system", 2)
    object.__setattr__(message, "src_component", 1)
    assert request.handle(message) == [] and request.outcome is None


def test_the_daemon_on_px4_falls_back_and_still_hears_mission_current(
    caplog: pytest.LogCaptureFixture,
) -> None:
    with fake_rig("px4", mission=CLEAR) as rig:
        daemon = rig.daemon(**DEFAULTS)
        rig.at_time(4.0, rig.stop.request)
        with caplog.at_level(logging.INFO, logger="quicknav_mav.daemon"):
            daemon.run()
    assert "SET_MESSAGE_INTERVAL answered FAILED; asked with REQUEST_DATA_STREAM" in caplog.text
    assert rig.mock.streams.intervals_ms == [1000, 1000]  # PX4's own 1 Hz, on every link
