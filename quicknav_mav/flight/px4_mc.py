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
  the overshoot piece is that band either side of the next leg (the return swings across
  it), all the way to B. The vehicle then reaches the next corner with its heading off the leg
  by up to atan(overshoot / what is left of the leg), which that corner adds to its own turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geo.shapes import Point2
from .polygons import ConvexPolygon
from .profiles import Px4McProfile
from .turns import STRAIGHT_RAD, Turn

__all__ = [
    "CHORD_SWING",
    "OVERSHOOT_FACTOR",
    "SETTLED",
    "Arrival",
    "braking_m",
    "px4_mc_end_region",
    "px4_mc_regions",
    "settled",
    "switch_radius_m",
    "switch_speed_m_s",
]

# The overshoot past the next leg, times PX4's braking distance of the velocity across it
# (calibrated against the test-side model: the setpoint keeps pointing at the leg; 1.75 left a
# 2 degree corner at 11 m/s 1 mm short, tests/flight/test_envelope_contains_track.py).
OVERSHOOT_FACTOR = 1.8
# How far the path from the switch point to the next waypoint swings past their chord, as a
# share of the braking distance of the velocity across the chord (calibrated: the test-side
# model swings up to a fifth of it, with MPC_ACC_HOR / MPC_JERK_AUTO near 1 s).
CHORD_SWING = 0.5
# PositionSmoothing::_isTurning: the velocity is more than acos(0.98) off the target's direction.
TURNING_RAD = math.acos(0.98)
# PositionSmoothing::_getL1Point: the look-ahead is max(acceptance radius, 5 m).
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


@dataclass(frozen=True, slots=True)
class Arrival:
    """How the vehicle may reach a corner while still coming back from the last one.

    Attributes:
        heading_rad: how far its heading may be off the incoming leg, either way.
        offset_m: how far it may be off the incoming leg's line, either side.
    """

    heading_rad: float = 0.0
    offset_m: float = 0.0


SETTLED = Arrival()


def _sin_range(lo: float, hi: float) -> float:
    """The largest sine over [lo, hi] within [0, pi]."""
    return 1.0 if lo <= math.pi / 2 <= hi else max(math.sin(lo), math.sin(hi))


def px4_mc_regions(
    profile: Px4McProfile,
    turn: Turn,
    *,
    speed_m_s: float,
    item_radius_m: float,
    arrives_settled: bool,
    carried: tuple[ConvexPolygon, ...] = (),
    arrival: Arrival = SETTLED,
) -> tuple[tuple[ConvexPolygon, ...], Arrival]:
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
        carried: the previous corner's pieces (where the vehicle may still be).
        arrival: how it may reach this corner (still coming back from the previous one's
            overshoot).

    Returns:
        The pieces, and how the vehicle may reach the next corner.
    """
    switch = switch_radius_m(profile, item_radius_m)
    if not arrives_settled:
        # It then heads for the next waypoint from wherever the turn left it: off the next leg
        # by up to what its velocity across the leg carries it (braked with the full limits,
        # OVERSHOOT_FACTOR on top) beyond the switch circle, so at the next corner its heading
        # is off by up to that over the leg's length.
        across = speed_m_s * _sin_range(
            max(turn.turn_rad - arrival.heading_rad, 0.0), min(turn.turn_rad + arrival.heading_rad, math.pi)
        )
        spread = switch + OVERSHOOT_FACTOR * braking_m(profile, across)
        after = Arrival(math.atan2(spread, turn.length_out_m), spread) if across > 0 else SETTLED
        return (_balloon(turn, switch + braking_m(profile, speed_m_s)),), after
    d = min(switch, turn.length_in_m)
    far = turn.point(ahead_m=turn.length_out_m)
    hull_points = [(turn.along_in(d).x, turn.along_in(d).y), (turn.w.x, turn.w.y), (far.x, far.y)]
    for region in carried:
        piece = _square_clip(region, turn.w.x, turn.w.y, switch)
        if piece is not None:
            hull_points.extend(piece.ring)
    # Heading from S for B the velocity swings past the chord's direction and back, so the path
    # may cross the chord S-B to its far side from W by CHORD_SWING of the braking distance of
    # the velocity across the chord.
    start = turn.along_in(d)
    chord = (far.x - start.x, far.y - start.y)
    length = math.hypot(*chord)
    if length > 0 and turn.side != 0:
        n = (-chord[1] / length * turn.side, chord[0] / length * turn.side)  # away from W
        sin_alpha = abs(turn.u1[0] * chord[1] - turn.u1[1] * chord[0]) / length
        swing = CHORD_SWING * braking_m(profile, speed_m_s * sin_alpha)
        hull_points += [(p.x + swing * n[0], p.y + swing * n[1]) for p in (start, far)]
    pieces = [ConvexPolygon.hull_of(hull_points)]
    # The heading change the velocity has to make: the corner's, give or take the heading
    # error it arrives with.
    lo = max(turn.turn_rad - arrival.heading_rad, 0.0)
    hi = min(turn.turn_rad + arrival.heading_rad, math.pi)
    if hi < STRAIGHT_RAD:
        return tuple(pieces), SETTLED
    setpoint_radius = item_radius_m if item_radius_m > 0 else profile.acceptance_radius_m
    corner = profile.corner_speed_m_s(turn.interior_rad, setpoint_radius, speed_m_s)
    speed = switch_speed_m_s(profile, corner, d, speed_m_s)
    # Across the next leg's line, and back along it past W (a turn sharper than 90 degrees):
    # the velocity components the trajectory must brake, against the room S leaves for each
    # (less the offset it may arrive with). The velocity moves along the straight line to its
    # new setpoint (the axes are time synchronised), so the component across the leg gets only
    # cos(theta / 2) of the limits; the setpoint itself still points at the leg, which
    # OVERSHOOT_FACTOR allows for.
    share = max(math.cos(hi / 2), 0.05)
    across = _sin_range(lo, hi)
    back = max(0.0, -math.cos(hi))
    room = max(d * turn.sin_turn - arrival.offset_m, 0.0)
    room_back = max(d * max(0.0, -math.cos(turn.turn_rad)) - arrival.offset_m, 0.0)
    # Within TURNING_RAD of the direction to its target the trajectory is not "turning" and
    # speeds up again (``PositionSmoothing::_isTurning``): the last of the heading error may be
    # flown at the leg's speed.
    lateral = max(speed * across, speed_m_s * math.sin(min(hi, TURNING_RAD)))
    over = OVERSHOOT_FACTOR * braking_m(profile, lateral, share) - room
    behind = OVERSHOOT_FACTOR * braking_m(profile, speed * back, share) - room_back
    if over <= 0 and behind <= 0:
        return tuple(pieces), SETTLED
    over = max(over, 0.0)
    behind = max(behind, over)
    reach = min(turn.length_out_m, max(setpoint_radius, _L1_MIN_M) + d + over)
    # The band of the overshoot either side of the next leg (coming back the trajectory swings
    # across the leg by no more than it overshot: the velocity loop is damped), as far as B:
    # from the far edge of the overshoot the path to B curves (its velocity starts along the
    # leg), so it is not bounded by the straight line to B.
    nx, ny = -turn.u2[1], turn.u2[0]
    band = [
        (p.x + side * over * nx, p.y + side * over * ny)
        for p in (turn.point(ahead_m=-behind), far)
        for side in (1.0, -1.0)
    ]
    pieces.append(ConvexPolygon.hull_of([*band, (far.x, far.y)]))
    # At the next corner it may still be off by the band, heading back at most across what is
    # left of the leg (any heading when the overshoot takes all of it).
    left = turn.length_out_m - reach
    return tuple(pieces), Arrival(math.atan2(over, left) if left > 0 else math.pi / 2, over)


def px4_mc_end_region(end: Point2, arrival: Arrival) -> ConvexPolygon | None:
    """Where the vehicle may be stopping at the path's last point when it gets there still off
    the leg (``arrival``): it stops on the point, converging from as far off as the band it
    arrives in, and may run that far past it. None when it arrives settled."""
    half = arrival.offset_m
    if half <= 0:
        return None
    return ConvexPolygon.hull_of(
        [(end.x + sx * half, end.y + sy * half) for sx in (1.0, -1.0) for sy in (1.0, -1.0)]
    )
