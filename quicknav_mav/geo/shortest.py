"""The exact Euclidean shortest leg around a set of boxes (the ``shortest`` planner).

Layer: core (geo). Standard library only.

A shortest path among polygonal obstacles bends only at obstacle corners, so the answer is a
shortest path in the visibility graph of the box corners plus the two leg ends. Building that
graph for every obstacle would cost O(n^2) edges and O(n^3) tests per leg; instead:

1. **Local obstacle set, grown until it is exact.** Start with the boxes the straight leg
   enters and the boxes touching them. Solve exactly *as if only those boxes existed*. Then
   check the path against every box (through the grid index). Removing obstacles can only make
   the shortest path shorter, so a path optimal for a subset that is also clear of every box is
   optimal for all of them. If it hits a box outside the set, add that box (and its touching
   neighbours) and solve again. The set only grows, so this terminates.
2. **Lazy A*** on the implicit visibility graph of that set, with the straight-line distance to
   the goal as the (consistent) heuristic. Edges are pushed without a visibility test and
   tested only when popped: most edges are never looked at.
3. **Taut-string pruning.** On a shortest path a bend at a corner c of box B wraps B: the lines
   into and out of c both touch B only at c (tangent), and the path turns towards B. A corner
   that also lies on another box's boundary (touching boxes) may be a pinch point and is not
   pruned. The tests compare the result with an independent all-pairs solver.

A corner inside the interior of a box of the local set is not a node. Touching edges and corners are allowed
(tolerance in ``shapes.py``).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

from ..errors import NoPathError
from .boxes import GridIndex
from .segment import hits_box
from .shapes import EPS_M, PLAN_EPS_M

__all__ = ["ShortestPlanner", "LegSolution"]

BoxTuple = tuple[float, float, float, float]
# corner k -> (sx, sy): the corner's outward direction (ap1 NW, ap2 NE, ap3 SW, ap4 SE)
CORNER_SIGNS = {1: (-1, 1), 2: (1, 1), 3: (-1, -1), 4: (1, -1)}
_PRUNE_TOL = 1e-9  # relative slack: pruning must never drop an edge that is tangent up to rounding


class LegSolution:
    """What a leg planner returns: points, and for each inner point the (box, corner) it is."""

    __slots__ = ("corners", "detected", "points")

    def __init__(
        self, points: list[tuple[float, float]], corners: list[tuple[int, int]], detected: list[int]
    ) -> None:
        self.points = points
        self.corners = corners
        self.detected = detected


class ShortestPlanner:
    """Exact shortest legs among ``boxes`` (indices into it identify boxes in results).

    Args:
        boxes: (xmin, ymin, xmax, ymax) per box, metres; they may overlap.
        grid: a :class:`GridIndex` over exactly these boxes.
    """

    def __init__(self, boxes: Sequence[BoxTuple], grid: GridIndex) -> None:
        self._boxes = boxes
        self._grid = grid
        self._corner_cache: dict[int, list[tuple[float, float, int, int, int, bool, tuple[int, ...]]]] = {}

    # -- queries on every box -------------------------------------------------------------

    def blocking(self, ax: float, ay: float, bx: float, by: float) -> list[int]:
        """Indices of the boxes whose interior the segment a-b enters, in index order."""
        boxes = self._boxes
        return sorted(
            i for i in self._grid.query_segment(ax, ay, bx, by) if hits_box(ax, ay, bx, by, boxes[i])
        )

    def _corners(self, b: int) -> list[tuple[float, float, int, int, int, bool, tuple[int, ...]]]:
        """Corners of box b: (x, y, k, sx, sy, prunable, boxes whose interior holds it); cached.

        Whether a corner is usable depends on the local set: one inside a box of the set is not
        a node, but one inside a box outside the set is (the subset problem must be solved
        exactly for the growing-set argument to hold; the final check catches the rest).
        """
        got = self._corner_cache.get(b)
        if got is not None:
            return got
        xmin, ymin, xmax, ymax = self._boxes[b]
        out: list[tuple[float, float, int, int, int, bool, tuple[int, ...]]] = []
        if xmax - xmin > 2 * EPS_M and ymax - ymin > 2 * EPS_M:
            for k, (x, y) in ((1, (xmin, ymax)), (2, (xmax, ymax)), (3, (xmin, ymin)), (4, (xmax, ymin))):
                inside: list[int] = []
                touching = False
                for o in self._grid.query_point(x, y):
                    if o == b:
                        continue
                    ob = self._boxes[o]
                    if (
                        ob[0] + PLAN_EPS_M < x < ob[2] - PLAN_EPS_M
                        and ob[1] + PLAN_EPS_M < y < ob[3] - PLAN_EPS_M
                    ):
                        inside.append(o)
                    elif ob[0] - EPS_M <= x <= ob[2] + EPS_M and ob[1] - EPS_M <= y <= ob[3] + EPS_M:
                        touching = True
                sx, sy = CORNER_SIGNS[k]
                out.append((x, y, k, sx, sy, not touching, tuple(inside)))
        self._corner_cache[b] = out
        return out

    def _touching(self, b: int) -> list[int]:
        """Boxes whose closed area meets box b's (b included)."""
        xmin, ymin, xmax, ymax = self._boxes[b]
        out = [b]
        for o in self._grid.query_box(xmin, ymin, xmax, ymax):
            ob = self._boxes[o]
            if (
                o != b
                and ob[0] <= xmax + EPS_M
                and ob[2] >= xmin - EPS_M
                and ob[1] <= ymax + EPS_M
                and ob[3] >= ymin - EPS_M
            ):
                out.append(o)
        return out

    # -- planning ---------------------------------------------------------------------------

    def plan(self, sx: float, sy: float, gx: float, gy: float, seed: Sequence[int] = ()) -> LegSolution:
        """The shortest path from s to g that enters no box.

        Args:
            sx, sy, gx, gy: leg ends, metres; neither inside a box.
            seed: boxes to include in the local set from the start (a hint; never needed).

        Raises:
            NoPathError: the boxes enclose s or g.
        """
        first = self.blocking(sx, sy, gx, gy)
        if not first and not seed:
            return LegSolution([(sx, sy), (gx, gy)], [], [])
        local: set[int] = set()
        for b in list(first) + list(seed):
            local.update(self._touching(b))
        while True:
            order = sorted(local)
            found = self._astar(sx, sy, gx, gy, order)
            if found is None:
                raise NoPathError(
                    f"no safe path from ({sx:.3f}, {sy:.3f}) to ({gx:.3f}, {gy:.3f}): the safe boxes "
                    "around one end leave no way out; move the waypoint or shrink the boxes"
                )
            points, corners = found
            new: set[int] = set()
            for i in range(len(points) - 1):
                ax, ay = points[i]
                bx, by = points[i + 1]
                for o in self._grid.query_segment(ax, ay, bx, by):
                    if o not in local and hits_box(ax, ay, bx, by, self._boxes[o]):
                        new.add(o)
            if not new:
                detected = _flight_order(set(first) | {b for b, _ in corners}, self._boxes, sx, sy, gx, gy)
                return LegSolution(points, corners, detected)
            for b in new:
                local.update(self._touching(b))

    def _astar(
        self, sx: float, sy: float, gx: float, gy: float, local: list[int]
    ) -> tuple[list[tuple[float, float]], list[tuple[int, int]]] | None:
        boxes = self._boxes
        xs = [sx, gx]
        ys = [sy, gy]
        kind: list[tuple[int, int]] = [(-1, 0), (-1, 0)]  # (box, corner k) per node
        sxs = [0, 0]
        sys_ = [0, 0]
        # sx * sy of a prunable corner, 0 where no pruning applies (start, goal, touching corners)
        wss = [0, 0]
        local_set = set(local)
        for b in local:
            for x, y, k, cx, cy, pr, inside in self._corners(b):
                if inside and not local_set.isdisjoint(inside):
                    continue
                xs.append(x)
                ys.append(y)
                kind.append((b, k))
                sxs.append(cx)
                sys_.append(cy)
                wss.append(cx * cy if pr else 0)
        n = len(xs)
        local_boxes = [boxes[b] for b in local]
        closed = [False] * n
        parent = [-1] * n
        open_nodes = list(range(1, n))
        heap: list[tuple[float, float, int, int]] = [(math.hypot(gx - sx, gy - sy), 0.0, 0, -1)]
        hs = [math.hypot(gx - xs[i], gy - ys[i]) for i in range(n)]
        tol = _PRUNE_TOL
        sqrt = math.sqrt
        push = heapq.heappush
        pop = heapq.heappop
        while heap:
            _, gv, v, u = pop(heap)
            if closed[v]:
                continue
            vx = xs[v]
            vy = ys[v]
            if u >= 0:
                ux = xs[u]
                uy = ys[u]
                blocked = False
                x0, x1 = (ux, vx) if ux <= vx else (vx, ux)
                y0, y1 = (uy, vy) if uy <= vy else (vy, uy)
                for box in local_boxes:
                    if box[0] >= x1 or box[2] <= x0 or box[1] >= y1 or box[3] <= y0:
                        continue
                    if hits_box(ux, uy, vx, vy, box):
                        blocked = True
                        break
                if blocked:
                    continue
            closed[v] = True
            parent[v] = u
            if v == 1:
                break
            if v != 0:
                open_nodes.remove(v)
            vss = wss[v] if u >= 0 else 0
            if vss:
                ax = vx - xs[u]
                ay = vy - ys[u]
                side = ay * sxs[v] - ax * sys_[v]  # > 0: the box lies left of the incoming line
                turn_tol2 = tol * tol * (ax * ax + ay * ay) * side * side
            else:
                ax = ay = side = turn_tol2 = 0.0
            for w in open_nodes:
                if closed[w]:
                    continue
                dx = xs[w] - vx
                dy = ys[w] - vy
                nb2 = dx * dx + dy * dy
                if nb2 == 0.0:
                    continue
                along = dx * dy
                slack = tol * nb2
                # Leaving v, or arriving at w, on a line that cuts that corner's box: a bend
                # there could be shortened, so no shortest path uses this edge that way.
                if along * vss > slack or along * wss[w] > slack:
                    continue
                # Turning away from v's box: cutting the corner would be shorter.
                turn = (ax * dy - ay * dx) * side
                if turn < 0.0 and turn * turn > turn_tol2 * nb2:
                    continue
                g2 = gv + sqrt(nb2)
                push(heap, (g2 + hs[w], g2, w, v))
        if not closed[1]:
            return None
        chain = [1]
        while chain[-1] != 0:
            chain.append(parent[chain[-1]])
        chain.reverse()
        points = [(xs[i], ys[i]) for i in chain]
        corners = [kind[i] for i in chain[1:-1]]
        return points, corners


def _flight_order(
    found: set[int], boxes: Sequence[BoxTuple], sx: float, sy: float, gx: float, gy: float
) -> list[int]:
    """Box indices sorted by where their centres lie along the leg s-g (then by index)."""
    dx = gx - sx
    dy = gy - sy
    return sorted(
        found,
        key=lambda b: (
            ((boxes[b][0] + boxes[b][2]) - 2 * sx) * dx + ((boxes[b][1] + boxes[b][3]) - 2 * sy) * dy,
            b,
        ),
    )
