"""Busy polling: a socket link's ``recv`` looks for the next chunk before it sleeps, while that pays.

``link.BusyPoll`` decides; ``UdpLink`` and ``TcpLink`` use it; ``MissionClient`` turns it on for
the length of a transfer (``TransferConfig.busy_poll_s``) and back off afterwards. Times here
are lower bounds only (a sleep lasts at least what it was asked for), never "fast enough".
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from quicknav_mav.errors import LinkClosed, LinkTimeout
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import BusyPoll, BusyPolling
from quicknav_mav.mavlink.link_tcp import TcpLink, TcpServerLink
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.testing.autopilot_items import Flavour
from quicknav_mav.testing.reliability import make_mission

from .conftest import LinkRig

# -- the decision, with stand-in receives -----------------------------------------------------


class Receives:
    """A non-blocking ``take`` that yields a chunk on its n-th call, and a sleeping ``wait``."""

    def __init__(self, *, chunk_on_take: int | None = None, wait_s: float = 0.0) -> None:
        self.chunk_on_take = chunk_on_take
        self.wait_s = wait_s
        self.takes = 0
        self.waits: list[float] = []

    def take(self) -> bytes | None:
        self.takes += 1
        return b"polled" if self.takes == self.chunk_on_take else None

    def wait(self, timeout_s: float) -> bytes:
        self.waits.append(timeout_s)
        time.sleep(self.wait_s)
        return b"slept"


def test_a_chunk_found_while_polling_is_returned_without_sleeping() -> None:
    poll = BusyPoll(window_s=10.0)
    receives = Receives(chunk_on_take=3)
    assert poll.recv(receives.take, receives.wait, 1.0) == b"polled"
    assert receives.takes == 3 and receives.waits == []


def test_after_the_window_it_sleeps_for_what_is_left_of_the_timeout() -> None:
    poll = BusyPoll(window_s=0.002)
    receives = Receives()
    start = time.perf_counter()
    assert poll.recv(receives.take, receives.wait, 1.0) == b"slept"
    assert time.perf_counter() - start >= 0.002
    assert receives.takes >= 1
    [left] = receives.waits
    assert 0.0 < left <= 1.0 - 0.002


class Stepped(Receives):
    """``Receives`` on a clock of its own: each take costs 0.1 ms, a wait its ``wait_s``."""

    clock = [0.0]

    def take(self) -> bytes | None:
        self.clock[0] += 0.0001
        return super().take()

    def wait(self, timeout_s: float) -> bytes:
        self.waits.append(timeout_s)
        self.clock[0] += self.wait_s
        return b"slept"


def test_a_slow_answer_turns_polling_off_and_a_quick_one_turns_it_back_on() -> None:
    # On the receives' own clock: a loaded machine cannot make a quick answer look slow.
    poll = BusyPoll(window_s=0.001, now=lambda: Stepped.clock[0])
    slow = Stepped(wait_s=0.005)  # the answer comes after the window
    poll.recv(slow.take, slow.wait, 1.0)
    assert slow.takes >= 10  # polled the whole window, 0.1 ms a take
    # Off now: the next recv sleeps at once, and a slow answer keeps it off.
    again = Stepped(wait_s=0.005)
    poll.recv(again.take, again.wait, 1.0)
    assert again.takes == 0 and again.waits == [1.0]
    # A recv that slept and got its chunk at once (well within the window): polling is back.
    quick = Stepped()
    poll.recv(quick.take, quick.wait, 1.0)
    assert quick.takes == 0
    after = Stepped(chunk_on_take=1)
    assert poll.recv(after.take, after.wait, 1.0) == b"polled"


def test_polling_never_outlasts_a_timeout_shorter_than_the_window() -> None:
    poll = BusyPoll(window_s=30.0)
    receives = Receives()
    start = time.perf_counter()
    poll.recv(receives.take, receives.wait, 0.01)
    assert time.perf_counter() - start < 15.0  # it would take 30 s if the window won
    assert receives.waits == [0.0] or receives.waits[0] < 0.01


def test_a_timeout_from_the_sleeping_receive_passes_through_and_turns_polling_off() -> None:
    poll = BusyPoll(window_s=0.001)

    def wait(timeout_s: float) -> bytes:
        raise LinkTimeout("nothing")

    with pytest.raises(LinkTimeout):
        poll.recv(lambda: None, wait, 0.005)
    receives = Receives()
    poll.recv(receives.take, receives.wait, 1.0)
    assert receives.takes == 0  # still off: nothing came within the window


# -- the socket links -------------------------------------------------------------------------


@pytest.fixture
def udp() -> Iterator[tuple[UdpLink, UdpLink]]:
    server = UdpLink.listen("127.0.0.1", 0)
    client = UdpLink.connect(*server.local_address)
    client.send(b"hello")
    assert server.recv(5.0) == b"hello"
    yield client, server
    client.close()
    server.close()


def spy(link: Any, name: str) -> list[int]:
    """Count calls of ``link.<name>`` (an instance attribute shadows the method)."""
    calls: list[int] = []
    method = getattr(link, name)

    def counted(*args: Any) -> Any:
        calls.append(1)
        return method(*args)

    setattr(link, name, counted)
    return calls


def test_the_socket_links_can_busy_poll() -> None:
    server = TcpServerLink("127.0.0.1", 0)
    tcp = TcpLink.connect(*server.local_address)
    udp = UdpLink.connect("127.0.0.1", 9)
    try:
        assert isinstance(udp, BusyPolling) and isinstance(tcp, BusyPolling)
        assert udp.busy_poll.window_s == 0.0 and tcp.busy_poll.window_s == 0.0  # off by default
    finally:
        for link in (tcp, server, udp):
            link.close()


def test_udp_takes_a_waiting_datagram_by_polling(udp: tuple[UdpLink, UdpLink]) -> None:
    client, server = udp
    client.busy_poll.window_s = 1.0
    sleeps = spy(client, "_wait")
    server.send(b"answer")  # on loopback it is in the receive queue when sendto returns
    assert client.recv(5.0) == b"answer"
    assert sleeps == []


def test_udp_polling_keeps_the_timeout_and_then_sleeps(udp: tuple[UdpLink, UdpLink]) -> None:
    client, server = udp
    client.busy_poll.window_s = 0.002
    start = time.perf_counter()
    with pytest.raises(LinkTimeout):
        client.recv(0.05)
    assert time.perf_counter() - start >= 0.045
    # Nothing came within the window: the next recv sleeps at once, and still gets its datagram.
    polls = spy(client, "_take")
    server.send(b"late")
    assert client.recv(5.0) == b"late"
    assert polls == []


def test_udp_polling_on_a_closed_link_says_closed(udp: tuple[UdpLink, UdpLink]) -> None:
    client, _ = udp
    client.busy_poll.window_s = 0.01
    client.close()
    with pytest.raises(LinkClosed):
        client.recv(0.1)


def test_udp_a_listener_learns_its_peers_from_polled_datagrams() -> None:
    server = UdpLink.listen("127.0.0.1", 0)
    client = UdpLink.connect(*server.local_address)
    try:
        server.busy_poll.window_s = 1.0
        client.send(b"hello")
        assert server.recv(5.0) == b"hello"
        assert len(server.peers) == 1
        server.send(b"back")
        assert client.recv(5.0) == b"back"
    finally:
        client.close()
        server.close()


def echo(link: UdpLink, stop: threading.Event, delay_s: float) -> None:
    while not stop.is_set():
        try:
            chunk = link.recv(0.05)
        except LinkTimeout:
            continue
        except LinkClosed:
            return
        time.sleep(delay_s)
        link.send(chunk)


def exchanges(delay_s: float, count: int, window_s: float) -> tuple[list[bytes], int, int]:
    """``count`` round trips with an echo that answers after ``delay_s``: (answers, recvs, polling recvs)."""
    server = UdpLink.listen("127.0.0.1", 0)
    client = UdpLink.connect(*server.local_address)
    stop = threading.Event()
    thread = threading.Thread(target=echo, args=(server, stop, delay_s), daemon=True)
    thread.start()
    client.busy_poll.window_s = window_s
    polled: set[int] = set()
    current = [0]
    take: Callable[[], bytes | None] = client._take

    def counted_take() -> bytes | None:
        polled.add(current[0])
        return take()

    client._take = counted_take  # type: ignore[method-assign]
    answers = []
    try:
        for n in range(count):
            current[0] = n
            client.send(b"%d" % n)
            answers.append(client.recv(5.0))
    finally:
        stop.set()
        thread.join(5)
        client.close()
        server.close()
    return answers, count, len(polled)


def test_a_peer_slower_than_the_window_costs_one_window_not_one_per_message() -> None:
    answers, recvs, polling = exchanges(delay_s=0.004, count=30, window_s=0.0005)
    assert answers == [b"%d" % n for n in range(30)]
    assert polling <= 2  # the first answer was late: polling stopped, and every later one is late too
    assert recvs == 30


def test_a_quick_peer_gets_every_answer_in_order_while_polling() -> None:
    answers, _, _ = exchanges(delay_s=0.0, count=300, window_s=0.002)
    assert answers == [b"%d" % n for n in range(300)]


def test_tcp_takes_waiting_bytes_by_polling_and_sees_the_server_go() -> None:
    server = TcpServerLink("127.0.0.1", 0)
    client = TcpLink.connect(*server.local_address)
    try:
        assert server.accept_pending(5.0) == 1
        client.busy_poll.window_s = 1.0
        sleeps = spy(client, "_wait")
        server.send(b"answer")
        received = b""
        while received != b"answer":
            received += client.recv(5.0)
        assert sleeps == [] or len(sleeps) <= 1  # TCP may split; the first part was polled
        server.close()
        with pytest.raises(LinkClosed):
            for _ in range(10):
                client.recv(1.0)
    finally:
        client.close()
        server.close()


# -- the transfer client ----------------------------------------------------------------------


def watch_windows(link: UdpLink) -> list[float]:
    """The busy-poll window in force at each ``recv`` of ``link``."""
    windows: list[float] = []
    recv = link.recv

    def recorded(timeout_s: float) -> bytes:
        windows.append(link.busy_poll.window_s)
        return recv(timeout_s)

    link.recv = recorded  # type: ignore[method-assign]
    return windows


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_the_client_polls_during_transfers_only(flavour: str) -> None:
    from .conftest import make_rig

    rig: LinkRig = make_rig("udp")
    try:
        mock = rig.autopilot(flavour=flavour, heartbeat_period_s=0.2)
        ground = rig.ground
        assert isinstance(ground, UdpLink)
        windows = watch_windows(ground)
        config = TransferConfig(busy_poll_s=0.003)
        client = MissionClient(ground, rig.clock, config=config, heartbeat_timeout_s=10.0)
        client.wait_heartbeat()
        assert set(windows) == {0.0}  # waiting for a heartbeat sleeps
        mission = make_mission(40)
        report = client.upload(mission)
        assert report.verified
        assert compare_missions(mock.kept(mission), mock.mission(), VerifyPolicy.for_flavour(mock.flavour)) == []
        assert windows.count(0.003) > len(mission.items)  # every transfer's recvs polled
        assert ground.busy_poll.window_s == 0.0  # and it is off again afterwards
    finally:
        rig.close()


def test_the_client_leaves_polling_off_when_told(link_pair: LinkRig) -> None:
    mock = link_pair.autopilot(flavour="px4", heartbeat_period_s=0.2)
    ground = link_pair.ground
    windows = watch_windows(ground) if isinstance(ground, UdpLink) else []
    client = MissionClient(
        ground, link_pair.clock, config=TransferConfig(busy_poll_s=0.0), heartbeat_timeout_s=10.0
    )
    mission = make_mission(10)
    assert client.upload(mission).verified
    assert compare_missions(mock.kept(mission), mock.mission(), VerifyPolicy.for_flavour(mock.flavour)) == []
    assert set(windows) <= {0.0}


def test_a_negative_window_is_refused() -> None:
    with pytest.raises(ValueError, match="busy-poll"):
        TransferConfig(busy_poll_s=-0.001)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_a_polling_client_keeps_its_promises_on_a_lossy_link(seed: int) -> None:
    """The network loses, duplicates and reorders (faults on the vehicle's side of the socket):
    the polling client still ends with the vehicle holding the new mission, verified, or a typed
    error, and the vehicle with the old or the new mission."""
    from quicknav_mav.errors import MissionStateUnknown, QuicknavError
    from quicknav_mav.testing.faults import Faults, FaultyLink
    from quicknav_mav.testing.reliability import UDP_TIMING

    from .conftest import make_rig

    flavour = Flavour.ARDUPILOT if seed % 2 else Flavour.PX4
    rig: LinkRig = make_rig("udp")
    faults = Faults(drop=0.1, duplicate=0.05, reorder=0.05)
    rig.vehicle_links[0] = FaultyLink(
        rig.vehicle_links[0], rig.clock, outbound=faults, inbound=faults, seed=seed
    )
    old, new = make_mission(50, offset=500), make_mission(50)
    try:
        mock = rig.autopilot(
            flavour=flavour.value, mission=old, timeouts=UDP_TIMING.autopilot(flavour), heartbeat_period_s=0.2
        )
        client = MissionClient(rig.ground, rig.clock, config=UDP_TIMING.client, heartbeat_timeout_s=10.0)
        policy = VerifyPolicy.for_flavour(flavour)
        try:
            report = client.upload(new)
        except MissionStateUnknown:
            pass  # said honestly: the restore ran out of retries too ("check it before flying")
        except QuicknavError:
            on_vehicle = mock.mission()
            assert not compare_missions(mock.kept(old), on_vehicle, policy) or not compare_missions(
                mock.kept(new), on_vehicle, policy
            )
        else:
            assert report.verified
            assert compare_missions(mock.kept(new), mock.mission(), policy) == []
        assert rig.ground.busy_poll.window_s == 0.0  # type: ignore[attr-defined]
    finally:
        rig.close()


def test_the_daemons_guard_polls_through_to_a_socket_and_not_to_a_serial_line() -> None:
    from quicknav_mav.daemon.lifecycle import GuardLink, StopRequest
    from quicknav_mav.mavlink.link import FakeClock, RealClock
    from quicknav_mav.mavlink.link_memory import memory_link_pair

    udp = UdpLink.connect("127.0.0.1", 9)
    try:
        guard = GuardLink(udp, RealClock(), lambda: None, StopRequest())
        assert isinstance(guard, BusyPolling) and guard.busy_poll is udp.busy_poll
    finally:
        udp.close()
    clock = FakeClock()
    memory, _ = memory_link_pair(clock)
    assert not isinstance(GuardLink(memory, clock, lambda: None, StopRequest()), BusyPolling)
