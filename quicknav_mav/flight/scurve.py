"""Where an ArduCopter or ArduRover flies at a corner: the S-curve blend, bounded.

Layer: core (flight). Imports ``geo`` and this package only.

Firmware (ArduPilot ``libraries/AP_Math/SCurve.cpp`` ``SCurve::advance_target_along_track``,
called by ``AC_WPNav::advance_wp_target_along_track`` and ``AR_WPNav::advance_wp_target_along_track``):
each leg is a rest-to-rest jerk-limited profile along a straight line. At a "fast" waypoint
(Copter: no hold time, ``ModeAuto::do_nav_wp``; Rover: no pivot turn, ``AR_WPNav::set_desired_location``)
the next leg's profile starts before this one ends, and the position target is the *sum* of
both: W - a(t) u1 + b(t) u2, where a is what this leg has left and b what the next has done.
The firmware starts the next leg only when (1) this leg is in its deceleration phase, (2) this
leg will finish before the next one ends its acceleration phase, and (3) the target at the
overlap's midpoint lies within the waypoint radius R of W (plus a speed and an acceleration
test). Otherwise the vehicle stops at W and the path is the polyline itself.

Two bounds follow, and the envelope is their intersection:

* **The chord triangle.** During the overlap this leg only decelerates and the next only
  accelerates (conditions 1 and 2), so the slope db/da = -v2/v1 of the curve (a(t), b(t)) is
  monotone: the curve is convex and lies under its chord. The path therefore stays inside the
  triangle (W - a0 u1, W, W + b0 u2), where a0 <= min(L1 / 2, deceleration distance) and
  b0 <= min(L2 / 2, acceleration distance): a rest-to-rest profile is symmetric, so neither
  phase covers more than half its leg.
* **The radius band.** The distance of the target to leg 1's line is b sin(theta), to leg 2's
  a sin(theta). Since a falls and b rises, at any moment min(a, b) <= max(a_m, b_m), the values
  at the midpoint, and condition 3 gives max(a_m, b_m) sin(theta) <= |midpoint - W| < R. So
  every point of the path is within R of one leg's line: inside the strip of width R along
  leg 1 or the strip along leg 2, on the inner side. One loop's lag widens the first: the
  firmware tests the midpoint and then moves the next leg on by dt in the same loop, so b runs
  one loop ahead of the profile it tested, and the strip along leg 1 is R + v dt sin(theta)
  wide (dt = 1 / SCHED_LOOP_RATE, 400 Hz by default and never under 50 Hz: ``LOOP_S``).

This is the *target* the position controller tracks, not the vehicle: its tracking error (wind,
GPS) is not part of the envelope, and belongs in ``--clearance``.
"""

from __future__ import annotations

from .polygons import ConvexPolygon
from .profiles import SCurveProfile
from .turns import STRAIGHT_RAD, Turn

__all__ = ["LOOP_S", "scurve_regions"]

# The longest main loop, seconds: SCHED_LOOP_RATE is 50 to 400 Hz (Copter and Rover run their
# navigation in the main loop, ``AP_Scheduler``).
LOOP_S = 1 / 50


def scurve_regions(
    profile: SCurveProfile, turn: Turn, *, speed_m_s: float, stops: bool
) -> tuple[ConvexPolygon, ...]:
    """The convex pieces the path may occupy at ``turn`` beyond the two legs themselves.

    Args:
        profile: the vehicle's S-curve limits.
        turn: the corner.
        speed_m_s: the highest speed either leg may fly (the profile's, or a DO_CHANGE_SPEED).
        stops: the vehicle stops at this waypoint (a hold time, the last waypoint): no blend.

    Returns:
        Two pieces (the triangle cut by each leg's strip), or none when the path is the
        polyline (a stop, no turn, or a reversal, which blends along the line itself).
    """
    if stops or turn.side == 0 or turn.turn_rad < STRAIGHT_RAD:
        return ()
    reach = profile.accel_distance_m(speed_m_s)
    a0 = min(turn.length_in_m / 2, reach)
    b0 = min(turn.length_out_m / 2, reach)
    triangle = ConvexPolygon.hull_of([turn.point(back_m=a0), turn.w, turn.point(ahead_m=b0)])
    pieces: list[ConvexPolygon] = []
    lag = speed_m_s * LOOP_S * turn.sin_turn
    for normal, width in (
        (turn.inner_normal_in(), profile.radius_m + lag),
        (turn.inner_normal_out(), profile.radius_m),
    ):
        # The strip (P - W) . n <= width on the inner side of one leg's line.
        offset = normal[0] * turn.w.x + normal[1] * turn.w.y + width
        piece = triangle.clipped(normal[0], normal[1], offset)
        if piece is not None:
            pieces.append(piece)
    return tuple(pieces)
