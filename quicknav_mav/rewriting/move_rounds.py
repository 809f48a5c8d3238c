"""Rounds of the move lever: move, measure, keep what helped, never leave a leg worse.

Layer: use case (rewriting). ``flight``, ``mission``, ``geo`` and this package; pure.

Each round moves the avoidance points of every leg still flown too close (``placement``) and
measures the whole mission again (a moved corner changes the turns of its neighbours too).
A leg's move starts at the shortfall it has and doubles each round, until it keeps the
clearance, a move is refused (a zone or the fence in the way), or ``MAX_MOVE_M``; then two
rounds halve the interval between the rung that cleared and the one below it. A move that
does not bring its leg to the clearance is taken back (a longer detour still flown too close
is no better). Last, the kept moves are measured together; any leg then flown closer than
before any move (or newly too close) takes back the moves of the legs that share a waypoint
with it, and a kept move that no longer clears its leg goes, until none is: moving never
makes the mission worse than growth alone left it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..flight import FlightProfile
from .engine import LegKey
from .placement import MAX_MOVE_M, leg_key, move_points
from .result import LegFlight, LegStatus, RewriteResult

__all__ = ["MOVE_ROUNDS", "REFINE_ROUNDS", "MoveRounds", "move_for_turns"]

MOVE_ROUNDS = 6
REFINE_ROUNDS = 2
_STEP_M = 0.1
_EPS_M = 1e-9

Measure = Callable[[RewriteResult], tuple[LegFlight | None, ...]]


@dataclass(frozen=True, slots=True)
class MoveRounds:
    """What the move lever left.

    Attributes:
        result, measured: the rewrite with the kept moves, and its flown clearances.
        moved_m: per leg kept moved, the furthest one of its points moved, metres.
        tried_m: per leg the lever tried, the furthest it moved a point, metres.
        offsets: the moves kept, as ``placement.move_points`` takes them.
    """

    result: RewriteResult
    measured: tuple[LegFlight | None, ...]
    moved_m: dict[LegKey, float]
    tried_m: dict[LegKey, float]
    offsets: dict[LegKey, float]


def _value(leg: LegFlight | None) -> float:
    return math.inf if leg is None or leg.min_clearance_m is None else leg.min_clearance_m


def _worse(before: LegFlight | None, after: LegFlight | None) -> bool:
    if before is None or after is None:
        return False
    return (before.ok and not after.ok) or _value(after) < _value(before) - 1e-6


def move_for_turns(
    result: RewriteResult,
    measured: tuple[LegFlight | None, ...],
    *,
    profile: FlightProfile,
    speed_m_s: float,
    measure: Measure,
) -> MoveRounds:
    """Move the avoidance points of the rewritten legs ``measured`` finds too close.

    Args:
        result, measured: the rewrite so far and its flown clearance per leg.
        profile, speed_m_s: the vehicle's guidance numbers and corner speed.
        measure: the flown clearances of a rewrite (``flyable``'s measurement).
    """
    clearance = result.settings.clearance_m
    pending = {
        leg_key(o): _value(f)
        for o, f in zip(result.legs, measured, strict=True)
        if f is not None and not f.ok and o.status is LegStatus.REWRITTEN and o.inserted
    }
    # A ladder per leg: the shortfall, then twice as much each round. The flown clearance is
    # not monotone in the move (a moved corner sharpens the turns at the leg's own ends, and a
    # leg between two moved points stops being skipped only once it is long enough), so every
    # rung is measured, and the smallest that brings the leg to the clearance is kept.
    first = {key: clearance - value + _STEP_M for key, value in pending.items()}
    cleared: dict[LegKey, float] = {}
    below: dict[LegKey, float] = {}  # per leg, the largest rung that did not clear it
    tried: dict[LegKey, float] = {}
    active = set(pending)
    for rung in range(MOVE_ROUNDS):
        if not active:
            break
        offsets = {**cleared, **{key: min(first[key] * 2**rung, MAX_MOVE_M) for key in active}}
        moves = move_points(result, offsets, profile, speed_m_s)
        now = dict(zip((leg_key(o) for o in moves.result.legs), measure(moves.result), strict=True))
        for key in sorted(active):
            if key in moves.refused:
                active.discard(key)  # a zone or the fence in the way: further is no better
                continue
            tried[key] = max(tried.get(key, 0.0), moves.moved_m.get(key, 0.0))
            leg = now[key]
            if leg is not None and leg.ok:
                cleared[key] = offsets[key]
            else:
                below[key] = offsets[key]
            if key in cleared or offsets[key] >= MAX_MOVE_M:
                active.discard(key)
    # Between the rung that cleared and the one below it, which did not, halve twice: each
    # leg's move then overshoots the smallest one the ladder can tell by a quarter rung at most
    # (a move costs distance: twice the move, roughly, per point).
    for _ in range(REFINE_ROUNDS):
        trial = {k: (below[k] + cleared[k]) / 2 for k in cleared if k in below}
        if not trial:
            break
        moves = move_points(result, {**cleared, **trial}, profile, speed_m_s)
        now = dict(zip((leg_key(o) for o in moves.result.legs), measure(moves.result), strict=True))
        for key, middle in trial.items():
            leg = now[key]
            if key not in moves.refused and leg is not None and leg.ok:
                cleared[key] = middle
            else:
                below[key] = middle
    chosen = dict(cleared)
    baseline = dict(zip((leg_key(o) for o in result.legs), measured, strict=True))
    while chosen:
        moves = move_points(result, chosen, profile, speed_m_s)
        final = measure(moves.result)
        worse = [
            o for o, leg in zip(moves.result.legs, final, strict=True) if _worse(baseline[leg_key(o)], leg)
        ]
        by_key = dict(zip((leg_key(o) for o in moves.result.legs), final, strict=True))
        # A move kept for its leg must still clear it with the others made too.
        unmet = [k for k in chosen if not ((leg := by_key.get(k)) is not None and leg.ok)]
        if not worse and not moves.refused and not unmet:
            return MoveRounds(moves.result, final, dict(moves.moved_m), tried, chosen)
        if unmet and not worse:
            for key in unmet:
                chosen.pop(key)
            continue
        # The legs sharing a waypoint with a worse one made it so (a moved corner changes the
        # turns on both sides of it); without any such, all moves go.
        ends = {seq for o in worse for seq in (o.from_seq, o.to_seq)}
        culprits = [k for k in chosen if k in moves.refused or k[0] in ends or k[1] in ends] or list(chosen)
        for key in culprits:
            chosen.pop(key)
    return MoveRounds(result, measured, {}, tried, {})
