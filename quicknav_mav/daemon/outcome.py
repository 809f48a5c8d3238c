"""What one daemon check ended with (``Outcome``) and what it did (``CheckReport``).

Layer: edge (daemon), pure. The service loop turns an outcome into back-off, retries and (with
``--once``) the exit status.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum

from .fence import FenceBreach
from .watcher import Reason

__all__ = ["CheckReport", "Outcome", "with_outcome"]


class Outcome(Enum):
    """What one check ended with."""

    UNCHANGED = "unchanged"
    """The vehicle's list is the one already handled (or our own upload)."""
    CLEAR = "clear"
    """A new list that crosses no obstacle: nothing uploaded."""
    UPLOADED = "uploaded"
    """The rewritten list was uploaded and verified."""
    DRY_RUN = "dry_run"
    """A dry run: what would be uploaded was reported."""
    IMPOSSIBLE = "impossible"
    """The rewrite is impossible; the list was left as it is and the ground station warned."""
    FENCE_BREACH = "fence_breach"
    """The rewrite would leave the geofence (``fence_policy``); the list was left as it is."""
    NO_FENCE = "no_fence"
    """The fence check was asked for and the vehicle's fence cannot be read; left as it is."""
    REJECTED = "rejected"
    """The autopilot refused the rewritten list for good (NO_SPACE, INVALID...); left as it was."""
    RETRY = "retry"
    """DENIED or a timeout: try again after the back-off."""
    ARMED = "armed"
    """A new list arrived while the vehicle is armed: left alone until it is disarmed."""
    ABORTED = "aborted"
    """A forced stop cut the upload; the original was put back."""
    DEFERRED = "deferred"
    """In flight: not the moment to upload (``daemon.inflight``); tried again when the vehicle
    moves on."""


@dataclass(frozen=True, slots=True)
class CheckReport:
    """What a check did, for logs and tests."""

    outcome: Outcome
    at: float = 0.0
    reasons: frozenset[Reason] = frozenset()
    """Why the check ran (``watcher.Reason``)."""
    items_before: int = 0
    items_after: int = 0
    inserted: int = 0
    added_m: float = 0.0
    breach: FenceBreach | None = None
    """What the fence policy refused (``Outcome.FENCE_BREACH``)."""
    busy: bool = False
    """``Outcome.RETRY`` because the autopilot refused the read (DENIED): another sender's
    upload is open. The read is tried again soon (``busy_retry``), not backed off."""


def with_outcome(report: CheckReport, outcome: Outcome) -> CheckReport:
    """``report`` with another outcome."""
    return replace(report, outcome=outcome)
