"""When an in-flight upload may start: its worst-case duration against the vehicle's progress.

Layer: edge (daemon), but pure: numbers in, a decision out.

An upload in flight is safe only if nothing the vehicle does during it can read a part of the
list that is not written yet or act on an index that is about to change (``firmware.inflight``):

* ArduPilot writes in place and reads the next command from storage when the current one
  completes: the upload must be over before the vehicle reaches the item it flies to
  (``to_target_m``); a Copter or Rover restarts its command from storage when the item it flies
  to changes, and then flies to the new item (the first avoidance point): the upload must also
  be over before it gets there (``to_new_target_m``).
* PX4 swaps the list in whole, but the current item it is told (the flag) is the one the vehicle
  flies to *now*: the vehicle must not have moved on before the swap.
* When the leg being flown is the one blocked, the vehicle keeps flying it until the new list
  takes effect: it must not reach the new zone first (``to_zone_m``).

So the upload starts only when ``estimate_s`` (the worst case at a stated risk,
``inflight_bound.upload_bound``; on a loss-free link ``upload_estimate_s``: ``UPLOAD_MARGIN``
times the measured time per item, for every item plus the opening and closing exchanges) is
shorter than the earliest of those times at the vehicle's timing speed
(``VehicleState.timing_speed_m_s``); the zone is compared with ``zone_estimate_s``, the worst
case until the vehicle turns. Otherwise it
waits for the vehicle to pass its target (a change further ahead then still has a leg to be
made in), or, when the vehicle flies into the zone and there is no time, it is too late.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

__all__ = ["UPLOAD_MARGIN", "Decision", "Timing", "decide", "upload_estimate_s"]

UPLOAD_MARGIN = 3.0
"""How many times the measured per-item time an upload is assumed to take (losses, retries)."""
_EXCHANGES = 2  # MISSION_COUNT ... MISSION_ACK, and the DO_SET_MISSION_CURRENT after it


class Decision(Enum):
    GO = "go"
    """Upload now."""
    WAIT = "wait"
    """Not now: re-plan when the vehicle has passed its target."""
    TOO_LATE = "too_late"
    """The vehicle reaches the new zone before any upload can take effect."""


@dataclass(frozen=True, slots=True)
class Timing:
    """One decision and the numbers behind it (for the log)."""

    decision: Decision
    estimate_s: float
    deadline_s: float | None
    why: str


def upload_estimate_s(items: int, per_item_s: float, *, fixed_s: float = 0.0) -> float:
    """The assumed worst duration of an upload of ``items`` items, seconds."""
    return UPLOAD_MARGIN * per_item_s * (items + _EXCHANGES) + fixed_s


def decide(
    *,
    estimate_s: float,
    speed_m_s: float,
    to_target_m: float | None,
    to_new_target_m: float | None,
    to_zone_m: float | None,
    current_leg_changes: bool,
    restarts_from_storage: bool,
    reach_m: float = 0.0,
    zone_estimate_s: float | None = None,
) -> Timing:
    """GO, WAIT or TOO_LATE for an upload that takes up to ``estimate_s``.

    Args:
        speed_m_s: the vehicle's timing speed (never 0).
        to_target_m, to_new_target_m, to_zone_m: from ``rewriting.inflight.InFlightPlan``.
        current_leg_changes: the first change is at the item the vehicle flies to.
        restarts_from_storage: the vehicle restarts its command when that item changes
            (ArduPilot Copter and Rover).
        reach_m: an item counts as reached this far from it (the acceptance radius), metres.
        zone_estimate_s: how long until the vehicle turns away from the new zone, when that is
            later than the list being written (ArduPilot: the DO_SET_MISSION_CURRENT after the
            final ACK; ``inflight_bound``); None: ``estimate_s``.
    """
    zone_by = estimate_s if zone_estimate_s is None else max(zone_estimate_s, estimate_s)
    limits: list[tuple[float, str]] = []
    if to_target_m is not None:
        limits.append((max(to_target_m - reach_m, 0.0) / speed_m_s, "reaching its target"))
    if current_leg_changes and restarts_from_storage and to_new_target_m is not None:
        limits.append((max(to_new_target_m - reach_m, 0.0) / speed_m_s, "reaching the first new point"))
    zone_s = None if to_zone_m is None or not current_leg_changes else to_zone_m / speed_m_s
    if zone_s is not None:
        limits.append((zone_s, "entering the new zone"))
    if not limits:
        return Timing(Decision.GO, estimate_s, None, "the vehicle flies to no positioned item")
    # Each deadline against what it waits for: the stored list for the target and the restart,
    # the vehicle turning for the zone.
    slack = [(limit - (zone_by if what == "entering the new zone" else estimate_s), limit, what) for limit, what in limits]
    margin, deadline, what = min(slack)
    if margin > 0:
        return Timing(Decision.GO, estimate_s, deadline, f"the upload ends before {what}")
    if zone_s is not None and zone_s <= zone_by:
        return Timing(
            Decision.TOO_LATE, estimate_s, deadline, "the vehicle enters the new zone before an upload ends"
        )
    return Timing(Decision.WAIT, estimate_s, deadline, f"the upload may not end before {what}")
