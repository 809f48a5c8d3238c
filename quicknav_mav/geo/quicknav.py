"""QuickNav, the paper's Algorithm 1, on non-overlapping boxes (the ``quicknav`` planner).

Layer: core (geo). Standard library only.

For one leg from the current point P to the destination D:

1. Lemma 1 (equations 8 to 11): find every box whose half-diagonal f_k the segment P-D
   intercepts (``segment.intercepted_half_diagonals``). Each intercepted f_k makes its corner
   ap_k a candidate.
2. Insert the candidate nearest to P. **Tie-breaking** (deterministic, documented): candidates
   whose distance to P is within 1e-9 m (plus 1e-12 relative) of the nearest are tied; among
   them the smallest k wins (ap1 before ap2, ap3, ap4), then the box of the earliest obstacle
   in input order. A candidate equal to P or D is never chosen (it would make no progress).
3. Lemma 2: both new legs, P-ap and ap-D, are checked again, P-ap first; the refinement works
   on a stack of pending targets, so the path is produced in flight order.

The greedy rule can fail. It stops, and raises :class:`GreedyFailure`, on

* a *loop*: a chosen corner is already on the path or already pending;
* a *dead end*: every candidate is P or D itself;
* the *budget*: more refinement steps than 8 per nearby box plus 64.

The caller then plans that leg with ``shortest`` and marks it as a fallback.

Scaling: for each leg the boxes in a corridor around the straight leg are fetched once from the
grid. The corridor is convex, so a sub-leg whose ends are both inside it stays inside it; when
a chosen corner falls outside, the corridor is widened and fetched again. Each test is then
against the few nearby boxes only, not all of them.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Sequence

from .boxes import GridIndex
from .segment import dist_point_segment, hits_box, intercepted_half_diagonals
from .shortest import LegSolution

__all__ = ["GreedyFailure", "QuickNavPlanner"]

BoxTuple = tuple[float, float, float, float]
_TIE_ABS_M = 1e-9
_SMALL = 64
_TIE_REL = 1e-12


class GreedyFailure(Exception):
    """The greedy corner rule could not clear a leg (internal; the facade falls back)."""

    def __init__(self, reason: str, detected: list[int]) -> None:
        super().__init__(reason)
        self.reason = reason
        self.detected = detected


def _corner_xy(box: BoxTuple, k: int) -> tuple[float, float]:
    if k == 1:
        return (box[0], box[3])
    if k == 2:
        return (box[2], box[3])
    if k == 3:
        return (box[0], box[1])
    return (box[2], box[1])


class QuickNavPlanner:
    """The paper's greedy corner rule over non-overlapping boxes.

    Args:
        boxes: (xmin, ymin, xmax, ymax) per box, metres, in tie-breaking order (index order).
            They must not overlap (merge them first); touching is fine.
        grid: a :class:`GridIndex` over exactly these boxes.
    """

    def __init__(self, boxes: Sequence[BoxTuple], grid: GridIndex) -> None:
        self._boxes = boxes
        self._grid = grid
        # With few boxes a scan of all of them beats walking the grid (Table 1 has <= 44).
        self._all: set[int] | None = set(range(len(boxes))) if len(boxes) <= _SMALL else None
        self._everything = _Corridor(boxes, self._all or set(), 0.0, 0.0, 1.0, 0.0)

    def blocking(self, ax: float, ay: float, bx: float, by: float) -> list[int]:
        """Indices of the boxes whose interior the segment a-b enters, in index order."""
        boxes = self._boxes
        return sorted(
            i for i in self._grid.query_segment(ax, ay, bx, by) if hits_box(ax, ay, bx, by, boxes[i])
        )

    def _corridor(self, sx: float, sy: float, gx: float, gy: float, r: float) -> _Corridor:
        return _Corridor(self._boxes, self._grid.query_segment(sx, sy, gx, gy, pad=r), sx, sy, gx, gy)

    def plan(self, sx: float, sy: float, gx: float, gy: float) -> LegSolution:
        """Plan the leg s-g; raises :class:`GreedyFailure` when the greedy rule cannot."""
        boxes = self._boxes
        if self._all is not None:
            local = self._everything
            radius = math.inf
        else:
            radius = self._grid.cell_m
            local = self._corridor(sx, sy, gx, gy, radius)
        ts = (sx - local.ox) * local.ux + (sy - local.oy) * local.uy
        tg = (gx - local.ox) * local.ux + (gy - local.oy) * local.uy
        x0, x1 = (sx, gx) if sx <= gx else (gx, sx)
        y0, y1 = (sy, gy) if sy <= gy else (gy, sy)
        first = [
            b
            for b, box in (local.near(ts, tg) if ts <= tg else local.near(tg, ts))
            if not (box[0] >= x1 or box[2] <= x0 or box[1] >= y1 or box[3] <= y0)
            and hits_box(sx, sy, gx, gy, box)
        ]
        if not first:
            return LegSolution([(sx, sy), (gx, gy)], [], [])
        need = 0.0
        for b in first:
            xmin, ymin, xmax, ymax = boxes[b]
            half_diagonal = 0.5 * math.hypot(xmax - xmin, ymax - ymin)
            centre = dist_point_segment((xmin + xmax) * 0.5, (ymin + ymax) * 0.5, sx, sy, gx, gy)
            need = max(need, centre + half_diagonal + 1e-3)
        if need > radius:
            radius = need
            local = self._corridor(sx, sy, gx, gy, radius)
        budget = 8 * len(local.boxes) + 64
        detected: list[int] = []
        seen_detected: set[int] = set()
        points: list[tuple[float, float]] = [(sx, sy)]
        corners: list[tuple[int, int]] = []
        visited: set[tuple[float, float]] = {(sx, sy)}
        # Pending targets, the leg's goal at the bottom; entries are (x, y, box, k).
        stack: list[tuple[float, float, int, int]] = [(gx, gy, -1, 0)]
        pending: set[tuple[float, float]] = {(gx, gy)}
        px, py = sx, sy
        steps = 0
        while stack:
            dx_, dy_, db, dk = stack[-1]
            steps += 1
            if steps > budget:
                raise GreedyFailure("budget", detected)
            candidates: list[tuple[float, int, int, float, float]] = []
            new_hits: list[tuple[float, int]] = []
            hit_any = False
            x0, x1 = (px, dx_) if px <= dx_ else (dx_, px)
            y0, y1 = (py, dy_) if py <= dy_ else (dy_, py)
            tp = (px - local.ox) * local.ux + (py - local.oy) * local.uy
            td = (dx_ - local.ox) * local.ux + (dy_ - local.oy) * local.uy
            for b, box in local.near(tp, td) if tp <= td else local.near(td, tp):
                if box[0] >= x1 or box[2] <= x0 or box[1] >= y1 or box[3] <= y0:
                    continue
                if not hits_box(px, py, dx_, dy_, box):
                    continue
                hit_any = True
                if b not in seen_detected:
                    seen_detected.add(b)
                    # Reported in flight order: where along this sub-leg the box's centre lies.
                    new_hits.append(
                        (
                            ((box[0] + box[2]) - px - px) * (dx_ - px)
                            + ((box[1] + box[3]) - py - py) * (dy_ - py),
                            b,
                        )
                    )
                ks = intercepted_half_diagonals(px, py, dx_, dy_, box)
                if not ks:
                    ks = [1, 2, 3, 4]  # numerical guard: the interior is entered, so some f_k is
                for k in ks:
                    cx, cy = _corner_xy(box, k)
                    if (cx == px and cy == py) or (cx == dx_ and cy == dy_):
                        continue
                    d2 = (cx - px) ** 2 + (cy - py) ** 2
                    candidates.append((d2, k, b, cx, cy))
            if new_hits:
                new_hits.sort()
                detected.extend(b for _, b in new_hits)
            if not hit_any:
                # Lemma 2 holds for this sub-leg: fly it.
                stack.pop()
                pending.discard((dx_, dy_))
                points.append((dx_, dy_))
                if db >= 0:
                    corners.append((db, dk))
                visited.add((dx_, dy_))
                px, py = dx_, dy_
                continue
            if not candidates:
                raise GreedyFailure("dead end", detected)
            dmin = min(c[0] for c in candidates) ** 0.5
            limit = dmin + _TIE_ABS_M + _TIE_REL * dmin
            tied = [c for c in candidates if c[0] ** 0.5 <= limit]
            _, k, b, cx, cy = min(tied, key=lambda c: (c[1], c[2]))
            if (cx, cy) in visited or (cx, cy) in pending:
                raise GreedyFailure("loop", detected)
            if dist_point_segment(cx, cy, sx, sy, gx, gy) > radius - 1e-9:
                radius = 2.0 * max(radius, dist_point_segment(cx, cy, sx, sy, gx, gy))
                local = self._corridor(sx, sy, gx, gy, radius)
                budget = max(budget, 8 * len(local.boxes) + 64)
            stack.append((cx, cy, b, k))
            pending.add((cx, cy))
        return LegSolution(points, corners, detected)


class _Corridor:
    """The boxes near one leg, sorted by where they start along the leg's direction.

    A sub-leg between parameters t0 <= t1 (metres along the leg from its start) can only meet
    boxes whose projection [lo, hi] overlaps [t0, t1]: bisect on ``lo`` bounds the scan. With
    few boxes in all, one such list along the x axis serves every leg.
    """

    __slots__ = ("boxes", "length", "los", "ox", "oy", "ux", "uy", "widest")

    def __init__(
        self, boxes: Sequence[BoxTuple], found: set[int], sx: float, sy: float, gx: float, gy: float
    ) -> None:
        length = math.hypot(gx - sx, gy - sy)
        self.length = length
        self.ox = sx
        self.oy = sy
        self.ux = (gx - sx) / length if length > 0 else 1.0
        self.uy = (gy - sy) / length if length > 0 else 0.0
        ax = abs(self.ux)
        ay = abs(self.uy)
        rows: list[tuple[float, int, BoxTuple]] = []
        widest = 0.0
        for i in sorted(found):
            box = boxes[i]
            half = 0.5 * ((box[2] - box[0]) * ax + (box[3] - box[1]) * ay)
            mid = ((box[0] + box[2]) * 0.5 - sx) * self.ux + ((box[1] + box[3]) * 0.5 - sy) * self.uy
            rows.append((mid - half, i, box))
            widest = max(widest, 2 * half)
        rows.sort()
        self.los = [r[0] for r in rows]
        self.boxes = [(r[1], r[2]) for r in rows]
        self.widest = widest + 1e-6

    def near(self, t0: float, t1: float) -> list[tuple[int, BoxTuple]]:
        """Boxes whose projection may overlap [t0, t1] (t0 <= t1), in ascending lo."""
        lo = bisect_left(self.los, t0 - self.widest)
        hi = bisect_right(self.los, t1 + 1e-6)
        return self.boxes[lo:hi]
