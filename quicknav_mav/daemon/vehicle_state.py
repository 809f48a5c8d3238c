"""``VehicleState``: where the flying vehicle is, what it flies to, in which mode, how fast.

Layer: edge (daemon), but pure: fed the autopilot's own messages and the time; no I/O. The
service feeds it only frames that passed the trust check (the autopilot's ids, from its
address), so a spoofer cannot move the vehicle the re-planner plans from.

* GLOBAL_POSITION_INT: latitude, longitude, altitude above home (``relative_alt``) and the
  velocity (north, east, down, cm/s). The speed the re-planner times uploads with is the
  highest horizontal speed seen over the last ``speed_window_s`` (a vehicle that slows for a
  turn speeds up again), never below ``min_speed_m_s``.
* MISSION_CURRENT.seq: the item flown to, in wire numbering; ``target_seq`` gives it in the
  model's (ArduPilot's seq; PX4's plus one). MISSION_ITEM_REACHED for that item makes the target
  unknown until the next MISSION_CURRENT: the vehicle has moved on, to an item the streamed
  MISSION_CURRENT (2 Hz, and lossy) may not say for half a second or more, and a re-plan made
  meanwhile would take the item it already flies to for one still ahead (an ArduPlane keeps
  flying its copy in memory straight through the new zone).
* HEARTBEAT: the mode (``custom_mode``, named by ``firmware.modes``) and whether it is armed.
* ``changed``: a counter that moves when the target or the mode changes, for a deferred
  re-plan to know that the moment it waited for may have come.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from ..firmware import Vehicle
from ..firmware.modes import is_mission_mode, mode_name
from ..mavlink.messages import Heartbeat, Message, MissionCurrent, MissionItemReached, OtherMessage

__all__ = ["Fix", "VehicleState"]

MAV_MODE_FLAG_SAFETY_ARMED = 128
AIRBORNE_ALT_M = 2.0
"""Above home by more than this (GLOBAL_POSITION_INT.relative_alt), a vehicle is flying."""
AIRBORNE_SPEED_M_S = 1.0
"""Faster than this over the ground, a vehicle is moving (a rover, a plane's take-off run)."""


@dataclass(frozen=True, slots=True)
class Fix:
    """One GLOBAL_POSITION_INT: degrees, metres above home, m/s north/east/up, clock seconds."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    north_m_s: float
    east_m_s: float
    up_m_s: float
    at: float

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.north_m_s, self.east_m_s)


@dataclass(slots=True)
class VehicleState:
    """What the autopilot said about its flight (see the module docstring).

    Args:
        vehicle: the vehicle (which mode table applies).
        home_on_wire: ArduPilot numbering (home at wire seq 0).
        speed_window_s: how long a speed counts toward the timing speed, seconds.
        min_speed_m_s: the timing speed's floor, m/s.
    """

    vehicle: Vehicle
    home_on_wire: bool
    speed_window_s: float = 10.0
    min_speed_m_s: float = 1.0
    fix: Fix | None = None
    wire_seq: int | None = None
    custom_mode: int | None = None
    armed: bool = False
    changed: int = 0
    _speeds: deque[tuple[float, float]] = field(default_factory=deque)

    def observe(self, message: Message, now: float) -> None:
        """Take one of the autopilot's messages into account."""
        if isinstance(message, MissionCurrent):
            if message.seq != self.wire_seq:
                self.changed += 1
            self.wire_seq = message.seq
        elif isinstance(message, MissionItemReached):
            if message.seq == self.wire_seq:
                self.wire_seq = None  # moved on: to what, the next MISSION_CURRENT says
                self.changed += 1
        elif isinstance(message, Heartbeat):
            if message.custom_mode != self.custom_mode:
                self.changed += 1
            self.custom_mode = message.custom_mode
            self.armed = bool(message.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
        elif isinstance(message, OtherMessage) and message.name == "GLOBAL_POSITION_INT":
            self._position(message, now)

    def _position(self, message: OtherMessage, now: float) -> None:
        def number(name: str) -> float:
            value = message.get(name, 0)
            return float(value) if isinstance(value, int | float) else 0.0

        lat, lon = number("lat") * 1e-7, number("lon") * 1e-7
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0) or (lat == 0.0 and lon == 0.0):
            return  # no fix yet
        fix = Fix(
            lat, lon, number("relative_alt") / 1000.0, number("vx") / 100.0, number("vy") / 100.0,
            -number("vz") / 100.0, now,
        )  # fmt: skip
        self.fix = fix
        self._speeds.append((now, fix.ground_speed_m_s))
        while self._speeds and self._speeds[0][0] < now - self.speed_window_s:
            self._speeds.popleft()

    @property
    def target_seq(self) -> int | None:
        """The item flown to, in the model's numbering (None: not heard yet)."""
        if self.wire_seq is None:
            return None
        return self.wire_seq if self.home_on_wire else self.wire_seq + 1

    @property
    def mode(self) -> str | None:
        """The portable mode name (``auto``, ``loiter``, ``rtl``...), or None if unknown."""
        return None if self.custom_mode is None else mode_name(self.vehicle, self.custom_mode)

    @property
    def flying_mission(self) -> bool:
        """Armed and in the mode that flies the mission."""
        return self.armed and self.custom_mode is not None and is_mission_mode(self.vehicle, self.custom_mode)

    def airborne(self, now: float, max_age_s: float = 3.0) -> bool:
        """The last position (at most ``max_age_s`` old) shows the vehicle off the ground or
        moving: flying, whatever the last HEARTBEAT said (one that armed it may have been lost)."""
        fix = self.fix
        if fix is None or now - fix.at > max_age_s:
            return False
        return fix.alt_m > AIRBORNE_ALT_M or fix.ground_speed_m_s > AIRBORNE_SPEED_M_S

    def timing_speed_m_s(self) -> float:
        """The speed uploads are timed against: the highest lately seen, at least the floor."""
        seen = max((speed for _, speed in self._speeds), default=0.0)
        return max(seen, self.min_speed_m_s)

    def fresh(self, now: float, max_age_s: float) -> bool:
        """True when the last position is at most ``max_age_s`` old."""
        return self.fix is not None and now - self.fix.at <= max_age_s
