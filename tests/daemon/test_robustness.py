"""Back-off on DENIED, shutdown in the middle of an upload, reconnection, own-upload ids."""

from __future__ import annotations

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link import Link
from quicknav_mav.mavlink.messages import MissionCount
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


def test_denied_while_another_sender_uploads_backs_off_exponentially() -> None:
    with fake_rig("ardupilot", mission=CLEAR) as rig:
        daemon = rig.daemon()
        gcs = MavCodec(255, 190)

        def stalled_upload() -> None:  # a ground station that starts an upload and goes quiet
            rig.gcs.send(gcs.encode(MissionCount(target_system=1, target_component=1, count=5)))

        rig.at_time(2.0, stalled_upload)
        rig.at_time(30.0, rig.stop.request)
        daemon.run()
        retries = [r.at for r in daemon.stats.outcomes if r.outcome is Outcome.RETRY]
        assert len(retries) >= 3
        gaps = [b - a for a, b in zip(retries, retries[1:], strict=False)]
        assert all(later > earlier for earlier, later in zip(gaps, gaps[1:], strict=False))
        # ArduPilot drops the stalled upload after 8 s; the daemon then reads the list again.
        assert daemon.stats.outcomes[-1].outcome in (Outcome.UNCHANGED, Outcome.CLEAR)


def _stop_when_uploading(rig, times: int):
    def on_message(message) -> None:
        if isinstance(message, MissionCount) and message.mission_type == MissionType.MISSION:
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


def test_a_forced_stop_during_an_upload_restores_the_original() -> None:
    with fake_rig("ardupilot", mission=CROSSING) as rig:
        _stop_when_uploading(rig, 2)
        daemon = rig.daemon()
        assert daemon.run() == 0
        assert daemon.stats.outcomes[-1].outcome is Outcome.ABORTED
        # ArduPilot truncated its list at MISSION_COUNT; the daemon put the original back.
        assert strip(rig.mock.mission()) == strip(CROSSING)
        assert not rig.mock.busy()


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


def test_an_upload_between_our_read_and_our_upload_is_put_back_and_rewritten() -> None:
    from .helpers import OTHER_CROSSING

    with fake_rig("px4", mission=CROSSING) as rig:
        raced = []

        def on_message(message) -> None:
            # The first time the daemon starts its upload's own read of the vehicle, a ground
            # station has just replaced the mission (loaded directly, as if uploaded).
            from quicknav_mav.mavlink.messages import MissionRequestList

            if isinstance(message, MissionRequestList) and len(raced) == 1:
                rig.mock.load(OTHER_CROSSING)
            if isinstance(message, MissionRequestList):
                raced.append(message)

        rig.companion_links[0] = SendHook(rig.companion_links[0], on_message)
        daemon = rig.daemon()
        rig.at_time(10.0, rig.stop.request)
        daemon.run()
        held = rig.mock.mission()
        # The newer mission was not lost: it is the one that ends up rewritten.
        assert len(held.items) > len(OTHER_CROSSING.items)
        flown = iter(strip(held))
        assert all(item in flown for item in strip(OTHER_CROSSING))  # its items, in order
        outcomes = [r.outcome for r in daemon.stats.outcomes]
        assert Outcome.RETRY in outcomes  # the race was seen and undone
        assert outcomes.count(Outcome.UPLOADED) == 1
