"""Why the planner does not use numpy: one segment against n boxes, plain Python vs numpy.

The planners' grid index hands each segment test a handful of nearby boxes. At that size a
Python loop over ``geo.segment.hits_box`` beats a vectorised numpy slab test, whose per-call
overhead dominates; numpy only wins on sets the index never produces.

Run: ``python -m benchmarks --only segment``.
"""

from __future__ import annotations

import random
import timeit

from quicknav_mav.geo.segment import hits_box


def main(argv: list[str] | None = None) -> int:
    try:
        import numpy as np
    except ImportError:  # numpy comes with matplotlib; without it there is nothing to compare
        print("numpy is not installed; nothing to compare")
        return 0
    rng = random.Random(1)
    print("| boxes | Python loop µs | numpy µs |")
    print("|---|---|---|")
    for n in (4, 8, 16, 32, 64, 1000):
        boxes = []
        for _ in range(n):
            x, y = rng.uniform(0, 100), rng.uniform(0, 100)
            boxes.append((x, y, x + 2.0, y + 2.0))
        arr = np.array(boxes)

        def python_loop(boxes: list[tuple[float, float, float, float]] = boxes) -> list[int]:
            return [i for i, b in enumerate(boxes) if hits_box(0.0, 0.0, 100.0, 100.0, b)]

        def vectorised(arr: np.ndarray = arr) -> np.ndarray:  # type: ignore[type-arg]
            tx0, tx1 = arr[:, 0] / 100.0, arr[:, 2] / 100.0
            ty0, ty1 = arr[:, 1] / 100.0, arr[:, 3] / 100.0
            t_in = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
            t_out = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
            return np.nonzero((t_in < t_out) & (t_out > 0.0) & (t_in < 1.0))[0]

        reps = 3000
        py_us = min(timeit.repeat(python_loop, number=reps, repeat=5)) / reps * 1e6
        np_us = min(timeit.repeat(vectorised, number=reps, repeat=5)) / reps * 1e6
        print(f"| {n} | {py_us:.1f} | {np_us:.1f} |")
    return 0
