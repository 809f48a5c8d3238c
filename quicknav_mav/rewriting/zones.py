"""Obstacle descriptions (WGS84 shapes) -> safe zones (axis-aligned boxes in local metres).

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

* A point becomes the square of half-size ``half_size_m`` (the set's ``safe_margin_m`` unless
  given) centred on it: the paper's safe perimeter p.
* A polygon becomes the bounding box of its projected vertices, grown by that margin on every
  side. (Its edges are short next to the frame's 100 km radius, where a geodesic edge bows
  from its chord by under 2 cm, so the vertices bound the footprint.)
* A circle becomes the square around its projected centre of half-size radius + margin. (The
  frame's scale error is under 4e-5 inside its radius, 4 mm on a 100 m circle.)
* A line is cut into pieces of at most ``LINE_PIECE_M`` (50 m); each piece becomes its
  bounding box grown by that margin (ids ``line#1``, ``line#2``...), so a wire that runs
  diagonally across the route does not become one box over the whole area.
* Local points and boxes are in the mission's frame already; they are grown the same way.

The horizontal accuracy (``accuracy_m``) is added to the margin: the safe zone covers every
place the obstacle may be. Heights become metres above home (``top_above_home_m``): a home
height as it is, an AGL height as if the ground there were at home's level, an AMSL height
minus home's AMSL altitude (when home has none, the obstacle blocks at every altitude and the
zone says so with the flag ``amsl-without-home``); the vertical accuracy raises the top.

Every geodetic position is checked against the frame's radius first: an obstacle the frame
cannot represent faithfully is refused with its id, never silently distorted.
"""

from __future__ import annotations

import math

from ..errors import ProjectionError
from ..geo.frame import LocalFrame
from ..geo.shapes import Box, Point2
from ..mission.obstacles import (
    LINE_PIECE_M,
    CircleShape,
    HeightRef,
    LineShape,
    LocalBoxShape,
    LocalPointShape,
    ObstacleSet,
    ObstacleSpec,
    PointShape,
    PolygonShape,
)
from .result import SafeZone

__all__ = ["anchors_of", "safe_zones", "top_above_home_m"]


def top_above_home_m(spec: ObstacleSpec, home_amsl_m: float | None) -> float | None:
    """The obstacle's top (plus its vertical accuracy) above home, metres; None blocks at
    every altitude (no height, or an AMSL height without home's AMSL altitude)."""
    if spec.height_m is None:
        return None
    top = spec.height_m + spec.vertical_accuracy_m
    if spec.height_ref is HeightRef.AMSL:
        return None if home_amsl_m is None else top - home_amsl_m
    return top


def anchors_of(spec: ObstacleSpec) -> list[tuple[float, float]]:
    """The WGS84 positions that define a shape (none for local shapes)."""
    shape = spec.shape
    if isinstance(shape, PointShape | CircleShape):
        return [(shape.lat_deg, shape.lon_deg)]
    if isinstance(shape, PolygonShape | LineShape):
        return list(shape.vertices)
    return []


def _line_pieces(points: list[tuple[float, float]]) -> list[Box]:
    """Each segment cut into pieces no longer than ``LINE_PIECE_M``, as their bounding boxes."""
    pieces = []
    for (ax, ay), (bx, by) in zip(points, points[1:], strict=False):
        count = max(1, math.ceil(math.hypot(bx - ax, by - ay) / LINE_PIECE_M))
        for k in range(count):
            x0, y0 = ax + (bx - ax) * k / count, ay + (by - ay) * k / count
            x1, y1 = ax + (bx - ax) * (k + 1) / count, ay + (by - ay) * (k + 1) / count
            pieces.append(Box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1)))
    return pieces


def _boxes(spec: ObstacleSpec, margin_m: float, points: list[tuple[float, float]]) -> list[Box]:
    shape = spec.shape
    if isinstance(shape, PointShape):
        return [Box.around(Point2(*points[0]), margin_m)]
    if isinstance(shape, CircleShape):
        return [Box.around(Point2(*points[0]), shape.radius_m + margin_m)]
    if isinstance(shape, PolygonShape):
        xs = [x for x, _ in points]
        ys = [y for _, y in points]
        return [Box(min(xs), min(ys), max(xs), max(ys)).grown(margin_m)]
    if isinstance(shape, LineShape):
        return [piece.grown(margin_m) for piece in _line_pieces(points)]
    if isinstance(shape, LocalPointShape):
        return [Box.around(Point2(shape.x_m, shape.y_m), margin_m)]
    assert isinstance(shape, LocalBoxShape)
    return [Box(shape.xmin_m, shape.ymin_m, shape.xmax_m, shape.ymax_m).grown(margin_m)]


def _footprint(spec: ObstacleSpec, points: list[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    shape = spec.shape
    if isinstance(shape, PolygonShape | LineShape):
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


def safe_zones(
    obstacles: ObstacleSet, frame: LocalFrame, *, home_amsl_m: float | None = None
) -> tuple[SafeZone, ...]:
    """Every obstacle's safe zone in ``frame``, in input order (a line's pieces in a row).

    All positions are projected in one PROJ call, and so are the zones' outlines back (a
    mission with 10,000 obstacles takes tens of milliseconds, not seconds).

    Args:
        home_amsl_m: home's altitude above mean sea level, metres, for AMSL heights.

    Raises:
        ProjectionError: an obstacle lies beyond the frame's radius; the message names it.
    """
    specs = obstacles.obstacles
    anchors = [anchors_of(spec) for spec in specs]
    projected = frame.to_local_many([p for group in anchors for p in group])
    boxes: list[Box] = []
    footprints: list[tuple[tuple[float, float], ...]] = []
    owners: list[tuple[ObstacleSpec, str]] = []
    at = 0
    for spec, group in zip(specs, anchors, strict=True):
        points = projected[at : at + len(group)]
        at += len(group)
        # aeqd keeps distances from the origin exactly, so hypot is the geodesic distance.
        for (lat, lon), (x, y) in zip(group, points, strict=True):
            if math.hypot(x, y) > frame.max_radius_m:
                frame.check(lat, lon, f"obstacle {spec.id!r}")
        pieces = _boxes(spec, obstacles.half_size_of(spec) + spec.accuracy_m, points)
        for index, box in enumerate(pieces):
            for corner in box.corners():
                if math.hypot(corner.x, corner.y) > frame.max_radius_m:
                    raise ProjectionError(
                        f"obstacle {spec.id!r} reaches {math.hypot(corner.x, corner.y) / 1000:.1f} km from "
                        f"{frame.origin_name}, beyond the {frame.max_radius_m / 1000:.0f} km the local frame is faithful in"
                    )
            boxes.append(box)
            footprints.append(_footprint(spec, points))
            owners.append((spec, spec.id if len(pieces) == 1 else f"{spec.id}#{index + 1}"))
    corners = [
        xy
        for box in boxes
        for xy in ((box.xmin, box.ymin), (box.xmax, box.ymin), (box.xmax, box.ymax), (box.xmin, box.ymax))
    ]
    rings = frame.to_geodetic_many(corners)
    return tuple(
        SafeZone(
            id=zone_id,
            box=box,
            ring=tuple(rings[4 * k : 4 * k + 4]),
            height_m=top_above_home_m(spec, home_amsl_m),
            source=spec.source,
            footprint_m=footprint,
            accuracy_m=spec.accuracy_m,
            flags=_zone_flags(spec, home_amsl_m),
        )
        for k, ((spec, zone_id), box, footprint) in enumerate(zip(owners, boxes, footprints, strict=True))
    )


def _zone_flags(spec: ObstacleSpec, home_amsl_m: float | None) -> tuple[str, ...]:
    if not spec.flags and spec.height_ref is not HeightRef.AMSL:
        return ()  # the YAML's obstacles: nothing to say, nothing to build
    flags = set(spec.flags)
    if spec.height_ref is HeightRef.AMSL and spec.height_m is not None and home_amsl_m is None:
        flags.add("amsl-without-home")
    return tuple(sorted(flags))
