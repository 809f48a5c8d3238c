"""Convex polygons in local metres: the pieces a flight envelope is made of.

Layer: core (flight). Imports ``geo.shapes`` and the standard library only; no I/O.

A corner of a flown path is bounded by a few convex polygons (a triangle cut by a strip, a
quadrilateral of overshoot); the envelope needs three questions answered about them: is a
point inside, how far is a safe-zone box, and what is left after cutting by a half-plane.
Vertices are kept counter-clockwise; degenerate polygons (a segment, a point) are allowed, so
that a corner with no cut at all is still a valid, zero-area piece.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ..geo.shapes import Box, Point2

__all__ = ["ConvexPolygon", "box_distance", "segment_box_distance", "segment_distance"]


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _hull(points: Iterable[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    """Andrew's monotone chain: the convex hull, counter-clockwise, collinear points dropped."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return tuple(pts)
    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and _cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and _cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return tuple(lower[:-1] + upper[:-1])


def segment_distance(
    a: tuple[float, float], b: tuple[float, float], c: tuple[float, float], d: tuple[float, float]
) -> float:
    """The distance between segments a-b and c-d, metres (0 when they cross)."""
    d1 = _cross(a, b, c)
    d2 = _cross(a, b, d)
    d3 = _cross(c, d, a)
    d4 = _cross(c, d, b)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return 0.0
    return min(
        _point_segment(a, c, d), _point_segment(b, c, d), _point_segment(c, a, b), _point_segment(d, a, b)
    )


def _point_segment(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    dx = b[0] - a[0]
    dy = b[1] - a[1]
    length_sq = dx * dx + dy * dy
    if length_sq == 0.0:
        return math.hypot(p[0] - a[0], p[1] - a[1])
    t = max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length_sq))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def _box_ring(box: Box) -> tuple[tuple[float, float], ...]:
    return ((box.xmin, box.ymin), (box.xmax, box.ymin), (box.xmax, box.ymax), (box.xmin, box.ymax))


def _inside_box(p: tuple[float, float], box: Box) -> bool:
    return box.xmin <= p[0] <= box.xmax and box.ymin <= p[1] <= box.ymax


def segment_box_distance(a: tuple[float, float], b: tuple[float, float], box: Box) -> float:
    """The distance from segment a-b to the closed box, metres (0 when they meet)."""
    if _inside_box(a, box) or _inside_box(b, box):
        return 0.0
    ring = _box_ring(box)
    return min(segment_distance(a, b, ring[i], ring[(i + 1) % 4]) for i in range(4))


def box_distance(ring: Sequence[tuple[float, float]], box: Box) -> float:
    """The distance from a convex ring (counter-clockwise; 1 to n points) to a closed box."""
    if any(_inside_box(p, box) for p in ring):
        return 0.0
    corners = _box_ring(box)
    if len(ring) >= 3 and any(_contains(ring, c, 0.0) for c in corners):
        return 0.0
    if len(ring) == 1:
        return segment_box_distance(ring[0], ring[0], box)
    edges = [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring) if len(ring) > 2 else 1)]
    return min(segment_box_distance(a, b, box) for a, b in edges)


def _contains(ring: Sequence[tuple[float, float]], p: tuple[float, float], tol_m: float) -> bool:
    """True when ``p`` is inside the counter-clockwise ring or within ``tol_m`` of it."""
    n = len(ring)
    if n >= 3:
        inside = True
        for i in range(n):
            a = ring[i]
            b = ring[(i + 1) % n]
            length = math.hypot(b[0] - a[0], b[1] - a[1])
            if length > 0.0 and _cross(a, b, p) / length < -tol_m:
                inside = False
                break
        if inside:
            return True
        if tol_m <= 0.0:
            return False
    if n == 1:
        return math.hypot(p[0] - ring[0][0], p[1] - ring[0][1]) <= tol_m
    edges = range(n) if n > 2 else range(1)
    return min(_point_segment(p, ring[i], ring[(i + 1) % n]) for i in edges) <= tol_m


@dataclass(frozen=True, slots=True)
class ConvexPolygon:
    """A convex polygon (or a segment or point) in local metres, vertices counter-clockwise.

    Build one with :meth:`hull_of`; the constructor expects a ring that is already convex and
    counter-clockwise.
    """

    ring: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if not self.ring:
            raise ValueError("a ConvexPolygon needs at least one vertex")
        if not all(math.isfinite(x) and math.isfinite(y) for x, y in self.ring):
            raise ValueError(f"ConvexPolygon needs finite vertices, got {self.ring!r}")

    @classmethod
    def hull_of(cls, points: Iterable[Point2 | tuple[float, float]]) -> ConvexPolygon:
        """The convex hull of ``points`` (at least one)."""
        pts = [(p.x, p.y) if isinstance(p, Point2) else (float(p[0]), float(p[1])) for p in points]
        return cls(_hull(pts))

    @property
    def area_m2(self) -> float:
        """The area, square metres (0 for a segment or a point)."""
        n = len(self.ring)
        if n < 3:
            return 0.0
        return 0.5 * sum(
            self.ring[i][0] * self.ring[(i + 1) % n][1] - self.ring[(i + 1) % n][0] * self.ring[i][1]
            for i in range(n)
        )

    def contains(self, point: Point2, tol_m: float = 1e-9) -> bool:
        """True when ``point`` lies inside the polygon or within ``tol_m`` metres of it."""
        return _contains(self.ring, (point.x, point.y), tol_m)

    def distance_to_box(self, box: Box) -> float:
        """The distance from this polygon to the closed ``box``, metres (0 when they meet)."""
        return box_distance(self.ring, box)

    def clipped(self, nx: float, ny: float, offset: float) -> ConvexPolygon | None:
        """The part with ``nx * x + ny * y <= offset`` (Sutherland-Hodgman), or None if empty.

        Args:
            nx, ny: the half-plane's outward normal (need not be unit length).
            offset: the half-plane's bound, in the normal's units times metres.
        """

        def side(p: tuple[float, float]) -> float:
            return nx * p[0] + ny * p[1] - offset

        ring = self.ring
        if len(ring) == 1:
            return self if side(ring[0]) <= 0 else None
        out: list[tuple[float, float]] = []
        pairs = [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
        for a, b in pairs:
            sa, sb = side(a), side(b)
            if sa <= 0:
                out.append(a)
            if (sa < 0 < sb) or (sb < 0 < sa):
                t = sa / (sa - sb)
                out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
        if not out:
            return None
        return ConvexPolygon(_hull(out)) if len(out) > 1 else ConvexPolygon(tuple(out))
