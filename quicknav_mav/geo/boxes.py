"""The boxes a planner plans around: merging of overlapping boxes and a uniform-grid index.

Layer: core (geo). Standard library only.

Merging (QuickNav only, the paper's "increasing the square box ratio"): two boxes whose open
interiors overlap are replaced by their bounding box, again and again until no two overlap.
Touching boxes (a shared edge or corner) are not merged. The result remembers which input
obstacles each box covers.

The grid index registers every box in each square cell it overlaps. A segment query walks the
columns the segment spans and, per column, only the rows the segment (plus a pad) can reach,
so a query costs O(cells crossed + boxes found), not O(all boxes).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from .shapes import EPS_M, Box

__all__ = ["GridIndex", "PlannedBox", "merge_overlapping"]

BoxTuple = tuple[float, float, float, float]


@dataclass(frozen=True, slots=True)
class PlannedBox:
    """A box a planner plans around, and the obstacles it stands for.

    Attributes:
        box: the box, metres (grown by the clearance, and for QuickNav possibly merged).
        obstacle_ids: the ids of the obstacles it covers, in input order.
        order: the input index of the first obstacle it covers; fixes tie-breaking.
    """

    box: Box
    obstacle_ids: tuple[str, ...]
    order: int

    @property
    def merged(self) -> bool:
        """True when this box stands for more than one obstacle."""
        return len(self.obstacle_ids) > 1


def merge_overlapping(boxes: Sequence[PlannedBox]) -> tuple[PlannedBox, ...]:
    """Merge boxes whose interiors overlap into their bounding box, until no two overlap.

    Each round finds every overlapping pair with a sweep over xmin (O(n log n + pairs)) and
    joins connected groups with union-find; a round that merges nothing ends it. Boxes with no
    interior (zero width or height) are kept as they are and never merged.

    Returns:
        The boxes in order of their first obstacle; ``obstacle_ids`` of a merged box lists
        every covered id in input order.
    """
    current = list(boxes)
    while True:
        parent = list(range(len(current)))

        def find(i: int, parent: list[int] = parent) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        by_x = sorted(range(len(current)), key=lambda i: current[i].box.xmin)
        active: list[int] = []
        merged_any = False
        for i in by_x:
            bi = current[i].box
            if bi.xmax <= bi.xmin or bi.ymax <= bi.ymin:
                continue
            active = [j for j in active if current[j].box.xmax > bi.xmin]
            for j in active:
                bj = current[j].box
                if bj.ymin < bi.ymax and bi.ymin < bj.ymax and bj.xmin < bi.xmax:
                    ri, rj = find(i), find(j)
                    if ri != rj:
                        parent[ri] = rj
                        merged_any = True
            active.append(i)
        if not merged_any:
            return tuple(sorted(current, key=lambda b: b.order))
        groups: dict[int, list[PlannedBox]] = {}
        for i, pb in enumerate(current):
            groups.setdefault(find(i), []).append(pb)
        nxt: list[PlannedBox] = []
        for members in groups.values():
            if len(members) == 1:
                nxt.append(members[0])
                continue
            box = members[0].box
            for m in members[1:]:
                box = box.union(m.box)
            pairs = sorted((o, oid) for m in members for o, oid in _ids_with_order(m))
            ids = tuple(oid for _, oid in pairs)
            nxt.append(PlannedBox(box=box, obstacle_ids=ids, order=min(m.order for m in members)))
        current = nxt


def _ids_with_order(pb: PlannedBox) -> Iterable[tuple[int, str]]:
    # Ids of a merged box are already in input order; keep their relative order stable.
    return ((pb.order, oid) for oid in pb.obstacle_ids)


class GridIndex:
    """Uniform-grid spatial index over boxes (metres); queries return box indices.

    Args:
        boxes: (xmin, ymin, xmax, ymax) per box; boxes without interior are not indexed.
        cell_m: the cell size in metres; by default twice the median box size (at least 1 m).
    """

    def __init__(self, boxes: Sequence[BoxTuple], cell_m: float | None = None) -> None:
        self.boxes = list(boxes)
        if cell_m is None:
            sizes = sorted(max(b[2] - b[0], b[3] - b[1]) for b in self.boxes) or [1.0]
            cell_m = max(2.0 * sizes[len(sizes) // 2], 1.0)
        self.cell_m = cell_m
        inv = 1.0 / cell_m
        self._inv = inv
        cells: dict[tuple[int, int], list[int]] = {}
        for idx, (xmin, ymin, xmax, ymax) in enumerate(self.boxes):
            if xmax - xmin <= 2 * EPS_M or ymax - ymin <= 2 * EPS_M:
                continue
            for i in range(math.floor(xmin * inv), math.floor(xmax * inv) + 1):
                for j in range(math.floor(ymin * inv), math.floor(ymax * inv) + 1):
                    cells.setdefault((i, j), []).append(idx)
        self._cells = cells

    def query_point(self, x: float, y: float) -> list[int]:
        """Indices of the boxes registered in the cell of (x, y) and, on a cell edge, its
        neighbours: every box whose closed area contains the point is among them."""
        inv = self._inv
        i0 = math.floor((x - EPS_M) * inv)
        i1 = math.floor((x + EPS_M) * inv)
        j0 = math.floor((y - EPS_M) * inv)
        j1 = math.floor((y + EPS_M) * inv)
        cells = self._cells
        if i0 == i1 and j0 == j1:
            return list(cells.get((i0, j0), ()))
        found: set[int] = set()
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                found.update(cells.get((i, j), ()))
        return list(found)

    def query_box(self, xmin: float, ymin: float, xmax: float, ymax: float) -> set[int]:
        """Indices of every box registered in a cell that the closed box meets (a superset)."""
        inv = self._inv
        cells = self._cells
        found: set[int] = set()
        for i in range(math.floor((xmin - EPS_M) * inv), math.floor((xmax + EPS_M) * inv) + 1):
            for j in range(math.floor((ymin - EPS_M) * inv), math.floor((ymax + EPS_M) * inv) + 1):
                got = cells.get((i, j))
                if got:
                    found.update(got)
        return found

    def query_segment(self, ax: float, ay: float, bx: float, by: float, pad: float = EPS_M) -> set[int]:
        """Indices of every box that may come within ``pad`` metres (per axis) of segment a-b.

        The result is a superset: callers run the exact test on it.
        """
        inv = self._inv
        cs = self.cell_m
        cells = self._cells
        found: set[int] = set()
        if ax > bx:
            ax, ay, bx, by = bx, by, ax, ay
        xlo = ax - pad
        xhi = bx + pad
        dx = bx - ax
        slope = (by - ay) / dx if dx > 0.0 else None
        for i in range(math.floor(xlo * inv), math.floor(xhi * inv) + 1):
            # The part of the segment whose x lies within pad of this column (never empty: the
            # column range starts and ends within pad of the segment's ends).
            cx0 = max(i * cs - pad, ax)
            cx1 = min((i + 1) * cs + pad, bx)
            if slope is None:
                y0, y1 = (ay, by) if ay <= by else (by, ay)
            else:
                ya = ay + slope * (cx0 - ax)
                yb = ay + slope * (cx1 - ax)
                y0, y1 = (ya, yb) if ya <= yb else (yb, ya)
            for j in range(math.floor((y0 - pad) * inv), math.floor((y1 + pad) * inv) + 1):
                got = cells.get((i, j))
                if got:
                    found.update(got)
        return found
