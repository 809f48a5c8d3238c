"""What the rewrites of one mission share when only some legs' margins change between them.

Layer: use case (rewriting). Pure: a plain container, no I/O.

``rewrite_flyable`` rewrites the same mission among the same obstacles with the same options
several times; only ``leg_margins_m`` differs (a few legs' detours grown for the corners the
firmware cuts). Everything that does not depend on the margins comes out the same each time:
the safe zones, the planners, every leg's planning (for a leg, its margin is in the key), its
avoidance points and what the detection planner finds on a straight line. ``RewriteReuse``
keeps them for the next rewrite, under the setting they were made in (the mission and obstacle
objects themselves and every other option), and drops them when the setting changes, so a
rewrite that finds them gets what computing them would give.
"""

from __future__ import annotations

from typing import Any

from ..mission.model import Position
from .result import SafeZone

__all__ = ["RewriteReuse"]


def _same(a: object, b: object) -> bool:
    return a is b or (type(a) is type(b) and a == b)


class RewriteReuse:
    """The shared parts of the rewrites of one setting (module docstring)."""

    def __init__(self) -> None:
        self._setting: tuple[object, ...] | None = None
        self.zones: tuple[SafeZone, ...] | None = None
        self.pool: Any = None
        """The ``planning.PlannerPool`` of ``zones`` (typed loosely: ``planning`` imports this)."""
        self.grown: dict[float, Any] = {}
        """The pools grown by a leg's margin, by margin."""
        self.plans: dict[tuple[object, ...], Any] = {}
        """(leg, want_detour, margin) -> its ``LegPlanning`` (planned on the input mission)."""
        self.detours: dict[tuple[object, ...], Any] = {}
        """(leg, margin) -> its avoidance items, notes and the planning they came from."""
        self.detected: dict[tuple[Position, Position], tuple[str, ...]] = {}
        """What the detection planner found on a straight line between two positions."""

    def use(self, setting: tuple[object, ...]) -> RewriteReuse:
        """This reuse for ``setting``: emptied first when the last rewrite had another."""
        old = self._setting
        if old is None or len(old) != len(setting) or not all(map(_same, old, setting)):
            self._setting = setting
            self.zones = None
            self.pool = None
            self.grown.clear()
            self.plans.clear()
            self.detours.clear()
            self.detected.clear()
        return self
