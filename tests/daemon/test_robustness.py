"""Back-off on DENIED, shutdown in the middle of an upload, reconnection, own-upload ids."""

from __future__ import annotations

import logging

import pytest

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.service import BUSY_WINDOW_S
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link import Link
from quicknav_mav.mavlink.messages import MissionCount, MissionItemInt, MissionRequestList
from quicknav_mav.mission.model import MissionType

from .helpers import CLEAR, CROSSING, fake_rig
from .test_service import strip


class SendHook:
    """A link that calls ``on_frame(message)`` for every message the daemon sends."""

    def __init__(self, inner: Link, on_message) -> None:
        self.inner = inner
        self._codec = MavCodec(0, 0)
        self._on_message = on_message

    @property
    def closed(self) -> bool:
        return self.inner.closed

    def send(self, data: bytes) -> None:
        for message in self._codec.feed(data):
            self._on_message(message)
        self.inner.send(data)

    def recv(self, timeout_s: float) -> bytes:
        return self.inner.recv(timeout_s)

    def close(self) -> None:
        self.inner.close()


def test_denied_while_another_sender_uploads_is_read_again_soon_until_it_ends(caplog) -> None:
    caplog.set_level(logging.INFO, logger="quicknav_mav.daemon")
    with fake_rig("ardupilot", mission=CLEAR) as rig:
        daemon = rig.daemon()
        gcs = MavCodec(255, 190)

        def stalled_upload() -> None:  # a ground station that starts an upload and goes quiet
            rig.gcs.send(gcs.encode(MissionCount(target_system=1, target_component=1, count=5)))

        rig.at_time(2.0, stalled_upload)
        rig.at_time(30.0, rig.stop.request)
        daemon.run()
        retries = [r.at for r in daemon.stats.outcomes if r.outcome is Outcome.RETRY]
        assert all(r.busy for r in daemon.stats.outcomes if r.outcome is Outcome.RETRY)
        # ArduPilot DENIES every read while the upload is open (8 s, until its timeout drops
        # it): read again every ``busy_retry`` (0.2 s) for ``BUSY_WINDOW_S``, then backed off
        # as before (a stalled upload is about to be dropped, leaving a half-written list).
        soon = [t for t in retries if t - retries[0] < BUSY_WINDOW_S]
        assert len(soon) >= 15
        assert max(b - a for a, b in zip(soon, soon[1:], strict=False)) < 0.5
        later = [t for t in retries if t - retries[0] >= BUSY_WINDOW_S]
        gaps = [b - a for a, b in zip(later, later[1:], strict=False)]
        assert gaps and gaps[0] >= 1.0 and all(b > a for a, b in zip(gaps, gaps[1:], strict=False))
        # ... and the first read it accepts, soon after the upload ended, reads the list again.
        assert daemon.stats.outcomes[-1].outcome in (Outcome.UNCHANGED, Outcome.CLEAR)
        # A busy autopilot is expected while a ground station uploads: told once, not warned about.
        busy = [r for r in caplog.records if getattr(r, "event", None) == "download_failed"]
        assert len(busy) == 1
        assert busy[0].levelno == logging.INFO and "another transfer" in busy[0].getMessage()


def test_an_upload_that_ends_is_read_within_busy_retry_of_its_end() -> None:
    with fake_rig("ardupilot", mission=CLEAR) as rig:
        daemon = rig.daemon()
        gcs = MavCodec(255, 190)
        done = rig.clock.monotonic() + 3.5

        def begin() -> None:  # a ground station's upload of home alone, its item sent at ``done``
            rig.gcs.send(gcs.encode(MissionCount(target_system=1, target_component=1, count=1)))

        def item() -> None:
            rig.gcs.send(
                gcs.encode(MissionItemInt(target_system=1, target_component=1, seq=0, frame=0, command=16))
            )

        rig.at_time(2.0, begin)
        rig.at_time(3.5, item)
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
        retries = [r for r in daemon.stats.outcomes if r.outcome is Outcome.RETRY]
        assert retries and all(r.busy and r.at < done for r in retries)  # refused while it lasted
        read = next(r for r in daemon.stats.outcomes if r.at > done)
        assert read.outcome is not Outcome.RETRY and read.items_before == 0  # the uploaded list
        assert read.at - done <= 0.2 + 0.05  # ``busy_retry`` after the upload's end, not 1-2 s


def _stop_when_uploading(rig, times: int):
    """``times`` stop requests as the first MISSION upload starts (not again at a restore's)."""
    fired: list[bool] = []

    def on_message(message) -> None:
        if isinstance(message, MissionCount) and message.mission_type == MissionType.MISSION and not fired:
            fired.append(True)
            for _ in range(times):
                rig.stop.request("SIGTERM received")

    rig.companion_links[0] = SendHook(rig.companion_links[0], on_message)


def test_a_stop_during_an_upload_finishes_it_first() -> None:
    with fake_rig("ardupilot", mission=CROSSING) as rig:
        _stop_when_uploading(rig, 1)
        daemon = rig.daemon()
        assert daemon.run() == 0
        assert rig.stop.requested
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        held = rig.mock.mission()
        assert len(held.items) > len(CROSSING.items)  # the complete, verified rewrite


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_forced_stop_during_an_upload_restores_the_original(flavour: str) -> None:
    with fake_rig(flavour, mission=CROSSING) as rig:
        sent: list[tuple[float, object]] = []
        _stop_when_uploading(rig, 2)
        rig.companion_links[0] = SendHook(
            rig.companion_links[0], lambda m: sent.append((rig.clock.monotonic(), m))
        )
        daemon = rig.daemon()
        assert daemon.run() == 0
        assert daemon.stats.outcomes[-1].outcome is Outcome.ABORTED
        # ArduPilot truncated its list at MISSION_COUNT; PX4 never swapped the cut upload in.
        assert strip(rig.mock.mission()) == strip(rig.mock.kept(CROSSING))
        assert not rig.mock.busy()
        counts = [
            i
            for i, (_, m) in enumerate(sent)
            if isinstance(m, MissionCount) and m.mission_type == MissionType.MISSION
        ]
        before_restore = [m for _, m in sent[counts[0] + 1 : counts[-1]]]
        if flavour == "ardupilot":
            # The same sender restarts the upload with the original at once: no list read
            # first, which ArduPilot would DENY until its 8 s upload timeout.
            assert len(counts) == 2 and not any(isinstance(m, MissionRequestList) for m in before_restore)
            assert sent[counts[1]][0] - sent[counts[0]][0] < 2.0
        else:  # the staged upload was dropped: PX4 still holds the original, nothing to upload
            assert len(counts) == 1


def test_the_daemon_reconnects_when_the_link_drops() -> None:
    with fake_rig("px4", mission=CLEAR, companions=2) as rig:
        daemon = rig.daemon()
        rig.at_time(3.0, rig.companion_links[0].close)
        rig.at_time(6.0, lambda: rig.mock.load(CROSSING))
        rig.at_time(15.0, rig.stop.request)
        daemon.run()
        assert daemon.stats.connections == 2
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        assert len(rig.mock.mission().items) > len(CROSSING.items)


def test_the_daemon_reconnects_when_the_autopilot_goes_silent() -> None:
    with fake_rig("px4", mission=CLEAR, companions=2) as rig:
        daemon = rig.daemon(reconnect_after=3.0, timeout=0.5)
        first = rig.companion_links[0]

        def mute() -> None:  # the radio link dies: nothing arrives any more
            first.set_receiver(lambda data: None)  # type: ignore[attr-defined]

        rig.at_time(2.0, mute)
        rig.at_time(20.0, rig.stop.request)
        daemon.run()
        assert daemon.stats.connections == 2


def test_px4_own_upload_is_recognised_by_its_plan_id() -> None:
    with fake_rig("px4", mission=CROSSING) as rig:
        daemon = rig.daemon()
        rig.at_time(12.0, rig.stop.request)
        daemon.run()
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        own_id = rig.mock.opaque_id()
        assert own_id != 0 and own_id in daemon.watcher.own_ids
        assert daemon.watcher.alarms == 0  # our own id in MISSION_CURRENT was no alarm
        later = daemon.stats.outcomes[1:]
        assert later and all(r.outcome is Outcome.UNCHANGED for r in later)


def test_a_ground_station_upload_on_px4_is_noticed_by_its_plan_id_before_the_poll() -> None:
    with fake_rig("px4", mission=CLEAR) as rig:
        daemon = rig.daemon(poll_interval=60.0)
        rig.at_time(3.0, lambda: rig.mock.load(CROSSING))
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
        uploaded = [r for r in daemon.stats.outcomes if r.outcome is Outcome.UPLOADED]
        start = 1000.0  # the fake clock's start
        assert uploaded and uploaded[0].at <= start + 3.0 + 1.5  # MISSION_CURRENT comes at 1 Hz
        assert daemon.watcher.alarms >= 1


def test_the_daemon_reads_the_vehicle_once_per_rewrite() -> None:
    """The mission a check downloaded is the original of its upload: no second read first."""
    from quicknav_mav.mavlink.messages import MissionRequestList

    with fake_rig("px4", mission=CROSSING) as rig:
        reads: list[float] = []

        def on_message(message) -> None:
            if isinstance(message, MissionRequestList) and message.mission_type == MissionType.MISSION:
                reads.append(rig.clock.monotonic())

        rig.companion_links[0] = SendHook(rig.companion_links[0], on_message)
        daemon = rig.daemon(once=True)
        assert daemon.run() == 0
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        assert len(reads) == 2  # the check's download and the upload's read-back, nothing else


def test_a_ground_station_upload_under_way_is_not_lost() -> None:
    """A ground station starts uploading right after the daemon read the mission: ArduPilot
    denies the daemon's upload (the uploader holds the lock), and the newer mission is the one
    rewritten once the ground station is done."""
    from quicknav_mav.mavlink.messages import MissionAck

    from .helpers import OTHER_CROSSING

    gcs = MavCodec(255, 190)
    with fake_rig("ardupilot", mission=CROSSING) as rig:
        started = []

        def on_message(message) -> None:
            # The daemon's download ends with its MISSION_ACK: the ground station begins now.
            if isinstance(message, MissionAck) and not started:
                started.append(rig.clock.monotonic())
                rig.gcs.send(gcs.encode(MissionCount(target_system=1, target_component=1, count=4)))

        def ground_station_done() -> None:
            rig.mock.load(OTHER_CROSSING)  # as if its upload had completed

        rig.companion_links[0] = SendHook(rig.companion_links[0], on_message)
        daemon = rig.daemon()
        rig.at_time(9.0, ground_station_done)  # ArduPilot has dropped the silent upload by then
        rig.at_time(25.0, rig.stop.request)
        daemon.run()
        outcomes = [r.outcome for r in daemon.stats.outcomes]
        assert outcomes[0] is Outcome.RETRY  # DENIED: the ground station's upload holds the lock
        assert outcomes.count(Outcome.UPLOADED) == 1
        held = rig.mock.mission()
        assert len(held.items) > len(OTHER_CROSSING.items)
        flown = iter(strip(held))
        assert all(item in flown for item in strip(OTHER_CROSSING))  # the newer mission, rewritten
