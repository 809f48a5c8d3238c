"""The transport seam: ``Link`` (bytes in and out) and ``Clock`` (monotonic time), with fakes.

Layer: adapters (mavlink). Imports only the standard library and ``errors``.

What flows over a ``Link`` is **MAVLink bytes**, in every implementation: the in-memory pair
carries packed frames exactly as a socket does, so tests exercise pymavlink's real encoding and
our frame scanner. Messages are a layer above (``connection.MavConnection``).

The contract (checked for every implementation by ``testing.conformance.check_link``):

* ``send(data)`` hands one chunk (usually one frame) to the transport. It never blocks for long
  and never partially sends. After ``close()`` it raises ``LinkClosed``.
* ``recv(timeout_s)`` returns the next non-empty chunk, waiting at most ``timeout_s`` seconds of
  the link's clock. It raises ``LinkTimeout`` when nothing arrives in time (it never returns
  None or b""), and ``LinkClosed`` once this end is closed, or once the peer has closed and
  everything it sent has been read (for transports that can tell, see ``detects_peer_close``).
* Chunk boundaries are the transport's: a datagram link returns whole datagrams; a stream link
  (TCP, serial) may merge or split chunks, and only the byte order is kept.
* ``close()`` is idempotent.

**Busy polling** (``BusyPoll``, on the socket links): a ``recv`` may first look for a chunk in a
tight loop for ``window_s`` before it sleeps in the kernel. Waking a sleeping thread when a
datagram arrives costs more than a fast peer takes to answer (about 45 us each way across cores
on the 2-core virtual machine of the benchmarks, against a round trip of 7 us with both ends
polling), and a transfer is a chain of such round trips. Off by default (``window_s`` 0); the
transfer client turns it on for the length of a transfer (``TransferConfig.busy_poll_s``). It
stops polling while the peer answers slower than the window, so a slow link (a radio, a
simulator that handles MAVLink once per loop) costs one window at most, not one per message.

``Clock.monotonic()`` is the only time source below the edge. ``RealClock`` reads
``time.monotonic()``; ``FakeClock`` is advanced by the code under test (a recv that would wait
moves it forward instead) and can run callbacks at given times, which is how an in-memory peer
reacts without threads or sleeps.
"""

from __future__ import annotations

import heapq
import itertools
import os
import threading
import time
from collections.abc import Callable
from typing import Protocol, runtime_checkable

_yield = getattr(os, "sched_yield", lambda: None)
"""Between polls: a process waiting for this CPU (the vehicle, on a single core) runs first."""

__all__ = ["BusyPoll", "BusyPolling", "Clock", "FakeClock", "Link", "RealClock"]


@runtime_checkable
class Link(Protocol):
    """A bidirectional MAVLink byte transport."""

    def send(self, data: bytes) -> None:
        """Send one chunk of bytes.

        Raises:
            LinkClosed: this end was closed.
            LinkError: the operating system refused the send.
        """

    def recv(self, timeout_s: float) -> bytes:
        """The next chunk received, waiting at most ``timeout_s`` seconds.

        Raises:
            LinkTimeout: nothing arrived in time.
            LinkClosed: this end (or, where detectable, the peer) is closed.
        """
        ...

    def close(self) -> None:
        """Release the transport; later calls raise ``LinkClosed``. Idempotent."""

    @property
    def closed(self) -> bool:
        """True once ``close()`` was called."""
        ...


class BusyPoll:
    """How long a socket link's ``recv`` polls before it sleeps, and whether that pays now.

    Polling pays while the peer answers within the window: a chunk that arrives within it keeps
    polling on; one that arrives later (or none at all) turns it off until a chunk arrives
    within the window of a ``recv`` that slept. Between polls it yields the CPU
    (``sched_yield``): when the peer is a process waiting for this very CPU (one core, or both
    ends on one), it runs at once instead of after our window; on an idle CPU the call returns
    at once. Real time (``time.perf_counter``), as the socket timeouts are.
    """

    __slots__ = ("_now", "_paying", "window_s")

    def __init__(self, window_s: float = 0.0, *, now: Callable[[], float] = time.perf_counter) -> None:
        self.window_s = window_s
        """Seconds to poll before sleeping; 0 (the default): never poll."""
        self._paying = True
        self._now = now  # a test's own clock: the decision is then the same on any machine

    def recv(
        self, take: Callable[[], bytes | None], wait: Callable[[float], bytes], timeout_s: float
    ) -> bytes:
        """A link's ``recv``: poll ``take`` first while that pays, then sleep in ``wait``.

        Args:
            take: a non-blocking receive: a chunk waiting now, or None.
            wait: the link's sleeping receive, given what is left of ``timeout_s``.
            timeout_s: the whole wait allowed.
        """
        start = self._now()
        if self._paying and timeout_s > 0.0:
            end = start + min(self.window_s, timeout_s)
            while True:
                chunk = take()
                if chunk is not None:
                    return chunk
                if self._now() >= end:
                    self._paying = False  # stays off if the wait below times out
                    break
                _yield()
            timeout_s = max(timeout_s - (self._now() - start), 0.0)
        chunk = wait(timeout_s)
        self._paying = self._now() - start < self.window_s
        return chunk


@runtime_checkable
class BusyPolling(Protocol):
    """A link whose ``recv`` can poll before sleeping (``UdpLink``, ``TcpLink``)."""

    busy_poll: BusyPoll


class Clock(Protocol):
    """Monotonic time in seconds."""

    def monotonic(self) -> float: ...


class RealClock:
    """The operating system's monotonic clock."""

    def monotonic(self) -> float:
        return time.monotonic()


class FakeClock:
    """A clock that moves only when told to, and runs scheduled callbacks on the way.

    Thread-safe, so a test may share it with a thread, but it is meant for single-threaded,
    deterministic tests: ``advance`` and ``run_until`` run every callback that falls due, in
    time order (ties in scheduling order), with the clock set to the callback's time.

    Args:
        start: the initial reading in seconds.
    """

    def __init__(self, start: float = 1000.0) -> None:
        self._now = start
        self._lock = threading.RLock()
        self._queue: list[tuple[float, int, Callable[[], None]]] = []
        self._counter = itertools.count()

    def monotonic(self) -> float:
        with self._lock:
            return self._now

    def call_at(self, when_s: float, callback: Callable[[], None]) -> None:
        """Run ``callback`` when the clock reaches ``when_s`` (at once if that is now or past)."""
        with self._lock:
            heapq.heappush(self._queue, (max(when_s, self._now), next(self._counter), callback))

    def call_later(self, delay_s: float, callback: Callable[[], None]) -> None:
        """Run ``callback`` ``delay_s`` seconds from now."""
        with self._lock:
            self.call_at(self._now + max(delay_s, 0.0), callback)

    def pending(self) -> int:
        """How many callbacks are scheduled."""
        with self._lock:
            return len(self._queue)

    def advance(self, seconds: float) -> None:
        """Move the clock forward, running every callback that falls due."""
        with self._lock:
            target = self._now + max(seconds, 0.0)
        self.run_until(target)

    def run_until(self, deadline_s: float, done: Callable[[], bool] | None = None) -> bool:
        """Run due callbacks in time order until ``done()`` holds or the deadline passes.

        Returns:
            True if ``done()`` became true (the clock stays at that callback's time); False if
            the deadline was reached (the clock is then at ``deadline_s``).
        """
        while True:
            if done is not None and done():
                return True
            with self._lock:
                if not self._queue or self._queue[0][0] > deadline_s:
                    self._now = max(self._now, deadline_s)
                    return done is not None and done()
                when, _, callback = heapq.heappop(self._queue)
                self._now = max(self._now, when)
            callback()
