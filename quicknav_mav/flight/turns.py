"""The geometry of one corner of a path: legs, turn angle, and which side is inside.

Layer: core (flight). Imports ``geo.shapes`` only.

At a waypoint W the vehicle arrives along the unit vector ``u1`` and leaves along ``u2``. The
turn angle is the change of heading (0 straight on, pi a reversal). The *inner* side of a leg
is the side the vehicle turns to; every firmware cuts the corner on the inner side, and a
vehicle that turns late overshoots to the *outer* side. For a left turn the inner normal of
each leg is its left normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geo.shapes import Point2

__all__ = ["Turn", "turn_at"]

# Below this turn angle (radians) a corner is flown straight on by every firmware.
STRAIGHT_RAD = 1e-6


@dataclass(frozen=True, slots=True)
class Turn:
    """One corner: the waypoint, the legs' unit vectors and lengths, and the turn.

    Attributes:
        w: the waypoint, metres.
        u1, u2: unit vectors of the incoming and outgoing legs.
        length_in_m, length_out_m: the legs' lengths, metres.
        turn_rad: the heading change, radians in [0, pi].
        side: +1 for a left turn, -1 for a right turn, 0 when straight or reversed.
    """

    w: Point2
    u1: tuple[float, float]
    u2: tuple[float, float]
    length_in_m: float
    length_out_m: float
    turn_rad: float
    side: int

    @property
    def interior_rad(self) -> float:
        """The angle between the legs at the waypoint (pi straight on, 0 a reversal)."""
        return math.pi - self.turn_rad

    @property
    def sin_turn(self) -> float:
        return math.sin(self.turn_rad)

    def inner_normal_in(self) -> tuple[float, float]:
        """The unit normal of the incoming leg pointing to the inside of the turn."""
        return (-self.side * self.u1[1], self.side * self.u1[0])

    def inner_normal_out(self) -> tuple[float, float]:
        """The unit normal of the outgoing leg pointing to the inside of the turn."""
        return (-self.side * self.u2[1], self.side * self.u2[0])

    def point(self, back_m: float = 0.0, ahead_m: float = 0.0, inner_m: float = 0.0) -> Point2:
        """W - back * u1 + ahead * u2 + inner * (the outgoing leg's inner normal)."""
        n = self.inner_normal_out()
        return Point2(
            self.w.x - back_m * self.u1[0] + ahead_m * self.u2[0] + inner_m * n[0],
            self.w.y - back_m * self.u1[1] + ahead_m * self.u2[1] + inner_m * n[1],
        )

    def along_in(self, back_m: float, inner_m: float = 0.0) -> Point2:
        """The point ``back_m`` before W on the incoming leg, ``inner_m`` to its inside."""
        n = self.inner_normal_in()
        return Point2(
            self.w.x - back_m * self.u1[0] + inner_m * n[0],
            self.w.y - back_m * self.u1[1] + inner_m * n[1],
        )


def turn_at(before: Point2, w: Point2, after: Point2) -> Turn | None:
    """The corner at ``w`` between the legs before -> w and w -> after, or None when a leg
    has no length (no direction, so no turn)."""
    l1 = before.distance_to(w)
    l2 = w.distance_to(after)
    if l1 <= 0.0 or l2 <= 0.0:
        return None
    u1 = ((w.x - before.x) / l1, (w.y - before.y) / l1)
    u2 = ((after.x - w.x) / l2, (after.y - w.y) / l2)
    cross = u1[0] * u2[1] - u1[1] * u2[0]
    dot = max(-1.0, min(1.0, u1[0] * u2[0] + u1[1] * u2[1]))
    turn = math.atan2(abs(cross), dot)
    side = 0 if abs(cross) < 1e-12 else (1 if cross > 0 else -1)
    return Turn(w=w, u1=u1, u2=u2, length_in_m=l1, length_out_m=l2, turn_rad=turn, side=side)
