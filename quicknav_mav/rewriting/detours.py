"""Plan every leg, choose where its avoidance points go, and check the result leg by leg.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

``plan_detours`` plans each leg of the input and inserts a detour for the blocked ones that
can be rewritten (``semantics.insertion_slot``); legs that share a slot share its detour (they
start at the same position and lead to the same item, by the slot rule). ``violations`` then
takes the rewritten mission's own legs, explored like the input's, and finds every one that
crosses a safe zone without being a leg the report already calls blocked: a detour that made
some other path cross (a jump's other outcome flying it, say) is taken back and its leg
reported blocked instead, so the output never holds a crossing leg the report does not name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..errors import QuicknavError
from ..mission.edit import SeqMap
from ..mission.legs import Leg, Legs, find_legs
from ..mission.model import HOME_SEQ, Mission, MissionItem, Position
from ..mission.numbering import shown
from .planning import LegPlanning
from .result import RewriteWarning
from .semantics import (
    Refusal,
    acceptance_warnings,
    camera_distances_by_seq,
    insertion_slot,
    jump_targets,
    meaning_warnings,
    placement_warnings,
)

__all__ = ["Planned", "plan_detours", "violations"]


@dataclass(frozen=True, slots=True)
class Planned:
    """One input leg as planned: ``slot`` is where its avoidance points went, if anywhere."""

    leg: Leg
    planning: LegPlanning
    slot: int | None


PlanLeg = Callable[[Mission, Leg, bool], LegPlanning]
DetourItems = Callable[[Leg, LegPlanning], tuple[LegPlanning, list[MissionItem], list[RewriteWarning]]]


def plan_detours(
    mission: Mission,
    legs: Legs,
    *,
    plan: PlanLeg,
    detour_items: DetourItems,
    clearance_m: float,
    taken_back: dict[int, str],
) -> tuple[dict[int, list[MissionItem]], list[Planned], list[RewriteWarning]]:
    """Plan each leg; insert detours where they keep every item's meaning.

    Args:
        plan: plans one leg (``want_detour``: plan the detour too).
        detour_items: the avoidance items for a blocked leg (and the planning they came from).
        taken_back: slots whose detour ``violations`` refused on an earlier attempt, and why.

    Returns:
        (insertions: slot -> items, one ``Planned`` per leg in order, warnings).
    """
    cameras = camera_distances_by_seq(mission)
    targets = jump_targets(mission)
    insertions: dict[int, list[MissionItem]] = {}
    by_slot: dict[int, LegPlanning] = {}
    planned: list[Planned] = []
    warnings: list[RewriteWarning] = []
    for leg in legs.legs:
        slot = insertion_slot(mission, leg, legs, explain=False)
        taken = isinstance(slot, int) and slot in taken_back
        if isinstance(slot, int) and taken:
            slot = Refusal("jump-not-rewritten" if leg.jumps else "shared-destination", taken_back[slot])
        planning = plan(mission, leg, isinstance(slot, int) and slot not in by_slot)
        warnings.extend(planning.warnings)
        if not planning.blocked:
            planned.append(Planned(leg, planning, None))
            continue
        if isinstance(slot, Refusal) and not taken:
            slot = insertion_slot(mission, leg, legs)  # the same refusal, naming the other legs
        if planning.through_end_zone is not None:
            slot = Refusal("climb-crosses", planning.through_end_zone)
        ids = planning.detection.detected
        if isinstance(slot, Refusal):
            warnings.append(
                RewriteWarning(
                    code=slot.code,
                    message=f"leg {leg.label} crosses obstacle(s) {', '.join(ids)} and is left as it is: {slot.reason}",
                    seq=leg.via_seq if leg.via_seq is not None else leg.to_seq,
                    obstacle_ids=ids,
                )
            )
            planned.append(Planned(leg, planning, None))
            continue
        shared = by_slot.get(slot)
        if shared is not None:  # same start, same destination: the detour already planned
            planned.append(Planned(leg, shared, slot))
            continue
        assert planning.detour is not None
        warnings.extend(
            RewriteWarning(code=w.code, message=w.message, seq=w.seq, obstacle_ids=w.obstacle_ids or ids)
            for w in placement_warnings(mission, leg, slot, targets)
        )
        planning, items, notes = detour_items(leg, planning)
        warnings.extend(notes)
        insertions[slot] = items
        by_slot[slot] = planning
        warnings.extend(meaning_warnings(mission, leg, cameras[leg.to_seq]))
        warnings.extend(acceptance_warnings(mission, leg, clearance_m))
        planned.append(Planned(leg, planning, slot))
    return insertions, planned, warnings


def _key(leg: Leg, from_seq: int, to_seq: int) -> tuple[int, int, Position, Position]:
    return (from_seq, to_seq, leg.start, leg.end)


def violations(
    rewritten: Mission,
    legs: Legs,
    planned: list[Planned],
    insertions: dict[int, list[MissionItem]],
    *,
    home: Position | None,
    blocked: Callable[[Leg], tuple[str, ...]],
) -> dict[int, str]:
    """Slots whose detour makes a leg of ``rewritten`` cross a zone, and why.

    Args:
        legs: the input's legs (for its autopilot).
        blocked: the obstacles a leg of ``rewritten`` crosses (empty: clear).

    Raises:
        QuicknavError: a crossing leg that no detour made and the report does not name (a
            bug: the message asks for the mission).
    """
    seq_map = SeqMap.for_insertions(insertions)
    old_of: dict[int, int] = {HOME_SEQ: HOME_SEQ}
    for old in range(1, len(rewritten.items) - sum(map(len, insertions.values())) + 1):
        old_of[seq_map(old)] = old
    slot_of: dict[int, int] = {}
    # A leg may also start where an inserted point is without starting *at* it: an item at
    # 0, 0 (or a takeoff on ArduPilot) after the point inherits its position.
    slot_at: dict[tuple[float | None, float | None], int] = {}
    for slot, items in insertions.items():
        first = seq_map(slot) - len(items)
        for k, item in enumerate(items):
            slot_of[first + k] = slot
            slot_at[(item.x, item.y)] = slot
    reported = {
        _key(p.leg, p.leg.from_seq, p.leg.to_seq) for p in planned if p.slot is None and p.planning.blocked
    }
    found: dict[int, str] = {}
    for leg in find_legs(rewritten, home=home, autopilot=legs.autopilot, start=legs.start).legs:
        ids = blocked(leg)
        if not ids:
            continue
        ends = (leg.from_seq, leg.to_seq)
        culprits = {slot_of[seq] for seq in ends if seq in slot_of}
        culprits.update(
            slot_at[point]
            for point in ((leg.start.lat_deg, leg.start.lon_deg), (leg.end.lat_deg, leg.end.lon_deg))
            if point in slot_at
        )
        if not culprits:
            original = (old_of.get(leg.from_seq), old_of.get(leg.to_seq))
            if None not in original and _key(leg, *original) in reported:  # type: ignore[arg-type]
                continue  # an input leg left as it is, and named
            raise QuicknavError(
                f"internal check failed: rewritten leg {leg.label} crosses obstacle(s) {', '.join(ids)}; "
                "please report this mission and its obstacles"
            )
        for slot in culprits:
            found.setdefault(
                slot,
                f"avoidance points before item {shown(slot)} would also be flown on another path, leg {leg.label} of the "
                f"rewritten mission, which would then cross obstacle(s) {', '.join(ids)}",
            )
    return found
