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

__all__ = ["safe_zones"]


def _anchors(spec: ObstacleSpec) -> list[tuple[float, float]]:
    """The WGS84 positions that define a shape (none for local shapes)."""
    shape = spec.shape
    if isinstance(shape, PointShape | CircleShape):
        return [(shape.lat_deg, shape.lon_deg)]
    if isinstance(shape, PolygonShape):
        return list(shape.vertices)
    return []


def _box(spec: ObstacleSpec, margin_m: float, points: list[tuple[float, float]]) -> Box:
    shape = spec.shape
    if isinstance(shape, PointShape):
        return Box.around(Point2(*points[0]), margin_m)
    if isinstance(shape, CircleShape):
        return Box.around(Point2(*points[0]), shape.radius_m + margin_m)
    if isinstance(shape, PolygonShape):
        xs = [x for x, _ in points]
        ys = [y for _, y in points]
        return Box(min(xs), min(ys), max(xs), max(ys)).grown(margin_m)
    if isinstance(shape, LocalPointShape):
        return Box.around(Point2(shape.x_m, shape.y_m), margin_m)
    assert isinstance(shape, LocalBoxShape)
    return Box(shape.xmin_m, shape.ymin_m, shape.xmax_m, shape.ymax_m).grown(margin_m)


def _footprint(spec: ObstacleSpec, points: list[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    shape = spec.shape
    if isinstance(shape, PolygonShape):
        return tuple(points)
    if isinstance(shape, CircleShape):
        (x, y), r = points[0], shape.radius_m
        return tuple(
            (x + r * math.cos(k * math.pi / 18), y + r * math.sin(k * math.pi / 18)) for k in range(36)
        )
    if isinstance(shape, LocalBoxShape):
        return (
            (shape.xmin_m, shape.ymin_m),
            (shape.xmax_m, shape.ymin_m),
            (shape.xmax_m, shape.ymax_m),
            (shape.xmin_m, shape.ymax_m),
        )
    return ()


def safe_zones(obstacles: ObstacleSet, frame: LocalFrame) -> tuple[SafeZone, ...]:
    """Every obstacle's safe zone in ``frame``, in input order.

    All positions are projected in one PROJ call, and so are the zones' outlines back (a
    mission with 10,000 obstacles takes tens of milliseconds, not seconds).

    Raises:
        ProjectionError: an obstacle lies beyond the frame's radius; the message names it.
    """
    specs = obstacles.obstacles
    anchors = [_anchors(spec) for spec in specs]
    projected = frame.to_local_many([p for group in anchors for p in group])
    boxes: list[Box] = []
    footprints: list[tuple[tuple[float, float], ...]] = []
    at = 0
    for spec, group in zip(specs, anchors, strict=True):
        points = projected[at : at + len(group)]
        at += len(group)
        # aeqd keeps distances from the origin exactly, so hypot is the geodesic distance.
        for (lat, lon), (x, y) in zip(group, points, strict=True):
            if math.hypot(x, y) > frame.max_radius_m:
                frame.check(lat, lon, f"obstacle {spec.id!r}")
        box = _box(spec, obstacles.half_size_of(spec), points)
        for corner in box.corners():
            if math.hypot(corner.x, corner.y) > frame.max_radius_m:
                raise ProjectionError(
                    f"obstacle {spec.id!r} reaches {math.hypot(corner.x, corner.y) / 1000:.1f} km from "
                    f"{frame.origin_name}, beyond the {frame.max_radius_m / 1000:.0f} km the local frame is faithful in"
                )
        boxes.append(box)
        footprints.append(_footprint(spec, points))
    corners = [
        xy
        for box in boxes
        for xy in ((box.xmin, box.ymin), (box.xmax, box.ymin), (box.xmax, box.ymax), (box.xmin, box.ymax))
    ]
    rings = frame.to_geodetic_many(corners)
    return tuple(
        SafeZone(
            id=spec.id,
            box=box,
            ring=tuple(rings[4 * k : 4 * k + 4]),
            height_m=spec.height_m,
            source=spec.source,
            footprint_m=footprint,
        )
        for k, (spec, box, footprint) in enumerate(zip(specs, boxes, footprints, strict=True))
    )
