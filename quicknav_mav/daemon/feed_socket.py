"""``FeedSocket``: the datagram socket the obstacle feed arrives on (UDP or a Unix socket).

Layer: edge (daemon). The one place the feed touches the operating system: it binds, reads
without blocking, answers the sender and, for a Unix socket, removes its path on close.

``udp:HOST:PORT`` binds that address (``udp:127.0.0.1:14600``: only processes on the companion
can reach it); ``unix:/run/quicknav/feed.sock`` binds a Unix datagram socket (its permissions
decide who may report; a stale path left by a killed daemon is replaced). Every datagram is one
message (``formats.obstacle_feed``); the answer goes back to the sender's address (a Unix
sender must bind its own path to get one).
"""

from __future__ import annotations

import contextlib
import os
import socket
import stat
from typing import Any

from ..errors import ConfigError

__all__ = ["FeedSocket", "parse_feed_url"]

_MAX_DATAGRAM = 65_536
_MAX_PER_POLL = 64


def parse_feed_url(url: str) -> tuple[str, str | tuple[str, int]]:
    """``("udp", (host, port))`` or ``("unix", path)``.

    Raises:
        ConfigError: any other form (names the value).
    """
    kind, _, rest = url.partition(":")
    if kind == "unix" and rest:
        return "unix", rest
    if kind == "udp":
        host, _, port = rest.rpartition(":")
        if host and port.isdigit() and 0 <= int(port) <= 65535:
            return "udp", (host, int(port))
    raise ConfigError(
        f"obstacle feed {url!r}: expected udp:HOST:PORT (udp:127.0.0.1:14600) or unix:/path/to/socket",
        field="obstacle_feed",
    )


class FeedSocket:
    """A bound, non-blocking datagram socket.

    Raises:
        ConfigError: the address cannot be bound (in use, no permission), named.
    """

    def __init__(self, url: str) -> None:
        kind, address = parse_feed_url(url)
        self.url = url
        self._path: str | None = None
        family = socket.AF_UNIX if kind == "unix" else socket.AF_INET
        self._socket = socket.socket(family, socket.SOCK_DGRAM)
        try:
            if isinstance(address, str):
                with contextlib.suppress(FileNotFoundError):
                    if stat.S_ISSOCK(os.stat(address).st_mode):
                        os.unlink(address)  # a killed daemon's
                self._socket.bind(address)
                self._path = address
            else:
                self._socket.bind(address)
        except OSError as exc:
            self._socket.close()
            raise ConfigError(
                f"obstacle feed {url}: cannot bind ({exc.strerror or exc})", field="obstacle_feed"
            ) from None
        self._socket.setblocking(False)

    @property
    def address(self) -> object:
        """The bound address (a UDP (host, port) with the real port, or the Unix path)."""
        return self._socket.getsockname()

    def receive(self) -> list[tuple[bytes, Any]]:
        """The datagrams waiting now (at most a bounded number per call), with their senders."""
        out: list[tuple[bytes, Any]] = []
        for _ in range(_MAX_PER_POLL):
            try:
                data, sender = self._socket.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            out.append((data, sender))
        return out

    def answer(self, sender: Any, data: bytes) -> None:
        """Send ``data`` back to ``sender`` (a sender without an address gets nothing)."""
        if not sender:
            return
        with contextlib.suppress(OSError):
            self._socket.sendto(data, sender)

    def close(self) -> None:
        self._socket.close()
        if self._path is not None:
            with contextlib.suppress(OSError):
                os.unlink(self._path)
