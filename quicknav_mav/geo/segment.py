"""Segment predicates the planners use (not the final check, which lives apart in ``check.py``).

Layer: core (geo). Standard library only.

* :func:`hits_box`: does a segment enter a box's interior shrunk by ``PLAN_EPS_M``? A
  Liang-Barsky clip against open slabs: O(1), no allocation.
* :func:`intercepted_half_diagonals`: the paper's Lemma 1. Which of the four half-diagonals
  f1..f4 (centre to corner ap_k, equations 4 to 7, generalised from squares to rectangles) does
  a segment intercept (equations 8 to 11)? Touching f_k only at its corner ap_k is not an
  interception: a path may pass through a corner.

Why Lemma 1 is the same as "enters the interior": the two diagonals cut a box into four
triangles. A segment that starts outside (or on the boundary) and enters the open interior
must leave the triangle it entered through one of the triangle's two other sides, which are
half-diagonals (a straight segment cannot leave through the box edge it came in by). So an
interception of some f_k away from ap_k happens exactly when the interior is entered.
"""

from __future__ import annotations

import math

from .shapes import PLAN_EPS_M

__all__ = ["box_interval", "dist_point_segment", "hits_box", "intercepted_half_diagonals"]

BoxTuple = tuple[float, float, float, float]


def hits_box(ax: float, ay: float, bx: float, by: float, box: BoxTuple, eps: float = PLAN_EPS_M) -> bool:
    """True when segment a-b meets the open box shrunk by ``eps`` metres (Liang-Barsky)."""
    xmin = box[0] + eps
    xmax = box[2] - eps
    ymin = box[1] + eps
    ymax = box[3] - eps
    if xmin >= xmax or ymin >= ymax:
        return False
    dx = bx - ax
    dy = by - ay
    # Each axis allows an open parameter interval (lo, hi); the segment is t in [0, 1].
    lo = -math.inf
    hi = math.inf
    if dx == 0.0:
        if not xmin < ax < xmax:
            return False
    else:
        t1 = (xmin - ax) / dx
        t2 = (xmax - ax) / dx
        if t1 > t2:
            t1, t2 = t2, t1
        lo = t1
        hi = t2
    if dy == 0.0:
        if not ymin < ay < ymax:
            return False
    else:
        t1 = (ymin - ay) / dy
        t2 = (ymax - ay) / dy
        if t1 > t2:
            t1, t2 = t2, t1
        if t1 > lo:
            lo = t1
        if t2 < hi:
            hi = t2
    return lo < hi and lo < 1.0 and hi > 0.0


def box_interval(
    ax: float, ay: float, bx: float, by: float, box: BoxTuple, eps: float = PLAN_EPS_M
) -> tuple[float, float] | None:
    """The part of segment a-b (t in [0, 1]) inside the open box shrunk by ``eps`` metres, as
    (t0, t1), or None when it stays out. A segment of no length inside the box is inside over
    the whole of [0, 1]. ``hits_box`` is the same clip as a yes/no, kept apart because the
    planners call it in their inner loop and it allocates nothing."""
    lo, hi = 0.0, 1.0
    for start, delta, low, high in (
        (ax, bx - ax, box[0] + eps, box[2] - eps),
        (ay, by - ay, box[1] + eps, box[3] - eps),
    ):
        if low >= high:
            return None
        if delta == 0.0:
            if not low < start < high:
                return None
            continue
        t1, t2 = sorted(((low - start) / delta, (high - start) / delta))
        lo, hi = max(lo, t1), min(hi, t2)
    return (lo, hi) if lo < hi else None


def intercepted_half_diagonals(ax: float, ay: float, bx: float, by: float, box: BoxTuple) -> list[int]:
    """The k (1..4) whose half-diagonal f_k the segment a-b intercepts away from ap_k.

    f1 runs to ap1 (xmin, ymax), f2 to ap2 (xmax, ymax), f3 to ap3 (xmin, ymin), f4 to ap4
    (xmax, ymin).

    Precondition (QuickNav guarantees it): the segment enters the box's open interior and
    neither end lies inside it. Then the segment contains the whole chord of its line through
    the box, so f_k is intercepted exactly when the centre and ap_k lie strictly on opposite
    sides of the line, or the line passes through the centre (which is on every f_k); a line
    through ap_k itself only touches that corner. Five cross products, no division.
    """
    xmin, ymin, xmax, ymax = box
    dx = bx - ax
    dy = by - ay
    sc = dx * ((ymin + ymax) * 0.5 - ay) - dy * ((xmin + xmax) * 0.5 - ax)
    if sc == 0.0:
        return [1, 2, 3, 4]
    out: list[int] = []
    top = dx * (ymax - ay)
    bottom = dx * (ymin - ay)
    left = dy * (xmin - ax)
    right = dy * (xmax - ax)
    if sc * (top - left) < 0.0:
        out.append(1)
    if sc * (top - right) < 0.0:
        out.append(2)
    if sc * (bottom - left) < 0.0:
        out.append(3)
    if sc * (bottom - right) < 0.0:
        out.append(4)
    return out


def dist_point_segment(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from point p to segment a-b, metres."""
    dx = bx - ax
    dy = by - ay
    n2 = dx * dx + dy * dy
    if n2 == 0.0:
        return math.hypot(px - ax, py - ay)
    t = ((px - ax) * dx + (py - ay) * dy) / n2
    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))
