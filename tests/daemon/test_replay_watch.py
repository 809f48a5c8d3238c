"""The watcher fed from recorded logs through the replay link."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.daemon.offline import watch_link
from quicknav_mav.daemon.watcher import Reason
from quicknav_mav.mavlink.link import FakeClock, RealClock
from quicknav_mav.mavlink.replay import ReplayLink, read_records

CORPUS = Path(__file__).resolve().parents[2].parent / "shared" / "corpus" / "tlog"
LOG = CORPUS / "dronekit__examples-flight_replay-flight.tlog"
if not LOG.exists():  # a checkout without the shared corpus next to it
    LOG = Path(__file__).resolve().parents[1] / "data" / "corpus" / "tlog" / LOG.name


@pytest.fixture(scope="module")
def corpus_records():
    # The issue asks for this recording to be read end to end: without it the test fails (a
    # missing corpus must not pass unnoticed as a skip).
    assert LOG.exists(), (
        f"the corpus log {LOG.name} is missing: put the shared corpus next to the checkout "
        f"(../shared/corpus/tlog/) or copy the file to tests/data/corpus/tlog/"
    )
    return read_records(LOG)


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
