"""TCP links: ``tcp:HOST:PORT`` (client) and ``tcpin:HOST:PORT`` (listener).

Layer: adapters (mavlink). The only module that creates TCP sockets. Imports the standard
library, ``errors`` and ``link``.

TCP is a byte stream: chunks may merge or split (the frame scanner does not care), order is
kept and nothing is lost. A client link sees the server going away: ``recv`` raises
``LinkClosed`` once the stream ends. The listener accepts any number of connections while it
receives, reads from all of them and sends every chunk to all of them (as SITL's TCP port
does); a peer that hangs up is simply dropped from the set. A client link can busy-poll
(``link.BusyPoll``) where the platform has ``MSG_DONTWAIT``.
"""

from __future__ import annotations

import select
import socket

from ..errors import LinkClosed, LinkError, LinkTimeout
from .link import BusyPoll, RealClock

__all__ = ["TcpLink", "TcpServerLink"]

_READ_BYTES = 65536
_CLOCK = RealClock()
_DONTWAIT = getattr(socket, "MSG_DONTWAIT", 0)  # not on Windows: no busy polling there


def _family(host: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in host else socket.AF_INET


class TcpLink:
    """A MAVLink link over one connected TCP socket (``tcp:``)."""

    def __init__(self, sock: socket.socket, label: str) -> None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setblocking(True)
        self._sock = sock
        self._closed = False
        self._eof = False
        self.label = label
        self.busy_poll = BusyPoll()
        """Polling before ``recv`` sleeps (``link.BusyPoll``); off until a transfer client sets it."""

    @classmethod
    def connect(cls, host: str, port: int, *, timeout_s: float = 5.0) -> TcpLink:
        """Connect to ``host:port``.

        Raises:
            LinkError: the connection was refused, timed out or the name does not resolve.
        """
        try:
            sock = socket.create_connection((host, port), timeout=timeout_s)
        except OSError as exc:
            raise LinkError(f"tcp:{host}:{port}: cannot connect: {exc.strerror or exc}") from exc
        sock.settimeout(None)
        return cls(sock, f"tcp:{host}:{port}")

    def __repr__(self) -> str:
        return f"TcpLink({self.label!r}, closed={self._closed})"

    @property
    def closed(self) -> bool:
        return self._closed

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed(f"{self.label}: send on a closed link")
        try:
            self._sock.sendall(data)
        except OSError as exc:
            if self._closed or isinstance(exc, (BrokenPipeError, ConnectionResetError)):
                raise LinkClosed(f"{self.label}: the other end closed the connection") from exc
            raise LinkError(f"{self.label}: send failed: {exc}") from exc

    def recv(self, timeout_s: float) -> bytes:
        if self.busy_poll.window_s > 0.0 and _DONTWAIT:
            return self.busy_poll.recv(self._take, self._wait, timeout_s)
        return self._wait(timeout_s)

    def _wait(self, timeout_s: float) -> bytes:
        """The next bytes of the stream, sleeping in select() for at most ``timeout_s``."""
        self._check_open()
        try:
            readable, _, _ = select.select([self._sock], [], [], max(timeout_s, 0.0))
            if not readable:
                raise LinkTimeout(f"{self.label}: nothing received in {timeout_s:g} s")
            data = self._sock.recv(_READ_BYTES)
        except (OSError, ValueError) as exc:
            raise self._failed(exc) from exc
        return self._data(data)

    def _take(self) -> bytes | None:
        """Bytes already waiting on the socket, or None (busy polling)."""
        self._check_open()
        try:
            data = self._sock.recv(_READ_BYTES, _DONTWAIT)
        except BlockingIOError:
            return None
        except (OSError, ValueError) as exc:
            raise self._failed(exc) from exc
        return self._data(data)

    def _check_open(self) -> None:
        if self._closed:
            raise LinkClosed(f"{self.label}: recv on a closed link")
        if self._eof:
            raise LinkClosed(f"{self.label}: the other end closed the connection")

    def _failed(self, exc: BaseException) -> LinkClosed | LinkError:
        if self._closed:
            return LinkClosed(f"{self.label}: closed while receiving")
        if isinstance(exc, ConnectionResetError):
            self._eof = True
            return LinkClosed(f"{self.label}: the connection was reset")
        return LinkError(f"{self.label}: receive failed: {exc}")

    def _data(self, data: bytes) -> bytes:
        if not data:
            self._eof = True
            raise LinkClosed(f"{self.label}: the other end closed the connection")
        return data

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass  # already disconnected
        self._sock.close()


class TcpServerLink:
    """A listening TCP link (``tcpin:``) serving every client that connects."""

    def __init__(self, host: str, port: int) -> None:
        self.label = f"tcpin:{host}:{port}"
        sock = socket.socket(_family(host), socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((host, port))
            sock.listen(8)
        except OSError as exc:
            sock.close()
            raise LinkError(f"{self.label}: cannot listen: {exc.strerror or exc}") from exc
        self._listener = sock
        self._clients: list[socket.socket] = []
        self._closed = False

    def __repr__(self) -> str:
        return f"TcpServerLink({self.label!r}, clients={len(self._clients)}, closed={self._closed})"

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def local_address(self) -> tuple[str, int]:
        host, port = self._listener.getsockname()[:2]
        return str(host), int(port)

    @property
    def client_count(self) -> int:
        return len(self._clients)

    def accept_pending(self, timeout_s: float = 0.0) -> int:
        """Accept clients waiting to connect (up to ``timeout_s`` for the first); returns the count."""
        accepted = 0
        wait = max(timeout_s, 0.0)
        while not self._closed:
            readable, _, _ = select.select([self._listener], [], [], wait)
            if not readable:
                break
            client, _ = self._listener.accept()
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._clients.append(client)
            accepted += 1
            wait = 0.0
        return accepted

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed(f"{self.label}: send on a closed link")
        self.accept_pending()
        for client in list(self._clients):
            try:
                client.sendall(data)
            except OSError:
                self._drop(client)

    def recv(self, timeout_s: float) -> bytes:
        deadline = _CLOCK.monotonic() + max(timeout_s, 0.0)
        while True:
            if self._closed:
                raise LinkClosed(f"{self.label}: recv on a closed link")
            wait = max(deadline - _CLOCK.monotonic(), 0.0)
            try:
                readable, _, _ = select.select([self._listener, *self._clients], [], [], wait)
            except (OSError, ValueError) as exc:
                if self._closed:
                    raise LinkClosed(f"{self.label}: closed while receiving") from exc
                raise LinkError(f"{self.label}: receive failed: {exc}") from exc
            if not readable:
                raise LinkTimeout(f"{self.label}: nothing received in {timeout_s:g} s")
            if self._listener in readable:
                self.accept_pending()
            for client in readable:
                if client is self._listener:
                    continue
                try:
                    data = client.recv(_READ_BYTES)
                except OSError:
                    data = b""
                if data:
                    return data
                self._drop(client)
            # Only connects or hang-ups happened: wait on for data until the deadline.

    def _drop(self, client: socket.socket) -> None:
        if client in self._clients:
            self._clients.remove(client)
        client.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for client in self._clients:
            client.close()
        self._clients.clear()
        self._listener.close()
