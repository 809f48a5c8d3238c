"""UDP links: ``udpin:HOST:PORT`` (listen, answer whoever spoke) and ``udpout:HOST:PORT``.

Layer: adapters (mavlink). The only module that creates UDP sockets. Imports the standard
library, ``errors`` and ``link``.

* ``UdpLink.listen(host, port)`` binds (port 0 picks a free one; see ``local_address``). It
  sends each chunk to every peer it has heard from, as a flight controller's telemetry port
  talks to every ground station on it. Until someone has spoken, ``send`` has nobody to send
  to: the chunk is dropped and counted in ``unaddressed_drops``. A port another socket has
  bound is refused ("the address is in use"): no SO_REUSEADDR, which on Linux lets a second
  UDP socket bind the same port and silently take its traffic.
* **Peers** are earned: an address becomes a peer only with a datagram that ``accept_peer``
  approves (``open_link`` passes ``codec.valid_frame_start``: a complete MAVLink frame with a
  good checksum), so garbage from a port scan never receives the mission upload. A peer silent
  for ``peer_expiry_s`` (30 s) is dropped, and there are at most ``max_peers`` (8): further
  addresses are not added until one expires (first come keeps its place: a flood of spoofed
  addresses cannot push the vehicle out). Datagrams from anyone are still returned by ``recv``.
* ``UdpLink.connect(host, port)`` sends to that address and accepts datagrams from anyone.
* ``last_sender`` is the address of the datagram ``recv`` returned last (both kinds), so a
  caller can tell the vehicle's frames from a third address's (``link_peer.AutopilotLink``).
* One datagram is one chunk. UDP promises neither delivery nor order; on loopback both hold
  unless the receiver falls behind by more than its socket buffer, which is asked for 4 MiB.
* UDP cannot tell that the peer went away: ``recv`` then just times out.
* ``busy_poll`` (``link.BusyPoll``): with a window set, ``recv`` first polls the socket without
  blocking for that long, while the peer answers within it.
"""

from __future__ import annotations

import errno
import select
import socket
from collections.abc import Callable
from typing import Any

from ..errors import LinkClosed, LinkError, LinkTimeout
from .link import BusyPoll, Clock, RealClock

__all__ = ["UdpLink"]

_MAX_DATAGRAM = 65535
_BUFFER_BYTES = 4 * 1024 * 1024
MAX_PEERS = 8
PEER_EXPIRY_S = 30.0


def _family(host: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in host else socket.AF_INET


class UdpLink:
    """A MAVLink link over one UDP socket; build with ``listen`` or ``connect``."""

    def __init__(
        self,
        sock: socket.socket,
        *,
        target: tuple[str, int] | None,
        label: str,
        accept_peer: Callable[[bytes], bool] | None = None,
        max_peers: int = MAX_PEERS,
        peer_expiry_s: float = PEER_EXPIRY_S,
        clock: Clock | None = None,
    ) -> None:
        self._sock = sock
        self._target = target
        self._peers: list[tuple[str, int]] = []
        self._heard: dict[Any, float] = {}  # peer address as the socket gives it -> last heard
        self._accept_peer = accept_peer
        self._max_peers = max_peers
        self._expiry_s = peer_expiry_s
        self._clock = clock or RealClock()
        self._next_expiry = 0.0
        self.refused_peers = 0
        """Datagrams from a new address that did not earn it a place (invalid, or no room)."""
        self.last_sender: tuple[str, int] | None = None
        """Where the datagram ``recv`` returned last came from."""
        self._closed = False
        self.label = label
        self.unaddressed_drops = 0
        sock.setblocking(False)  # waits are ``poll`` calls of our own (``_wait``)
        self._poller = select.poll()
        self._poller.register(sock, select.POLLIN)
        self.busy_poll = BusyPoll()
        """Polling before ``recv`` sleeps (``link.BusyPoll``); off until a transfer client sets it."""

    @classmethod
    def listen(
        cls,
        host: str,
        port: int,
        *,
        accept_peer: Callable[[bytes], bool] | None = None,
        max_peers: int = MAX_PEERS,
        peer_expiry_s: float = PEER_EXPIRY_S,
        clock: Clock | None = None,
    ) -> UdpLink:
        """Bind ``host:port`` and answer the peers heard from (``udpin:``).

        Args:
            host: the local address to bind.
            port: the port (0: a free one).
            accept_peer: whether a datagram from a new address makes it a peer (None: any).
            max_peers: how many peers at most.
            peer_expiry_s: a peer silent this long is dropped, seconds.
            clock: for the expiry (default: the real clock).

        Raises:
            LinkError: the address cannot be bound (in use, not local, bad name).
        """
        sock = socket.socket(_family(host), socket.SOCK_DGRAM)
        try:
            cls._grow_buffers(sock)
            sock.bind((host, port))
        except OSError as exc:
            sock.close()
            if exc.errno == errno.EADDRINUSE:
                raise LinkError(
                    f"udpin:{host}:{port}: the address is in use (another program, or another "
                    "quicknav-mav, listens on it); stop it or choose another port"
                ) from exc
            raise LinkError(f"udpin:{host}:{port}: cannot bind: {exc.strerror or exc}") from exc
        return cls(
            sock, target=None, label=f"udpin:{host}:{port}", accept_peer=accept_peer, max_peers=max_peers,
            peer_expiry_s=peer_expiry_s, clock=clock,
        )  # fmt: skip

    @classmethod
    def connect(cls, host: str, port: int) -> UdpLink:
        """Send to ``host:port`` from an ephemeral local port (``udpout:``).

        Raises:
            LinkError: the host name does not resolve.
        """
        try:
            info = socket.getaddrinfo(host, port, _family(host), socket.SOCK_DGRAM)
        except OSError as exc:
            raise LinkError(f"udpout:{host}:{port}: cannot resolve {host!r}: {exc}") from exc
        family, _, _, _, address = info[0]
        sock = socket.socket(family, socket.SOCK_DGRAM)
        cls._grow_buffers(sock)
        return cls(sock, target=(str(address[0]), int(address[1])), label=f"udpout:{host}:{port}")

    @staticmethod
    def _grow_buffers(sock: socket.socket) -> None:
        # Bursts of 1,000 frames must not overflow the kernel's default ~200 kB buffer. The
        # kernel caps the request at net.core.rmem_max, which is fine: this is best effort.
        for option in (socket.SO_RCVBUF, socket.SO_SNDBUF):
            try:
                sock.setsockopt(socket.SOL_SOCKET, option, _BUFFER_BYTES)
            except OSError:  # pragma: no cover - platform without the option
                pass

    def __repr__(self) -> str:
        return f"UdpLink({self.label!r}, closed={self._closed})"

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def local_address(self) -> tuple[str, int]:
        """The bound (host, port), e.g. to find the port picked for port 0."""
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    @property
    def peers(self) -> tuple[tuple[str, int], ...]:
        """Addresses heard from, in the order first heard."""
        return tuple(self._peers)

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed(f"{self.label}: send on a closed link")
        if self._target is not None:
            targets = [self._target]
        else:
            self._expire()
            targets = self._peers
        if not targets:
            self.unaddressed_drops += 1
            return
        for address in targets:
            try:
                self._sock.sendto(data, address)
            except (BlockingIOError, InterruptedError, TimeoutError):
                # A full send buffer loses the datagram, exactly as the network may (the
                # socket is non-blocking: a send never waits).
                self.unaddressed_drops += 1
            except OSError as exc:
                if self._closed:
                    raise LinkClosed(f"{self.label}: closed while sending") from exc
                raise LinkError(f"{self.label}: send to {address[0]}:{address[1]} failed: {exc}") from exc

    def recv(self, timeout_s: float) -> bytes:
        if self.busy_poll.window_s > 0.0:
            return self.busy_poll.recv(self._take, self._wait, timeout_s)
        return self._wait(timeout_s)

    def _wait(self, timeout_s: float) -> bytes:
        """The next non-empty datagram, sleeping in the kernel for at most ``timeout_s``.

        The socket is non-blocking: a datagram that is already there (the usual case in a
        transfer, where the answer often arrives while the last message is decoded) costs one
        ``recvfrom``; otherwise one ``poll`` sleeps until data or the timeout, then ``recvfrom``.
        (A socket timeout would cost a ``settimeout`` and a ``poll`` before every ``recvfrom``,
        and a ``poll`` before every ``sendto``.)
        """
        while True:
            data = self._read()
            if data is not None:
                return data
            if timeout_s > 0.0:
                try:
                    ready = self._poller.poll(timeout_s * 1000.0)  # milliseconds, rounded up
                except (OSError, ValueError) as exc:
                    raise self._failed(exc) from exc
                if ready:
                    continue  # read what woke us (an ICMP error or a stray wake-up: wait again)
            if self._closed:
                raise LinkClosed(f"{self.label}: closed while receiving")
            raise LinkTimeout(f"{self.label}: nothing received in {timeout_s:g} s")

    def _take(self) -> bytes | None:
        """A datagram already waiting, or None: one look of busy polling (``link.BusyPoll``)."""
        return self._read()

    def _read(self) -> bytes | None:
        """A datagram already waiting on the (non-blocking) socket, or None."""
        if self._closed:
            raise LinkClosed(f"{self.label}: recv on a closed link")
        try:
            data, address = self._sock.recvfrom(_MAX_DATAGRAM)
        except (BlockingIOError, ConnectionRefusedError):
            # ConnectionRefused: an ICMP "port unreachable" from an earlier send; not data
            return None
        except (OSError, ValueError) as exc:
            raise self._failed(exc) from exc
        self._heard_from(address, data)
        return data or None

    def _failed(self, exc: BaseException) -> LinkClosed | LinkError:
        if self._closed:
            return LinkClosed(f"{self.label}: closed while receiving")
        return LinkError(f"{self.label}: receive failed: {exc}")

    def _heard_from(self, address: Any, data: bytes) -> None:
        self.last_sender = address
        if self._target is not None:
            return
        heard = self._heard
        if address in heard:
            heard[address] = self._clock.monotonic()
            return
        if not data or (self._accept_peer is not None and not self._accept_peer(data)):
            self.refused_peers += 1  # garbage never earns a place (nor the mission upload)
            return
        self._expire()
        if len(heard) >= self._max_peers:
            self.refused_peers += 1
            return
        heard[address] = self._clock.monotonic()
        self._peers.append((str(address[0]), int(address[1])))

    def _expire(self) -> None:
        """Drop peers silent for ``peer_expiry_s`` (looked at most once a second)."""
        now = self._clock.monotonic()
        if now < self._next_expiry:
            return
        self._next_expiry = now + 1.0
        stale = [address for address, last in self._heard.items() if now - last > self._expiry_s]
        for address in stale:
            del self._heard[address]
            peer = (str(address[0]), int(address[1]))
            if peer in self._peers:
                self._peers.remove(peer)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._sock.close()
