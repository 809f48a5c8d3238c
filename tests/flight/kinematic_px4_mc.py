"""A test-side kinematic model of a PX4 multicopter flying a mission's waypoints.

Written from PX4's rules, independently of ``quicknav_mav.flight``:

* the navigator moves on to the next waypoint as soon as the vehicle is within the acceptance
  radius (``MissionBlock::is_mission_item_reached_or_completed``);
* the velocity setpoint points at the target, or, while the velocity is more than about 11
  degrees off that direction, at an L1 point max(r, 5 m) ahead on the current leg
  (``PositionSmoothing::_getCrossingPoint``, ``_isTurning``, ``_getL1Point``);
* its size is the fastest speed that still slows to the corner speed by the target, the corner
  speed being sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * r * tan(alpha / 2))
  and never more than the speed that could still stop at the waypoint after it
  (``computeXYSpeedFromWaypoints<3>``, ``computeMaxSpeedInWaypoint``,
  ``computeMaxSpeedFromDistance``), held while turning;
* the trajectory's velocity follows the setpoint under the acceleration and jerk limits, along
  the straight line to it (a jerk-limited loop standing in for ``VelocitySmoothing`` with its
  time synchronisation across the axes).

The vehicle is taken to be on its trajectory setpoint.
"""

from __future__ import annotations

import math

DT_S = 0.02


def _unit(x: float, y: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return (0.0, 0.0) if n < 1e-12 else (x / n, y / n)


def _corner_speed(p, target, nxt, *, accel, jerk, traj_p, radius, cruise) -> float:
    gap = math.hypot(nxt[0] - target[0], nxt[1] - target[1])
    if gap <= 0.001:
        return 0.0
    if gap < radius:
        return 0.0  # waypoint_overlap
    a = _unit(target[0] - p[0], target[1] - p[1])
    b = _unit(target[0] - nxt[0], target[1] - nxt[1])
    alpha = math.acos(max(-1.0, min(1.0, a[0] * b[0] + a[1] * b[1])))
    alpha = min(max(alpha, 0.0), math.pi - 1e-6)
    # computeXYSpeedFromWaypoints<3> looks one waypoint further and plans to stop there.
    exit_speed = min(cruise, _speed_from_distance(jerk, accel, gap, 0.0))
    return min(math.sqrt(traj_p * accel * radius * math.tan(alpha / 2)), exit_speed, cruise)


def _speed_from_distance(jerk: float, accel: float, distance: float, final: float) -> float:
    b = 4 * accel * accel / jerk
    c = -2 * accel * distance - final * final
    return max(0.5 * (-b + math.sqrt(b * b - 4 * c)), final)


def _track_velocity(
    v: tuple[float, float],
    a: tuple[float, float],
    target: tuple[float, float],
    accel: float,
    jerk: float,
    dt: float,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """One step of jerk-limited velocity tracking, synchronised across the axes as
    ``VelocitySmoothing::timeSynchronization`` does: the velocity moves along the straight line
    to its setpoint. Returns (new velocity, new acceleration)."""
    ex, ey = target[0] - v[0], target[1] - v[1]
    error = math.hypot(ex, ey)
    if error < 1e-9:
        wanted = (0.0, 0.0)
    else:
        # The acceleration that still lets us ramp it to zero as the error closes.
        size = min(accel, math.sqrt(2 * jerk * error))
        wanted = (ex / error * size, ey / error * size)
    cx, cy = wanted[0] - a[0], wanted[1] - a[1]
    change = math.hypot(cx, cy)
    limit = jerk * dt
    if change > limit:
        cx, cy = cx / change * limit, cy / change * limit
    a_new = (a[0] + cx, a[1] + cy)
    v_new = (v[0] + (a[0] + a_new[0]) / 2 * dt, v[1] + (a[1] + a_new[1]) / 2 * dt)
    # Do not step across the setpoint within one step.
    if error < math.hypot(*a_new) * dt:
        v_new, a_new = target, (0.0, 0.0)
    return v_new, a_new


def fly_px4_mc(
    points: list[tuple[float, float]],
    *,
    acceptance: float,
    cruise: float,
    accel: float,
    jerk: float,
    traj_p: float,
    dt: float = DT_S,
) -> list[tuple[float, float]]:
    """The trajectory's positions flying ``points`` in order (starting at rest on the first)."""
    p = points[0]
    v = (0.0, 0.0)
    a = (0.0, 0.0)
    index = 1
    track = [p]
    speed_previous = 0.0
    steps = 0
    # Bounded in time and memory: the path at a tenth of the cruise speed, plus a minute.
    total = sum(math.dist(points[i], points[i + 1]) for i in range(len(points) - 1))
    budget = int((10 * total / cruise + 60) / dt)
    while True:
        steps += 1
        if steps > budget:
            raise RuntimeError("PX4 model did not finish")
        last = index == len(points) - 1
        target = points[index]
        prev = points[index - 1]
        nxt = points[index + 1] if not last else target
        if not last and math.hypot(target[0] - p[0], target[1] - p[1]) <= acceptance:
            index += 1
            continue
        if last and math.hypot(target[0] - p[0], target[1] - p[1]) < 0.05 and math.hypot(*v) < 0.05:
            return track
        to_target = (target[0] - p[0], target[1] - p[1])
        speed_now = math.hypot(*v)
        turning = False
        if speed_now > 0.2 and math.hypot(*to_target) > acceptance:
            cos_align = (v[0] * to_target[0] + v[1] * to_target[1]) / (speed_now * math.hypot(*to_target))
            turning = cos_align < 0.98
        crossing = target
        if turning and not last:
            leg = (target[0] - prev[0], target[1] - prev[1])
            length = math.hypot(*leg)
            u = _unit(*leg)
            along = (p[0] - prev[0]) * u[0] + (p[1] - prev[1]) * u[1]
            if along < length:
                closest = (prev[0] + u[0] * along, prev[1] + u[1] * along)
                cross = math.hypot(p[0] - closest[0], p[1] - closest[1])
                l1 = max(acceptance, 5.0)
                ahead = math.sqrt(l1 * l1 - cross * cross) if l1 > cross else 0.0
                crossing = (closest[0] + ahead * u[0], closest[1] + ahead * u[1])
        corner = (
            0.0
            if last
            else _corner_speed(
                p, target, nxt, accel=accel, jerk=jerk, traj_p=traj_p, radius=acceptance, cruise=cruise
            )
        )
        speed = min(cruise, _speed_from_distance(jerk, accel, math.hypot(*to_target), corner))
        if turning:
            speed = min(speed_previous, speed)
        else:
            speed_previous = speed
        direction = _unit(crossing[0] - p[0], crossing[1] - p[1])
        setpoint = (direction[0] * speed, direction[1] * speed)
        v_new, a = _track_velocity(v, a, setpoint, accel, jerk, dt)
        p = (p[0] + (v[0] + v_new[0]) / 2 * dt, p[1] + (v[1] + v_new[1]) / 2 * dt)
        v = v_new
        track.append(p)
