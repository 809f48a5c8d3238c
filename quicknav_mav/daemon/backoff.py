"""Exponential back-off with a cap, on an injected clock (pure: no sleeping, no clock reads).

Layer: edge (daemon); standard library only.

The daemon backs off when the autopilot answers DENIED (another ground station is uploading,
ArduPilot's single-writer lock) or a transfer times out, and when a link cannot be (re)opened.
No jitter: there is one daemon per vehicle, so there is no herd to spread out, and tests stay
exact.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Backoff"]


@dataclass(slots=True)
class Backoff:
    """Delays of ``initial_s``, then doubled on every failure, never more than ``max_s``.

    Args:
        initial_s: the first delay, seconds.
        max_s: the cap, seconds.
        factor: growth per failure.
    """

    initial_s: float = 1.0
    max_s: float = 30.0
    factor: float = 2.0
    failures: int = 0
    not_before: float = 0.0

    def __post_init__(self) -> None:
        if not (0 < self.initial_s <= self.max_s) or self.factor < 1:
            raise ValueError("back-off needs 0 < initial_s <= max_s and factor >= 1")

    def delay_s(self) -> float:
        """The delay the next failure will impose."""
        return min(self.initial_s * self.factor**self.failures, self.max_s)

    def failed(self, now: float) -> float:
        """Record a failure at ``now``; returns the time before which nothing should be retried."""
        delay = self.delay_s()
        self.failures += 1
        self.not_before = now + delay
        return self.not_before

    def wait(self, now: float, delay_s: float) -> float:
        """Wait ``delay_s`` from ``now`` without counting a failure; returns the time before
        which nothing should be retried."""
        self.not_before = now + delay_s
        return self.not_before

    def succeeded(self) -> None:
        """Reset after a success."""
        self.failures = 0
        self.not_before = 0.0

    def ready(self, now: float) -> bool:
        """True when the back-off period is over."""
        return now >= self.not_before
