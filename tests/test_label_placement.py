"""The greedy label placement shared by the HTML map and the plot: whatever it places lies
inside the bounds and overlaps nothing placed or marked before it (property-tested)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.html_map import Taken, first_free

Box = tuple[float, float, float, float]
coordinate = st.floats(0, 400, allow_nan=False)
size = st.floats(1, 60, allow_nan=False)


def _box(x: float, y: float, w: float, h: float) -> Box:
    return (x, y, x + w, y + h)


def _overlap(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.tuples(coordinate, coordinate, size, size), max_size=20),
    st.lists(st.lists(st.tuples(coordinate, coordinate, size, size), min_size=1, max_size=4), max_size=60),
)
def test_placed_labels_never_overlap_and_stay_inside(marks: list, labels: list) -> None:
    bounds = (0.0, 0.0, 420.0, 420.0)
    taken = Taken()
    fixed = [_box(*m) for m in marks]
    for box in fixed:
        taken.add(box)
    placed: list[Box] = []
    for candidates in labels:
        boxes = [_box(*c) for c in candidates]
        chosen = first_free(boxes, taken, bounds)
        if chosen is None:
            # Left out only when every candidate is outside or covers something.
            for box in boxes:
                inside = box[0] >= 0 and box[1] >= 0 and box[2] <= 420 and box[3] <= 420
                assert not inside or any(_overlap(box, other) for other in fixed + placed)
            continue
        assert chosen in boxes and chosen[2] <= 420 and chosen[3] <= 420 and chosen[0] >= 0
        assert not any(_overlap(chosen, other) for other in fixed + placed)
        # The first free candidate is the one taken (earlier places are preferred).
        for box in boxes[: boxes.index(chosen)]:
            inside = box[0] >= 0 and box[1] >= 0 and box[2] <= 420 and box[3] <= 420
            assert not inside or any(_overlap(box, other) for other in fixed + placed)
        placed.append(chosen)
