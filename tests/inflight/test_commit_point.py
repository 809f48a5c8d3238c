"""The commit point of an in-flight upload to ArduPilot (``daemon.inflight_commit``): an upload
is harmless until it writes its first changed item; there the daemon checks again, and when the
vehicle could read an unwritten changed item before the rest ends, the upload stops there, the
vehicle keeps its old list (read back after ArduPilot's own upload timeout), and the re-plan is
tried again.

Shown three ways: the guard and the commit seq alone; the upload machine and client against the
mock ArduPilot (the items from the commit point on are never sent, the list read back is the old
one); and a flight on the fake clock where the upload's first items stall on the link until an
ArduPlane has passed its target: with the guard the upload stops, the old list is kept and flown
as before (every waypoint once, in order); the same scene without the guard (the code before)
leaves the vehicle flying a list that changed under it (a waypoint flown twice).
"""

from __future__ import annotations

from typing import Any

import pytest

from quicknav_mav.daemon.inflight import InFlightReplanner
from quicknav_mav.daemon.inflight_commit import CommitGuard, commit_seq, moved_m
from quicknav_mav.errors import UploadStopped
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.frames import peek_frame
from quicknav_mav.mavlink.link import Clock, FakeClock, Link
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.messages import MissionAck, MissionItemInt, MissionResult, StatusText
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mission.model import Mission
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_items import Flavour
from quicknav_mav.testing.autopilot_runner import drive_on_fake_clock
from quicknav_mav.testing.reliability import make_mission

from .flying import WAYPOINTS, reached_waypoints
from .rigs import fly_fake, fly_udp

# -- the commit seq and the guard --------------------------------------------------------


def test_the_commit_point_is_the_first_changed_item_in_wire_numbering() -> None:
    old = make_mission(6)
    changed = Mission(items=(*old.items[:3], make_mission(1, offset=50).items[0], *old.items[3:]))
    assert commit_seq(old, changed) == 4  # index 3, ArduPilot seq 4 (home is seq 0)
    assert commit_seq(old, old) == 7  # nothing differs: past the end
    appended = Mission(items=(*old.items, make_mission(1, offset=50).items[0]))
    assert commit_seq(old, appended) == 7  # the first appended item
    # A shorter list is truncated by MISSION_COUNT itself: the commit point is the start.
    assert commit_seq(old, Mission(items=old.items[:4])) == 0


def test_the_guard_lets_the_identical_prefix_through_and_decides_once_at_the_commit_point() -> None:
    asked: list[int] = []

    def check() -> bool:
        asked.append(1)
        return False

    guard = CommitGuard(4, check)
    assert all(guard(seq) for seq in range(4))
    assert asked == []
    assert guard(4) is False and guard(5) is False
    assert asked == [1] and guard.asked_at_seq == 4


def test_moved_is_never_short_of_the_distance() -> None:
    one_km_north = 1000 / 111_194.9  # degrees of latitude (mean radius)
    assert 1000.0 <= moved_m(-35.0, 149.0, -35.0 + one_km_north, 149.0) <= 1002.0


# -- the upload machine and the client against the mock ArduPilot ------------------------


def test_a_stopped_upload_sends_nothing_from_the_commit_point_and_the_old_list_is_read_back() -> None:
    clock = FakeClock()
    ground, vehicle_link = memory_link_pair(clock, names=("ground", "vehicle"))
    mock = MockAutopilot([vehicle_link], clock, flavour=Flavour.ARDUPILOT, mission=make_mission(8, offset=1000))
    old = mock.mission()  # as the vehicle stores it, as the daemon has it (it downloaded it)
    new = Mission(items=(*old.items[:5], *make_mission(3, offset=7).items), home=old.home)
    driver = drive_on_fake_clock(mock, clock)
    sent: list[int] = []
    spy = _Spy(ground, sent)
    client = MissionClient(spy, clock, flavour=Flavour.ARDUPILOT, config=TransferConfig(), vehicle=mock.vehicle)
    guard = CommitGuard(commit_seq(old, new), lambda: False)
    try:
        started = clock.monotonic()
        with pytest.raises(UploadStopped, match="still has its original") as stopped:
            client.upload(new, original=old, guard=guard, flying=True)
        waited = clock.monotonic() - started
    finally:
        driver.stop()
        ground.close()
        vehicle_link.close()
    assert guard.commit == 6 and stopped.value.item == 6
    assert max(sent) == 5  # items 0..5 went (the identical prefix), not one from the commit point on
    assert not mock.kept(old) != mock.mission()  # the vehicle holds the old list
    # ArduPilot has no cancel: the client waited out its 8 s upload timeout before the read-back
    # (a download while it still receives would be DENIED).
    assert waited >= 8.0
    # ... and said so, as ArduPilot does (MissionItemProtocol_Waypoints::timeout, then the ACK).
    assert "Mission upload timeout" in spy.texts
    assert MissionResult.OPERATION_CANCELLED in spy.acks


class _Spy:
    """A link that notes the seq of every MISSION_ITEM_INT sent through it, and the vehicle's
    STATUSTEXTs and MISSION_ACK results."""

    def __init__(self, inner: Link, sent: list[int]) -> None:
        self.inner, self.sent = inner, sent
        self.codec = MavCodec(0, 0)
        self.texts: list[str] = []
        self.acks: list[int] = []

    def send(self, data: bytes) -> None:
        peek = peek_frame(data)
        if peek is not None and peek.kind is MissionItemInt:
            self.sent.append(peek.seq)
        self.inner.send(data)

    def recv(self, timeout_s: float) -> bytes:
        data = self.inner.recv(timeout_s)
        for message in self.codec.feed(data):
            if isinstance(message, StatusText):
                self.texts.append(message.text)
            elif isinstance(message, MissionAck):
                self.acks.append(message.result)
        return data

    def close(self) -> None:
        self.inner.close()

    @property
    def closed(self) -> bool:
        return self.inner.closed


# -- in flight: a stall before the commit point ------------------------------------------


class _StallItem:
    """Drops every sending of MISSION_ITEM_INT ``seq`` for ``for_s`` after the first one: the
    upload's identical prefix stalls on the link (an outage) while the vehicle flies on."""

    def __init__(self, inner: Link, clock: Clock, *, seq: int, for_s: float) -> None:
        self.inner, self.clock, self.seq, self.for_s = inner, clock, seq, for_s
        self.until: float | None = None
        self.dropped = 0

    def send(self, data: bytes) -> None:
        peek = peek_frame(data)
        if peek is not None and peek.kind is MissionItemInt and peek.seq == self.seq:
            now = self.clock.monotonic()
            if self.until is None:
                self.until = now + self.for_s
            if now < self.until:
                self.dropped += 1
                return
        self.inner.send(data)

    def recv(self, timeout_s: float) -> bytes:
        return self.inner.recv(timeout_s)

    def close(self) -> None:
        self.inner.close()

    @property
    def closed(self) -> bool:
        return self.inner.closed

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)  # what else the daemon asks of its link (UDP: addresses)


def _stalled_flight(*, udp: bool = False) -> tuple[Any, _StallItem]:
    made: list[_StallItem] = []

    def wrap(link: Link, clock: Clock) -> Link:
        # Item 2 is the first of the prefix (home 0, takeoff 1): 7.5 s of outage, under
        # ArduPilot's 8 s upload timeout; the Plane, 140 m from its target at 20 m/s (40 m/s
        # over UDP, sped up twice), passes it meanwhile.
        made.append(_StallItem(link, clock, seq=2, for_s=7.5))
        return made[-1]

    run = fly_udp("plane", "ahead", speedup=2.0, wrap=wrap) if udp else fly_fake("plane", "ahead", wrap=wrap)
    return run, made[0]


def _events(caplog: pytest.LogCaptureFixture, name: str) -> list[Any]:
    return [r for r in caplog.records if getattr(r, "event", None) == name]


@pytest.mark.timeout(180)
@pytest.mark.parametrize("udp", [False, True], ids=["memory", "udp"])
def test_a_stall_before_the_commit_point_stops_the_upload_and_the_old_list_is_flown_as_before(
    caplog: pytest.LogCaptureFixture, udp: bool
) -> None:
    caplog.set_level("INFO", logger="quicknav_mav.daemon")
    run, stall = _stalled_flight(udp=udp)
    assert stall.dropped > 0
    stops = _events(caplog, "inflight_upload_stopped")
    assert len(stops) >= 1
    first = stops[0]
    assert first.commit_seq == 5  # the first avoidance point, after the target (3) and the DO item (4)
    assert "still has its original" in first.error  # read back after ArduPilot's timeout
    commit = _events(caplog, "inflight_commit_point")[0]
    assert commit.go is False and "target" in commit.why  # it would reach it before the rest was written
    assert any(
        t == "QuickNav: crane-1 item 3: upload stopped; kept" for t in run.texts
    ), run.texts
    # Flown as before: every original waypoint once and in order, nothing twice.
    assert reached_waypoints(run.mock) == WAYPOINTS


@pytest.mark.timeout(180)
@pytest.mark.parametrize("udp", [False, True], ids=["memory", "udp"])
def test_without_the_guard_the_same_stall_leaves_the_vehicle_flying_a_half_written_list(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture, udp: bool
) -> None:
    # The code before the commit point: the upload went on whatever the vehicle had done.
    monkeypatch.setattr(InFlightReplanner, "_commit_guard", lambda self, *args: None)
    caplog.set_level("INFO", logger="quicknav_mav.daemon")
    run, stall = _stalled_flight(udp=udp)
    assert stall.dropped > 0
    assert _events(caplog, "inflight_upload_stopped") == []
    reached = reached_waypoints(run.mock)
    # The Plane read the old items past its target while the upload had not written them, then
    # the new list under it: it flies a waypoint again (or skips one) rather than the list once.
    assert reached != WAYPOINTS, reached
