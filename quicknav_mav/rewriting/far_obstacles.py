"""Obstacles too far from a mission to matter: dropped with a note, instead of refusing the mission.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

An obstacle file often covers a whole region (a country's obstacle data set, a national
airspace file) while one mission flies a few kilometres of it. An obstacle that lies beyond the
local frame's faithful radius cannot be made a safe zone (``zones.safe_zones`` refuses it), so
without this step one distant obstacle would stop every mission. It is dropped only when it
provably cannot touch any leg; whatever is not provably far stays, and is refused as before
(never falsely clear).

Why the test is sound: the frame is azimuthal equidistant (aeqd), so a position's distance
from the origin in the plane is its geodesic distance. Every leg end lies within ``reach`` of
the origin, and a leg is checked as the chord between its ends, which stays inside that disc.
An obstacle's safe zone lies inside the bounding box of its projected anchors grown by its
margin (``zones``). If that grown box stays more than ``reach`` plus a pad from the origin,
no leg can meet it. The pad (1 km plus 5 % of the box's size) covers aeqd's shape distortion
beyond the faithful radius (a geodesic edge bows from its chord there by well under 1 % of its
length at a few hundred kilometres) and the vehicle's own path between waypoints. An obstacle
whose box holds the origin (an airspace around the whole mission) is never dropped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import ProjectionError
from ..geo.frame import LocalFrame
from ..mission.legs import Leg
from ..mission.obstacles import CircleShape, ObstacleSet, ObstacleSpec
from .result import RewriteWarning
from .zones import anchors_of

__all__ = ["FAR_PAD_M", "drop_far_obstacles"]

FAR_PAD_M = 1000.0
_PAD_FRACTION = 0.05
_SHOWN_IDS = 5


def _box_distance_m(xs: Sequence[float], ys: Sequence[float], grow_m: float) -> float:
    """Distance from the origin to the box around (xs, ys) grown by ``grow_m``; 0 if inside."""
    dx = max(min(xs) - grow_m, 0.0, -(max(xs) + grow_m))
    dy = max(min(ys) - grow_m, 0.0, -(max(ys) + grow_m))
    return math.hypot(dx, dy)


def _is_far(
    spec: ObstacleSpec, points: Sequence[tuple[float, float]], margin_m: float, reach_m: float, radius_m: float
) -> bool:
    if not all(math.isfinite(v) for point in points for v in point):
        return False
    if all(math.hypot(x, y) <= radius_m for x, y in points):
        return False  # the frame holds it: it becomes a zone as usual
    xs = [x for x, _ in points]
    ys = [y for _, y in points]
    grow = margin_m + (spec.shape.radius_m if isinstance(spec.shape, CircleShape) else 0.0)
    span = math.hypot(max(xs) - min(xs), max(ys) - min(ys)) + 2 * grow
    return _box_distance_m(xs, ys, grow) > reach_m + FAR_PAD_M + _PAD_FRACTION * span


def drop_far_obstacles(
    obstacles: ObstacleSet, frame: LocalFrame, legs: Sequence[Leg], clearance_m: float
) -> tuple[ObstacleSet, list[RewriteWarning]]:
    """``obstacles`` without those beyond the frame's radius that no leg of ``legs`` can reach,
    and one ``obstacle-far`` note naming them (none when nothing was dropped)."""
    specs = obstacles.obstacles
    anchors = [anchors_of(spec) for spec in specs]
    if not legs or not any(anchors):
        return obstacles, []
    ends = [(p.lat_deg, p.lon_deg) for leg in legs for p in (leg.start, leg.end)]
    try:
        projected = frame.to_local_many([p for group in anchors for p in group] + ends)
    except ProjectionError:
        return obstacles, []  # safe_zones names the position PROJ cannot take
    count = sum(len(group) for group in anchors)
    reach = max(math.hypot(x, y) for x, y in projected[count:])
    kept: list[ObstacleSpec] = []
    dropped: list[str] = []
    at = 0
    for spec, group in zip(specs, anchors, strict=True):
        points = projected[at : at + len(group)]
        at += len(group)
        margin = obstacles.half_size_of(spec) + spec.accuracy_m + clearance_m
        if group and _is_far(spec, points, margin, reach, frame.max_radius_m):
            dropped.append(spec.id)
        else:
            kept.append(spec)
    if not dropped:
        return obstacles, []
    shown = ", ".join(repr(i) for i in dropped[:_SHOWN_IDS])
    more = f" and {len(dropped) - _SHOWN_IDS} more" if len(dropped) > _SHOWN_IDS else ""
    note = RewriteWarning(
        code="obstacle-far",
        message=(
            f"{len(dropped)} obstacle(s) lie beyond the {frame.max_radius_m / 1000:.0f} km the local "
            f"frame around {frame.origin_name} is faithful in, and more than {FAR_PAD_M / 1000:.0f} km "
            f"beyond every leg, so they cannot touch this mission and were left out: {shown}{more}"
        ),
        obstacle_ids=tuple(dropped),
    )
    trimmed = ObstacleSet(
        obstacles=tuple(kept),
        safe_margin_m=obstacles.safe_margin_m,
        attributions=obstacles.attributions,
        empty_sources=obstacles.empty_sources,
    )
    return trimmed, [note]
