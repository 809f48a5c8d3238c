"""The mock autopilot flies: arming, modes, the mission, position and progress messages.

Layer: testing. Uses the firmware model (modes, in-flight rules), the local frame (``geo``) and
the mission programs (``autopilot_flight_ardupilot``, ``autopilot_flight_px4``); time comes in as
``now`` (clock seconds), so it runs on a ``FakeClock`` as on real time.

The vehicle is a point that flies straight at ``speed_m_s`` (climbing or descending at
``climb_m_s`` on the way) toward the item its firmware's program says, and reaches it within
``acceptance_m``. ``speedup`` multiplies how fast simulated time runs against the clock, for
tests over real sockets: positions, velocities and hold times all follow the simulated time, so
what a companion sees is a vehicle ``speedup`` times faster.

What each item does (as the firmware flies it, simplified to a point that turns at once):

* NAV_TAKEOFF: climbs where it stands to the item's altitude (PX4 then flies to its position
  when it has one).
* NAV_WAYPOINT, NAV_SPLINE_WAYPOINT: flies there; then holds param1 seconds (Copter, Rover and
  PX4; Plane keeps no hold time).
* NAV_LOITER_TIME: flies there, holds param1 s; NAV_LOITER_TURNS: holds for the turns' length at
  param3 radius (the mock does not draw the circles); NAV_LOITER_UNLIM: stays; NAV_DELAY: param1 s.
* NAV_RETURN_TO_LAUNCH: flies home and lands; NAV_LAND: flies to its position (if any) and lands.
  Landed, the vehicle disarms.
* DO_CHANGE_SPEED: param2 is the new speed; other DO and CONDITION items run at once.

Modes (``firmware.modes``): AUTO (Mission on PX4) runs the program, leaving it stops the program
(ArduPilot keeps the index and resumes there; PX4 keeps its current item); LOITER/HOLD, GUIDED
and manual modes hold position; RTL flies home and lands; LAND lands where it is. A completed
mission holds position (ArduPlane switches to RTL, ``Plane::exit_mission_callback``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..firmware import Vehicle
from ..firmware.modes import custom_mode_of_params, mode_name, mode_number
from ..geo.frame import LocalFrame
from ..mavlink.messages import Message, MissionCurrent, MissionItemReached, OtherMessage, StatusText
from ..mavlink.wire_items import Flavour
from .autopilot_ardupilot import DEFAULT_HOME
from .autopilot_flight_ardupilot import ArduPilotProgram
from .autopilot_flight_px4 import Px4Program
from .autopilot_items import WireItem
from .autopilot_status import mission_current
from .autopilot_storage import MISSION, Engine

__all__ = ["FlightSettings", "MockFlight", "Reached", "TrackSample"]

MAV_RESULT_ACCEPTED, MAV_RESULT_UNSUPPORTED, MAV_RESULT_FAILED = 0, 3, 4
CMD_ARM_DISARM = 400
CMD_DO_SET_MODE = 176
CMD_MISSION_START = 300
CMD_RETURN_TO_LAUNCH = 20
FORCE_DISARM = 21196.0
_E7 = 1e-7
_RELATIVE_FRAMES = (3, 6, 10, 11)
_LANDED_M = 0.05


@dataclass(frozen=True, slots=True)
class FlightSettings:
    """How the mock flies.

    Args:
        speed_m_s: horizontal ground speed, m/s (simulated).
        speedup: simulated seconds per clock second (1: real time).
        climb_m_s: vertical speed, m/s (simulated).
        acceptance_m: an item is reached within this horizontal distance, m.
        step_s: clock seconds between two steps while armed.
        fly: arm, switch to the mission mode and start the mission at once (``--fly``).
    """

    speed_m_s: float = 10.0
    speedup: float = 1.0
    climb_m_s: float = 3.0
    acceptance_m: float = 2.0
    step_s: float = 0.05
    fly: bool = False

    def __post_init__(self) -> None:
        for name in ("speed_m_s", "speedup", "climb_m_s", "step_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not (math.isfinite(self.acceptance_m) and self.acceptance_m >= 0):
            raise ValueError(f"acceptance_m must be a number >= 0, got {self.acceptance_m!r}")


@dataclass(frozen=True, slots=True)
class TrackSample:
    """One point of the flown track: clock and simulated time, position, current seq, mode."""

    t_s: float
    sim_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    seq: int
    mode: str
    armed: bool


@dataclass(frozen=True, slots=True)
class Reached:
    """A mission item the vehicle completed (MISSION_ITEM_REACHED): wire seq and where it was."""

    seq: int
    command: int
    lat_deg: float
    lon_deg: float
    t_s: float


@dataclass(slots=True)
class _Target:
    seq: int
    item: WireItem
    x: float
    y: float
    alt_m: float | None
    arrived_at: float | None = None
    climbed: bool = False


@dataclass(slots=True)
class MockFlight:
    """The flying part of a ``MockAutopilot`` (see the module docstring).

    Args:
        vehicle: the vehicle build (modes, Plane's behaviour, the change detector).
        flavour: ArduPilot or PX4 (which program runs).
        engine: the mission engine whose storage the program reads.
        settings: speeds and time acceleration.
        now: the clock reading at start.
    """

    vehicle: Vehicle
    flavour: Flavour
    engine: Engine
    settings: FlightSettings
    now: float
    armed: bool = False
    custom_mode: int = 0
    sim_s: float = 0.0
    outbox: list[Message] = field(default_factory=list)
    track: list[TrackSample] = field(default_factory=list)
    reached: list[Reached] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)
    speed_m_s: float = 0.0
    x: float = 0.0
    y: float = 0.0
    alt_m: float = 0.0
    _frame: LocalFrame = field(init=False)
    _last: float = field(init=False)
    _velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    _target: _Target | None = None
    _reported_seq: int = -1
    _take_off: bool = False
    program: ArduPilotProgram | Px4Program = field(init=False)

    def __post_init__(self) -> None:
        home = self.home()
        self._frame = LocalFrame(home.x * _E7, home.y * _E7, origin_name="home")
        self._last = self.now
        self.speed_m_s = self.settings.speed_m_s
        self.custom_mode = mode_number(self.vehicle, "manual")
        if self.flavour is Flavour.ARDUPILOT:
            lists = self.engine.storage.lists
            self.program = ArduPilotProgram(
                self.vehicle, lambda: lists[MISSION].items, self.home, self._run_do, self._text
            )
        else:
            self.program = Px4Program(self.engine, self._run_do, self._text)
        self._take_off = self.settings.fly  # at the first step, once the mission is stored

    # -- state --------------------------------------------------------------------------------

    def home(self) -> WireItem:
        return self.engine.home or DEFAULT_HOME

    @property
    def mode(self) -> str:
        return mode_name(self.vehicle, self.custom_mode) or f"mode {self.custom_mode}"

    def position(self) -> tuple[float, float]:
        """(lat, lon) degrees."""
        return self._frame.to_geodetic(self.x, self.y)

    def current_wire_seq(self) -> int:
        """The item the program flies to (what MISSION_CURRENT reports)."""
        return self.engine.current_seq

    # -- commands -----------------------------------------------------------------------------

    def command(self, command: int, params: tuple[float, ...]) -> int | None:
        """A COMMAND_LONG the flight handles (a MAV_RESULT), or None for the mock's own."""
        if command == CMD_ARM_DISARM:
            if params[0] == 1.0:
                self.arm(True)
                return MAV_RESULT_ACCEPTED
            if params[0] == 0.0:
                flying = self.alt_m > _LANDED_M
                if flying and params[1] != FORCE_DISARM:
                    return MAV_RESULT_FAILED  # AP_Arming::disarm refuses in flight unless forced
                self.arm(False)
                return MAV_RESULT_ACCEPTED
            return MAV_RESULT_UNSUPPORTED
        if command == CMD_DO_SET_MODE:
            wanted = custom_mode_of_params(self.vehicle, params[1], params[2])
            return MAV_RESULT_ACCEPTED if self.set_mode(wanted) else MAV_RESULT_FAILED
        if command == CMD_MISSION_START:
            self.start_mission(int(params[0]) if self.flavour is Flavour.PX4 and params[0] > 0 else 0)
            return MAV_RESULT_ACCEPTED
        if command == CMD_RETURN_TO_LAUNCH:
            return (
                MAV_RESULT_ACCEPTED if self.set_mode(mode_number(self.vehicle, "rtl")) else MAV_RESULT_FAILED
            )
        return None

    def arm(self, armed: bool) -> None:
        if armed and not self.armed:
            self._text(
                6, "Arming motors" if self.flavour is Flavour.ARDUPILOT else "Armed by external command"
            )
        if not armed and self.armed:
            self.program.stop()
            self._text(6, "Disarming motors" if self.flavour is Flavour.ARDUPILOT else "Disarmed")
        self.armed = armed

    def set_mode(self, custom_mode: int) -> bool:
        """Switch mode (False: no such mode on this vehicle)."""
        name = mode_name(self.vehicle, custom_mode)
        if name is None:
            return False
        was_auto = self.mode == "auto"
        self.custom_mode = custom_mode
        if name == "auto" and not was_auto and self.armed:
            self.program.resume()  # ArduPilot start_or_resume (MIS_RESTART 0); PX4 on_activation
            self._target = None
        elif name != "auto" and was_auto:
            self.program.stop()
        return True

    def start_mission(self, first: int = 0) -> None:
        """MISSION_START (or ``--fly``): the mission mode, the mission from its first item
        (Copter ``handle_command_mission_start``: AUTO, then ``mission.start``)."""
        self.custom_mode = mode_number(self.vehicle, "auto")
        if isinstance(self.program, Px4Program):
            self.program.start(first)
        else:
            self.program.start()
        self._target = None
        self._sync()

    def set_current(self, seq: int) -> bool:
        """DO_SET_MISSION_CURRENT / MISSION_SET_CURRENT: the program's answer."""
        ok = self.program.set_current(seq)
        if ok:
            self._target = None
            self._sync()
        return ok

    # -- time ---------------------------------------------------------------------------------

    def next_wakeup(self) -> float | None:
        """When ``step`` next has something to do (None: disarmed, nothing moves)."""
        return self._last + self.settings.step_s if self.armed or self._take_off else None

    def step(self, now: float) -> None:
        """Fly from the last step to ``now``; what the vehicle says goes to ``outbox``."""
        dt = max(now - self._last, 0.0)
        self._last = now
        if self._take_off:
            self._take_off = False
            self.arm(True)
            self.start_mission()
        if not self.armed:
            return
        sim_dt = dt * self.settings.speedup
        self.sim_s += sim_dt
        before = (self.x, self.y, self.alt_m)
        name = self.mode
        if name == "auto":
            self._fly_mission(sim_dt)
        elif name == "rtl":
            home = self._frame.to_local(self.home().x * _E7, self.home().y * _E7)
            if self._fly_to(home[0], home[1], None, sim_dt):
                self._descend(sim_dt)
        elif name == "land":
            self._descend(sim_dt)
        if dt > 0:
            self._velocity = tuple(
                (a - b) / dt for a, b in zip((self.x, self.y, self.alt_m), before, strict=True)
            )  # type: ignore[assignment]
        self._sync()
        lat, lon = self.position()
        self.track.append(
            TrackSample(now, self.sim_s, lat, lon, self.alt_m, self.engine.current_seq, self.mode, self.armed)
        )
        if self.alt_m <= 0.0 and name in ("rtl", "land") and self._velocity[2] <= 0:
            self._landed()

    def _sync(self) -> None:
        """The program's index is what MISSION_CURRENT reports (ArduPilot); PX4 reports
        changes of its current item at once (``MavlinkMissionManager::send``)."""
        if isinstance(self.program, ArduPilotProgram):
            self.engine.current_seq = self.program.index
            running = self.program.running
            if hasattr(self.engine, "mission_running"):
                self.engine.mission_running = running
        elif self.engine.current_seq != self._reported_seq:
            self._reported_seq = self.engine.current_seq
            self.outbox.append(mission_current(self.engine, self.flavour))

    # -- flying the mission ---------------------------------------------------------------

    def _fly_mission(self, dt: float) -> None:
        program = self.program
        if program.check_for_change():
            self._target = None
        nav = program.nav
        if nav is None:
            if program.complete and self.vehicle is Vehicle.PLANE:
                self.set_mode(mode_number(self.vehicle, "rtl"))
            return
        target = self._target
        if target is None or target.seq != nav[0] or target.item != nav[1]:
            target = self._target = self._target_for(*nav)
        if self._advance_item(target, dt):
            self._done(target)

    def _target_for(self, seq: int, item: WireItem) -> _Target:
        alt = self._alt_of(item)
        if item.command == CMD_RETURN_TO_LAUNCH:
            home = self.home()
            x, y = self._frame.to_local(home.x * _E7, home.y * _E7)
            return _Target(seq, item, x, y, None)
        if item.x == 0 and item.y == 0:
            return _Target(seq, item, self.x, self.y, alt)  # "where the vehicle is"
        x, y = self._frame.to_local(item.x * _E7, item.y * _E7)
        return _Target(seq, item, x, y, alt)

    def _alt_of(self, item: WireItem) -> float | None:
        if item.frame in _RELATIVE_FRAMES:
            return item.z
        if item.frame in (0, 5):
            return item.z - self.home().z
        return None

    def _advance_item(self, target: _Target, dt: float) -> bool:
        """Fly ``target`` for ``dt``; True once it is complete."""
        command = target.item.command
        if command == 22 or command == 84:  # NAV_TAKEOFF, NAV_VTOL_TAKEOFF
            if not target.climbed:
                goal = target.alt_m if target.alt_m is not None else self.alt_m
                target.climbed = self._climb(goal, dt)
                return target.climbed and (self.flavour is not Flavour.PX4 or target.item.x == 0)
            return self._fly_to(target.x, target.y, target.alt_m, dt)
        if command == CMD_RETURN_TO_LAUNCH or command == 21:  # RTL, NAV_LAND
            if self._fly_to(target.x, target.y, None, dt):
                return self._descend(dt)
            return False
        if target.arrived_at is None:
            if not self._fly_to(target.x, target.y, target.alt_m, dt):
                return False
            target.arrived_at = self.sim_s
        return self.sim_s - target.arrived_at >= self._hold_s(target.item)

    def _hold_s(self, item: WireItem) -> float:
        command = item.command
        if command == 17:
            return math.inf  # NAV_LOITER_UNLIM
        if command == 18:  # NAV_LOITER_TURNS
            radius = abs(item.param3) or 10.0
            return item.param1 * 2 * math.pi * radius / self.speed_m_s
        if command in (19, 93):  # NAV_LOITER_TIME, NAV_DELAY
            return max(item.param1, 0.0)
        if command in (16, 82) and self.vehicle is not Vehicle.PLANE:
            return max(item.param1, 0.0)  # hold time (ArduPlane stores none)
        return 0.0

    def _done(self, target: _Target) -> None:
        lat, lon = self.position()
        self.reached.append(Reached(target.seq, target.item.command, lat, lon, self.sim_s))
        self.outbox.append(MissionItemReached(seq=target.seq))
        if self.flavour is Flavour.ARDUPILOT:
            self._text(6, f"Reached command #{target.seq}")
        self._target = None
        landed = target.item.command in (CMD_RETURN_TO_LAUNCH, 21)
        self.program.nav_done()
        if landed:
            self._landed()

    def _landed(self) -> None:
        self.alt_m = 0.0
        self.arm(False)

    # -- kinematics -----------------------------------------------------------------------

    def _fly_to(self, x: float, y: float, alt_m: float | None, dt: float) -> bool:
        """Move toward (x, y) (climbing toward ``alt_m`` on the way); True once within reach."""
        if alt_m is not None:
            self._climb(alt_m, dt)
        dx, dy = x - self.x, y - self.y
        distance = math.hypot(dx, dy)
        step = self.speed_m_s * dt
        if distance <= self.settings.acceptance_m:
            return True
        if step >= distance:
            self.x, self.y = x, y
            return True
        self.x += dx / distance * step
        self.y += dy / distance * step
        return False

    def _climb(self, alt_m: float, dt: float) -> bool:
        step = self.settings.climb_m_s * dt
        if abs(alt_m - self.alt_m) <= step:
            self.alt_m = alt_m
            return True
        self.alt_m += step if alt_m > self.alt_m else -step
        return False

    def _descend(self, dt: float) -> bool:
        return self._climb(0.0, dt)

    # -- messages ---------------------------------------------------------------------------

    def _run_do(self, seq: int, item: WireItem) -> None:
        if item.command == 178 and item.param2 > 0:  # DO_CHANGE_SPEED: param2 m/s
            self.speed_m_s = item.param2

    def _text(self, severity: int, text: str) -> None:
        self.texts.append(text)
        self.outbox.append(StatusText(severity=severity, text=text[:50]))

    def position_message(self, boot_ms: int) -> OtherMessage:
        """GLOBAL_POSITION_INT now: the velocity is what a companion measures (sped up)."""
        lat, lon = self.position()
        vx, vy, vz = self._velocity
        heading = (math.degrees(math.atan2(vx, vy)) % 360.0) if (vx or vy) else 0.0
        fields = {
            "time_boot_ms": boot_ms & 0xFFFFFFFF,
            "lat": round(lat * 1e7),
            "lon": round(lon * 1e7),
            "alt": round((self.home().z + self.alt_m) * 1000),
            "relative_alt": round(self.alt_m * 1000),
            "vx": _cm_s(vy),  # north
            "vy": _cm_s(vx),  # east
            "vz": _cm_s(-vz),  # down
            "hdg": round(heading * 100) % 36000,
        }
        return OtherMessage(name="GLOBAL_POSITION_INT", fields=tuple(fields.items()))

    def mission_current_now(self) -> MissionCurrent:
        return mission_current(self.engine, self.flavour)


def _cm_s(metres_per_s: float) -> int:
    return max(-32768, min(32767, round(metres_per_s * 100)))
