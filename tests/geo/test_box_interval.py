"""``box_interval`` agrees with ``hits_box`` and returns the part of the segment inside the box."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.geo.segment import box_interval, hits_box

coord = st.floats(-50.0, 50.0, allow_nan=False)


@given(coord, coord, coord, coord, coord, coord, st.floats(0.0, 30.0), st.floats(0.0, 30.0))
def test_the_interval_is_where_the_segment_is_inside(ax, ay, bx, by, x0, y0, w, h) -> None:  # type: ignore[no-untyped-def]
    box = (x0, y0, x0 + w, y0 + h)
    interval = box_interval(ax, ay, bx, by, box, 0.0)
    assert (interval is not None) == hits_box(ax, ay, bx, by, box, 0.0)
    if interval is not None:
        t0, t1 = interval
        assert 0.0 <= t0 < t1 <= 1.0
        t = (t0 + t1) / 2
        x, y = ax + t * (bx - ax), ay + t * (by - ay)
        assert box[0] < x < box[2] and box[1] < y < box[3]


def test_a_point_inside_is_inside_over_the_whole_segment() -> None:
    assert box_interval(5.0, 5.0, 5.0, 5.0, (0.0, 0.0, 10.0, 10.0), 0.0) == (0.0, 1.0)
    assert box_interval(5.0, 15.0, 5.0, 15.0, (0.0, 0.0, 10.0, 10.0), 0.0) is None
