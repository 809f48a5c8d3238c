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

__all__ = [
    "ConvexPolygon",
    "box_distance",
    "segment_box_distance",
    "signed_box_distance",
    "signed_segment_box_distance",
]


_APART_M = 1e-9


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


def _point_box(p: tuple[float, float], box: Box) -> float:
    dx = max(box.xmin - p[0], 0.0, p[0] - box.xmax)
    dy = max(box.ymin - p[1], 0.0, p[1] - box.ymax)
    return math.hypot(dx, dy)


def _segment_meets_box(a: tuple[float, float], b: tuple[float, float], box: Box) -> bool:
    """True when segment a-b touches the closed box."""
    return _clip_segment(a, b, box) is not None


def segment_box_distance(a: tuple[float, float], b: tuple[float, float], box: Box) -> float:
    """The distance from segment a-b to the closed box, metres (0 when they meet)."""
    return box_distance((a, b), box)


def box_distance(ring: Sequence[tuple[float, float]], box: Box) -> float:
    """The distance from a convex ring (counter-clockwise; 1 to n points) to a closed box.

    Two disjoint convex sets are closest at a vertex of one of them, so once nothing crosses,
    the distance is the nearest of the ring's vertices to the box and the box's corners to the
    ring's edges.
    """
    n = len(ring)
    edges = [(ring[i], ring[(i + 1) % n]) for i in range(n if n > 2 else 1)] if n > 1 else []
    corners = _box_ring(box)
    # Bounding boxes clearly apart: nothing crosses, so the tests that would say so are skipped
    # (the margin is far above the rounding of those tests, so their answer would be no).
    xs = [x for x, _ in ring]
    ys = [y for _, y in ring]
    apart = (
        min(xs) - box.xmax > _APART_M
        or box.xmin - max(xs) > _APART_M
        or min(ys) - box.ymax > _APART_M
        or box.ymin - max(ys) > _APART_M
    )
    if not apart:
        if any(_segment_meets_box(a, b, box) for a, b in edges) or (n == 1 and _inside_box(ring[0], box)):
            return 0.0
        if n >= 3 and any(_contains(ring, c, 0.0) for c in corners):
            return 0.0
    best = min(_point_box(p, box) for p in ring)
    for c in corners:
        for a, b in edges:
            best = min(best, _point_segment(c, a, b))
    return best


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
        sides = [side(p) for p in ring]
        if max(sides) <= 0:
            return self  # wholly inside: most clips against a box are this
        if min(sides) > 0:
            return None
        out: list[tuple[float, float]] = []
        pairs = [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
        for k, (a, b) in enumerate(pairs):
            sa, sb = sides[k], sides[(k + 1) % len(ring)]
            if sa <= 0:
                out.append(a)
            if (sa < 0 < sb) or (sb < 0 < sa):
                t = sa / (sa - sb)
                out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
        if not out:
            return None
        return ConvexPolygon(_hull(out)) if len(out) > 1 else ConvexPolygon(tuple(out))


def _depth(p: tuple[float, float], box: Box) -> float:
    """How far inside the box ``p`` is (<= 0 outside), metres."""
    return min(p[0] - box.xmin, box.xmax - p[0], p[1] - box.ymin, box.ymax - p[1])


def _box_clip(ring: Sequence[tuple[float, float]], box: Box) -> ConvexPolygon | None:
    piece: ConvexPolygon | None = ConvexPolygon(tuple(ring))
    for nx, ny, offset in (
        (1.0, 0.0, box.xmax),
        (-1.0, 0.0, -box.xmin),
        (0.0, 1.0, box.ymax),
        (0.0, -1.0, -box.ymin),
    ):
        if piece is None:
            return None
        piece = piece.clipped(nx, ny, offset)
    return piece


def _ties(box: Box) -> tuple[tuple[float, float, float], ...]:
    """The lines (nx, ny, c: nx * x + ny * y = c) where two of the box's four edge distances
    are equal: its two midlines and the four lines through its corners at 45 degrees. Between
    them the depth is linear, so its maximum over a convex piece lies on a piece's vertex, on
    one of these lines, or where three distances meet."""
    return (
        (1.0, 0.0, (box.xmin + box.xmax) / 2),  # x - xmin = xmax - x
        (0.0, 1.0, (box.ymin + box.ymax) / 2),  # y - ymin = ymax - y
        (1.0, -1.0, box.xmin - box.ymin),  # x - xmin = y - ymin
        (1.0, 1.0, box.xmin + box.ymax),  # x - xmin = ymax - y
        (1.0, 1.0, box.xmax + box.ymin),  # xmax - x = y - ymin
        (1.0, -1.0, box.xmax - box.ymax),  # xmax - x = ymax - y
    )


def _max_depth(ring: Sequence[tuple[float, float]], box: Box) -> float:
    """How deep the deepest point of a convex piece lying inside the box is (a segment when
    ``ring`` has two points): exact, from its vertices, its edges' crossings of the lines where
    the depth bends, and the points where three edge distances meet."""
    candidates = list(ring)
    edges = [(ring[0], ring[1])] if len(ring) == 2 else list(zip(ring, (*ring[1:], ring[0]), strict=True))
    ties = _ties(box)
    for a, b in edges:
        for nx, ny, c in ties:
            fa = nx * a[0] + ny * a[1] - c
            fb = nx * b[0] + ny * b[1] - c
            if (fa < 0) != (fb < 0) and fa != fb:
                t = fa / (fa - fb)
                candidates.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    if len(ring) >= 3:
        half = min(box.xmax - box.xmin, box.ymax - box.ymin) / 2
        cy = (box.ymin + box.ymax) / 2
        cx = (box.xmin + box.xmax) / 2
        # The ends of the box's medial axis (three distances equal) and its centre.
        for q in ((box.xmin + half, cy), (box.xmax - half, cy), (cx, box.ymin + half), (cx, box.ymax - half)):
            if _contains(ring, q, 0.0):
                candidates.append(q)
    return max(0.0, max(_depth(p, box) for p in candidates))


def signed_box_distance(ring: Sequence[tuple[float, float]], box: Box) -> float:
    """The distance from a convex ring to a box, metres; negative when it enters the box: minus
    how deep its deepest point lies inside."""
    gap = box_distance(ring, box)
    if gap > 0:
        return gap
    centre = ((box.xmin + box.xmax) / 2, (box.ymin + box.ymax) / 2)
    if len(ring) >= 3 and _contains(ring, centre, 0.0):
        return -_depth(centre, box)  # no point lies deeper than the centre
    inside = _box_clip(ring, box)
    if inside is None:
        return 0.0
    return -_max_depth(inside.ring, box)


def _clip_segment(
    a: tuple[float, float], b: tuple[float, float], box: Box
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The part of segment a-b inside the closed box (Liang-Barsky), or None."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    t0, t1 = 0.0, 1.0
    for p, q in ((-dx, a[0] - box.xmin), (dx, box.xmax - a[0]), (-dy, a[1] - box.ymin), (dy, box.ymax - a[1])):
        if p == 0:
            if q < 0:
                return None
            continue
        r = q / p
        if p < 0:
            t0 = max(t0, r)
        else:
            t1 = min(t1, r)
        if t0 > t1:
            return None
    return (a[0] + t0 * dx, a[1] + t0 * dy), (a[0] + t1 * dx, a[1] + t1 * dy)


def signed_segment_box_distance(a: tuple[float, float], b: tuple[float, float], box: Box) -> float:
    """``signed_box_distance`` for segment a-b: negative by the depth of its deepest point."""
    gap = segment_box_distance(a, b, box)
    if gap > 0:
        return gap
    inside = _clip_segment(a, b, box)
    if inside is None:
        return 0.0
    return -_max_depth(inside, box)
