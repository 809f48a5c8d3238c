"""Warnings about the whole mission: unchecked legs, altitudes, fallbacks, loiters, clearance.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.
"""

from __future__ import annotations

from ..geo.frame import LocalFrame
from ..mission.legs import LegGap, LegKind
from ..mission.model import Mission
from .result import LegOutcome, RewriteWarning, SafeZone
from .semantics import loiter_radius_m, loiter_warning

__all__ = ["COPTER_TURN_RADIUS_M", "mission_warnings"]

COPTER_TURN_RADIUS_M = 2.0
"""ArduPilot Copter's WPNAV_RADIUS default: how early it turns at a waypoint, metres."""


def mission_warnings(
    mission: Mission,
    frame: LocalFrame,
    zones: tuple[SafeZone, ...],
    gaps: tuple[LegGap, ...],
    outcomes: tuple[LegOutcome, ...],
    clearance_m: float,
) -> list[RewriteWarning]:
    """Warnings about the mission as a whole, once its legs are planned."""
    warnings: list[RewriteWarning] = []
    for gap in gaps:
        warnings.append(
            RewriteWarning(
                code="leg-unchecked",
                message=f"the leg into item {gap.seq} is not checked: {gap.reason}",
                seq=gap.seq,
            )
        )
    unknown = [o for o in outcomes if o.altitude_m is None and o.kind is not LegKind.RETURN]
    if unknown and any(zone.height_m is not None for zone in zones):
        warnings.append(
            RewriteWarning(
                code="altitude-unknown",
                message=(
                    f"{len(unknown)} leg(s), first {unknown[0].from_seq} -> {unknown[0].to_seq}, fly at altitudes that "
                    "cannot be compared with obstacle heights (terrain frame, or AMSL without a home altitude); "
                    "every obstacle was treated as tall enough to block them"
                ),
                seq=unknown[0].to_seq,
            )
        )
    for outcome in outcomes:
        if outcome.fallback:
            warnings.append(
                RewriteWarning(
                    code="fallback",
                    message=(
                        f"leg {outcome.from_seq} -> {outcome.to_seq}: QuickNav's corner rule could not clear it; "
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
