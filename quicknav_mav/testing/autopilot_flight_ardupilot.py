"""ArduPilot's mission program for the flying mock: ``AP_Mission`` run over storage as it stands.

Layer: testing (pure). The firmware model's in-flight facts (``firmware.inflight``) and the
mock's item types; no I/O, no clock.

Imitates ``libraries/AP_Mission/AP_Mission.cpp`` and ``AP_Mission_ChangeDetector.cpp``:

* ``storage`` is the engine's MISSION list itself, seq 0 first, written in place by uploads
  (``autopilot_ardupilot``): MISSION_COUNT truncates it, items replace or append one by one, so
  a read in the middle of an upload sees new items up to the last written and old ones after.
  Index 0 reads as home (``read_cmd_from_storage``); an index at or past the count is absent.
* The running NAV command is a copy (``nav``); when it completes the next one is searched from
  the index after it (``advance_current_nav_cmd``): DO commands met on the way run at once,
  DO_JUMPs are followed with counters kept per jump *index* (``get_next_cmd``,
  ``get_jump_times_run``, ``increment_jump_times_run``; repeat -1 forever, at most 64 jumps per
  search), and no NAV command before the end completes the mission (``complete``).
* ``set_current(seq)`` is ``set_current_cmd``: while running the command at seq starts at once
  (the search begins there); 0 restarts at 1 and clears the counters; an index past the list,
  or a list of only home, fails.
* Copter and Rover check the next three NAV commands (``check_for_mission_change``,
  ``get_next_nav_cmd``) on every step and, when they changed with the index unchanged while
  flying to a waypoint, restart the current command (``restart_current_nav_cmd``: read again
  from storage at its index) with "Auto mission changed, restarted command". Plane does not.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..firmware import Vehicle
from ..firmware.inflight import CHANGE_DETECTOR_COMMANDS, has_change_detector, is_nav_command
from .autopilot_items import WireItem

__all__ = ["ArduPilotProgram"]

DO_JUMP = 177
DO_JUMP_TAG = 601
JUMP_TAG = 600
REPEAT_FOREVER = -1
_MAX_JUMPS = 64  # get_next_cmd's max_loops
_WAYPOINTS = (16, 82)  # NAV_WAYPOINT, NAV_SPLINE_WAYPOINT: ModeAuto SubMode::WP


@dataclass(slots=True)
class ArduPilotProgram:
    """``AP_Mission`` over ``storage`` (the list the uploads write; see the module docstring).

    Args:
        vehicle: which build (decides the change detector).
        storage: returns the engine's stored MISSION list, seq 0 first (read live, never copied).
        home: returns the vehicle's home (what index 0 reads as).
        run_do: runs a DO command the search passes (DO_CHANGE_SPEED...).
        text: sends a STATUSTEXT (severity, text).
    """

    vehicle: Vehicle
    storage: Callable[[], Sequence[WireItem]]
    home: Callable[[], WireItem]
    run_do: Callable[[int, WireItem], None]
    text: Callable[[int, str], None]
    running: bool = False
    complete: bool = False
    nav: tuple[int, WireItem] | None = None
    """The running NAV command: its index and the copy read when it started."""
    index: int = 0
    """``_nav_cmd.index``: kept while stopped, so that AUTO resumes there."""
    jumps: dict[int, int] = field(default_factory=dict)
    """Times run, per DO_JUMP index (``_jump_tracking``)."""
    _watched: tuple[int, tuple[WireItem, ...]] | None = None

    # -- storage ------------------------------------------------------------------------------

    def read(self, index: int) -> WireItem | None:
        """``read_cmd_from_storage``: index 0 is home; None past the stored count."""
        if index == 0:
            return self.home()
        stored = self.storage()
        if index >= len(stored):
            return None
        return stored[index]

    def _count(self) -> int:
        return max(len(self.storage()), 1)

    def _next_cmd(self, start: int, *, count_jumps: bool) -> tuple[int, WireItem] | None:
        """``get_next_cmd``: the first non-jump command at or after ``start``."""
        index = start
        loops = _MAX_JUMPS
        while index < self._count():
            item = self.read(index)
            if item is None:
                return None
            if item.command not in (DO_JUMP, DO_JUMP_TAG):
                return index, item
            loops -= 1
            if loops == 0:
                return None
            target = self._jump_target(item)
            if target is None or target == 0 or target >= self._count():
                return None
            repeat = int(item.param2)
            if repeat == REPEAT_FOREVER:
                index = target
                continue
            if self.jumps.get(index, 0) < repeat:
                if count_jumps:
                    self.jumps[index] = self.jumps.get(index, 0) + 1
                    self.text(6, f"Mission: {index} Jump {self.jumps[index]}/{repeat}")
                index = target
            else:
                index += 1
        return None

    def _jump_target(self, item: WireItem) -> int | None:
        if item.command == DO_JUMP:
            return int(item.param1)
        tag = int(item.param1)  # DO_JUMP_TAG: the lowest index of a JUMP_TAG with this tag
        for index in range(1, self._count()):
            found = self.read(index)
            if found is not None and found.command == JUMP_TAG and int(found.param1) == tag:
                return index
        return None

    def _next_nav(self, start: int) -> tuple[int, WireItem] | None:
        """``get_next_nav_cmd``: follows jumps without counting them."""
        index = start
        while index < self._count():
            found = self._next_cmd(index, count_jumps=False)
            if found is None:
                return None
            if is_nav_command(found[1].command):
                return found
            index = found[0] + 1
        return None

    # -- running ------------------------------------------------------------------------------

    def start(self) -> None:
        """``start``: from the first command, counters cleared."""
        self.running, self.complete = True, False
        self.jumps.clear()
        self.nav = None
        self.index = 0
        self._advance(1)

    def stop(self) -> None:
        """``stop``: the index is kept for ``resume``."""
        self.running = False

    def resume(self) -> None:
        """``resume``: a completed mission starts again; otherwise the command at the kept
        index is read again from storage and restarted."""
        if self.complete or self.index == 0:
            self.start()
            return
        self.running = True
        if self.read(self.index) is None:
            self.start()  # "a command that has been excluded from the current mission"
            return
        self.set_current(self.index)

    def nav_done(self) -> None:
        """The running NAV command completed (``verify_command``): on to the next."""
        self.nav = None
        self._advance(self.index + 1)

    def set_current(self, index: int) -> bool:
        """``set_current_cmd``: False for an index past the list or a list of only home."""
        if index >= self._count() or self._count() == 1:
            return False
        if index == 0:
            self.jumps.clear()
            index = 1
        if not self.running:
            found = self._next_nav(index)
            self.index = found[0] if found is not None else index
            return True
        self.nav = None
        self._advance(index)
        return True

    def _advance(self, start: int) -> None:
        index = start
        while self.running and self.nav is None:
            found = self._next_cmd(index, count_jumps=True)
            if found is None:
                self._complete()
                return
            index, item = found
            if is_nav_command(item.command):
                self.nav = (index, item)
                self.index = index
                self.text(6, f"Mission: {index} {_name(item.command)}")
            else:
                self.run_do(index, item)
            index += 1

    def _complete(self) -> None:
        self.running = False
        self.complete = True
        self.nav = None
        self.text(6, "Mission complete")

    # -- the change detector ------------------------------------------------------------------

    def check_for_change(self) -> bool:
        """``check_for_mission_change`` + ``restart_current_nav_cmd``: True if restarted."""
        if not has_change_detector(self.vehicle) or not self.running or self.nav is None:
            return False
        current = self.nav[0]
        upcoming: list[WireItem] = []
        index = current
        while len(upcoming) < CHANGE_DETECTOR_COMMANDS:
            found = self._next_nav(index)
            if found is None:
                break
            upcoming.append(found[1])
            index = found[0] + 1
        watched = (current, tuple(upcoming))
        previous, self._watched = self._watched, watched
        if previous is None or previous[0] != current or previous[1] == watched[1]:
            return False
        if self.nav[1].command not in _WAYPOINTS:
            return False  # Copter and Rover restart only in SubMode::WP
        if current >= self._count():
            self.text(2, "Auto mission changed but failed to restart command")
            return False
        self.set_current(current)
        self.text(2, "Auto mission changed, restarted command")
        return True


def _name(command: int) -> str:
    return {
        16: "WP",
        17: "LoitUnlim",
        18: "LoitTurns",
        19: "LoitTime",
        20: "RTL",
        21: "Land",
        22: "Takeoff",
    }.get(command, str(command))
