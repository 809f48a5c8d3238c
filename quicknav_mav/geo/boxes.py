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
from collections.abc import Sequence
from dataclasses import dataclass

from .shapes import EPS_M, Box

__all__ = ["GridIndex", "PlannedBox", "merge_overlapping"]

BoxTuple = tuple[float, float, float, float]
_OFF = 1 << 31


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

    Args:
        boxes: each with a single obstacle or already merged; ``order`` is the input index.

    Returns:
        The boxes in order of their first obstacle; ``obstacle_ids`` of a merged box lists
        every covered id in input order. Unmerged boxes are returned as given.
    """
    rects, groups = merge_rects([b.box.as_tuple() for b in boxes])
    out: list[PlannedBox] = []
    for rect, group in zip(rects, groups, strict=True):
        if len(group) == 1:
            out.append(boxes[group[0]])
            continue
        pairs = sorted((boxes[i].order, k, oid) for i in group for k, oid in enumerate(boxes[i].obstacle_ids))
        out.append(
            PlannedBox(
                box=Box(*rect),
                obstacle_ids=tuple(oid for _, _, oid in pairs),
                order=min(boxes[i].order for i in group),
            )
        )
    out.sort(key=lambda b: b.order)
    return tuple(out)


def merge_rects(rects_in: Sequence[BoxTuple]) -> tuple[list[BoxTuple], list[tuple[int, ...]]]:
    """Merge overlapping rectangles until no two overlap; plain tuples in, plain tuples out.

    Each round finds every overlapping pair with one sweep over xmin (O(n log n + pairs)) and
    joins connected groups with union-find; a round that merges nothing ends it (a merged box
    is bigger and may overlap boxes its members did not). Boxes with no interior (zero width or
    height) are kept as they are and never merged.

    Returns:
        (rectangles, members): ``members[k]`` are the input indices (ascending) that
        rectangle k covers; the output is ordered by its first member.
    """
    rects = list(rects_in)
    members: list[tuple[int, ...]] = [(i,) for i in range(len(rects))]
    # Sweep over xmin within horizontal strips about two box heights tall (each box in every
    # strip it spans): the active list stays short however wide the area is.
    heights = sorted(r[3] - r[1] for r in rects) or [1.0]
    inv = 1.0 / max(2.0 * heights[len(heights) // 2], 1e-6)
    # After the first round only the new (merged) boxes can overlap anything: pairs of
    # unchanged boxes were tested already. ``dirty`` marks the new ones (None: all).
    dirty: list[bool] | None = None
    while True:
        n = len(rects)
        parent = list(range(n))

        def find(i: int, parent: list[int] = parent) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        merged_any = False
        wanted: set[int] | None = None
        if dirty is not None:
            wanted = set()
            for i, r in enumerate(rects):
                if dirty[i]:
                    wanted.update(range(math.floor(r[1] * inv), math.floor(r[3] * inv) + 1))
        strips: dict[int, list[int]] = {}
        for i, r in enumerate(rects):
            if r[2] <= r[0] or r[3] <= r[1]:
                continue
            for k in range(math.floor(r[1] * inv), math.floor(r[3] * inv) + 1):
                if wanted is not None and k not in wanted:
                    continue
                got = strips.get(k)
                if got is None:
                    strips[k] = [i]
                else:
                    got.append(i)
        for strip in strips.values():
            if len(strip) < 2:
                continue
            strip.sort(key=rects.__getitem__)
            active: list[int] = []
            for i in strip:
                xmin, ymin, xmax, ymax = rects[i]
                di = dirty is None or dirty[i]
                still: list[int] = []
                for j in active:
                    rj = rects[j]
                    if rj[2] > xmin:
                        still.append(j)
                        if rj[1] < ymax and ymin < rj[3] and (di or dirty[j]):  # type: ignore[index]
                            ri, rr = find(i), find(j)
                            if ri != rr:
                                parent[ri] = rr
                                merged_any = True
                still.append(i)
                active = still
        if not merged_any:
            break
        groups: dict[int, list[int]] = {}
        for i in range(n):
            groups.setdefault(find(i), []).append(i)
        nrects: list[tuple[float, float, float, float]] = []
        nmembers: list[tuple[int, ...]] = []
        ndirty: list[bool] = []
        for group in groups.values():
            ndirty.append(len(group) > 1)
            if len(group) == 1:
                i = group[0]
                nrects.append(rects[i])
                nmembers.append(members[i])
                continue
            nrects.append(
                (
                    min(rects[i][0] for i in group),
                    min(rects[i][1] for i in group),
                    max(rects[i][2] for i in group),
                    max(rects[i][3] for i in group),
                )
            )
            nmembers.append(tuple(sorted(m for i in group for m in members[i])))
        rects, members, dirty = nrects, nmembers, ndirty
    order = sorted(range(len(rects)), key=lambda k: members[k][0])
    return [rects[k] for k in order], [members[k] for k in order]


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
        # Cells are keyed by one int, (i << 32) + j + 2**31: hashing an int is cheaper than a
        # tuple, and |i|, |j| < 2**31 cells covers any Earth-sized frame.
        cells: dict[int, list[int]] = {}
        for idx, (xmin, ymin, xmax, ymax) in enumerate(self.boxes):
            if xmax - xmin <= 2 * EPS_M or ymax - ymin <= 2 * EPS_M:
                continue
            j0 = math.floor(ymin * inv) + _OFF
            j1 = math.floor(ymax * inv) + _OFF + 1
            for i in range(math.floor(xmin * inv), math.floor(xmax * inv) + 1):
                base = i << 32
                for j in range(j0, j1):
                    got = cells.get(base + j)
                    if got is None:
                        cells[base + j] = [idx]
                    else:
                        got.append(idx)
        self._cells = cells

    def query_point(self, x: float, y: float) -> list[int]:
        """Indices of the boxes registered in the cell of (x, y) and, on a cell edge, its
        neighbours: every box whose closed area contains the point is among them."""
        inv = self._inv
        i0 = math.floor((x - EPS_M) * inv)
        i1 = math.floor((x + EPS_M) * inv)
        j0 = math.floor((y - EPS_M) * inv) + _OFF
        j1 = math.floor((y + EPS_M) * inv) + _OFF
        cells = self._cells
        if i0 == i1 and j0 == j1:
            return list(cells.get((i0 << 32) + j0, ()))
        found: set[int] = set()
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                found.update(cells.get((i << 32) + j, ()))
        return list(found)

    def query_box(self, xmin: float, ymin: float, xmax: float, ymax: float) -> set[int]:
        """Indices of every box registered in a cell that the closed box meets (a superset)."""
        inv = self._inv
        cells = self._cells
        found: set[int] = set()
        j0 = math.floor((ymin - EPS_M) * inv) + _OFF
        j1 = math.floor((ymax + EPS_M) * inv) + _OFF + 1
        for i in range(math.floor((xmin - EPS_M) * inv), math.floor((xmax + EPS_M) * inv) + 1):
            base = i << 32
            for j in range(j0, j1):
                got = cells.get(base + j)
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
        floor = math.floor
        found: set[int] = set()
        if ax > bx:
            ax, ay, bx, by = bx, by, ax, ay
        dx = bx - ax
        i0 = floor((ax - pad) * inv)
        i1 = floor((bx + pad) * inv)
        if i0 == i1 or dx == 0.0:
            y0, y1 = (ay, by) if ay <= by else (by, ay)
            j0 = floor((y0 - pad) * inv) + _OFF
            j1 = floor((y1 + pad) * inv) + _OFF + 1
            for i in range(i0, i1 + 1):
                base = i << 32
                for j in range(j0, j1):
                    got = cells.get(base + j)
                    if got:
                        found.update(got)
            return found
        slope = (by - ay) / dx
        for i in range(i0, i1 + 1):
            # The part of the segment whose x lies within pad of this column (never empty: the
            # column range starts and ends within pad of the segment's ends).
            cx0 = i * cs - pad
            if cx0 < ax:
                cx0 = ax
            cx1 = (i + 1) * cs + pad
            if cx1 > bx:
                cx1 = bx
            ya = ay + slope * (cx0 - ax)
            yb = ay + slope * (cx1 - ax)
            if ya > yb:
                ya, yb = yb, ya
            base = i << 32
            for j in range(floor((ya - pad) * inv) + _OFF, floor((yb + pad) * inv) + _OFF + 1):
                got = cells.get(base + j)
                if got:
                    found.update(got)
        return found
