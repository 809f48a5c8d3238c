"""Ways to run a ``MockAutopilot``: on a fake clock without threads, or on real time and links.

Layer: testing. Imports ``autopilot``, the mavlink ``link`` module and the standard library.

* ``drive_on_fake_clock(autopilot, clock)``: every link gets the autopilot as its receiver
  (``set_receiver``, which ``MemoryLink`` and ``FaultyLink`` over one provide) and the
  autopilot's timers become callbacks on the ``FakeClock``. A client in the same thread, whose
  ``recv`` advances the fake clock, then talks to it deterministically and without sleeping.
* ``AutopilotThread(autopilot)``: real time. One reader thread per link hands what it receives
  to the autopilot itself, and one timer thread runs its timers; a lock lets one of them at a
  time touch the autopilot. ``with AutopilotThread(ap):`` starts it and stops and joins every
  thread on exit. (The readers used to queue each datagram for a single service thread: that
  handoff, a thread wake-up and a GIL switch per message, cost the mock more than its mission
  logic, and every client, ours and MAVSDK alike, waited for it.)
"""

from __future__ import annotations

import itertools
import logging
import math
import threading
from collections.abc import Callable
from types import TracebackType
from typing import Protocol

from ..errors import LinkClosed, LinkError, LinkTimeout
from ..mavlink.link import FakeClock
from .autopilot import MockAutopilot

__all__ = ["AutopilotThread", "FakeClockDriver", "drive_on_fake_clock"]

log = logging.getLogger(__name__)


class _HasReceiver(Protocol):
    def set_receiver(self, callback: Callable[[bytes], None] | None) -> None: ...


class FakeClockDriver:
    """Runs a ``MockAutopilot`` from a ``FakeClock``'s scheduler (see ``drive_on_fake_clock``)."""

    def __init__(self, autopilot: MockAutopilot, clock: FakeClock) -> None:
        self.autopilot = autopilot
        self.clock = clock
        self._token = itertools.count()
        self._current = -1
        self._scheduled_at = math.inf
        self._stopped = False
        for index, link in enumerate(autopilot.links):
            receiver = getattr(link, "set_receiver", None)
            if receiver is None:
                raise TypeError(f"link {index} ({link!r}) cannot deliver to a receiver; use a MemoryLink")
            receiver(self._receiver_for(index))
        self._schedule()

    def _receiver_for(self, index: int) -> Callable[[bytes], None]:
        def receive(data: bytes) -> None:
            if not self._stopped:
                self.autopilot.feed(index, data)
                self._schedule()

        return receive

    def _schedule(self) -> None:
        when = self.autopilot.next_wakeup()
        if when >= self._scheduled_at or self._stopped:
            return
        token = next(self._token)
        self._current = token
        self._scheduled_at = when
        self.clock.call_at(when, lambda: self._fire(token))

    def _fire(self, token: int) -> None:
        if token != self._current or self._stopped:
            return  # superseded by an earlier wake-up
        self._scheduled_at = math.inf
        self.autopilot.tick()
        if self.autopilot.next_wakeup() <= self.clock.monotonic():
            # A timer that does not move after firing would spin the fake clock forever.
            raise RuntimeError(f"mock autopilot timer stuck at {self.clock.monotonic()}")
        self._schedule()

    def stop(self) -> None:
        """Stop reacting; pending callbacks become no-ops."""
        self._stopped = True
        for link in self.autopilot.links:
            receiver = getattr(link, "set_receiver", None)
            if receiver is not None:
                receiver(None)


def drive_on_fake_clock(autopilot: MockAutopilot, clock: FakeClock) -> FakeClockDriver:
    """Make ``autopilot`` react to its links and timers from ``clock``'s scheduler."""
    return FakeClockDriver(autopilot, clock)


class AutopilotThread:
    """Serve a ``MockAutopilot`` on real time in background threads.

    Args:
        autopilot: the autopilot; its clock must be real (``RealClock``).
        poll_s: how long a reader waits in ``recv`` before checking for a stop.
        close_links: close the autopilot's links when stopping.
    """

    def __init__(self, autopilot: MockAutopilot, *, poll_s: float = 0.05, close_links: bool = True) -> None:
        if isinstance(autopilot.clock, FakeClock):
            raise TypeError("AutopilotThread needs a real clock; use drive_on_fake_clock for a FakeClock")
        self.autopilot = autopilot
        self._poll_s = poll_s
        self._close_links = close_links
        self._lock = threading.Lock()  # one thread at a time inside the autopilot
        self._wake = threading.Event()  # a reader moved the autopilot's next wake-up
        self._planned = -math.inf  # when the timer thread means to look again (clock seconds)
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self.error: BaseException | None = None
        """An unexpected exception that ended the service thread, if any."""

    def start(self) -> AutopilotThread:
        for index, link in enumerate(self.autopilot.links):
            reader = threading.Thread(
                target=self._read, args=(index, link), name=f"autopilot-link-{index}", daemon=True
            )
            self._threads.append(reader)
        self._threads.append(threading.Thread(target=self._serve, name="autopilot", daemon=True))
        for thread in self._threads:
            thread.start()
        return self

    def stop(self) -> None:
        """Stop every thread, wait for them, and close the links (if asked)."""
        self._stop.set()
        self._wake.set()
        for thread in self._threads:
            thread.join(timeout=5.0)
        if self._close_links:
            for link in self.autopilot.links:
                link.close()

    def __enter__(self) -> AutopilotThread:
        return self.start()

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()

    def call(self, action: Callable[[], object]) -> object:
        """Run ``action`` with the autopilot to itself (no reader or timer inside it meanwhile)."""
        with self._lock:
            result = action()
        self._wake.set()  # the action may have moved the next wake-up (a flight started)
        return result

    def wait(self, timeout_s: float | None = None) -> bool:
        """Block until stopped (or ``timeout_s`` passes); True if stopped."""
        return self._stop.wait(timeout_s)

    def _read(self, index: int, link: object) -> None:
        recv = link.recv  # type: ignore[attr-defined]
        ap = self.autopilot
        while not self._stop.is_set():
            try:
                data = recv(self._poll_s)
            except LinkTimeout:
                continue
            except LinkClosed:
                return
            except LinkError as exc:
                log.warning("link %d: %s", index, exc)
                continue
            try:
                with self._lock:
                    ap.feed(index, data)
                    sooner = ap.next_wakeup() < self._planned
            except BaseException as exc:  # noqa: BLE001 - reported through .error, never swallowed
                self._failed(exc)
                return
            if sooner:
                self._wake.set()  # e.g. an upload began: its re-request timer starts now

    def _serve(self) -> None:
        ap = self.autopilot
        try:
            while not self._stop.is_set():
                with self._lock:
                    now = ap.clock.monotonic()
                    if now >= ap.next_wakeup():
                        ap.tick()
                    wait = min(max(ap.next_wakeup() - now, 0.0), self._poll_s)
                    self._planned = now + wait
                if self._wake.wait(wait):
                    self._wake.clear()
        except BaseException as exc:  # noqa: BLE001 - reported through .error, never swallowed
            self._failed(exc)

    def _failed(self, exc: BaseException) -> None:
        self.error = exc
        log.error("mock autopilot stopped on an unexpected error", exc_info=exc)
        self._stop.set()
