"""Obstacle descriptions (WGS84 shapes) -> safe zones (axis-aligned boxes in local metres).

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

* A point becomes the square of half-size ``half_size_m`` (the set's ``safe_margin_m`` unless
  given) centred on it: the paper's safe perimeter p.
* A polygon becomes the bounding box of its projected vertices, grown by that margin on every
  side. (Its edges are short next to the frame's 100 km radius, where a geodesic edge bows
  from its chord by under 2 cm, so the vertices bound the footprint.)
* A circle becomes the square around its projected centre of half-size radius + margin. (The
  frame's scale error is under 4e-5 inside its radius, 4 mm on a 100 m circle.)
* Local points and boxes are in the mission's frame already; they are grown the same way.

Every geodetic position is checked against the frame's radius first: an obstacle the frame
cannot represent faithfully is refused with its id, never silently distorted.
"""

from __future__ import annotations

import math

from ..errors import ProjectionError
from ..geo.frame import LocalFrame
from ..geo.shapes import Box, Point2
from ..mission.obstacles import (
    CircleShape,
    LocalBoxShape,
    LocalPointShape,
    ObstacleSet,
    ObstacleSpec,
    PointShape,
    PolygonShape,
)
from .result import SafeZone

__all__ = ["safe_zones", "zone_ring"]


def _local_box(spec: ObstacleSpec, margin_m: float, frame: LocalFrame) -> Box:
    shape = spec.shape
    what = f"obstacle {spec.id!r}"
    if isinstance(shape, PointShape):
        frame.check(shape.lat_deg, shape.lon_deg, what)
        return Box.around(Point2(*frame.to_local(shape.lat_deg, shape.lon_deg)), margin_m)
    if isinstance(shape, CircleShape):
        frame.check(shape.lat_deg, shape.lon_deg, what)
        return Box.around(Point2(*frame.to_local(shape.lat_deg, shape.lon_deg)), shape.radius_m + margin_m)
    if isinstance(shape, PolygonShape):
        for lat, lon in shape.vertices:
            frame.check(lat, lon, f"{what} vertex")
        points = frame.to_local_many(list(shape.vertices))
        xs = [x for x, _ in points]
        ys = [y for _, y in points]
        return Box(min(xs), min(ys), max(xs), max(ys)).grown(margin_m)
    if isinstance(shape, LocalPointShape):
        box = Box.around(Point2(shape.x_m, shape.y_m), margin_m)
    else:
        assert isinstance(shape, LocalBoxShape)
        box = Box(shape.xmin_m, shape.ymin_m, shape.xmax_m, shape.ymax_m).grown(margin_m)
    for corner in box.corners():
        if math.hypot(corner.x, corner.y) > frame.max_radius_m:
            raise ProjectionError(
                f"{what} reaches {math.hypot(corner.x, corner.y) / 1000:.1f} km from {frame.origin_name}, "
                f"beyond the {frame.max_radius_m / 1000:.0f} km the local frame is faithful in"
            )
    return box


def zone_ring(box: Box, frame: LocalFrame) -> tuple[tuple[float, float], ...]:
    """The box's corners SW, SE, NE, NW as (lat, lon) degrees."""
    return tuple(
        frame.to_geodetic(x, y)
        for x, y in ((box.xmin, box.ymin), (box.xmax, box.ymin), (box.xmax, box.ymax), (box.xmin, box.ymax))
    )


def safe_zones(obstacles: ObstacleSet, frame: LocalFrame) -> tuple[SafeZone, ...]:
    """Every obstacle's safe zone in ``frame``, in input order.

    Raises:
        ProjectionError: an obstacle lies beyond the frame's radius; the message names it.
    """
    zones: list[SafeZone] = []
    for spec in obstacles.obstacles:
        box = _local_box(spec, obstacles.half_size_of(spec), frame)
        zones.append(
            SafeZone(
                id=spec.id, box=box, ring=zone_ring(box, frame), height_m=spec.height_m, source=spec.source
            )
        )
    return tuple(zones)
