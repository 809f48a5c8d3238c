"""The last line of defence: does a path enter the open interior of any box?

Layer: core (geo). Standard library only.

This module is deliberately independent of the planners: it shares no code with them (not even
their spatial index or their half-diagonal test) so that a bug in a planner cannot hide itself.
It uses the separating-axis theorem for a segment against an open box: they are disjoint iff
one of three axes separates them, x, y, or the segment's normal. Every planner runs
:func:`first_violation` on every path before returning it.

Tolerance: a box counts only by its interior shrunk by ``EPS_M`` (1e-6 m) on every side, so a
path may run along an edge or through a corner, or graze a box by less than a micrometre.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Iterable, Sequence

from .shapes import EPS_M

__all__ = ["PathChecker", "first_violation", "segment_enters_box"]


def segment_enters_box(
    ax: float,
    ay: float,
    bx: float,
    by: float,
    box: tuple[float, float, float, float],
    eps_m: float = EPS_M,
) -> bool:
    """True when the closed segment a-b meets the open box shrunk by ``eps_m`` metres.

    Args:
        ax, ay, bx, by: segment endpoints, metres.
        box: (xmin, ymin, xmax, ymax), metres.
        eps_m: how deep a point must be, metres, before it counts as inside.
    """
    xmin = box[0] + eps_m
    ymin = box[1] + eps_m
    xmax = box[2] - eps_m
    ymax = box[3] - eps_m
    if xmin >= xmax or ymin >= ymax:
        return False  # no interior left
    # Axis x and axis y: the projections are [min, max] of the segment and (xmin, xmax) open.
    if max(ax, bx) <= xmin or min(ax, bx) >= xmax:
        return False
    if max(ay, by) <= ymin or min(ay, by) >= ymax:
        return False
    # The segment's normal: the segment projects to one value; the open box to an open range.
    dx = bx - ax
    dy = by - ay
    if dx == 0.0 and dy == 0.0:
        return True  # a point, inside both open ranges above
    s1 = dx * (ymin - ay) - dy * (xmin - ax)
    s2 = dx * (ymin - ay) - dy * (xmax - ax)
    s3 = dx * (ymax - ay) - dy * (xmin - ax)
    s4 = dx * (ymax - ay) - dy * (xmax - ax)
    lo = min(s1, s2, s3, s4)
    hi = max(s1, s2, s3, s4)
    return lo < 0.0 < hi


def first_violation(
    path: Sequence[tuple[float, float]],
    boxes: Iterable[tuple[float, float, float, float]],
    eps_m: float = EPS_M,
) -> tuple[int, int] | None:
    """The first (segment index, box index) where ``path`` enters a box, or None if it is safe.

    A plain double loop on purpose (O(segments x boxes)); :class:`PathChecker` is the same test
    with a sorted-slab filter for many boxes.
    """
    box_list = list(boxes)
    for i in range(len(path) - 1):
        ax, ay = path[i]
        bx, by = path[i + 1]
        for j, box in enumerate(box_list):
            if segment_enters_box(ax, ay, bx, by, box, eps_m):
                return (i, j)
    return None


class PathChecker:
    """Checks paths against a fixed set of boxes, with its own index (boxes sorted by xmin).

    The index is a one-dimensional slab filter written independently of the planners' grid:
    for a segment spanning [x0, x1] only boxes with ``xmin < x1`` and ``xmin > x0 - widest``
    can meet it; bisect finds them and the exact test decides.

    Args:
        boxes: (xmin, ymin, xmax, ymax) per box, metres; the indices reported are into this.
        eps_m: the tolerance of :func:`segment_enters_box`, metres.
    """

    def __init__(self, boxes: Sequence[tuple[float, float, float, float]], eps_m: float = EPS_M) -> None:
        self._eps = eps_m
        live = [i for i, b in enumerate(boxes) if b[2] - b[0] > 2 * eps_m and b[3] - b[1] > 2 * eps_m]
        live.sort(key=lambda i: boxes[i][0])
        self._order = live
        self._boxes = [boxes[i] for i in live]
        self._xmins = [b[0] for b in self._boxes]
        self._widest = max((b[2] - b[0] for b in self._boxes), default=0.0)

    def first_violation(self, path: Sequence[tuple[float, float]]) -> tuple[int, int] | None:
        """The first (segment index, box index) where ``path`` enters a box, or None."""
        xmins = self._xmins
        boxes = self._boxes
        eps = self._eps
        for i in range(len(path) - 1):
            ax, ay = path[i]
            bx, by = path[i + 1]
            x0, x1 = (ax, bx) if ax <= bx else (bx, ax)
            y0, y1 = (ay, by) if ay <= by else (by, ay)
            lo = bisect_right(xmins, x0 - self._widest)
            hi = bisect_left(xmins, x1)
            for j in range(lo, hi):
                box = boxes[j]
                if box[2] <= x0 or box[1] >= y1 or box[3] <= y0:
                    continue
                if segment_enters_box(ax, ay, bx, by, box, eps):
                    return (i, self._order[j])
        return None
