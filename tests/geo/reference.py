"""Test-only reference geometry, written independently of ``quicknav_mav.geo``.

* :func:`clip_enters`: segment against open box by Cyrus-Beck/Liang-Barsky clipping in the
  p/q form (the package uses the separating-axis theorem in ``check.py`` and a slab clip of its
  own in ``segment.py``).
* :func:`reference_shortest`: the exact shortest path by brute force: every box corner not
  strictly inside a box is a node, every pair is tested against every box (O(n^3)), then
  Dijkstra. No spatial index, no pruning, no lazy evaluation.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

Box4 = tuple[float, float, float, float]


def clip_enters(ax: float, ay: float, bx: float, by: float, box: Box4, eps: float = 1e-6) -> bool:
    xmin, ymin, xmax, ymax = box[0] + eps, box[1] + eps, box[2] - eps, box[3] - eps
    if xmin >= xmax or ymin >= ymax:
        return False
    t0, t1 = 0.0, 1.0
    dx, dy = bx - ax, by - ay
    for p, q in ((-dx, ax - xmin), (dx, xmax - ax), (-dy, ay - ymin), (dy, ymax - ay)):
        if p == 0:
            if q <= 0:
                return False
        else:
            r = q / p
            if p < 0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
    return t0 < t1


def path_enters_any(path: Sequence[tuple[float, float]], boxes: Sequence[Box4], eps: float = 1e-6) -> bool:
    return any(clip_enters(*path[i], *path[i + 1], box, eps) for i in range(len(path) - 1) for box in boxes)


def reference_shortest(start: tuple[float, float], goal: tuple[float, float], boxes: Sequence[Box4]) -> float:
    """Length of the exact shortest start-goal path avoiding the open interiors (inf if none)."""
    nodes = [start, goal]
    for b in boxes:
        for c in ((b[0], b[3]), (b[2], b[3]), (b[0], b[1]), (b[2], b[1])):
            if not any(o[0] < c[0] < o[2] and o[1] < c[1] < o[3] for o in boxes):
                nodes.append(c)
    n = len(nodes)
    dist = [math.inf] * n
    dist[0] = 0.0
    done = [False] * n
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v in range(n):
            if done[v] or any(clip_enters(*nodes[u], *nodes[v], b, 1e-7) for b in boxes):
                continue
            nd = d + math.dist(nodes[u], nodes[v])
            if nd < dist[v]:
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return dist[1]
