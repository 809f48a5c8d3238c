"""Keeping a detour inside the geofence: plan again, with the fence's outside walled off.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

The planners know boxes, not fences. When a detour leaves the fence while the straight leg did
not, the usual cause is that it goes round an obstacle on the side where the fence is close.
So the obstacle(s) whose corner it turns at where it leaves are stretched, on that side, out
past the far edge of the fence: a wall no detour can pass on that side. The leg is planned
again (the other side of the obstacle is now the way round), and checked again; up to
``MAX_ATTEMPTS`` times, stretching the obstacles of each new exit. If no detour stays inside,
the first one is kept and the fence check reports it (and the policy decides).

The wall is a planning device only: the rewritten mission is checked against the real zones,
and the report lists the real obstacles.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from ..errors import NoPathError, PlannerLimitError, WaypointInObstacleError
from ..geo.shapes import Box
from ..mission.model import MissionItem
from .fence_check import FenceExit
from .fence_guard import FenceGuard
from .planning import LegPlanning, PlannerPool
from .result import RewriteWarning, SafeZone

__all__ = ["MAX_ATTEMPTS", "FencedDetour", "detour_inside_fence"]

MAX_ATTEMPTS = 3


@dataclass(frozen=True, slots=True)
class FencedDetour:
    """The detour to use.

    Attributes:
        planning: the planning it came from.
        items: its avoidance items.
        notes: the altitude notes of those items.
        walled: ids of the obstacles stretched to find it (empty: the first detour was used).
    """

    planning: LegPlanning
    items: list[MissionItem]
    notes: list[RewriteWarning]
    walled: tuple[str, ...] = ()


def _turned_at(found: FenceExit, inserted_ids: list[tuple[str, ...]]) -> set[str]:
    """The obstacles of the avoidance points at either end of where the route leaves."""
    vertices = (found.index,) if found.at_vertex else (found.index, found.index + 1)
    return {oid for v in vertices if 1 <= v <= len(inserted_ids) for oid in inserted_ids[v - 1]}


def _wall(box: Box, forbidden: tuple[float, float], bounds: tuple[float, float, float, float]) -> Box:
    """``box`` stretched past ``bounds`` on its side that faces ``forbidden`` (the dominant axis
    of the direction out of the fence where the detour left it)."""
    dx, dy = forbidden
    xmin, ymin, xmax, ymax = bounds
    # Past the fence by its own size: going round the wall's end then costs more than any way
    # round the other side inside the fence, so no planner takes it.
    beyond = max(math.hypot(xmax - xmin, ymax - ymin), 100.0)
    if abs(dx) >= abs(dy):
        if dx > 0:
            return replace(box, xmax=max(box.xmax, xmax + beyond))
        return replace(box, xmin=min(box.xmin, xmin - beyond))
    if dy > 0:
        return replace(box, ymax=max(box.ymax, ymax + beyond))
    return replace(box, ymin=min(box.ymin, ymin - beyond))


def detour_inside_fence(
    guard: FenceGuard,
    pool: PlannerPool,
    first: FencedDetour,
    straight: list[tuple[float, float]],
    replan: Callable[[PlannerPool], LegPlanning],
    to_items: Callable[[LegPlanning], tuple[list[MissionItem], list[RewriteWarning]]],
) -> FencedDetour:
    """A detour that stays inside the fence when one can be found this way, else ``first``.

    Args:
        guard: the fence check.
        pool: the rewrite's planners (their zones are the ones stretched).
        first: the detour planned as usual.
        straight: the leg's ends, (lat, lon).
        replan: plans the leg with another pool (a detour is wanted).
        to_items: a planning's avoidance items and notes.
    """
    if guard.route_exit(straight) is not None:
        return first  # the input already leaves the fence here: nothing of ours to fix
    bounds = guard.geometry.bounds()
    zones = {zone.id: zone for zone in pool.zones}
    current = first
    walled: dict[str, SafeZone] = {}
    for attempt in range(MAX_ATTEMPTS + 1):
        route = [straight[0], *((item.x or 0.0, item.y or 0.0) for item in current.items), straight[1]]
        found = guard.route_exit(route)
        if found is None:
            return current
        if attempt == MAX_ATTEMPTS:
            break
        assert current.planning.detour is not None
        ids = _turned_at(found, [p.obstacle_ids for p in current.planning.detour.inserted])
        if not ids or bounds is None:
            break
        for oid in ids:
            zone = walled.get(oid, zones[oid])
            walled[oid] = replace(zone, box=_wall(zone.box, found.forbidden, bounds))
        stretched = tuple(walled.get(zone.id, zone) for zone in pool.zones)
        try:
            planning = replan(PlannerPool(stretched, planner=pool.planner, clearance_m=pool.clearance_m))
        except (NoPathError, PlannerLimitError, WaypointInObstacleError):
            break  # the wall closed the way, or reaches a waypoint: no detour this way
        if planning.detour is None:
            break
        items, notes = to_items(planning)
        current = FencedDetour(planning, items, notes, tuple(sorted(walled)))
    return first
