"""Rewrite with only the obstacles near the route, widening until the flown route is covered.

Layer: use case (rewriting). Pure: the obstacles come from a ``fetch`` callback (the CLI and
the daemon pass one that reads files or the ``.qno`` index, ``formats.obstacle_sources``), so
no I/O happens here.

Why it loops: obstacles are filtered to an area around the mission's legs before anything
becomes a box (a national file has 600,000 of them). A detour can leave that area, and an
obstacle dropped as far from the straight legs could lie on it. So after each rewrite the area
around the route *as flown* is computed; while it is not inside the area already fetched (or
the flight got longer than the time window the zones were chosen for) the area is widened and
the rewrite done again with what the wider fetch returns. Every leg the vehicle flies is then
checked against every obstacle within ``margin_m`` of it, never assumed clear.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import QuicknavError
from ..mission.legs import find_legs
from ..mission.model import FlightPlan, Mission
from ..mission.nearby import Area, area_around
from ..mission.obstacles import ObstacleSet
from .engine import rewrite_mission
from .result import RewriteResult

__all__ = ["NEAR_MARGIN_M", "NearRewrite", "flown_time_s", "rewrite_near"]

NEAR_MARGIN_M = 200.0
"""Added to clearance and turn allowance: how far from a leg obstacles are fetched at first."""
_MAX_ROUNDS = 8


@dataclass(frozen=True, slots=True)
class NearRewrite:
    """The rewrite, the obstacles it used, the area they were fetched for and the flight time."""

    result: RewriteResult
    obstacles: ObstacleSet
    area: Area
    duration_s: float
    rounds: int


def flown_time_s(result: RewriteResult) -> float:
    """The rewritten mission's flight time, seconds (legs at their speed, as the report counts)."""
    return sum(leg.length_m / leg.speed_m_s for leg in result.legs)


def _routes(mission: Mission, options: dict[str, Any]) -> list[list[tuple[float, float]]]:
    # The legs the rewrite will check: from the vehicle's home too when the mission has none
    # (else the first fetch misses them and a second round has to widen the area).
    autopilot = options.get("autopilot")
    legs = find_legs(
        mission,
        home=options.get("vehicle_home"),
        autopilot=autopilot if isinstance(autopilot, int) else None,
    )
    routes = [
        [(leg.start.lat_deg, leg.start.lon_deg), (leg.end.lat_deg, leg.end.lon_deg)] for leg in legs.legs
    ]
    home = mission.home_position or options.get("vehicle_home")
    if home is not None:
        routes.append([(home.lat_deg, home.lon_deg)])
    return routes


def rewrite_near(
    source: FlightPlan | Mission,
    fetch: Callable[[Area, float], ObstacleSet],
    *,
    margin_m: float,
    rewrite: Callable[..., RewriteResult] = rewrite_mission,
    **options: Any,
) -> NearRewrite:
    """``rewrite_mission`` with the obstacles ``fetch`` returns for the area around the route.

    Args:
        source: the plan or mission.
        fetch: (area, flight time in seconds) -> the obstacles that matter there and then.
        margin_m: how far from every flown leg obstacles must have been fetched, metres
            (clearance + the vehicle's turn allowance; each obstacle's own size and accuracy
            is added by the filter).
        rewrite: the rewriter (``rewrite_mission``, or ``flyable.rewrite_flyable`` with its
            flight options bound: planning for the path the vehicle flies).
        options: passed to ``rewrite`` (planner, altitude, clearance_m, fence...).

    Raises:
        Whatever ``rewrite`` raises; QuicknavError when the route keeps growing.
    """
    mission = source.mission if isinstance(source, FlightPlan) else source
    straight = rewrite_mission(source, ObstacleSet(), **{**options, "fence_policy": "warn"})
    duration = flown_time_s(straight)
    area = area_around(_routes(mission, options), margin_m)
    obstacles = fetch(area, duration)
    for rounds in range(1, _MAX_ROUNDS + 1):
        result = rewrite(source, obstacles, **options)
        flown = flown_time_s(result)
        need = area_around([list(leg.route) for leg in result.legs], margin_m)
        if area.covers(need) and flown <= duration:
            return NearRewrite(result, obstacles, area, duration, rounds)
        area = area.joined(need)
        duration = max(duration, flown)
        wider = fetch(area, duration)
        if {s.id for s in wider.obstacles} == {s.id for s in obstacles.obstacles}:
            return NearRewrite(result, obstacles, area, duration, rounds)
        obstacles = wider
    raise QuicknavError(
        f"the rewritten route kept reaching obstacles beyond the area fetched after {_MAX_ROUNDS} rounds; "
        "please report this mission and its obstacle files"
    )
