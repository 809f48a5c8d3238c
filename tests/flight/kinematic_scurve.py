"""A test-side kinematic model of ArduPilot's S-curve waypoint navigation (Copter and Rover).

Written from the firmware's rules, independently of ``quicknav_mav.flight`` (it shares no
code with the envelope it checks):

* every leg is a rest-to-rest profile along its line: jerk rises over ``tj`` as a raised
  cosine, holds, falls over ``tj`` (``SCurve::add_segments_jerk``), acceleration holds, and
  the same mirrored, then cruise, then the mirror image to rest (``SCurve::calculate_track``);
* the target is the sum of the legs' offsets; the next leg starts when this one is in its
  deceleration phase, will finish before the next one ends its acceleration phase, and the
  overlap's midpoint is within the waypoint radius, slower than both legs' speeds and under the
  corner acceleration (``SCurve::advance_target_along_track``);
* the leg counts as done once the next leg has run as long as this one had left (the same
  function), and the following leg is then planned (``AC_WPNav::set_wp_destination``);
* a waypoint with a hold time, or the last one, is a full stop.

The vehicle is taken to be on its target (no tracking error): that is the part the envelope
bounds.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

DT_S = 0.02


@dataclass
class Leg:
    """One leg's rest-to-rest profile, tabulated."""

    origin: tuple[float, float]
    unit: tuple[float, float]
    length: float
    speed_max: float
    times: list[float]
    positions: list[float]
    speeds: list[float]
    accels: list[float]
    accel_end: float
    decel_start: float

    @property
    def end(self) -> float:
        return self.times[-1]

    def _index(self, t: float) -> int:
        return min(max(bisect_right(self.times, t) - 1, 0), len(self.times) - 1)

    def state(self, t: float) -> tuple[float, float, float]:
        """(position, speed, acceleration) along the leg at time ``t`` (clamped)."""
        if t <= 0:
            return 0.0, 0.0, 0.0
        if t >= self.end:
            return self.length, 0.0, 0.0
        i = self._index(t)
        if i + 1 >= len(self.times):
            return self.positions[-1], self.speeds[-1], self.accels[-1]
        t0, t1 = self.times[i], self.times[i + 1]
        f = (t - t0) / (t1 - t0)
        return (
            self.positions[i] + f * (self.positions[i + 1] - self.positions[i]),
            self.speeds[i] + f * (self.speeds[i + 1] - self.speeds[i]),
            self.accels[i] + f * (self.accels[i + 1] - self.accels[i]),
        )


def _accel_phase(
    speed: float, accel: float, jerk: float, tj: float, step: float
) -> list[tuple[float, float, float, float]]:
    """(t, s, v, a) samples of accelerating from rest to ``speed``."""
    peak = accel
    if peak * (peak / jerk + tj) > speed:
        peak = (-tj + math.sqrt(tj * tj + 4 * speed / jerk)) * jerk / 2
    jm = jerk
    t2 = peak / jerk - tj
    if t2 < 0:
        # Too slow to reach full jerk: two raised-cosine ramps of tj, peak = speed / (2 tj).
        t2 = 0.0
        peak = min(peak, speed / (2 * tj))
        jm = peak / tj
    ramp = 2 * tj + t2
    t4 = max(speed / peak - ramp, 0.0)

    def jerk_at(t: float) -> float:
        def ramp_jerk(u: float, sign: float) -> float:
            if u < tj:
                return sign * jm * (1 - math.cos(math.pi * u / tj)) / 2
            if u < tj + t2:
                return sign * jm
            if u < ramp:
                return sign * jm * (1 + math.cos(math.pi * (u - tj - t2) / tj)) / 2
            return 0.0

        if t < ramp:
            return ramp_jerk(t, 1.0)
        if t < ramp + t4:
            return 0.0
        return ramp_jerk(t - ramp - t4, -1.0)

    total = 2 * ramp + t4
    samples = [(0.0, 0.0, 0.0, 0.0)]
    t = s = v = a = 0.0
    h = step / 10
    while t < total - 1e-12:
        for _ in range(10):
            dh = min(h, total - t)  # end exactly at the phase's end
            if dh <= 0:
                break
            j = jerk_at(t + dh / 2)
            a_new = a + j * dh
            v_new = v + (a + a_new) / 2 * dh
            s += (v + v_new) / 2 * dh
            a, v = a_new, v_new
            t += dh
        samples.append((t, s, v, a))
    return samples


def make_leg(
    origin: tuple[float, float],
    goal: tuple[float, float],
    *,
    speed: float,
    accel: float,
    jerk: float,
    tj: float,
    step: float = DT_S,
) -> Leg:
    """The profile of one leg, slowed until its two ramps fit in its length."""
    length = math.hypot(goal[0] - origin[0], goal[1] - origin[1])
    unit = ((goal[0] - origin[0]) / length, (goal[1] - origin[1]) / length)
    cruise = speed
    if 2 * _accel_phase(speed, accel, jerk, tj, 4 * step)[-1][1] > length:
        lo, hi = 0.0, speed
        for _ in range(30):
            mid = (lo + hi) / 2
            if 2 * _accel_phase(mid, accel, jerk, tj, 4 * step)[-1][1] <= length:
                lo = mid
            else:
                hi = mid
        cruise = lo
    ramp = _accel_phase(cruise, accel, jerk, tj, step)
    for _ in range(100):  # the fine integration can land a hair over
        if 2 * ramp[-1][1] <= length:
            break
        cruise *= 0.999
        ramp = _accel_phase(cruise, accel, jerk, tj, step)
    else:
        raise ValueError(f"no speed fits a leg of {length} m")
    d = ramp[-1][1]
    t_acc = ramp[-1][0]
    v_top = ramp[-1][2]
    if v_top < 1e-3:  # a leg too short to move along: the tabulation below would be unbounded
        raise ValueError(f"leg of {length} m has no speed to fly it at")
    cruise_time = max(length - 2 * d, 0.0) / max(v_top, 1e-9)
    times, pos, vel, acc = [], [], [], []
    for t, s, v, a in ramp:
        times.append(t)
        pos.append(s)
        vel.append(v)
        acc.append(a)
    n = max(1, math.ceil(cruise_time / step))
    for k in range(1, n + 1):
        times.append(t_acc + cruise_time * k / n)
        pos.append(d + v_top * cruise_time * k / n)
        vel.append(v_top)
        acc.append(0.0)
    decel_start = times[-1]
    for t, s, v, a in reversed(ramp[:-1]):
        times.append(decel_start + t_acc - t)
        pos.append(length - s)
        vel.append(v)
        acc.append(-a)
    return Leg(origin, unit, length, speed, times, pos, vel, acc, t_acc, decel_start)


def fly_scurve(
    points: list[tuple[float, float]],
    *,
    radius: float,
    speed: float,
    accel: float,
    jerk: float,
    tj: float,
    accel_corner: float | None = None,
    holds: set[int] | None = None,
    dt: float = DT_S,
) -> list[tuple[float, float]]:
    """The target positions flying ``points`` in order, sampled every ``dt`` seconds.

    Args:
        radius: WPNAV_RADIUS (Copter) or max(WP_RADIUS, TURN_RADIUS) (Rover), metres.
        speed, accel, jerk: the leg profile's limits.
        tj: the jerk ramp time, seconds.
        accel_corner: the corner acceleration limit (Copter 4.5+: 2 * accel).
        holds: indices of points with a hold time (full stops).
    """
    holds = holds or set()
    corner_accel = accel_corner if accel_corner is not None else 2 * accel
    legs = [
        make_leg(points[i], points[i + 1], speed=speed, accel=accel, jerk=jerk, tj=tj)
        for i in range(len(points) - 1)
        if points[i] != points[i + 1]
    ]
    elapsed = [0.0] * len(legs)
    done = [False] * len(legs)
    track = [points[0]]
    current = 0
    started_next = False
    hold_left = 0.0

    def position() -> tuple[float, float]:
        x, y = legs[0].origin
        for i, leg in enumerate(legs):
            s = leg.length if done[i] else leg.state(elapsed[i])[0]
            x += leg.unit[0] * s
            y += leg.unit[1] * s
        return x, y

    def fast(i: int) -> bool:
        # The waypoint at the end of leg i is point i + 1 (legs are never zero-length here).
        return i + 1 < len(legs) and (i + 1) not in holds

    guard = 0
    # Bounded in time and memory: every leg flown end to end, every hold, and a minute.
    budget = int((sum(leg.end for leg in legs) + len(holds) + 60) / dt)
    while current < len(legs):
        guard += 1
        if guard > budget:
            raise RuntimeError("S-curve model did not finish")
        leg = legs[current]
        if hold_left > 0:
            hold_left -= dt
            track.append(position())
            continue
        # The previous leg keeps running out its own profile (prev_leg.move_to_pos_vel_accel).
        if current > 0 and not done[current - 1]:
            elapsed[current - 1] += dt
            if elapsed[current - 1] >= legs[current - 1].end:
                done[current - 1] = True
        elapsed[current] += dt
        if fast(current):
            nxt = legs[current + 1]
            remaining = leg.end - elapsed[current]
            if not started_next and elapsed[current] >= leg.end:
                # No blend happened: the leg ended at rest on W, the next starts from rest.
                done[current] = True
                current += 1
            elif not started_next:
                if elapsed[current] >= leg.decel_start and remaining <= nxt.accel_end:
                    s1, v1, a1 = leg.state(elapsed[current] + remaining / 2)
                    s2, v2, a2 = nxt.state(remaining / 2)
                    px = -leg.unit[0] * leg.length + leg.unit[0] * s1 + nxt.unit[0] * s2
                    py = -leg.unit[1] * leg.length + leg.unit[1] * s1 + nxt.unit[1] * s2
                    vx = leg.unit[0] * v1 + nxt.unit[0] * v2
                    vy = leg.unit[1] * v1 + nxt.unit[1] * v2
                    ax = leg.unit[0] * a1 + nxt.unit[0] * a2
                    ay = leg.unit[1] * a1 + nxt.unit[1] * a2
                    if (
                        math.hypot(px, py) < radius
                        and math.hypot(vx, vy) < min(leg.speed_max, nxt.speed_max)
                        and math.hypot(ax, ay) < corner_accel
                    ):
                        started_next = True
                        elapsed[current + 1] += dt
            else:
                elapsed[current + 1] += dt
                if elapsed[current + 1] >= remaining:
                    current += 1
                    started_next = False
            track.append(position())
            continue
        if elapsed[current] >= leg.end:
            done[current] = True
            if current + 1 in holds:
                hold_left = 1.0
            current += 1
            started_next = False
        track.append(position())
    return track
