"""``FaultyLink``: any ``Link`` with seeded drop, duplicate, reorder and delay per direction.

Layer: testing. Imports the standard library, ``errors`` and the mavlink ``link`` module.

Faults act on chunks (one chunk is one frame for every sender in this project), drawn from a
``random.Random`` per direction seeded from ``seed``, in a fixed order per chunk (drop, then
duplicate, then reorder), so a run on a ``FakeClock`` is exactly repeatable.

* **drop**: the chunk is lost.
* **duplicate**: the chunk is delivered twice.
* **reorder**: the chunk is held back and delivered right after the next chunk, or after
  ``hold_s`` if nothing follows (then it is only late).
* **delay**: every chunk is delivered ``delay_s`` later (on top of the above).

Time: on a ``FakeClock`` held and delayed chunks are released by clock callbacks. On a real clock
they are released whenever the link is used (``send`` and ``recv`` both do it; ``recv`` never
waits past the next release), which the readers of every driver in this project do constantly.
With ``set_receiver`` (the ``MemoryLink`` push mode), inbound faults apply before the callback.
"""

from __future__ import annotations

import heapq
import itertools
import random
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import LinkClosed, LinkTimeout
from ..mavlink.link import Clock, FakeClock, Link

__all__ = ["FaultCounts", "Faults", "FaultyLink"]


@dataclass(frozen=True, slots=True)
class Faults:
    """Fault rates for one direction (probabilities in [0, 1], times in seconds)."""

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay_s: float = 0.0
    hold_s: float = 0.05

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"fault rate {name}={value!r} must be between 0 and 1")
        if self.delay_s < 0 or self.hold_s <= 0:
            raise ValueError("fault delay must be >= 0 and hold time > 0 seconds")

    @property
    def none(self) -> bool:
        return not (self.drop or self.duplicate or self.reorder or self.delay_s)


@dataclass(slots=True)
class FaultCounts:
    """What the faults did to one direction's chunks."""

    chunks: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0


class _Direction:
    """The fault pipeline of one direction: decides, holds and releases chunks."""

    def __init__(
        self, faults: Faults, rng: random.Random, clock: Clock, deliver: Callable[[bytes], None]
    ) -> None:
        self.faults = faults
        self.rng = rng
        self.clock = clock
        self.deliver = deliver
        self.counts = FaultCounts()
        self._held: tuple[float, bytes] | None = None  # (expiry, chunk) waiting for a successor
        self._pending: list[tuple[float, int, bytes]] = []  # delayed: (due, order, chunk)
        self._order = itertools.count()
        self._lock = threading.RLock()
        self._fake = clock if isinstance(clock, FakeClock) else None
        self._wake = threading.Condition(self._lock)
        self._delivering = threading.RLock()
        self._releaser: threading.Thread | None = None
        self._stopped = False

    def push(self, chunk: bytes) -> None:
        """One chunk enters: apply the faults, deliver whatever is due."""
        with self._lock:
            f = self.faults
            self.counts.chunks += 1
            # Draw every decision for every chunk, so that the stream of draws depends on the
            # stream of chunks alone.
            drop = self.rng.random() < f.drop
            duplicate = self.rng.random() < f.duplicate
            reorder = self.rng.random() < f.reorder
            now = self.clock.monotonic()
            copies: list[bytes] = []
            if drop:
                self.counts.dropped += 1
            else:
                copies = [chunk, chunk] if duplicate else [chunk]
                self.counts.duplicated += int(duplicate)
            held = self._held[1] if (self._held is not None and copies) else None
            if held is not None:
                self._held = None  # a successor arrived: the held chunk goes right after it
            if reorder and copies and self._held is None and held is None:
                self.counts.reordered += 1
                self._held = (now + f.hold_s, copies.pop(0))
                if self._fake is not None:
                    self._fake.call_later(f.hold_s, self.release_due)
                self._kick()
            for item in copies:
                self._schedule(now, item)
            if held is not None:
                self._schedule(now, held)
        self.release_due()

    def _schedule(self, now: float, chunk: bytes) -> None:
        heapq.heappush(self._pending, (now + self.faults.delay_s, next(self._order), chunk))
        if self._fake is not None and self.faults.delay_s > 0:
            self._fake.call_later(self.faults.delay_s, self.release_due)
        self._kick()

    def _kick(self) -> None:
        """On a real clock, make sure a thread releases held and delayed chunks on time, so a
        sender that goes quiet still has its last chunks delivered."""
        if self._fake is not None or self._stopped:
            return
        with self._lock:
            self._wake.notify_all()
            if self._releaser is None and (self._pending or self._held is not None):
                self._releaser = threading.Thread(
                    target=self._release_loop, name="fault-release", daemon=True
                )
                self._releaser.start()

    def _release_loop(self) -> None:
        while True:
            with self._lock:
                due = self.next_release()
                if due is None or self._stopped:
                    self._releaser = None
                    return
                wait = due - self.clock.monotonic()
                if wait > 0:
                    self._wake.wait(wait)
                    continue
            self.release_due()

    def stop(self) -> None:
        with self._lock:
            self._stopped = True
            self._wake.notify_all()
            thread = self._releaser
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=2.0)

    def release_due(self) -> None:
        """Deliver every chunk whose time has come (held chunks past ``hold_s`` included)."""
        # One deliverer at a time, from taking the chunks to handing them on: otherwise two
        # threads releasing at once could pass each other and break the order.
        with self._delivering:
            ready: list[bytes] = []
            with self._lock:
                now = self.clock.monotonic()
                if self._held is not None and self._held[0] <= now:
                    self._schedule(now, self._held[1])
                    self._held = None
                while self._pending and self._pending[0][0] <= now:
                    ready.append(heapq.heappop(self._pending)[2])
            for chunk in ready:
                self.deliver(chunk)

    def flush(self) -> None:
        """Deliver everything held or delayed now, in order."""
        with self._delivering:
            with self._lock:
                ready = [chunk for _, _, chunk in sorted(self._pending)]
                self._pending.clear()
                if self._held is not None:
                    ready.append(self._held[1])
                    self._held = None
            for chunk in ready:
                self.deliver(chunk)

    def next_release(self) -> float | None:
        with self._lock:
            times = [self._pending[0][0]] if self._pending else []
            if self._held is not None:
                times.append(self._held[0])
            return min(times, default=None)


class FaultyLink:
    """Wrap ``inner`` with seeded faults on what we send (``outbound``) and receive (``inbound``).

    Args:
        inner: the real link.
        clock: the clock ``inner`` runs on.
        outbound: faults applied to ``send``.
        inbound: faults applied to what ``recv`` (or the receiver callback) gets.
        seed: seeds both directions' random generators.
    """

    def __init__(
        self,
        inner: Link,
        clock: Clock,
        *,
        outbound: Faults = Faults(),
        inbound: Faults = Faults(),
        seed: int = 0,
    ) -> None:
        self.inner = inner
        self.clock = clock
        self._inbox: deque[bytes] = deque()
        self._receiver: Callable[[bytes], None] | None = None
        self._out = _Direction(outbound, random.Random(f"{seed}:out"), clock, self._deliver_out)
        self._in = _Direction(inbound, random.Random(f"{seed}:in"), clock, self._arrive)

    def __repr__(self) -> str:
        return f"FaultyLink({self.inner!r})"

    @property
    def outbound(self) -> FaultCounts:
        return self._out.counts

    @property
    def inbound(self) -> FaultCounts:
        return self._in.counts

    @property
    def closed(self) -> bool:
        return self.inner.closed

    def _deliver_out(self, chunk: bytes) -> None:
        try:
            self.inner.send(chunk)
        except LinkClosed:
            pass  # a late (delayed or held) chunk for a link that has gone: lost, as on a wire

    def _arrive(self, chunk: bytes) -> None:
        receiver = self._receiver
        if receiver is not None:
            receiver(chunk)
        else:
            self._inbox.append(chunk)

    def set_receiver(self, callback: Callable[[bytes], None] | None) -> None:
        """Push mode (see ``MemoryLink.set_receiver``): chunks go through the inbound faults first."""
        self._receiver = callback
        inner_set = getattr(self.inner, "set_receiver", None)
        if inner_set is None:
            raise TypeError(f"{self.inner!r} has no push mode (set_receiver)")
        inner_set(None if callback is None else self._in.push)
        while callback is not None and self._inbox:
            callback(self._inbox.popleft())

    def send(self, data: bytes) -> None:
        if self.inner.closed:
            raise LinkClosed(f"{self!r}: send on a closed link")
        self._in.release_due()
        self._out.push(bytes(data))

    def recv(self, timeout_s: float) -> bytes:
        if self.inner.closed:
            raise LinkClosed(f"{self!r}: recv on a closed link")
        deadline = self.clock.monotonic() + max(timeout_s, 0.0)
        while True:
            self._out.release_due()
            self._in.release_due()
            if self._inbox:
                return self._inbox.popleft()
            now = self.clock.monotonic()
            wait = max(deadline - now, 0.0)
            for due in (self._in.next_release(), self._out.next_release()):
                if due is not None:
                    wait = min(wait, max(due - now, 0.0))
            try:
                chunk = self.inner.recv(wait)
            except LinkTimeout:
                if self.clock.monotonic() < deadline:
                    continue
                self._in.release_due()
                if self._inbox:
                    return self._inbox.popleft()
                raise
            self._in.push(chunk)

    def close(self) -> None:
        """Deliver what was sent and is still held or delayed, then close the inner link."""
        if not self.inner.closed:
            self._out.flush()
        self._out.stop()
        self._in.stop()
        self.inner.close()
