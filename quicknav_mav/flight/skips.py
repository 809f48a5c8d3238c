"""Legs a fixed-wing aircraft skips: so short that it accepts their end as soon as it is on them.

Layer: core (flight). Imports ``geo`` and this package only; no I/O.

ArduPlane moves on to the next waypoint once it is within the acceptance distance
(``Plane::verify_nav_wp``), PX4 within max(NAV_ACC_RAD, NPFG's switch distance)
(``Navigator::get_acceptance_radius``). A leg no longer than that (plus the roll loop's lag)
is over as soon as it begins, and the aircraft heads for the legs after it: QuickNav's
avoidance points, metres apart, are such legs for a plane.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..geo.shapes import Point2
from .profiles import FixedWingProfile
from .turns import turn_at

__all__ = ["Ahead", "foot", "skipped_ahead"]


def foot(p: Point2, a: Point2, b: Point2) -> Point2:
    """The point of the line through ``a`` and ``b`` nearest ``p``."""
    dx, dy = b.x - a.x, b.y - a.y
    length_sq = dx * dx + dy * dy
    t = 0.0 if length_sq == 0.0 else ((p.x - a.x) * dx + (p.y - a.y) * dy) / length_sq
    return Point2(a.x + t * dx, a.y + t * dy)


@dataclass(frozen=True, slots=True)
class Ahead:
    """The legs past a corner the aircraft accepts as soon as it is on them.

    Attributes:
        skipped: the outgoing leg is no longer than the switch distance at its end plus the
            roll lag (the aircraft moves on past its end at once).
        turn_rad: the heading changes at the ends of the skipped legs, summed.
        lines: the legs after each skipped one (the aircraft may follow any of their lines).
    """

    skipped: bool
    turn_rad: float = 0.0
    lines: tuple[tuple[Point2, Point2], ...] = ()


# How many legs past a corner are looked at for ones the aircraft skips.
_SKIP_LOOKAHEAD = 8


def skipped_ahead(
    profile: FixedWingProfile,
    points: Sequence[Point2],
    radii_m: Sequence[float],
    i: int,
    *,
    speed_m_s: float,
    lag_s: float,
) -> Ahead:
    """Which legs past points[i] a fixed-wing aircraft accepts at once: each no longer than the
    switch distance at its end (none at the path's end; ``radii_m`` are the points' param2)
    plus the roll loop's lag of flight."""
    total = 0.0
    lines: list[tuple[Point2, Point2]] = []
    skipped = False
    j = i
    while j + 1 < len(points) and len(lines) < _SKIP_LOOKAHEAD:
        after = turn_at(points[j], points[j + 1], points[j + 2]) if j + 2 < len(points) else None
        switch = 0.0
        if j + 2 < len(points):
            turn_rad = math.pi if after is None else after.turn_rad
            switch = profile.switch_distance_m(speed_m_s, turn_rad, radii_m[j + 1])
        if points[j].distance_to(points[j + 1]) > switch + speed_m_s * lag_s:
            break
        skipped = True
        if j + 2 >= len(points):
            break
        total += math.pi if after is None else after.turn_rad
        lines.append((points[j + 1], points[j + 2]))
        j += 1
    return Ahead(skipped=skipped, turn_rad=total, lines=tuple(lines))


