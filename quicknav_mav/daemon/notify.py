"""What the daemon tells the ground station: short STATUSTEXT lines (at most 50 characters).

Layer: edge (daemon), but pure: builds ``StatusText`` messages from rewrite results and errors.

MAVLink 1 STATUSTEXT holds 50 characters, and ground stations show them in a one-line banner,
so every text starts with "QuickNav" and names the item (seq in the vehicle's numbering as
the ground station shows it: the model's seq, where home is 0).
"""

from __future__ import annotations

from ..errors import (
    AltitudeChoiceError,
    BlockedLegError,
    ConfigError,
    FenceFormatError,
    InvalidMissionError,
    NoPathError,
    PlannerLimitError,
    ProjectionError,
    QuicknavError,
    UnsupportedItemError,
    WaypointInObstacleError,
)
from ..mavlink.messages import StatusText
from ..mission.model import Mission
from ..rewrite import LegStatus, RewriteResult
from .fence import FENCE_WARNING_CODES, FenceBreach

__all__ = [
    "SEVERITY_INFO",
    "SEVERITY_NOTICE",
    "SEVERITY_WARNING",
    "armed_text",
    "blocked_text",
    "empty_obstacles_text",
    "failure_reason",
    "failure_text",
    "fence_breach_text",
    "fence_unreadable_text",
    "fence_warning_text",
    "home_unknown_text",
    "rewritten_text",
    "summary",
    "unchecked_from_home",
]

SEVERITY_WARNING = 4
SEVERITY_NOTICE = 5
SEVERITY_INFO = 6
MAX_TEXT = 50


def _text(severity: int, text: str) -> StatusText:
    return StatusText(severity=severity, text=text[:MAX_TEXT])


def summary(result: RewriteResult) -> tuple[int, float]:
    """(avoidance points inserted, metres added to the route)."""
    added = sum(leg.length_m - leg.straight_length_m for leg in result.legs)
    return result.inserted_count, added


def rewritten_text(result: RewriteResult, *, dry_run: bool = False) -> StatusText:
    """ "QuickNav: 6 avoidance points, +23 m" (or what a dry run would have done)."""
    points, added = summary(result)
    noun = "point" if points == 1 else "points"
    if dry_run:
        return _text(SEVERITY_NOTICE, f"QuickNav dry run: would add {points} {noun}, +{added:.0f} m")
    return _text(SEVERITY_INFO, f"QuickNav: {points} avoidance {noun}, +{added:.0f} m")


def failure_text(error: QuicknavError) -> StatusText:
    """A WARNING naming the item and the reason when a rewrite is impossible (the reason the log
    line gives, in a few words); the mission is left as it is."""
    item = f"item {error.item}" if error.item is not None else "a leg"
    if isinstance(error, WaypointInObstacleError):
        ids = ",".join(error.obstacle_ids) or "?"
        text = f"QuickNav: {item} inside {ids}; unchanged"
    elif isinstance(error, NoPathError):
        text = f"QuickNav: no path at {item}; unchanged"
    elif isinstance(error, BlockedLegError):
        crosses = f"crosses {','.join(error.obstacle_ids)}" if error.obstacle_ids else "unchecked"
        text = f"QuickNav: leg to {item} {crosses}; unchanged"
    else:
        reason = failure_reason(error)
        text = f"QuickNav: {item} {reason}; unchanged" if reason else f"QuickNav: cannot rewrite {item}; unchanged"
    return _text(SEVERITY_WARNING, text)


def failure_reason(error: QuicknavError) -> str | None:
    """A few words for why a rewrite failed ("too far from home", "bad param1"), or None."""
    if isinstance(error, ProjectionError):
        # LocalFrame.project: "... lies 123 km from home; one local frame is faithful only within".
        return "too far from home" if " km from " in error.message else "bad position"
    if isinstance(error, PlannerLimitError):
        return "too big for planner"
    if isinstance(error, AltitudeChoiceError):
        return "needs --altitude"
    if isinstance(error, UnsupportedItemError):
        return "unsupported"
    if isinstance(error, FenceFormatError):
        return "bad fence"
    if isinstance(error, InvalidMissionError | ConfigError) and error.field:
        return f"bad {error.field}"[:20]
    return None


def blocked_text(result: RewriteResult) -> StatusText | None:
    """A WARNING for the first leg that crosses an obstacle but cannot be rewritten, if any."""
    for leg in result.legs:
        if leg.status is LegStatus.BLOCKED:
            ids = ",".join(leg.detected) or "?"
            item = leg.via_seq if leg.via_seq is not None else leg.to_seq  # RTL 5, not home's 0
            return _text(SEVERITY_WARNING, f"QuickNav: leg to item {item} crosses {ids}")
    return None


def flight_text(result: RewriteResult) -> StatusText | None:
    """A WARNING for the first leg whose flown path (its corners, per the vehicle's firmware)
    stays closer to a zone than the clearance, if any."""
    if result.flight is None:
        return None
    for outcome, leg in zip(result.legs, result.flight.legs, strict=True):
        if outcome.status is LegStatus.BLOCKED:
            continue  # ``blocked_text`` says it crosses: its straight line does, whatever its corners
        if leg is not None and not leg.ok and leg.min_clearance_m is not None:
            zone = leg.zone_id or "?"
            to = outcome.via_seq if outcome.via_seq is not None else outcome.to_seq
            if leg.min_clearance_m < 0:
                return _text(SEVERITY_WARNING, f"QuickNav: leg to {to} flies {-leg.min_clearance_m:.1f}m into {zone}")
            return _text(SEVERITY_WARNING, f"QuickNav: leg to {to} flies {leg.min_clearance_m:.1f}m from {zone}")
    return None


def armed_text() -> StatusText:
    """Sent once when a new mission arrives while the vehicle is armed."""
    return _text(SEVERITY_WARNING, "QuickNav: armed; mission not rewritten")


def fence_breach_text(breach: FenceBreach) -> StatusText:
    """A WARNING when the fence policy refuses the rewrite; the mission is left as it is."""
    item = f"item {breach.item}" if breach.item is not None else "a leg"
    if breach.code == "leg-leaves-fence":
        return _text(SEVERITY_WARNING, f"QuickNav: leg to {item} leaves fence; unchanged")
    return _text(SEVERITY_WARNING, f"QuickNav: {item} detour leaves fence; unchanged")


def fence_warning_text(result: RewriteResult) -> StatusText | None:
    """A WARNING for the first leg that leaves the fence in a mission that is uploaded anyway
    (``--fence-policy warn``, or the operator's own leg under ``error``)."""
    for warning in result.warnings:
        if warning.code in FENCE_WARNING_CODES:
            item = f"item {warning.seq}" if warning.seq is not None else "a leg"
            return _text(SEVERITY_WARNING, f"QuickNav: leg to {item} leaves fence")
    return None


def fence_unreadable_text() -> StatusText:
    """Sent once per mission when the fence check was asked for and the fence cannot be read."""
    return _text(SEVERITY_WARNING, "QuickNav: cannot read fence; unchanged")


RTL = 20


def unchecked_from_home(result: RewriteResult) -> tuple[list[int], list[int]]:
    """Without a home: (items whose leg from an unknown position is unchecked, RTL items)."""
    mission = result.original
    rtls = [Mission.seq_of(i) for i, item in enumerate(mission.items) if item.command == RTL]
    # An RTL leg to an unknown home is a gap of its own (at the RTL item): named once, as RTL.
    gaps = [gap.seq for gap in result.gaps if gap.seq not in rtls]
    return gaps, rtls


def home_unknown_text(result: RewriteResult) -> StatusText | None:
    """A WARNING naming the legs left unchecked because neither the mission nor the vehicle
    says where home is (the first leg, RTL legs), e.g. "QuickNav: no home; item 1, RTL 5 unchecked"."""
    gaps, rtls = unchecked_from_home(result)
    if not gaps and not rtls:
        return None
    named = [f"item {seq}" for seq in gaps[:2]] + [f"RTL {seq}" for seq in rtls[:2]]
    return _text(SEVERITY_WARNING, f"QuickNav: no home; {', '.join(named)} unchecked")


def empty_obstacles_text(sources: tuple[str, ...]) -> StatusText:
    """Sent once when an obstacle file holds no obstacles (a failed copy, the wrong file?)."""
    if len(sources) == 1:
        name = sources[0].replace("\\", "/").rsplit("/", 1)[-1]
        return _text(SEVERITY_WARNING, f"QuickNav: no obstacles in {name}")
    return _text(SEVERITY_WARNING, f"QuickNav: {len(sources)} obstacle files are empty")
