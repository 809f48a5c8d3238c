"""Where a PX4 multicopter flies at a corner: switch at the acceptance radius, cut, overshoot.

Layer: core (flight). Imports ``geo`` and this package only.

Firmware (PX4/PX4-Autopilot):

* The navigator starts the next leg as soon as the vehicle is within the acceptance radius of
  the waypoint (``MissionBlock::is_mission_item_reached_or_completed``: ``NAV_ACC_RAD``; older
  releases use the item's param2 when it is set, so the model takes the larger of the two).
* ``FlightTaskAuto`` then steers the trajectory toward the next leg: while the velocity is more
  than about 11 degrees off the direction to the target it aims at an L1 point max(r, 5 m)
  ahead on the new leg, afterwards straight at the next waypoint
  (``PositionSmoothing::_getCrossingPoint``, ``_getL1Point``, ``_isTurning``). So from the
  switch point S the path heads for points of the next leg and then for the next waypoint B:
  it stays in the triangle (S, W, B). A vehicle still off the track when it reaches the next
  acceptance circle (a short leg) may reach it at any heading; then the bound is the circle
  grown by the braking reach, and its hull with the next waypoint.
* The speed at the corner is sized for the arc tangent to both legs at the acceptance circle,
  v = sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * r * tan(alpha / 2)) (``TrajMath.hpp``
  ``computeMaxSpeedInWaypoint``), and at the switch the vehicle is at most as fast as it may be
  to still slow to that speed by W (``computeMaxSpeedFromDistance``). The trajectory's velocity
  follows its setpoint under ``MPC_ACC_HOR`` and ``MPC_JERK_AUTO``: if the velocity across the
  next leg cannot be braked within the switch point's distance to that leg, the vehicle
  overshoots it by at most the difference (PX4's own braking distance,
  ``computeBrakingDistanceFromVelocity``: v (v / 2a + a / j)), and from there heads for B:
  the overshoot piece is the hull of that band near W and B.
"""

from __future__ import annotations

import math

from .polygons import ConvexPolygon
from .profiles import Px4McProfile
from .turns import STRAIGHT_RAD, Turn

__all__ = ["braking_m", "px4_mc_regions", "settled", "switch_radius_m", "switch_speed_m_s"]

# PositionSmoothing::_getL1Point: the look-ahead is max(acceptance radius, 5 m).
OVERSHOOT_FACTOR = 1.5
_L1_MIN_M = 5.0


def switch_speed_m_s(profile: Px4McProfile, corner_speed: float, distance_m: float, cruise: float) -> float:
    """The fastest the trajectory may be ``distance_m`` before W and still slow to
    ``corner_speed`` by W (``TrajMath.hpp`` ``computeMaxSpeedFromDistance``), capped by
    ``cruise``."""
    a = profile.accel_m_s2
    b = 4.0 * a * a / profile.jerk_m_s3
    c = -2.0 * a * distance_m - corner_speed * corner_speed
    speed = 0.5 * (-b + math.sqrt(b * b - 4.0 * c))
    return min(max(speed, corner_speed), cruise)


def braking_m(profile: Px4McProfile, speed_m_s: float, share: float = 1.0) -> float:
    """PX4's braking distance from ``speed_m_s`` (``computeBrakingDistanceFromVelocity`` with
    the full acceleration as the delay term): v (v / 2a + a / j), metres, when only ``share``
    of the acceleration and jerk limits works on this component."""
    a = profile.accel_m_s2 * share
    return speed_m_s * (speed_m_s / (2 * a) + a / (profile.jerk_m_s3 * share))


def switch_radius_m(profile: Px4McProfile, item_radius_m: float) -> float:
    """Where the navigator switches legs: ``NAV_ACC_RAD`` (current releases), or the item's
    param2 when it is larger (older releases honour it)."""
    return max(profile.acceptance_radius_m, item_radius_m)


def settled(
    profile: Px4McProfile, turn: Turn, *, previous_switch_m: float, item_radius_m: float, speed_m_s: float
) -> bool:
    """True when the vehicle reaches this corner flying straight at it: the incoming leg is
    long enough to finish the previous corner's turn (its braking reach) before this corner's
    acceptance circle."""
    return turn.length_in_m >= previous_switch_m + switch_radius_m(profile, item_radius_m) + braking_m(
        profile, speed_m_s
    )


def _square_clip(region: ConvexPolygon, cx: float, cy: float, half: float) -> ConvexPolygon | None:
    piece: ConvexPolygon | None = region
    for nx, ny, offset in (
        (1.0, 0.0, cx + half),
        (-1.0, 0.0, half - cx),
        (0.0, 1.0, cy + half),
        (0.0, -1.0, half - cy),
    ):
        if piece is None:
            return None
        piece = piece.clipped(nx, ny, offset)
    return piece


def _balloon(turn: Turn, radius: float) -> ConvexPolygon:
    """The circle of ``radius`` around W (a circumscribed 16-gon) and the next waypoint."""
    grow = radius / math.cos(math.pi / 16)
    points = [
        (turn.w.x + grow * math.cos(k * math.pi / 8), turn.w.y + grow * math.sin(k * math.pi / 8))
        for k in range(16)
    ]
    far = turn.point(ahead_m=turn.length_out_m)
    points.append((far.x, far.y))
    return ConvexPolygon.hull_of(points)


def px4_mc_regions(
    profile: Px4McProfile,
    turn: Turn,
    *,
    speed_m_s: float,
    item_radius_m: float,
    arrives_settled: bool,
    carried: tuple[ConvexPolygon, ...] = (),
) -> tuple[ConvexPolygon, ...]:
    """The pieces a PX4 multicopter may occupy at ``turn``, beyond the legs.

    Args:
        profile: the vehicle's PX4 limits.
        turn: the corner.
        speed_m_s: the faster of the two legs' speeds.
        item_radius_m: the waypoint's param2 (0: none).
        arrives_settled: the vehicle flies straight at W when it reaches the acceptance circle
            (``settled``). When it does not (a short incoming leg: it may still be turning, at
            any heading), the bound is the circle the switch happens in, grown by the braking
            reach at the leg's speed, and its hull with the next waypoint.
    """
    switch = switch_radius_m(profile, item_radius_m)
    if not arrives_settled:
        return (_balloon(turn, switch + braking_m(profile, speed_m_s)),)
    d = min(switch, turn.length_in_m)
    far = turn.point(ahead_m=turn.length_out_m)
    hull_points = [(turn.along_in(d).x, turn.along_in(d).y), (turn.w.x, turn.w.y), (far.x, far.y)]
    for region in carried:
        piece = _square_clip(region, turn.w.x, turn.w.y, switch)
        if piece is not None:
            hull_points.extend(piece.ring)
    pieces = [ConvexPolygon.hull_of(hull_points)]
    if turn.turn_rad < STRAIGHT_RAD:
        return tuple(pieces)
    setpoint_radius = item_radius_m if item_radius_m > 0 else profile.acceptance_radius_m
    corner = profile.corner_speed_m_s(turn.interior_rad, setpoint_radius, speed_m_s)
    speed = switch_speed_m_s(profile, corner, d, speed_m_s)
    cos_turn = math.cos(turn.turn_rad)
    # Across the next leg's line, and back along it past W (a turn sharper than 90 degrees):
    # the velocity components the trajectory must brake, against the room S leaves for each.
    # The velocity moves along the straight line to its new setpoint (the axes are time
    # synchronised), so the component across the leg gets only cos(theta / 2) of the limits;
    # the setpoint itself still points at the leg, which OVERSHOOT_FACTOR allows for.
    share = max(math.cos(turn.turn_rad / 2), 0.05)
    over = OVERSHOOT_FACTOR * braking_m(profile, speed * turn.sin_turn, share) - d * turn.sin_turn
    behind = OVERSHOOT_FACTOR * braking_m(profile, speed * max(0.0, -cos_turn), share) - d * max(
        0.0, -cos_turn
    )
    if over <= 0 and behind <= 0:
        return tuple(pieces)
    over = max(over, 0.0)
    behind = max(behind, over)
    reach = min(turn.length_out_m, max(setpoint_radius, _L1_MIN_M) + d + over)
    pieces.append(
        ConvexPolygon.hull_of(
            [
                turn.point(ahead_m=-behind),
                turn.point(ahead_m=-behind, inner_m=-over),
                turn.point(ahead_m=reach, inner_m=-over),
                # From wherever the overshoot ends the trajectory heads straight for B.
                far,
            ]
        )
    )
    return tuple(pieces)
