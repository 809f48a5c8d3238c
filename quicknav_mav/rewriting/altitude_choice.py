"""When the default avoidance altitude needs the user's explicit choice.

Layer: use case (rewriting). ``mission``, ``errors`` and ``result``; pure.

Avoidance waypoints fly at 10 m above home unless the user says otherwise (``--altitude``).
That is the specified default, and right for a copter survey at 10 to 20 m; for a plane at
100 m or a terrain-following mission it sends the vehicle down to 10 m above home in the
middle of a leg, where nothing was checked for it (trees, power lines, rising ground). So when
the altitude was *not* chosen (``rewrite_mission(..., max_descent_m=M)``), a detour is refused,
with the choices spelt out, when:

* its avoidance point lies more than ``max_descent_m`` below the lowest end of its leg (both
  known above home; ``LegOutcome.altitude_m``), or
* its leg follows the terrain (an end in GLOBAL_TERRAIN_ALT) while the avoidance point is
  home-relative (or AMSL): over rising ground 10 m above home may be near or under the ground.

Given ``--altitude 10|leg|N`` explicitly, nothing here applies: the choice is the user's, and
the report's ``altitude-differs`` warning still says where the vehicle climbs or descends.
"""

from __future__ import annotations

from ..errors import AltitudeChoiceError
from ..mission.model import HOME_SEQ, Frame
from ..mission.numbering import shown
from .result import LegOutcome, RewriteResult

__all__ = ["DEFAULT_MAX_DESCENT_M", "check_altitude_choice"]

DEFAULT_MAX_DESCENT_M = 10.0
"""A detour may fly this far below its leg at the default altitude (a 20 m copter leg's detour at
10 m is allowed, a 21 m one asks)."""
_TERRAIN = {int(Frame.GLOBAL_TERRAIN_ALT), int(Frame.GLOBAL_TERRAIN_ALT_INT)}
_RELATIVE = {int(Frame.GLOBAL_RELATIVE_ALT), int(Frame.GLOBAL_RELATIVE_ALT_INT)}
_CHOICES = "--altitude leg (the detour follows its leg), --altitude N (N m above home) or --altitude 10"


def _follows_terrain(result: RewriteResult, leg: LegOutcome) -> bool:
    mission = result.original
    for seq in (leg.from_seq, leg.to_seq):
        if seq == HOME_SEQ or seq > len(mission.items):
            continue
        if mission.item_at(seq).frame in _TERRAIN:
            return True
    return False


def check_altitude_choice(result: RewriteResult, max_descent_m: float) -> None:
    """Refuse the first detour that the default altitude would fly too low (module docstring).

    Raises:
        AltitudeChoiceError: naming the leg, both altitudes and the choices (``item``: the
            leg's destination, in the input's numbering).
    """
    for leg in result.legs:
        if not leg.inserted:
            continue
        label = f"leg {shown(leg.from_seq)} -> {shown(leg.to_seq)}"
        if _follows_terrain(result, leg) and any(p.frame not in _TERRAIN for p in leg.inserted):
            lowest = min(p.alt_m for p in leg.inserted)
            raise AltitudeChoiceError(
                f"{label} follows the terrain (GLOBAL_TERRAIN_ALT) but its detour would fly {lowest:g} m "
                "above home (the default altitude), which over rising ground may be near or under the "
                f"ground; choose {_CHOICES}",
                item=leg.to_seq,
                field="altitude",
            )
        if leg.altitude_m is None:
            continue
        for point in leg.inserted:
            if point.frame not in _RELATIVE:
                continue
            descent = leg.altitude_m - point.alt_m
            if descent > max_descent_m:
                raise AltitudeChoiceError(
                    f"{label} flies at {leg.altitude_m:g} m above home and its detour would fly at "
                    f"{point.alt_m:g} m (the default altitude), {descent:g} m lower, more than the "
                    f"{max_descent_m:g} m allowed without a choice (--max-descent); choose {_CHOICES}",
                    item=leg.to_seq,
                    field="altitude",
                )
