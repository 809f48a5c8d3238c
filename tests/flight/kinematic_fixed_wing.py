"""Test-side kinematic models of a fixed-wing aircraft: ArduPlane's L1 and PX4's NPFG.

Written from the firmware's rules, independently of ``quicknav_mav.flight``: a point mass at
constant ground speed whose lateral acceleration is the guidance law's demand, capped by the
bank limit, reached through a first-order roll lag (ArduPlane ``RLL2SRV_TCONST``, PX4
``NPFG_ROLL_TC``, both 0.5 s by default).

* L1 (``AP_L1_Control::update_waypoint``): L1 = damping * period * V / pi; Nu = Nu1 + Nu2 with
  Nu2 the velocity's angle to the track and Nu1 = asin(crosstrack / L1) capped at 45 degrees
  capture; fly to A when behind it, to B when well past it; demand 4 zeta^2 V^2 / L1 sin(Nu)
  with Nu capped at 90 degrees, keeping the last turn direction while pointing away
  (``_prevent_indecision``). The next leg starts within the acceptance distance (the item's,
  or min(WP_RADIUS, L1) scaled for turns under 90 degrees) or past the finish line through the
  waypoint (``Plane::verify_nav_wp``).
* NPFG (``NPFG::guideToPath``, ``bearingVec``, ``lateralAccel``): track error bound
  V * period * damping; the bearing turns from straight at the path (far) to along it (on it)
  through the look-ahead angle pi/2 (e_norm - 1)^2; demand p V sin(error) with p = 4 pi zeta /
  period, held at p V beyond 90 degrees. The next leg starts within max(NAV_ACC_RAD,
  min(500 m, multiplier * bound)) (``Navigator::get_acceptance_radius``), or past the
  finish line.
"""

from __future__ import annotations

import math

G = 9.80665
DT_S = 0.05


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _l1_demand(pos, heading, speed, a, b, *, period, damping, last_nu: float) -> tuple[float, float]:
    """(lateral demand, Nu) for one step; ``last_nu`` is the previous step's Nu."""
    l1 = damping * period * speed / math.pi
    ab = (b[0] - a[0], b[1] - a[1])
    length = math.hypot(*ab)
    ab = (ab[0] / length, ab[1] / length)
    vel = (speed * math.cos(heading), speed * math.sin(heading))
    a_air = (pos[0] - a[0], pos[1] - a[1])
    cross_err = a_air[0] * ab[1] - a_air[1] * ab[0]
    wp_a_dist = math.hypot(*a_air)
    along = a_air[0] * ab[0] + a_air[1] * ab[1]
    if wp_a_dist > l1 and along / max(wp_a_dist, 1.0) < -0.7071:
        unit = (-a_air[0] / wp_a_dist, -a_air[1] / wp_a_dist)
        nu = math.atan2(vel[0] * unit[1] - vel[1] * unit[0], vel[0] * unit[0] + vel[1] * unit[1])
    elif along > length + speed * 3:
        b_air = (pos[0] - b[0], pos[1] - b[1])
        n = math.hypot(*b_air)
        unit = (-b_air[0] / n, -b_air[1] / n)
        nu = math.atan2(vel[0] * unit[1] - vel[1] * unit[0], vel[0] * unit[0] + vel[1] * unit[1])
    else:
        nu2 = math.atan2(vel[0] * ab[1] - vel[1] * ab[0], vel[0] * ab[0] + vel[1] * ab[1])
        sine_nu1 = max(-0.7071, min(0.7071, cross_err / max(l1, 0.1)))
        nu = math.asin(sine_nu1) + nu2
    # AP_L1_Control::_prevent_indecision: pointing away from the target, keep the last turn.
    target_bearing = math.atan2(b[1] - pos[1], b[0] - pos[0])
    if (
        abs(nu) > 0.9 * math.pi
        and abs(last_nu) > 0.9 * math.pi
        and abs(_wrap(target_bearing - heading)) > math.radians(120)
        and nu * last_nu < 0
    ):
        nu = last_nu
    raw = nu
    nu = max(-math.pi / 2, min(math.pi / 2, nu))
    # ArduPilot's % is x1*y2 - y1*x2 with x north, y east and a positive demand banks right;
    # here x is east and y north, so both the cross products and the demand change sign: a
    # positive demand turns left (counter-clockwise), like the angles computed above.
    return 4 * damping * damping * speed * speed / l1 * math.sin(nu), raw


def _npfg_demand(pos, heading, speed, a, b, *, period, damping) -> float:
    ab = (b[0] - a[0], b[1] - a[1])
    length = math.hypot(*ab)
    tangent = (ab[0] / length, ab[1] / length)
    rel = (pos[0] - a[0], pos[1] - a[1])
    signed_error = tangent[0] * rel[1] - tangent[1] * rel[0]  # + left of the track
    bound = speed * period * damping
    e_norm = min(abs(signed_error) / bound, 1.0)
    look_ahead = math.pi / 2 * (e_norm - 1) ** 2
    toward = (tangent[1], -tangent[0]) if signed_error > 0 else (-tangent[1], tangent[0])
    bearing = (
        math.cos(look_ahead) * toward[0] + math.sin(look_ahead) * tangent[0],
        math.cos(look_ahead) * toward[1] + math.sin(look_ahead) * tangent[1],
    )
    vel = (math.cos(heading), math.sin(heading))
    cross = vel[0] * bearing[1] - vel[1] * bearing[0]
    dot = vel[0] * bearing[0] + vel[1] * bearing[1]
    gain = 4 * math.pi * damping / period
    if dot < 0:
        return gain * speed * (1.0 if cross > 0 else -1.0)
    return gain * speed * cross


def _turn_deg(a, b, c) -> float:
    h1 = math.atan2(b[1] - a[1], b[0] - a[0])
    h2 = math.atan2(c[1] - b[1], c[0] - b[0])
    return abs(math.degrees(_wrap(h2 - h1)))


def fly_fixed_wing(
    points: list[tuple[float, float]],
    *,
    law: str,
    speed: float,
    period: float,
    damping: float,
    roll_limit_deg: float,
    radius: float,
    switch_multiplier: float = 0.32,
    item_radius: float = 0.0,
    roll_tau: float = 0.5,
    dt: float = DT_S,
) -> list[tuple[float, float]]:
    """Positions flying ``points`` in order, starting on the first one along the first leg.

    Args:
        law: ``"l1"`` (ArduPlane) or ``"npfg"`` (PX4).
        radius: ArduPlane WP_RADIUS, or PX4 NAV_ACC_RAD.
        item_radius: every waypoint's param2 (0: none).
    """
    pos = points[0]
    heading = math.atan2(points[1][1] - points[0][1], points[1][0] - points[0][0])
    lateral = 0.0
    limit = G * math.tan(math.radians(roll_limit_deg))
    index = 1
    track = [pos]
    steps = 0
    last_nu = 0.0
    total = sum(math.dist(points[i], points[i + 1]) for i in range(len(points) - 1))
    budget = int((total + 50 * speed * period) / (speed * dt)) + 1000
    while index < len(points):
        steps += 1
        if steps > budget:
            raise RuntimeError("fixed-wing model did not finish")
        a = points[index - 1]
        b = points[index]
        if law == "l1":
            demand, last_nu = _l1_demand(
                pos, heading, speed, a, b, period=period, damping=damping, last_nu=last_nu
            )
        else:
            demand = _npfg_demand(pos, heading, speed, a, b, period=period, damping=damping)
        demand = max(-limit, min(limit, demand))
        lateral += (demand - lateral) * min(dt / roll_tau, 1.0)
        heading += lateral / speed * dt
        pos = (pos[0] + speed * math.cos(heading) * dt, pos[1] + speed * math.sin(heading) * dt)
        ab = (b[0] - a[0], b[1] - a[1])
        passed = (pos[0] - b[0]) * ab[0] + (pos[1] - b[1]) * ab[1] > 0
        if index == len(points) - 1:
            if passed:  # the mission ends at its last waypoint's finish line
                return track
            track.append(pos)
            continue
        track.append(pos)
        if law == "l1":
            if item_radius > 0:
                accept = item_radius
            else:
                l1 = damping * period * speed / math.pi
                turn = min(_turn_deg(a, b, points[index + 1]), 90.0)
                accept = min(radius, l1) * turn / 90.0
        else:
            accept = max(
                item_radius if item_radius > 0 else radius,
                min(500.0, switch_multiplier * speed * period * damping),
            )
        if math.dist(pos, b) <= accept or passed:
            index += 1
    return track
