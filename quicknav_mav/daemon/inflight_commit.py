"""The commit point of an in-flight upload to ArduPilot: the first item that changes.

Layer: edge (daemon), but pure: missions and numbers in, a guard out; no I/O.

ArduPilot writes a mission in place, in seq order, as each item arrives
(``MissionItemProtocol::handle_mission_item`` -> ``MissionItemProtocol_Waypoints::replace_item``
-> ``AP_Mission::replace_cmd`` -> ``write_cmd_to_storage``), and MISSION_COUNT truncates the list
only when the new count is smaller (``AP_Mission::truncate``: ``if (_cmd_total > index)``). An
item rewritten as it was stores the same bytes, and ``AP_Mission_ChangeDetector`` sees no change
in it. So an upload whose list is no shorter is harmless until it writes its first item that
differs from what is stored: up to there the vehicle's list *is* the old one, whatever the
vehicle reads. That item is the commit point. Just before it is sent, the daemon checks again,
from the vehicle's latest MISSION_CURRENT and position, that the vehicle cannot read an
unwritten changed item before the rest of the upload ends at its worst (``inflight_bound``); if
it can, the upload stops there, with the old list on the vehicle (``CommitGuard``).

A shorter list is truncated at MISSION_COUNT, before any item: its commit point is the start,
where the check made before the upload stands alone (``commit_seq`` says 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from ..mission.model import Mission

__all__ = ["CommitGuard", "commit_seq", "moved_m"]

_EARTH_RADIUS_M = 6_371_008.8


def commit_seq(old: Mission, new: Mission) -> int:
    """The wire seq of the first item of ``new`` that differs from ``old`` (ArduPilot numbering:
    home at 0, never compared, the vehicle keeps its own), or 0 when ``new`` is shorter (MISSION_COUNT
    truncates at once). ``len(new) + 1`` when nothing differs."""
    if len(new.items) < len(old.items):
        return 0
    for index, (before, after) in enumerate(zip(old.items, new.items, strict=False)):
        if before != after:
            return Mission.seq_of(index)
    return Mission.seq_of(len(old.items))  # only appended items: the first one is the change


def moved_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """How far apart two fixes are, metres (haversine; an overestimate is on the safe side)."""
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dp, dl = p2 - p1, math.radians(lon2_deg - lon1_deg)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * _EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(h))) * 1.001


@dataclass(slots=True)
class CommitGuard:
    """``UploadMachine``'s guard: every item before ``commit`` may be written; at the commit
    point ``check()`` decides once, and its answer stands for the rest of the upload.

    Args:
        commit: the commit point's wire seq (``commit_seq``).
        check: True when the vehicle cannot read an unwritten changed item before the rest of
            the upload ends (the daemon's, from the vehicle's latest state).
    """

    commit: int
    check: Callable[[], bool]
    decided: bool | None = field(default=None)
    asked_at_seq: int | None = None

    def __call__(self, seq: int) -> bool:
        if seq < self.commit:
            return True
        if self.decided is None:
            self.asked_at_seq = seq
            self.decided = self.check()
        return self.decided
