"""MissionClient against the mock autopilot's real firmware timers, on a fake clock: uploads wait
out the vehicle's own re-requests, a lost download ACK does not cost PX4's 5 s, and a caller that
holds the vehicle's list is not made to read it again."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from quicknav_mav.errors import LinkTimeout
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link import Clock, Link
from quicknav_mav.mavlink.link_peer import upload_config
from quicknav_mav.mavlink.messages import Message, MissionAck, MissionRequest, MissionRequestList
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.mission.model import Mission, MissionType
from quicknav_mav.testing.reliability import make_mission

from .conftest import LinkRig

SHORT = TransferConfig(timeout_s=0.25, item_timeout_s=0.05, retries=2)


class Filter:
    """A ``Link`` around the client's end that drops chosen messages, each way, and counts sends."""

    def __init__(
        self,
        inner: Link,
        clock: Clock,
        *,
        drop_in: Callable[[Message], bool] = lambda m: False,
        drop_out: Callable[[Message], bool] = lambda m: False,
    ) -> None:
        self.inner = inner
        self.clock = clock
        self.drop_in = drop_in
        self.drop_out = drop_out
        self.sent: list[Message] = []
        self._in, self._out = MavCodec(0, 0), MavCodec(0, 0)

    @property
    def closed(self) -> bool:
        return self.inner.closed

    def send(self, data: bytes) -> None:
        messages = self._out.feed(data)
        self.sent.extend(messages)
        if not any(self.drop_out(m) for m in messages):
            self.inner.send(data)

    def recv(self, timeout_s: float) -> bytes:
        deadline = self.clock.monotonic() + timeout_s
        while True:
            chunk = self.inner.recv(max(deadline - self.clock.monotonic(), 0.0))
            if not any(self.drop_in(m) for m in self._in.feed(chunk)):
                return chunk
            if self.clock.monotonic() >= deadline:
                raise LinkTimeout("dropped")

    def close(self) -> None:
        self.inner.close()


def first(n: int, match: Callable[[Message], bool]) -> Callable[[Message], bool]:
    """True for the first ``n`` messages that ``match``."""
    left = [n]

    def drop(message: Message) -> bool:
        if left[0] and match(message):
            left[0] -= 1
            return True
        return False

    return drop


def test_short_timeouts_get_enough_retries_for_the_vehicle_to_ask_again() -> None:
    ardupilot = upload_config(SHORT, Flavour.ARDUPILOT)
    assert ardupilot.timeout_s * (ardupilot.retries + 1) >= 3.5  # three of ArduPilot's 1 s re-requests
    assert ardupilot.ignore_invalid_sequence and not ardupilot.ask_ack_again
    px4 = upload_config(SHORT, Flavour.PX4)
    assert px4.retries == 3 and not px4.ignore_invalid_sequence  # 1 s covers PX4's 0.25 s x 3.5
    assert (
        upload_config(TransferConfig(timeout_s=0.25, retries=6), Flavour.PX4).retries == 6
    )  # enough already
    assert upload_config(TransferConfig(), Flavour.ARDUPILOT).retries == 5  # the defaults allow 9 s


def test_an_upload_waits_for_ardupilots_one_second_re_requests(memory_rig: LinkRig) -> None:
    """Two requests for item 2 are lost: only ArduPilot's own re-requests, 1 s apart, move the
    upload on. Client timeouts of 0.25 s x 3 alone would call the vehicle silent after 0.75 s."""
    clock = memory_rig.clock
    ap = memory_rig.autopilot(flavour="ardupilot")  # the firmware's timers: 1 s re-request, 8 s give-up
    lossy = Filter(
        memory_rig.ground, clock, drop_in=first(2, lambda m: isinstance(m, MissionRequest) and m.seq == 2)
    )
    client = MissionClient(lossy, clock, config=SHORT, attempts=1)
    start = clock.monotonic()
    report = client.upload(make_mission(5))
    assert report.verified and report.attempts == 1
    assert clock.monotonic() - start >= 2.0  # two of the vehicle's re-request periods
    assert len(ap.mission().items) == 5


def test_px4_kept_busy_by_our_lost_download_ack_is_freed_at_once(memory_rig: LinkRig) -> None:
    """PX4 stays in its download state until the downloader's MISSION_ACK: when ours is lost, the
    next MISSION_COUNT is refused as busy. The client says the ACK again instead of waiting 5 s."""
    clock = memory_rig.clock
    memory_rig.autopilot(flavour="px4")
    lossy = Filter(memory_rig.ground, clock, drop_out=first(1, lambda m: isinstance(m, MissionAck)))
    client = MissionClient(lossy, clock, config=SHORT)
    start = clock.monotonic()
    report = client.upload(make_mission(4))
    assert report.verified and report.attempts == 2
    assert clock.monotonic() - start < 2.0  # not busy_wait_s (5 s)


def _list_requests(link: Filter) -> int:
    return sum(1 for m in link.sent if isinstance(m, MissionRequestList) and m.mission_type == 0)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_upload_with_the_original_in_hand_does_not_read_the_vehicle_first(
    memory_rig: LinkRig, flavour: str
) -> None:
    clock = memory_rig.clock
    memory_rig.autopilot(flavour=flavour, mission=make_mission(3))
    counted = Filter(memory_rig.ground, clock)
    client = MissionClient(counted, clock)
    held = client.download()
    assert _list_requests(counted) == 1
    report = client.upload(make_mission(6), original=held)
    assert report.verified and report.original is held
    assert _list_requests(counted) == 2  # the read-back only
    client.upload(make_mission(2))
    assert _list_requests(counted) == 4  # without it: read first, then the read-back


def test_an_original_of_another_list_type_is_refused(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(flavour="px4")
    client = MissionClient(memory_rig.ground, memory_rig.clock)
    fence = Mission(items=(), mission_type=MissionType.FENCE)
    with pytest.raises(ValueError, match="FENCE"):
        client.upload(make_mission(2), original=fence)
