"""Hypothesis strategies for planner scenarios (local metres)."""

from __future__ import annotations

from hypothesis import strategies as st

from quicknav_mav.geo import Box, Obstacle, Point2

# Coordinates on a 1/16 m lattice: differences are exact in binary floating point, which makes
# translation invariance an exact law, and lattice inputs are rich in touching and collinear
# cases (the hard ones).
coord = st.integers(min_value=-320, max_value=320).map(lambda v: v / 16)
half = st.integers(min_value=4, max_value=48).map(lambda v: v / 16)


@st.composite
def scenarios(
    draw: st.DrawFn, max_obstacles: int = 8, max_waypoints: int = 5
) -> tuple[list[Point2], list[Obstacle]]:
    """Waypoints (2..max) and obstacles, no waypoint inside or on the edge of a box."""
    wps = [Point2(draw(coord), draw(coord)) for _ in range(draw(st.integers(2, max_waypoints)))]
    obs: list[Obstacle] = []
    for i in range(draw(st.integers(0, max_obstacles))):
        if draw(st.booleans()):
            box = Box.around(Point2(draw(coord), draw(coord)), draw(half))
        else:
            x, y = draw(coord), draw(coord)
            box = Box(x, y, x + draw(half) * 2, y + draw(half) * 3)
        if any(
            box.xmin - 1e-3 <= p.x <= box.xmax + 1e-3 and box.ymin - 1e-3 <= p.y <= box.ymax + 1e-3
            for p in wps
        ):
            continue
        obs.append(Obstacle(f"O{i + 1}", box))
    return wps, obs
