"""The move lever: avoidance points placed for the turn the firmware flies through them.

Layer: use case (rewriting). ``flight``, ``mission``, ``geo`` and this package; pure.

Growing a detour's zones moves every corner of it and fails wherever a grown zone would cover
one of the mission's own waypoints (Table 1's missions put theirs 15-20 m beside the boxes).
Moving instead pushes each avoidance point of a leg that flies too close outward, away from
the centre of the zone whose corner it is (along the square's diagonal, so the two points on
one side of a box also move apart: a plane skips a leg shorter than its switch distance, and
flies straight across the box), by the depth the turn cuts there:
an arc of radius R tangent to both legs of a corner of turn angle theta passes
``R (1 / cos(theta / 2) - 1)`` inside the polyline's corner (the L1 cut of
``AP_L1_Control::update_waypoint`` and PX4's NPFG alike, ``docs/flight.md`` section 1), with
R the widest arc the envelope allows (``fixed_wing.WIDEST`` times the tightest turn), plus the
shortfall the flight model measured. The mission's own waypoints never move.

A moved leg is checked as the planner's are: each of its new straight pieces enters no zone
grown by the clearance (the planner's own test, so a second rewrite finds it clear) and keeps
at least the clearance (or what the planner's own detour kept, when that touched) from every
zone that blocks at its altitude, and its route leaves the fence nowhere the unmoved route did not. A
move that fails either check is refused for that leg.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

from ..flight import FlightProfile
from ..flight.fixed_wing import WIDEST, turn_radius_m
from ..flight.polygons import signed_segment_box_distance
from ..flight.profiles import FixedWingProfile
from ..geo.check import segment_enters_box
from ..geo.frame import geodesic_distance_m
from ..geo.shapes import Point2
from ..mission.model import Mission
from .altitude import blocks
from .engine import LegKey
from .fence_guard import make_guard
from .points import round_degrees
from .result import LegOutcome, LegStatus, RewriteResult, SafeZone

__all__ = ["MAX_MOVE_M", "Moves", "corner_cut_m", "move_points"]

MAX_MOVE_M = 160.0
"""No avoidance point moves further than this from where the planner put it, metres."""

_TOLERANCE_M = 1e-6


def leg_key(outcome: LegOutcome) -> LegKey:
    return (outcome.from_seq, outcome.to_seq, outcome.kind.value)


def corner_cut_m(profile: FlightProfile, turn_rad: float, speed_m_s: float) -> float:
    """How deep inside the polyline's corner the turn's widest tangent arc passes, metres:
    ``R (1 / cos(theta / 2) - 1)``. Zero for a multicopter or rover, whose cut the envelope
    measures and the shortfall alone covers."""
    if not isinstance(profile, FixedWingProfile) or turn_rad <= 0.0:
        return 0.0
    radius = WIDEST * turn_radius_m(profile, speed_m_s)
    half = min(turn_rad, math.radians(179.0)) / 2
    return radius * (1.0 / math.cos(half) - 1.0)


def _unit(dx: float, dy: float) -> tuple[float, float] | None:
    norm = math.hypot(dx, dy)
    return None if norm < 1e-9 else (dx / norm, dy / norm)


def _outward(before: Point2, point: Point2, after: Point2, away: Point2 | None) -> tuple[float, float, float]:
    """Which way ``point`` moves, and the turn angle there: away from ``away``, the centre of
    the zone whose corner it is (along the square's diagonal: outward and, for the two points
    on one side of a box, apart, so that a plane no longer skips the short leg between them),
    else along the corner's outer bisector."""
    u1 = _unit(point.x - before.x, point.y - before.y)
    u2 = _unit(after.x - point.x, after.y - point.y)
    turn = 0.0
    direction: tuple[float, float] | None = None
    if u1 is not None and u2 is not None:
        turn = math.acos(max(-1.0, min(1.0, u1[0] * u2[0] + u1[1] * u2[1])))
        direction = _unit(u1[0] - u2[0], u1[1] - u2[1])
    if away is not None:
        direction = _unit(point.x - away.x, point.y - away.y) or direction
    if direction is None:
        return 0.0, 0.0, turn
    return direction[0], direction[1], turn


@dataclass(frozen=True, slots=True)
class Moves:
    """The rewrite with its avoidance points moved, and what was refused.

    Attributes:
        result: the rewrite, the moved legs' items, routes, lengths and points updated.
        moved_m: per leg, the furthest any of its points moved, metres.
        refused: legs whose move would come closer to a zone than the clearance, or leave the
            fence (they keep the planner's points).
    """

    result: RewriteResult
    moved_m: dict[LegKey, float]
    refused: frozenset[LegKey]


def _centre(zones: list[SafeZone]) -> Point2 | None:
    """The centre of the box round ``zones``: a point rounding boxes the planner merged is a
    corner of their union."""
    if not zones:
        return None
    return Point2(
        (min(z.box.xmin for z in zones) + max(z.box.xmax for z in zones)) / 2,
        (min(z.box.ymin for z in zones) + max(z.box.ymax for z in zones)) / 2,
    )


def _route_length(route: tuple[tuple[float, float], ...]) -> float:
    return sum(geodesic_distance_m(*route[i], *route[i + 1]) for i in range(len(route) - 1))


def _closest(points: list[Point2], zones: list[SafeZone]) -> float:
    """The smallest distance from the polyline ``points`` to ``zones``, metres."""
    best = math.inf
    for a, b in zip(points, points[1:], strict=False):
        for zone in zones:
            best = min(best, signed_segment_box_distance((a.x, a.y), (b.x, b.y), zone.box))
    return best


def _entered(points: list[Point2], zones: list[SafeZone], clearance_m: float) -> set[str]:
    """The zones, grown by the clearance as the planner grows them (squares), that the
    polyline ``points`` enters, by the planner's own test (``geo.check``): a second rewrite
    must find the moved leg clear."""
    grown = [(z.id, z.box.grown(clearance_m).as_tuple() if clearance_m else z.box.as_tuple()) for z in zones]
    return {
        zone_id
        for a, b in zip(points, points[1:], strict=False)
        for zone_id, box in grown
        if segment_enters_box(a.x, a.y, b.x, b.y, box)
    }


def move_points(
    result: RewriteResult,
    extra_m: Mapping[LegKey, float],
    profile: FlightProfile,
    speed_m_s: float,
) -> Moves:
    """Move the avoidance points of each leg in ``extra_m`` outward by its corner's cut plus
    that many metres (``MAX_MOVE_M`` at most), keeping every mission waypoint in place.

    Args:
        result: a rewrite (``rewrite_mission``'s, fields and growth applied).
        extra_m: per rewritten input leg, the metres to move beyond the corner's cut (the
            shortfall the flight model measured, and more on later rounds).
        profile, speed_m_s: the vehicle's guidance numbers and the speed its corners are flown at.
    """
    frame = result.frame
    if frame is None or not extra_m:
        return Moves(result, {}, frozenset())
    clearance = result.settings.clearance_m
    guard = make_guard(result.fence, frame, result.original.home_position, result.settings)
    if result.fence and guard is None:
        # A fence that cannot be checked here (no frame or home for it): moving a point could
        # take the route out of it unseen, so nothing moves.
        return Moves(result, {}, frozenset(k for k in extra_m))
    by_id = {zone.id: zone for zone in result.zones}
    items = list(result.mission.items)
    outcomes: list[LegOutcome] = []
    moved: dict[LegKey, float] = {}
    refused: set[LegKey] = set()
    for outcome in result.legs:
        key = leg_key(outcome)
        extra = extra_m.get(key)
        if extra is None or outcome.status is not LegStatus.REWRITTEN or not outcome.inserted:
            outcomes.append(outcome)
            continue
        old = [Point2(*frame.to_local(lat, lon)) for lat, lon in outcome.route]
        new_points = list(old)
        new_inserted = []
        furthest = 0.0
        for k, point in enumerate(outcome.inserted, start=1):
            away = _centre([by_id[i] for i in point.obstacle_ids if i in by_id])
            dx, dy, turn = _outward(old[k - 1], old[k], old[k + 1], away)
            distance = min(corner_cut_m(profile, turn, speed_m_s) + max(extra, 0.0), MAX_MOVE_M)
            lat, lon = frame.to_geodetic(old[k].x + dx * distance, old[k].y + dy * distance)
            lat, lon = round_degrees(lat), round_degrees(lon)
            local = Point2(*frame.to_local(lat, lon))
            new_points[k] = local
            furthest = max(furthest, old[k].distance_to(local))
            new_inserted.append(replace(point, lat_deg=lat, lon_deg=lon, x_m=local.x, y_m=local.y))
        near = [z for z in result.zones if blocks(z.height_m, outcome.altitude_m)]
        floor = min(clearance, _closest(old, near)) - _TOLERANCE_M
        route = (outcome.route[0], *((p.lat_deg, p.lon_deg) for p in new_inserted), outcome.route[-1])
        # A move may not take the route out of the fence where the planner's route stayed in.
        leaves = (
            guard is not None
            and guard.route_exit(route) is not None
            and guard.route_exit(outcome.route) is None
        )
        crosses = _entered(new_points, near, clearance) - _entered(old, near, clearance)
        if _closest(new_points, near) < floor or crosses or leaves:
            refused.add(key)
            outcomes.append(outcome)
            continue
        for point in new_inserted:
            index = Mission.index_of(point.seq)
            items[index] = items[index].with_changes(x=point.lat_deg, y=point.lon_deg)
        moved[key] = furthest
        outcomes.append(
            replace(outcome, inserted=tuple(new_inserted), route=route, length_m=_route_length(route))
        )
    if not moved:
        return Moves(result, {}, frozenset(refused))
    mission = result.mission.with_items(tuple(items))
    plan = replace(result.plan, mission=mission) if result.plan is not None else None
    out = replace(result, mission=mission, plan=plan, legs=tuple(outcomes))
    return Moves(out, moved, frozenset(refused))
