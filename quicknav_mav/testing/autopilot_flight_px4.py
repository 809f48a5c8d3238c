"""PX4's mission program for the flying mock: the navigator over the active list.

Layer: testing (pure). The mock's item types only; no I/O, no clock.

Imitates ``src/modules/navigator/mission_base.cpp`` (``MissionBase``) over the list the mission
manager publishes (``autopilot_px4``, which swaps an upload in whole at its last item):

* The current item is ``engine.current_seq`` (what MISSION_CURRENT reports). Setting the mission
  items (``set_mission_items``) resolves DO_JUMPs there (``getNonJumpItem``: taken while
  ``do_jump_current_count < do_jump_repeat_count``, the count kept in the item), runs DO items
  and stops at the first item with a position; past the end the vehicle holds where it is
  ("Mission finished, loitering").
* Reaching an item reports MISSION_ITEM_REACHED and advances to the next seq.
* A new list (its plan id changed) comes with fresh jump counters; its current item is the one
  the upload flagged, or the old index clamped to the new length (``updateMavlinkMission``),
  and in Mission mode the vehicle retargets at once (``onMissionUpdate``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from .autopilot_items import WireItem
from .autopilot_storage import MISSION, Engine

__all__ = ["Px4Program"]

DO_JUMP = 177
_MAX_JUMP_RESOLUTIONS = 10  # getNonJumpItem's guard against jump cycles
_POSITION_COMMANDS = frozenset({16, 17, 18, 19, 20, 21, 22, 31, 82, 84, 85})


@dataclass(slots=True)
class Px4Program:
    """The navigator's mission over ``engine``'s active list (see the module docstring).

    Args:
        engine: the PX4 engine (its storage and ``current_seq``).
        run_do: runs a DO item the mission passes.
        text: sends a STATUSTEXT (severity, text).
    """

    engine: Engine
    run_do: Callable[[int, WireItem], None]
    text: Callable[[int, str], None]
    running: bool = False
    complete: bool = False
    counts: dict[int, int] = field(default_factory=dict)
    """``do_jump_current_count`` per seq of the active list."""
    _plan_id: int = 0

    @property
    def nav(self) -> tuple[int, WireItem] | None:
        """The item the vehicle flies to (None: none, the mission is finished or stopped)."""
        if not self.running or self.complete:
            return None
        items = self.engine.storage.items(MISSION)
        seq = self.engine.current_seq
        return (seq, items[seq]) if 0 <= seq < len(items) else None

    def start(self, first: int = 0) -> None:
        """Mission mode from ``first`` (MISSION_START, or a restart on the ground)."""
        self.engine.current_seq = first
        self.counts.clear()
        self.complete = False
        self.running = True
        self._plan_id = self.engine.opaque_id(MISSION)
        self._set_items()

    def resume(self) -> None:
        """Mission mode again: on from the current item (``on_activation``)."""
        if self.complete:
            self.start()
            return
        self.running = True
        self._set_items()

    def stop(self) -> None:
        self.running = False

    def nav_done(self) -> None:
        """The current item was reached (``advance_mission``)."""
        self.engine.current_seq += 1
        self._set_items()

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT while flying: retarget at once."""
        if not 0 <= seq < self.engine.count(MISSION):
            return False
        self.engine.current_seq = seq
        self.complete = False
        if self.running:
            self._set_items()
        return True

    def check_for_change(self) -> bool:
        """A new list swapped in: fresh counters; retarget now. True if it changed."""
        plan_id = self.engine.opaque_id(MISSION)
        if plan_id == self._plan_id:
            return False
        self._plan_id = plan_id
        self.counts.clear()
        self.complete = False
        if self.running:
            self._set_items()
        return True

    def _set_items(self) -> None:
        items = self.engine.storage.items(MISSION)
        resolutions = 0
        while self.running:
            seq = self.engine.current_seq
            if not 0 <= seq < len(items):
                self.complete = True
                self.text(6, "Mission finished, loitering")
                return
            item = items[seq]
            if item.command == DO_JUMP:
                resolutions += 1
                if resolutions > _MAX_JUMP_RESOLUTIONS:
                    self.complete = True
                    return
                target, repeat = int(item.param1), int(item.param2)
                if self.counts.get(seq, 0) < repeat:
                    self.counts[seq] = self.counts.get(seq, 0) + 1
                    self.engine.current_seq = target
                else:
                    self.engine.current_seq = seq + 1
                continue
            if item.command in _POSITION_COMMANDS:
                return
            self.run_do(seq, item)
            self.engine.current_seq = seq + 1
