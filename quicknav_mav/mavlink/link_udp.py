"""UDP links: ``udpin:HOST:PORT`` (listen, answer whoever spoke) and ``udpout:HOST:PORT``.

Layer: adapters (mavlink). The only module that creates UDP sockets. Imports the standard
library, ``errors`` and ``link``.

* ``UdpLink.listen(host, port)`` binds (port 0 picks a free one; see ``local_address``). It
  remembers every address a datagram came from and sends each chunk to all of them, as a flight
  controller's telemetry port talks to every ground station on it. Until someone has spoken,
  ``send`` has nobody to send to: the chunk is dropped and counted in ``unaddressed_drops``.
* ``UdpLink.connect(host, port)`` sends to that address and accepts datagrams from anyone.
* One datagram is one chunk. UDP promises neither delivery nor order; on loopback both hold
  unless the receiver falls behind by more than its socket buffer, which is asked for 4 MiB.
* UDP cannot tell that the peer went away: ``recv`` then just times out.
* ``busy_poll`` (``link.BusyPoll``): with a window set, ``recv`` first polls the socket without
  blocking for that long, while the peer answers within it.
"""

from __future__ import annotations

import socket
from typing import Any

from ..errors import LinkClosed, LinkError, LinkTimeout
from .link import BusyPoll

__all__ = ["UdpLink"]

_MAX_DATAGRAM = 65535
_BUFFER_BYTES = 4 * 1024 * 1024


def _family(host: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in host else socket.AF_INET


class UdpLink:
    """A MAVLink link over one UDP socket; build with ``listen`` or ``connect``."""

    def __init__(self, sock: socket.socket, *, target: tuple[str, int] | None, label: str) -> None:
        self._sock = sock
        self._target = target
        self._peers: list[tuple[str, int]] = []
        self._heard: set[Any] = set()  # addresses as the socket gives them, for a cheap check
        self._closed = False
        self.label = label
        self.unaddressed_drops = 0
        self._polling = False  # the socket is non-blocking for busy polling
        self.busy_poll = BusyPoll()
        """Polling before ``recv`` sleeps (``link.BusyPoll``); off until a transfer client sets it."""

    @classmethod
    def listen(cls, host: str, port: int) -> UdpLink:
        """Bind ``host:port`` and answer the peers heard from (``udpin:``).

        Raises:
            LinkError: the address cannot be bound (in use, not local, bad name).
        """
        sock = socket.socket(_family(host), socket.SOCK_DGRAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            cls._grow_buffers(sock)
            sock.bind((host, port))
        except OSError as exc:
            sock.close()
            raise LinkError(f"udpin:{host}:{port}: cannot bind: {exc.strerror or exc}") from exc
        return cls(sock, target=None, label=f"udpin:{host}:{port}")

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
        targets = [self._target] if self._target is not None else self._peers
        if not targets:
            self.unaddressed_drops += 1
            return
        for address in targets:
            try:
                self._sock.sendto(data, address)
            except (BlockingIOError, InterruptedError, TimeoutError):
                # A full send buffer loses the datagram, exactly as the network may (the
                # socket's timeout is the last recv's, so a send never waits long).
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
        """The next non-empty datagram, sleeping in the kernel for at most ``timeout_s``."""
        sock = self._sock
        self._polling = False
        while True:
            if self._closed:
                raise LinkClosed(f"{self.label}: recv on a closed link")
            try:
                # A socket timeout waits in C (poll, then recvfrom) instead of a select() call
                # from Python first: measured 1.5 instead of 1.9 us per datagram.
                sock.settimeout(max(timeout_s, 0.0))
                data, address = sock.recvfrom(_MAX_DATAGRAM)
            except (TimeoutError, BlockingIOError):
                if self._closed:
                    raise LinkClosed(f"{self.label}: closed while receiving") from None
                raise LinkTimeout(f"{self.label}: nothing received in {timeout_s:g} s") from None
            except ConnectionRefusedError:
                continue  # an ICMP "port unreachable" from an earlier send; not data
            except (OSError, ValueError) as exc:
                raise self._failed(exc) from exc
            self._heard_from(address)
            if data:
                return data

    def _take(self) -> bytes | None:
        """A datagram already waiting on the (non-blocking) socket, or None (busy polling)."""
        if self._closed:
            raise LinkClosed(f"{self.label}: recv on a closed link")
        if not self._polling:  # with a timeout, recvfrom would poll() for that long first
            self._sock.settimeout(0.0)
            self._polling = True
        try:
            data, address = self._sock.recvfrom(_MAX_DATAGRAM)
        except (BlockingIOError, ConnectionRefusedError):
            return None
        except (OSError, ValueError) as exc:
            raise self._failed(exc) from exc
        self._heard_from(address)
        return data or None

    def _failed(self, exc: BaseException) -> LinkClosed | LinkError:
        if self._closed:
            return LinkClosed(f"{self.label}: closed while receiving")
        return LinkError(f"{self.label}: receive failed: {exc}")

    def _heard_from(self, address: Any) -> None:
        if self._target is None and address not in self._heard:
            self._heard.add(address)
            peer = (str(address[0]), int(address[1]))
            if peer not in self._peers:
                self._peers.append(peer)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._sock.close()
