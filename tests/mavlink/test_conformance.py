"""Every Link implementation passes the same contract (testing.conformance.check_link)."""

from __future__ import annotations

import os
import select
import tty

import pytest

from quicknav_mav.errors import LinkClosed, LinkTimeout
from quicknav_mav.mavlink.link import FakeClock, RealClock
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.link_serial import SerialLink
from quicknav_mav.mavlink.link_tcp import TcpLink, TcpServerLink
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.conformance import LinkPair, check_link


def memory_fake_pair() -> LinkPair:
    clock = FakeClock()
    a, b = memory_link_pair(clock)
    return LinkPair(a, b, clock)


def memory_real_pair() -> LinkPair:
    a, b = memory_link_pair(RealClock())
    return LinkPair(a, b, RealClock())


def udp_pair() -> LinkPair:
    server = UdpLink.listen("127.0.0.1", 0)
    client = UdpLink.connect(*server.local_address)
    client.send(b"hello")  # udpin answers only peers it has heard from
    assert server.recv(5.0) == b"hello"
    return LinkPair(server, client, RealClock(), reliable=True, detects_peer_close=False, wait_s=2.0)


def tcp_pair() -> LinkPair:
    server = TcpServerLink("127.0.0.1", 0)
    client = TcpLink.connect(*server.local_address)
    assert server.accept_pending(5.0) == 1
    return LinkPair(client, server, RealClock(), stream=True, detects_peer_close=False, wait_s=2.0)


def tcp_client_sees_close_pair() -> LinkPair:
    server = TcpServerLink("127.0.0.1", 0)
    client = TcpLink.connect(*server.local_address)
    assert server.accept_pending(5.0) == 1
    # The client is 'b' here, so the close check proves a client sees the server go away.
    return LinkPair(server, client, RealClock(), stream=True, detects_peer_close=True, wait_s=2.0)


def polling(make_pair, window_s: float = 0.002):
    """``make_pair`` with busy polling on both ends that can poll (as during a transfer)."""

    def make() -> LinkPair:
        pair = make_pair()
        for end in (pair.a, pair.b):
            if hasattr(end, "busy_poll"):
                end.busy_poll.window_s = window_s
        return pair

    return make


class PtyMasterLink:
    """Test double: the far end of a pseudo-terminal, standing in for the autopilot's UART."""

    def __init__(self, fd: int) -> None:
        self._fd = fd
        self._closed = False

    @property
    def closed(self) -> bool:
        return self._closed

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed("pty closed")
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view) :]

    def recv(self, timeout_s: float) -> bytes:
        if self._closed:
            raise LinkClosed("pty closed")
        readable, _, _ = select.select([self._fd], [], [], timeout_s)
        if not readable:
            raise LinkTimeout("pty idle")
        return os.read(self._fd, 65536)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            os.close(self._fd)


def serial_pair() -> LinkPair:
    master, slave = os.openpty()
    tty.setraw(slave)
    port = SerialLink(os.ttyname(slave), 115200)
    os.close(slave)  # pyserial holds its own descriptor
    return LinkPair(
        port, PtyMasterLink(master), RealClock(), stream=True, detects_peer_close=False, wait_s=2.0
    )


@pytest.mark.parametrize(
    "make_pair",
    [
        memory_fake_pair,
        memory_real_pair,
        udp_pair,
        polling(udp_pair),
        tcp_pair,
        tcp_client_sees_close_pair,
        polling(tcp_client_sees_close_pair),
        serial_pair,
    ],
    ids=[
        "memory-fake-clock",
        "memory-real-clock",
        "udp",
        "udp-busy-poll",
        "tcp",
        "tcp-client",
        "tcp-client-busy-poll",
        "serial-pty",
    ],
)
def test_link_contract(make_pair) -> None:
    check_link(make_pair, burst=1000)


def test_fake_clock_timeout_never_sleeps() -> None:
    clock = FakeClock(start=0.0)
    a, _ = memory_link_pair(clock)
    for _ in range(1000):
        with pytest.raises(LinkTimeout):
            a.recv(1.5)
    assert clock.monotonic() == pytest.approx(1500.0)


class LossyLink:
    """A deliberately broken link: drops every 7th chunk it sends."""

    def __init__(self, inner) -> None:
        self._inner = inner
        self._count = 0

    @property
    def closed(self) -> bool:
        return self._inner.closed

    def send(self, data: bytes) -> None:
        self._count += 1
        if self._count % 7:
            self._inner.send(data)

    def recv(self, timeout_s: float) -> bytes:
        return self._inner.recv(timeout_s)

    def close(self) -> None:
        self._inner.close()


class NeverClosedLink(LossyLink):
    """A deliberately broken link: keeps working after close()."""

    def send(self, data: bytes) -> None:
        self._inner.send(data)

    def close(self) -> None:
        pass


@pytest.mark.parametrize("broken", [LossyLink, NeverClosedLink])
def test_contract_catches_broken_links(broken) -> None:
    def make_pair() -> LinkPair:
        clock = FakeClock()
        a, b = memory_link_pair(clock)
        return LinkPair(broken(a), b, clock)

    with pytest.raises(AssertionError):
        check_link(make_pair, burst=100)
