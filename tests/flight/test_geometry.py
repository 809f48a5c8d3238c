"""Convex pieces and corner geometry: hulls, clipping, containment and box distances."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.flight.polygons import (
    ConvexPolygon,
    segment_box_distance,
    signed_box_distance,
    signed_segment_box_distance,
)
from quicknav_mav.flight.turns import turn_at
from quicknav_mav.geo.shapes import Box, Point2

coord = st.floats(-50, 50)
points = st.lists(st.tuples(coord, coord), min_size=1, max_size=8)


def _brute_distance(poly: ConvexPolygon, box: Box, steps: int = 40) -> float:
    """Sample the polygon's boundary and the box's boundary densely."""
    ring = list(poly.ring)
    samples = []
    edges = len(ring) if len(ring) > 2 else 1
    for i in range(edges):
        a, b = ring[i], ring[(i + 1) % len(ring)]
        samples += [
            (a[0] + (b[0] - a[0]) * k / steps, a[1] + (b[1] - a[1]) * k / steps) for k in range(steps + 1)
        ]
    best = math.inf
    for x, y in samples:
        dx = max(box.xmin - x, 0.0, x - box.xmax)
        dy = max(box.ymin - y, 0.0, y - box.ymax)
        best = min(best, math.hypot(dx, dy))
    return best


@settings(max_examples=150, deadline=None)
@given(pts=points, cx=coord, cy=coord, w=st.floats(0.1, 20), h=st.floats(0.1, 20))
def test_box_distance_matches_sampling(pts: list, cx: float, cy: float, w: float, h: float) -> None:
    poly = ConvexPolygon.hull_of(pts)
    box = Box(cx, cy, cx + w, cy + h)
    found = poly.distance_to_box(box)
    sampled = _brute_distance(poly, box)
    # sampling can only over-estimate a positive distance; 0 means they meet
    assert found <= sampled + 1e-9
    if found > 0:
        assert sampled - found < 1.5  # coarse sampling of edges up to ~140 m long
        corners = [(box.xmin, box.ymin), (box.xmax, box.ymin), (box.xmax, box.ymax), (box.xmin, box.ymax)]
        assert not any(poly.contains(Point2(*c), 0.0) for c in corners)


def _segments_apart(a, b, c, d) -> float:
    """Segment-to-segment distance: 0 when they cross, else the nearest endpoint-to-segment."""

    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    def point_segment(p, u, v):
        dx, dy = v[0] - u[0], v[1] - u[1]
        length_sq = dx * dx + dy * dy
        t = (
            0.0
            if length_sq == 0
            else max(0.0, min(1.0, ((p[0] - u[0]) * dx + (p[1] - u[1]) * dy) / length_sq))
        )
        return math.hypot(p[0] - u[0] - t * dx, p[1] - u[1] - t * dy)

    d1, d2, d3, d4 = cross(a, b, c), cross(a, b, d), cross(c, d, a), cross(c, d, b)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return 0.0
    return min(point_segment(a, c, d), point_segment(b, c, d), point_segment(c, a, b), point_segment(d, a, b))


@settings(max_examples=200, deadline=None)
@given(pts=points, cx=coord, cy=coord, w=st.floats(0.1, 20), h=st.floats(0.1, 20))
def test_box_distance_is_the_nearest_pair_of_edges(
    pts: list, cx: float, cy: float, w: float, h: float
) -> None:
    """Exactly the smallest edge-to-edge distance (0 when one holds a point of the other)."""
    poly = ConvexPolygon.hull_of(pts)
    box = Box(cx, cy, cx + w, cy + h)
    ring = list(poly.ring)
    corners = [(box.xmin, box.ymin), (box.xmax, box.ymin), (box.xmax, box.ymax), (box.xmin, box.ymax)]
    edges = [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring) if len(ring) > 2 else 1)]
    expected = min(
        _segments_apart(a, b, corners[k], corners[(k + 1) % 4]) for a, b in edges for k in range(4)
    )
    if any(box.xmin <= x <= box.xmax and box.ymin <= y <= box.ymax for x, y in ring):
        expected = 0.0
    if len(ring) >= 3 and any(poly.contains(Point2(*c), 0.0) for c in corners):
        expected = 0.0
    assert poly.distance_to_box(box) == pytest.approx(expected, abs=1e-9)


@settings(max_examples=150, deadline=None)
@given(
    pts=st.lists(st.tuples(coord, coord), min_size=3, max_size=8),
    nx=st.floats(-1, 1),
    ny=st.floats(-1, 1),
    c=coord,
)
def test_clip_keeps_exactly_the_half_plane(pts: list, nx: float, ny: float, c: float) -> None:
    poly = ConvexPolygon.hull_of(pts)
    clipped = poly.clipped(nx, ny, c)
    for x, y in pts:
        inside = nx * x + ny * y <= c - 1e-9
        if inside and poly.contains(Point2(x, y)):
            assert clipped is not None and clipped.contains(Point2(x, y), 1e-7)
    if clipped is not None:
        for x, y in clipped.ring:
            assert nx * x + ny * y <= c + 1e-7
            assert poly.contains(Point2(x, y), 1e-7)


def test_hull_drops_interior_and_collinear_points() -> None:
    square = ConvexPolygon.hull_of([(0, 0), (2, 0), (2, 2), (0, 2), (1, 1), (1, 0)])
    assert len(square.ring) == 4
    assert square.area_m2 == pytest.approx(4.0)
    segment = ConvexPolygon.hull_of([(0, 0), (1, 1), (2, 2)])
    assert segment.ring == ((0, 0), (2, 2))
    assert segment.area_m2 == 0.0
    assert segment.contains(Point2(1, 1))
    assert not segment.contains(Point2(1, 1.1))


def test_segment_box_distance() -> None:
    box = Box(0, 0, 2, 2)
    assert segment_box_distance((-1, 3), (3, 3), box) == pytest.approx(1.0)
    assert segment_box_distance((-1, -1), (3, 3), box) == 0.0
    assert segment_box_distance((5, 5), (5, 5), box) == pytest.approx(math.hypot(3, 3))
    # straight through, no end and no corner inside the other
    assert segment_box_distance((-1, 1), (3, 1.5), box) == 0.0
    sliver = ConvexPolygon.hull_of([(-1, 0.9), (3, 1.0), (3, 1.1)])
    assert sliver.distance_to_box(box) == 0.0
    # just above: nearest at the corner (0, 2), square to the lower edge
    above = ConvexPolygon.hull_of([(-1, 2.5), (3, 2.6), (3, 2.7)])
    assert above.distance_to_box(box) == pytest.approx(
        0.5 * 4 / math.hypot(4, 0.1) + 0.025 * 4 / math.hypot(4, 0.1)
    )


def test_turn_geometry_sides_and_angles() -> None:
    left = turn_at(Point2(0, 0), Point2(10, 0), Point2(10, 10))
    assert left is not None
    assert left.side == 1
    assert left.turn_rad == pytest.approx(math.pi / 2)
    assert left.inner_normal_in() == pytest.approx((0.0, 1.0))  # north: inside a left turn
    assert left.inner_normal_out() == pytest.approx((-1.0, 0.0))  # west of the northbound leg
    right = turn_at(Point2(0, 0), Point2(10, 0), Point2(10, -10))
    assert right is not None and right.side == -1
    assert right.inner_normal_in() == pytest.approx((0.0, -1.0))
    straight = turn_at(Point2(0, 0), Point2(10, 0), Point2(20, 0))
    assert straight is not None and straight.side == 0 and straight.turn_rad == pytest.approx(0.0)
    back = turn_at(Point2(0, 0), Point2(10, 0), Point2(0, 0))
    assert back is not None and back.turn_rad == pytest.approx(math.pi)
    assert turn_at(Point2(0, 0), Point2(0, 0), Point2(1, 0)) is None


def _sampled_depth(samples: list, box: Box) -> float:
    return max(
        (min(x - box.xmin, box.xmax - x, y - box.ymin, box.ymax - y) for x, y in samples), default=-math.inf
    )


@settings(max_examples=150, deadline=None)
@given(a=st.tuples(coord, coord), b=st.tuples(coord, coord), cx=coord, cy=coord, w=st.floats(0.1, 40), h=st.floats(0.1, 40))
def test_signed_segment_distance_is_minus_the_deepest_sampled_point(a, b, cx, cy, w, h) -> None:
    """A leg straight through a zone is reported as deep as it goes (once it came out as -0:
    as if it only touched the zone, which a clearance of 0 would have passed)."""
    box = Box(cx, cy, cx + w, cy + h)
    found = signed_segment_box_distance(a, b, box)
    samples = [(a[0] + (b[0] - a[0]) * k / 4000, a[1] + (b[1] - a[1]) * k / 4000) for k in range(4001)]
    depth = _sampled_depth(samples, box)
    if depth > 1e-6:  # the segment enters the box
        assert found <= -depth + 1e-9  # never shallower than a point on it
        assert found >= -depth - 0.05  # and no deeper than the samples, within their spacing
    if found > 0:
        assert depth <= 0


@settings(max_examples=80, deadline=None)
@given(pts=points, cx=coord, cy=coord, w=st.floats(0.1, 40), h=st.floats(0.1, 40))
def test_signed_polygon_distance_is_minus_the_deepest_sampled_point(pts, cx, cy, w, h) -> None:
    poly = ConvexPolygon.hull_of(pts)
    box = Box(cx, cy, cx + w, cy + h)
    found = signed_box_distance(poly.ring, box)
    ring = poly.ring
    xs, ys = [x for x, _ in ring], [y for _, y in ring]
    grid = [
        (min(xs) + (max(xs) - min(xs)) * i / 60, min(ys) + (max(ys) - min(ys)) * j / 60)
        for i in range(61)
        for j in range(61)
    ]
    samples = [p for p in grid if poly.contains(Point2(*p), 1e-9)] + list(ring)
    depth = _sampled_depth(samples, box)
    if depth > 1e-6:
        assert found <= -depth + 1e-9
        spacing = math.hypot(max(xs) - min(xs), max(ys) - min(ys)) / 60
        assert found >= -depth - spacing - 1e-9
