"""Shapes, the independent path check, merging and the grid index."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.geo import EPS_M, Box, PathChecker, Point2, first_violation, segment_enters_box
from quicknav_mav.geo.boxes import GridIndex, PlannedBox, merge_overlapping

from .reference import clip_enters

UNIT = (0.0, 0.0, 2.0, 2.0)
coords = st.floats(min_value=-5, max_value=7, allow_nan=False)


def test_box_corners_follow_the_paper_numbering() -> None:
    box = Box.around(Point2(5, 3), 1)
    assert box.corners() == (Point2(4, 4), Point2(6, 4), Point2(4, 2), Point2(6, 2))  # NW NE SW SE


def test_box_and_point_reject_bad_numbers() -> None:
    with pytest.raises(ValueError):
        Point2(float("nan"), 0)
    with pytest.raises(ValueError):
        Box(1, 0, 0, 1)
    with pytest.raises(ValueError):
        Box.around(Point2(0, 0), -1)


@pytest.mark.parametrize(
    ("segment", "enters"),
    [
        ((-1, 0, 3, 0), False),  # along the bottom edge
        ((0, -1, 0, 3), False),  # along the left edge
        ((-1, 3, 3, -1), True),  # the anti-diagonal x + y = 2 cuts the interior
        ((-1, 1, 3, 1), True),  # straight through the middle
        ((2, 2, 3, 3), False),  # from a corner outwards
        ((2, 2, 1, 1), True),  # from a corner inwards
        ((-1, 1, 0, 1), False),  # stops on the edge
        ((1, 1, 1, 1), True),  # a point inside
        ((-1, 2 + 0.5 * EPS_M, 3, 2 + 0.5 * EPS_M), False),
        ((-1, 2 - 0.5 * EPS_M, 3, 2 - 0.5 * EPS_M), False),  # grazing by less than EPS_M
        ((-1, 2 - 3 * EPS_M, 3, 2 - 3 * EPS_M), True),
    ],
)
def test_segment_against_open_box(segment: tuple[float, float, float, float], enters: bool) -> None:
    assert segment_enters_box(*segment, UNIT) is enters


def test_touching_a_corner_tangentially_is_allowed() -> None:
    assert not segment_enters_box(0, 4, 4, 0, UNIT)  # x + y = 4 touches (2, 2) only


@settings(max_examples=300, deadline=None)
@given(coords, coords, coords, coords)
def test_check_agrees_with_independent_clipping_and_ignores_direction(
    ax: float, ay: float, bx: float, by: float
) -> None:
    box = (0.0, 0.0, 2.0, 1.5)
    got = segment_enters_box(ax, ay, bx, by, box)
    assert got == segment_enters_box(bx, by, ax, ay, box)
    # Away from the tolerance band both tests must agree exactly.
    if clip_enters(ax, ay, bx, by, box, 2 * EPS_M) or not clip_enters(ax, ay, bx, by, box, 0.5 * EPS_M):
        assert got == clip_enters(ax, ay, bx, by, box, EPS_M)


def test_path_checker_matches_the_plain_double_loop() -> None:
    rng = random.Random(4)
    boxes = [
        (x, y, x + rng.uniform(0.1, 4), y + rng.uniform(0.1, 4))
        for x, y in ((rng.uniform(0, 50), rng.uniform(0, 50)) for _ in range(80))
    ]
    checker = PathChecker(boxes)
    for _ in range(400):
        path = [(rng.uniform(-5, 55), rng.uniform(-5, 55)) for _ in range(rng.randint(2, 4))]
        slow = first_violation(path, boxes)
        fast = checker.first_violation(path)
        assert (slow is None) == (fast is None)
        if fast is not None:
            assert segment_enters_box(*path[fast[0]], *path[fast[0] + 1], boxes[fast[1]])


def _pb(box: Box, i: int) -> PlannedBox:
    return PlannedBox(box=box, obstacle_ids=(f"O{i + 1}",), order=i)


def test_merging_repeats_until_no_two_overlap_and_names_the_members() -> None:
    # O1 and O2 overlap; their union then overlaps O3, which overlaps neither alone. O4 only
    # touches the result and stays separate.
    boxes = [Box(0, 0, 2, 2), Box(1, 1, 3, 3), Box(2.5, -1, 4, 0.5), Box(4, 0, 5, 1)]
    merged = merge_overlapping([_pb(b, i) for i, b in enumerate(boxes)])
    assert [m.obstacle_ids for m in merged] == [("O1", "O2", "O3"), ("O4",)]
    assert merged[0].box == Box(0, -1, 4, 3)
    assert all(not a.box.overlaps(b.box) for a in merged for b in merged if a is not b)


def test_merging_random_sets_leaves_no_overlap_and_covers_every_input() -> None:
    rng = random.Random(9)
    for _ in range(50):
        boxes = [
            Box.around(Point2(rng.uniform(0, 30), rng.uniform(0, 30)), rng.uniform(0.5, 3)) for _ in range(40)
        ]
        merged = merge_overlapping([_pb(b, i) for i, b in enumerate(boxes)])
        assert sorted(oid for m in merged for oid in m.obstacle_ids) == sorted(f"O{i + 1}" for i in range(40))
        for a in merged:
            assert all(not a.box.overlaps(b.box) for b in merged if b is not a)
            for oid in a.obstacle_ids:
                inner = boxes[int(oid[1:]) - 1]
                assert a.box.xmin <= inner.xmin and inner.xmax <= a.box.xmax
                assert a.box.ymin <= inner.ymin and inner.ymax <= a.box.ymax


def test_grid_segment_query_finds_every_box_the_segment_enters() -> None:
    rng = random.Random(2)
    boxes = [
        (x, y, x + rng.uniform(0.2, 6), y + rng.uniform(0.2, 6))
        for x, y in ((rng.uniform(-50, 50), rng.uniform(-50, 50)) for _ in range(300))
    ]
    grid = GridIndex(boxes, cell_m=3.0)
    for _ in range(500):
        ax, ay, bx, by = (rng.uniform(-60, 60) for _ in range(4))
        if rng.random() < 0.2:
            bx = ax  # vertical segments too
        want = {i for i, b in enumerate(boxes) if clip_enters(ax, ay, bx, by, b, 0.0)}
        assert want <= grid.query_segment(ax, ay, bx, by)
        pad = rng.uniform(0, 5)
        near = {
            i
            for i, b in enumerate(boxes)
            if clip_enters(ax, ay, bx, by, (b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad), 0.0)
        }
        assert near <= grid.query_segment(ax, ay, bx, by, pad=pad)


def _crosses_half_diagonal(
    ax: float, ay: float, bx: float, by: float, box: tuple[float, float, float, float], k: int
) -> bool:
    """Lemma 1 by the book: does segment a-b meet the half-diagonal from the centre to ap_k,
    anywhere but at ap_k? (Parametric intersection, exact rational arithmetic.)"""
    from fractions import Fraction as F

    xmin, ymin, xmax, ymax = (F(v) for v in box)
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    kx, ky = {1: (xmin, ymax), 2: (xmax, ymax), 3: (xmin, ymin), 4: (xmax, ymin)}[k]
    ax_, ay_, bx_, by_ = F(ax), F(ay), F(bx), F(by)
    dx, dy, ex, ey = bx_ - ax_, by_ - ay_, kx - cx, ky - cy
    den = dx * ey - dy * ex
    wx, wy = cx - ax_, cy - ay_
    if den != 0:
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
        return 0 <= t <= 1 and 0 <= u < 1
    if wx * dy - wy * dx != 0:
        return False  # parallel, apart
    n2 = dx * dx + dy * dy
    tc = (wx * dx + wy * dy) / n2
    tk = ((kx - ax_) * dx + (ky - ay_) * dy) / n2
    return min(tc, tk) <= 1 and max(tc, tk) >= 0


lattice = st.integers(min_value=-8, max_value=8).map(lambda v: v / 2)


@settings(max_examples=300, deadline=None)
@given(lattice, lattice, lattice, lattice)
def test_lemma_1_half_diagonals_match_the_definition_and_detect_every_entry(
    ax: float, ay: float, bx: float, by: float
) -> None:
    from quicknav_mav.geo.segment import intercepted_half_diagonals

    box = (-1.0, -1.5, 2.0, 1.0)
    inside = lambda x, y: box[0] < x < box[2] and box[1] < y < box[3]  # noqa: E731
    if inside(ax, ay) or inside(bx, by) or (ax, ay) == (bx, by):
        return  # QuickNav's legs start and end outside every box, and have a length
    enters = clip_enters(ax, ay, bx, by, box, 0.0)
    by_definition = [k for k in (1, 2, 3, 4) if _crosses_half_diagonal(ax, ay, bx, by, box, k)]
    # Entering the interior is the same as intercepting some f_k away from ap_k ...
    assert enters == bool(by_definition)
    # ... and the planner's five-cross-product test finds exactly those f_k.
    if enters:
        assert intercepted_half_diagonals(ax, ay, bx, by, box) == by_definition
