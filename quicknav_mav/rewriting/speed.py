"""The horizontal speed in effect on each leg, for the report's flight time.

Layer: use case (rewriting). ``mission`` only; pure.

Assumptions (the report states them): the mission starts at the plan's ``hoverSpeed``
(multicopters, or when the vehicle type is unknown) or ``cruiseSpeed`` (fixed wing and VTOL),
else at ``DEFAULT_SPEED_M_S`` (QGroundControl's default hover speed). A DO_CHANGE_SPEED of speed
type 0 (airspeed) or 1 (ground speed) with param2 > 0 sets the speed from where it runs on;
-2 returns to the default, -1 and the climb/descent types change nothing. The DO items before a
leg's destination run when the leg begins, so they apply to that leg. Acceleration, hold times
and loiters are not counted.
"""

from __future__ import annotations

from ..mission.model import Command, Mission, PlanSettings

__all__ = ["DEFAULT_SPEED_M_S", "default_speed", "speeds_by_seq"]

DEFAULT_SPEED_M_S = 5.0
_FIXED_WING_TYPES = frozenset({1, *range(19, 26)})  # MAV_TYPE_FIXED_WING and the VTOL types


def default_speed(settings: PlanSettings | None, override_m_s: float | None = None) -> tuple[float, str]:
    """The starting speed, metres per second, and a phrase saying where it came from."""
    if override_m_s is not None:
        return override_m_s, "given"
    if settings is not None:
        fixed_wing = settings.vehicle_type in _FIXED_WING_TYPES
        if fixed_wing and settings.cruise_speed_m_s:
            return settings.cruise_speed_m_s, "the plan's cruiseSpeed"
        if not fixed_wing and settings.hover_speed_m_s:
            return settings.hover_speed_m_s, "the plan's hoverSpeed"
    return DEFAULT_SPEED_M_S, "default (QGroundControl's hover speed)"


def speeds_by_seq(mission: Mission, start_m_s: float) -> list[float]:
    """``result[seq]``: the speed in effect once every item up to ``seq - 1`` has run.

    Index 0 (home) and every seq up to ``len(mission) + 1`` are present.
    """
    speeds = [start_m_s, start_m_s]
    speed = start_m_s
    for item in mission.items:
        if item.command == Command.DO_CHANGE_SPEED and item.param1 in (0.0, 1.0) and item.param2 is not None:
            if item.param2 > 0:
                speed = item.param2
            elif item.param2 == -2:
                speed = start_m_s
        speeds.append(speed)
    return speeds
