"""Exhaustive search over QuickNav's candidate-corner sequences (the ``bruteforce`` planner).

Layer: core (geo). Standard library only.

The paper compares QuickNav with a brute-force method that "examines all the potential
solutions". Ours, for one leg: the candidate corners are the avoidance points ap1..ap4 of every
box QuickNav detects on that leg (every box one of its sub-legs intercepted, and every box the
straight leg enters). Every sequence of distinct candidate corners from start to goal whose
segments enter no box is a solution; the shortest one wins, ties going to the first found in
(box order, k) order. The search is a depth-first enumeration with branch and bound (a partial
sequence is dropped once it plus the straight line to the goal is no shorter than the best
found); that changes the work, not the answer.

Since QuickNav's own path is one of those sequences, bruteforce is never longer than QuickNav
on a leg QuickNav cleared itself, and never shorter than ``shortest``.

Size bound: the search is factorial in the number of candidates, so it refuses
(``PlannerLimitError``) a scenario of more than ``MAX_BOXES`` boxes, a leg with more than
``MAX_CANDIDATES`` candidate corners, or a search of more than ``MAX_STEPS`` steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import PlannerLimitError
from .boxes import GridIndex
from .segment import hits_box
from .shapes import PLAN_EPS_M
from .shortest import LegSolution, _flight_order

__all__ = ["BruteForcePlanner", "MAX_BOXES", "MAX_CANDIDATES", "MAX_STEPS"]

BoxTuple = tuple[float, float, float, float]
MAX_BOXES = 200
MAX_CANDIDATES = 24
MAX_STEPS = 2_000_000


class BruteForcePlanner:
    """Exhaustive corner-sequence search over non-overlapping boxes.

    Args:
        boxes: (xmin, ymin, xmax, ymax) per box, metres, in tie-breaking order.
        grid: a :class:`GridIndex` over exactly these boxes.
    """

    def __init__(self, boxes: Sequence[BoxTuple], grid: GridIndex) -> None:
        if len(boxes) > MAX_BOXES:
            raise PlannerLimitError(
                f"bruteforce searches at most {MAX_BOXES} boxes and this scenario has {len(boxes)}; "
                "use --planner quicknav or shortest for inputs this large"
            )
        self._boxes = boxes
        self._grid = grid

    def _clear(self, ax: float, ay: float, bx: float, by: float) -> bool:
        boxes = self._boxes
        return not any(hits_box(ax, ay, bx, by, boxes[i]) for i in self._grid.query_segment(ax, ay, bx, by))

    def _inside_any(self, x: float, y: float) -> bool:
        e = PLAN_EPS_M
        for i in self._grid.query_point(x, y):
            b = self._boxes[i]
            if b[0] + e < x < b[2] - e and b[1] + e < y < b[3] - e:
                return True
        return False

    def plan(
        self, sx: float, sy: float, gx: float, gy: float, candidate_boxes: Sequence[int]
    ) -> LegSolution | None:
        """The shortest safe corner sequence from s to g, or None if none exists.

        Args:
            candidate_boxes: indices of the boxes whose corners may be used.

        Raises:
            PlannerLimitError: too many candidates or too long a search.
        """
        if self._clear(sx, sy, gx, gy):
            return LegSolution([(sx, sy), (gx, gy)], [], [])
        cands: list[tuple[float, float, int, int]] = []
        for b in sorted(set(candidate_boxes)):
            xmin, ymin, xmax, ymax = self._boxes[b]
            for k, (x, y) in ((1, (xmin, ymax)), (2, (xmax, ymax)), (3, (xmin, ymin)), (4, (xmax, ymin))):
                if not self._inside_any(x, y):
                    cands.append((x, y, b, k))
        if len(cands) > MAX_CANDIDATES:
            raise PlannerLimitError(
                f"bruteforce: a leg from ({sx:.1f}, {sy:.1f}) to ({gx:.1f}, {gy:.1f}) has {len(cands)} "
                f"candidate corners, more than the {MAX_CANDIDATES} it searches exhaustively; use "
                "--planner quicknav or shortest"
            )
        n = len(cands)
        clear_cache: dict[tuple[int, int], bool] = {}
        xs = [c[0] for c in cands] + [sx, gx]
        ys = [c[1] for c in cands] + [sy, gy]
        start, goal = n, n + 1

        def clear(i: int, j: int) -> bool:
            key = (i, j) if i < j else (j, i)
            got = clear_cache.get(key)
            if got is None:
                got = self._clear(xs[i], ys[i], xs[j], ys[j])
                clear_cache[key] = got
            return got

        to_goal = [math.hypot(gx - xs[i], gy - ys[i]) for i in range(n + 2)]
        best_len = math.inf
        best_seq: list[int] = []
        used = [False] * n
        seq: list[int] = []
        steps = 0

        def search(cur: int, length: float) -> None:
            nonlocal best_len, best_seq, steps
            steps += 1
            if steps > MAX_STEPS:
                raise PlannerLimitError(
                    f"bruteforce: the search for the leg to ({gx:.1f}, {gy:.1f}) exceeded {MAX_STEPS} steps; "
                    "use --planner quicknav or shortest"
                )
            if clear(cur, goal):
                total = length + to_goal[cur]
                if total < best_len:
                    best_len = total
                    best_seq = list(seq)
                return  # any detour from here is longer (triangle inequality)
            for c in range(n):
                if used[c]:
                    continue
                step = math.hypot(xs[c] - xs[cur], ys[c] - ys[cur])
                if step == 0.0 or length + step + to_goal[c] >= best_len:
                    continue
                if not clear(cur, c):
                    continue
                used[c] = True
                seq.append(c)
                search(c, length + step)
                seq.pop()
                used[c] = False

        search(start, 0.0)
        if not best_seq and best_len == math.inf:
            return None
        points = [(sx, sy)] + [(xs[c], ys[c]) for c in best_seq] + [(gx, gy)]
        corners = [(cands[c][2], cands[c][3]) for c in best_seq]
        detected = _flight_order(set(candidate_boxes), self._boxes, sx, sy, gx, gy)
        return LegSolution(points, corners, detected)
