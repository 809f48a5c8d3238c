"""One leg of a flight envelope, prepared to be measured against many boxes.

Layer: core (flight). Imports ``geo.shapes`` and this package only; no I/O.

A rewrite measures every leg against each safe zone near it. What the leg brings to each
measurement (its segment, the corner pieces at its ends, their bounding boxes and their edges'
outward normals) is worked out once here instead of once per zone, and a zone that a cheap
lower bound already puts farther than the closest one found so far need not be measured
exactly. ``distance_to_box`` does the exact measurement operation for operation as
``FlightEnvelope.leg_distance_to_box`` always has (same values, same order), so every answer
is the same; the lower bound only decides which zones can be left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geo.shapes import Box
from .polygons import ConvexPolygon, signed_box_distance, signed_segment_box_distance

__all__ = ["LegView", "leg_view"]

# A lower bound rules a zone out only when it exceeds the distance to beat by this much: the
# bound and the exact distance are computed differently and may differ in the last bits.
BOUND_SLACK_M = 1e-9


@dataclass(frozen=True, slots=True)
class _Piece:
    """A corner piece with its bounding box and, for a polygon, its edges' outward unit
    normals and offsets (nx, ny, c: the piece lies where nx * x + ny * y <= c)."""

    ring: tuple[tuple[float, float], ...]
    xmin: float
    ymin: float
    xmax: float
    ymax: float
    edges: tuple[tuple[float, float, float], ...]

    def box_gap(self, box: Box) -> float:
        """The distance between this piece's bounding box and ``box`` (a lower bound)."""
        return math.hypot(
            max(box.xmin - self.xmax, 0.0, self.xmin - box.xmax),
            max(box.ymin - self.ymax, 0.0, self.ymin - box.ymax),
        )

    def lower_bound(self, box: Box) -> float:
        """No more than the distance from the piece to ``box``: the larger of the bounding
        boxes' gap and the gap across any edge of the piece (separating axes)."""
        bound = self.box_gap(box)
        for nx, ny, c in self.edges:
            # The box's corner farthest into the edge's half-plane.
            nearest = nx * (box.xmin if nx > 0 else box.xmax) + ny * (box.ymin if ny > 0 else box.ymax)
            if nearest - c > bound:
                bound = nearest - c
        return bound


def _piece(region: ConvexPolygon) -> _Piece:
    ring = region.ring
    xs = [x for x, _ in ring]
    ys = [y for _, y in ring]
    edges: list[tuple[float, float, float]] = []
    if len(ring) >= 3:
        for (ax, ay), (bx, by) in zip(ring, (*ring[1:], ring[0]), strict=True):
            length = math.hypot(bx - ax, by - ay)
            if length > 0.0:
                # Counter-clockwise ring: the outside of edge a -> b is on its right.
                nx, ny = (by - ay) / length, (ax - bx) / length
                edges.append((nx, ny, nx * ax + ny * ay))
    return _Piece(ring, min(xs), min(ys), max(xs), max(ys), tuple(edges))


@dataclass(frozen=True, slots=True)
class LegView:
    """A leg (segment a -> b) and the corner pieces at its ends, ready for many boxes.

    Attributes:
        a, b: the leg's ends, metres.
        pieces: the corner pieces, in the order the envelope gives them.
        bounds: the bounding box of the segment and every piece.
    """

    a: tuple[float, float]
    b: tuple[float, float]
    pieces: tuple[_Piece, ...]
    bounds: Box

    def lower_bound(self, box: Box) -> float:
        """No more than ``distance_to_box(box)`` when that is positive (0 when they may meet)."""
        a, b = self.a, self.b
        bound = math.hypot(
            max(box.xmin - max(a[0], b[0]), 0.0, min(a[0], b[0]) - box.xmax),
            max(box.ymin - max(a[1], b[1]), 0.0, min(a[1], b[1]) - box.ymax),
        )
        for piece in self.pieces:
            if bound <= 0.0:
                break
            bound = min(bound, piece.lower_bound(box))
        return bound

    def distance_to_box(self, box: Box) -> float:
        """How close the leg and its corner pieces come to ``box``, metres; negative when they
        enter: minus the depth of the deepest point inside."""
        best = signed_segment_box_distance(self.a, self.b, box)
        deepest = -min(box.xmax - box.xmin, box.ymax - box.ymin) / 2
        for piece in self.pieces:
            if best <= deepest:
                break  # through the box's centre: nothing goes deeper
            # The piece's bounding box is no closer than the piece: skip it when that is too
            # far; so is a piece an edge of which already separates it from the box by more.
            if piece.box_gap(box) < best and piece.lower_bound(box) <= best + BOUND_SLACK_M:
                best = min(best, signed_box_distance(piece.ring, box))
        return best


def leg_view(a: tuple[float, float], b: tuple[float, float], regions: tuple[ConvexPolygon, ...]) -> LegView:
    """The view of segment a -> b with the corner pieces ``regions``."""
    pieces = tuple(_piece(region) for region in regions)
    xmin, xmax = min(a[0], b[0]), max(a[0], b[0])
    ymin, ymax = min(a[1], b[1]), max(a[1], b[1])
    for piece in pieces:
        xmin, xmax = min(xmin, piece.xmin), max(xmax, piece.xmax)
        ymin, ymax = min(ymin, piece.ymin), max(ymax, piece.ymax)
    return LegView(a, b, pieces, Box(xmin, ymin, xmax, ymax))
