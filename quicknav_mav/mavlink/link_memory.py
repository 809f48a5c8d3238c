"""Two connected in-process links that carry real MAVLink bytes: ``memory_link_pair()``.

Layer: adapters (mavlink). Imports only the standard library, ``errors`` and ``link``.

Chunks arrive whole and in order, and closing one end is seen by the other (``recv`` raises
``LinkClosed`` once the peer closed and its chunks are read; ``send`` to a closed peer raises
``LinkClosed``).

Time: with a ``FakeClock`` the pair is deterministic and never sleeps. A ``recv`` with nothing
queued runs the clock's scheduled callbacks until a chunk arrives or the timeout has passed on
the fake clock, then raises ``LinkTimeout``. That is how a peer in the same thread answers: give
its end a receiver with ``set_receiver(callback)`` and every chunk sent to that end is handed to
the callback from the clock's scheduler (never re-entrantly from inside ``send``). With a
``RealClock`` the pair is thread-safe and ``recv`` blocks on a condition variable.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable

from ..errors import LinkClosed, LinkTimeout
from .link import Clock, FakeClock, RealClock

__all__ = ["MemoryLink", "memory_link_pair"]


class MemoryLink:
    """One end of an in-process pair; create with ``memory_link_pair``."""

    def __init__(self, clock: Clock, name: str, latency_s: float = 0.0) -> None:
        self.name = name
        self._clock = clock
        self._fake = clock if isinstance(clock, FakeClock) else None
        self._latency_s = latency_s
        self._cond = threading.Condition()
        self._queue: deque[bytes] = deque()
        self._closed = False
        self._peer: MemoryLink | None = None
        self._receiver: Callable[[bytes], None] | None = None

    def __repr__(self) -> str:
        return f"MemoryLink({self.name!r}, closed={self._closed})"

    @property
    def closed(self) -> bool:
        return self._closed

    def set_receiver(self, callback: Callable[[bytes], None] | None) -> None:
        """Hand every chunk that arrives at this end to ``callback`` instead of queueing it.

        With a ``FakeClock`` the callback runs from the clock's scheduler; with a real clock it
        runs in the sender's thread. Chunks already queued are handed over at once.
        """
        with self._cond:
            self._receiver = callback
            waiting = list(self._queue) if callback is not None else []
            if callback is not None:
                self._queue.clear()
        for chunk in waiting:
            self._dispatch(chunk)

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed(f"{self.name}: send on a closed link")
        peer = self._peer
        if peer is None or peer._closed:
            raise LinkClosed(f"{self.name}: the other end is closed")
        if not data:
            return
        chunk = bytes(data)
        if self._fake is not None and (self._latency_s > 0 or peer._receiver is not None):
            self._fake.call_later(self._latency_s, lambda: peer._arrive(chunk))
        else:
            peer._arrive(chunk)

    def _arrive(self, chunk: bytes) -> None:
        with self._cond:
            if self._closed:
                return
            if self._receiver is None:
                self._queue.append(chunk)
                self._cond.notify_all()
                return
        self._dispatch(chunk)

    def _dispatch(self, chunk: bytes) -> None:
        receiver = self._receiver
        if receiver is None:  # pragma: no cover - raced with set_receiver(None)
            return
        if self._fake is not None:
            self._fake.call_later(0.0, lambda: receiver(chunk))
        else:
            receiver(chunk)

    def _ready(self) -> bool:
        peer = self._peer
        return bool(self._queue) or self._closed or peer is None or peer._closed

    def recv(self, timeout_s: float) -> bytes:
        if self._closed:
            raise LinkClosed(f"{self.name}: recv on a closed link")
        if self._fake is not None:
            deadline = self._fake.monotonic() + max(timeout_s, 0.0)
            self._fake.run_until(deadline, self._ready)
        else:
            with self._cond:
                self._cond.wait_for(self._ready, timeout=max(timeout_s, 0.0))
        with self._cond:
            if self._queue:
                return self._queue.popleft()
            if self._closed:
                raise LinkClosed(f"{self.name}: closed while receiving")
            if self._peer is None or self._peer._closed:
                raise LinkClosed(f"{self.name}: the other end closed the link")
        raise LinkTimeout(f"{self.name}: nothing received in {timeout_s:g} s")

    def close(self) -> None:
        with self._cond:
            if self._closed:
                return
            self._closed = True
            self._queue.clear()
            self._cond.notify_all()
        peer = self._peer
        if peer is not None:
            with peer._cond:
                peer._cond.notify_all()


def memory_link_pair(
    clock: Clock | None = None, *, latency_s: float = 0.0, names: tuple[str, str] = ("a", "b")
) -> tuple[MemoryLink, MemoryLink]:
    """Two connected links: what one sends, the other receives.

    Args:
        clock: the clock that times ``recv``; a ``FakeClock`` makes the pair deterministic.
            Defaults to a ``RealClock``.
        latency_s: delivery delay in seconds (applied with a ``FakeClock`` only).
        names: labels used in error messages.
    """
    clock = clock or RealClock()
    a = MemoryLink(clock, names[0], latency_s)
    b = MemoryLink(clock, names[1], latency_s)
    a._peer = b
    b._peer = a
    return a, b
