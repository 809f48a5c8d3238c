"""Per-leg outcomes: what the report says about each leg of the input mission.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.
"""

from __future__ import annotations

from dataclasses import replace

from ..geo.frame import geodesic_distance_m
from ..mission.edit import SeqMap
from ..mission.legs import Leg
from ..mission.model import MissionItem
from .planning import LegPlanning
from .result import InsertedPoint, LegOutcome, LegStatus

__all__ = ["leg_outcome", "untouched_outcome"]


def _route_length(route: tuple[tuple[float, float], ...]) -> float:
    return sum(geodesic_distance_m(*route[i], *route[i + 1]) for i in range(len(route) - 1))


def untouched_outcome(leg: Leg, speeds: list[float]) -> LegOutcome:
    """The outcome of a leg nothing was done to (numbering unchanged, status clear)."""
    route = ((leg.start.lat_deg, leg.start.lon_deg), (leg.end.lat_deg, leg.end.lon_deg))
    length = _route_length(route)
    speed_seq = leg.via_seq if leg.via_seq is not None else leg.to_seq
    return LegOutcome(
        kind=leg.kind,
        from_seq=leg.from_seq,
        to_seq=leg.to_seq,
        via_seq=leg.via_seq,
        new_from_seq=leg.from_seq,
        new_to_seq=leg.to_seq,
        new_via_seq=leg.via_seq,
        status=LegStatus.CLEAR,
        detected=(),
        inserted=(),
        straight_length_m=length,
        length_m=length,
        speed_m_s=speeds[speed_seq],
        altitude_m=None,
        route=route,
        label=leg.label,
    )


def leg_outcome(
    leg: Leg,
    planning: LegPlanning,
    items: list[MissionItem] | None,
    first_seq: int,
    seq_map: SeqMap,
    speeds: list[float],
) -> LegOutcome:
    """The outcome of a planned leg.

    Args:
        items: the avoidance items inserted for it (None: nothing inserted).
        first_seq: the rewritten mission's seq of the first of ``items``.
        seq_map: input seq -> rewritten seq.
    """
    base = untouched_outcome(leg, speeds)
    inserted: tuple[InsertedPoint, ...] = ()
    route = base.route
    if items is not None:
        assert planning.detour is not None
        inserted = tuple(
            InsertedPoint(
                seq=first_seq + k,
                lat_deg=item.x or 0.0,
                lon_deg=item.y or 0.0,
                alt_m=item.z or 0.0,
                frame=item.frame,
                x_m=point.point.x,
                y_m=point.point.y,
                obstacle_ids=point.obstacle_ids,
                corner=point.corner,
            )
            for k, (item, point) in enumerate(zip(items, planning.detour.inserted, strict=True))
        )
        route = (route[0], *((p.lat_deg, p.lon_deg) for p in inserted), route[-1])
    status = LegStatus.REWRITTEN if inserted else (LegStatus.BLOCKED if planning.blocked else LegStatus.CLEAR)
    return replace(
        base,
        new_from_seq=seq_map(leg.from_seq),
        new_to_seq=seq_map(leg.to_seq),
        new_via_seq=None if leg.via_seq is None else seq_map(leg.via_seq),
        status=status,
        detected=planning.detection.detected,
        inserted=inserted,
        length_m=_route_length(route),
        altitude_m=planning.altitude_m,
        route=route,
        fallback=bool(planning.detour and planning.detour.fallback),
    )
