"""The watcher fed from recorded logs through the replay link."""

from __future__ import annotations

import pytest

from quicknav_mav.daemon.offline import watch_link
from quicknav_mav.daemon.watcher import Reason
from quicknav_mav.mavlink.link import FakeClock, RealClock
from quicknav_mav.mavlink.replay import ReplayLink, read_records
from tests.formats.corpus import flight_log


@pytest.fixture(scope="module")
def corpus_records():
    # The issue asks for this recording to be read end to end: ``flight_log`` fails, never
    # skips, when it is missing.
    return read_records(flight_log())


def test_corpus_flight_is_read_end_to_end_without_a_false_alarm(corpus_records) -> None:
    clock = FakeClock(0.0)
    replay = watch_link(ReplayLink(corpus_records, clock), clock, poll_interval_s=60.0)
    assert replay.messages == len(corpus_records) == 75_477
    assert replay.duration_s == pytest.approx(1377.0, abs=1.0)  # the recorded 23 minutes
    assert replay.alarms == []
    polls = [c for c in replay.checks if c.reasons == {Reason.POLL}]
    assert len(polls) == pytest.approx(1377 / 60, abs=1)


def test_untimed_replay_delivers_every_frame_back_to_back(corpus_records) -> None:
    clock = RealClock()
    link = ReplayLink(corpus_records[:5000], clock, timing=False)
    replay = watch_link(link, clock)
    assert replay.messages == 5000 and replay.alarms == []


def test_timed_replay_needs_a_fake_clock(corpus_records) -> None:
    with pytest.raises(TypeError):
        ReplayLink(corpus_records, RealClock())
