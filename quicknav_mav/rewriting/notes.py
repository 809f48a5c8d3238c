"""Warnings about the whole mission: unchecked legs, altitudes, fallbacks, loiters, clearance.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.
"""

from __future__ import annotations

from ..geo.frame import LocalFrame
from ..mission.legs import HOME_UNKNOWN_RTL, HOME_UNKNOWN_START, LegGap, LegKind, Legs
from ..mission.model import Mission
from ..mission.numbering import shown
from .altitude import HomeAltitude, relative_alt_m
from .result import LegOutcome, RewriteWarning, SafeZone
from .semantics import loiter_radius_m, loiter_warning

__all__ = [
    "COPTER_TURN_RADIUS_M",
    "HIGHEST_PLAUSIBLE_M",
    "altitude_warnings",
    "flow_warnings",
    "home_warnings",
    "mission_warnings",
]

COPTER_TURN_RADIUS_M = 2.0
"""ArduPilot Copter's WPNAV_RADIUS default: how early it turns at a waypoint, metres."""

HIGHEST_PLAUSIBLE_M = 500.0
"""Above this height over home a waypoint is more likely an AMSL altitude in a relative frame
than a plan (the corpus's highest is 250 m; drones fly below 120 m in most rules)."""

_BELOW_HOME_M = 1.0
"""Landing a few centimetres under home is normal (the foamy mission lands at -0.03 m)."""


def flow_warnings(legs: Legs) -> list[RewriteWarning]:
    """``home-unknown`` (``home_warnings``) and one ``jump-unresolved`` per jump that ends the
    mission (a DO_JUMP_TAG to a missing tag, a forever cycle with no NAV item)."""
    warnings = home_warnings(legs.gaps)
    warnings.extend(
        RewriteWarning(code="jump-unresolved", message=note.message, seq=note.seq) for note in legs.notes
    )
    return warnings


def home_warnings(gaps: tuple[LegGap, ...]) -> list[RewriteWarning]:
    """One ``home-unknown`` warning naming every leg that is not checked because home is
    unknown (the first leg, RTL legs): a PX4 mission without the vehicle's HOME_POSITION."""
    seqs = [gap.seq for gap in gaps if gap.reason.startswith((HOME_UNKNOWN_START, HOME_UNKNOWN_RTL))]
    if not seqs:
        return []
    named = ", ".join(f"item {shown(seq)}" for seq in seqs)
    return [
        RewriteWarning(
            code="home-unknown",
            message=(
                f"home is unknown (the mission has no home item and the vehicle's home was not given): "
                f"{len(seqs)} leg(s) are not checked, the legs into {named}; give the vehicle's home"
            ),
            seq=seqs[0],
        )
    ]


def mission_warnings(
    mission: Mission,
    frame: LocalFrame,
    zones: tuple[SafeZone, ...],
    gaps: tuple[LegGap, ...],
    outcomes: tuple[LegOutcome, ...],
    clearance_m: float,
    home_alt: HomeAltitude,
) -> list[RewriteWarning]:
    """Warnings about the mission as a whole, once its legs are planned."""
    warnings: list[RewriteWarning] = []
    for gap in gaps:
        warnings.append(
            RewriteWarning(
                code="leg-unchecked",
                message=f"the leg into item {shown(gap.seq)} is not checked: {gap.reason}",
                seq=gap.seq,
            )
        )
    unknown = [o for o in outcomes if o.altitude_m is None and o.kind is not LegKind.RETURN]
    if unknown and any(zone.height_m is not None for zone in zones):
        why = (
            "a terrain frame, or AMSL without a home altitude"
            if home_alt.amsl_m is not None
            else f"a terrain frame, or AMSL while home's altitude is unknown: {home_alt.source}; "
            "give it with --home-alt M (metres AMSL) or the vehicle's home"
        )
        warnings.append(
            RewriteWarning(
                code="altitude-unknown",
                message=(
                    f"{len(unknown)} leg(s), first {unknown[0].label}, fly at altitudes that cannot be compared with "
                    f"obstacle heights ({why}); every obstacle was treated as tall enough to block them"
                ),
                seq=unknown[0].to_seq,
            )
        )
    warnings.extend(altitude_warnings(mission, home_alt))
    for outcome in outcomes:
        if outcome.fallback:
            warnings.append(
                RewriteWarning(
                    code="fallback",
                    message=(
                        f"leg {shown(outcome.from_seq)} -> {shown(outcome.to_seq)}: QuickNav's corner rule could not clear it; "
                        "the exact shortest path was used instead"
                    ),
                    seq=outcome.to_seq,
                )
            )
    for index, item in enumerate(mission.items):
        seq = Mission.seq_of(index)
        radius = loiter_radius_m(mission, seq)
        position = item.position
        if radius > 0 and position is not None and not (position.lat_deg == 0.0 and position.lon_deg == 0.0):
            x, y = frame.to_local(position.lat_deg, position.lon_deg)
            found = loiter_warning(seq, radius, zones, x, y)
            if found is not None:
                warnings.append(found)
    if any(o.inserted for o in outcomes) and clearance_m < COPTER_TURN_RADIUS_M:
        warnings.append(
            RewriteWarning(
                code="clearance-small",
                message=(
                    f"the clearance is {clearance_m:g} m, but autopilots turn before reaching a waypoint "
                    f"(ArduPilot Copter's WPNAV_RADIUS is {COPTER_TURN_RADIUS_M:g} m by default, PX4 uses "
                    f"NAV_ACC_RAD): give --clearance at least that radius to keep the turns out of the zones"
                ),
            )
        )
    return warnings


def _seqs(found: list[tuple[int, float]]) -> str:
    listed = ", ".join(f"item {shown(seq)} ({alt:+g} m)" for seq, alt in found[:5])
    return listed + (f" and {len(found) - 5} more" if len(found) > 5 else "")


def altitude_warnings(mission: Mission, home_alt: HomeAltitude) -> list[RewriteWarning]:
    """Waypoints below home or implausibly high above it: the signs of an AMSL altitude read as
    relative or a relative one read as AMSL (PX4's feasibility check refuses waypoints below
    home, ``MissionFeasibilityChecker::checkHomePositionAltitude``)."""
    below: list[tuple[int, float]] = []
    high: list[tuple[int, float]] = []
    for index, item in enumerate(mission.items):
        position = item.position
        if position is None or not item.is_destination:
            continue
        relative = relative_alt_m(position, home_alt.amsl_m)
        if relative is None:
            continue
        seq = Mission.seq_of(index)
        if relative < -_BELOW_HOME_M:
            below.append((seq, relative))
        elif relative > HIGHEST_PLAUSIBLE_M:
            high.append((seq, relative))
    warnings: list[RewriteWarning] = []
    if below:
        warnings.append(
            RewriteWarning(
                code="altitude-below-home",
                message=(
                    f"{len(below)} waypoint(s) lie below home: {_seqs(below)} relative to home at "
                    f"{home_alt.amsl_m if home_alt.amsl_m is not None else 0:g} m AMSL; an altitude above home written "
                    "in an AMSL frame? (expected for a submarine); PX4 refuses such missions"
                ),
                seq=below[0][0],
            )
        )
    if high:
        warnings.append(
            RewriteWarning(
                code="altitude-implausible",
                message=(
                    f"{len(high)} waypoint(s) lie more than {HIGHEST_PLAUSIBLE_M:g} m above home: {_seqs(high)}; an "
                    "AMSL altitude written in a relative frame? Obstacle heights were compared with them as written"
                ),
                seq=high[0][0],
            )
        )
    return warnings
