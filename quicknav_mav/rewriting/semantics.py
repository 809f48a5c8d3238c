"""Where avoidance points may go in the sequence, and what inserting them changes.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

Where: items inserted in front of seq k (a *slot*) are flown by every path of the program that
steps from item k - 1 to item k in sequence, and by no path that jumps to k (a jump keeps
pointing at the item it targeted); ``mission.flow`` records which slots each leg steps
through. A leg's avoidance points may go into slot k when

* from k the program always reaches the leg's destination (no jump on the way that can go
  either way, no other NAV item): the points are followed by exactly that destination;
* every path through k starts where this leg starts (the same position): no other leg, a
  jump's other outcome, a landing sequence or an unknown start, flies the detour planned for
  this one;
* k is not inside a survey or corridor scan (a ComplexItem's items are never edited);
* in flight, k is not before the item the vehicle flies to (``Legs.first_slot``): items
  inserted there would move that item and every jump counter the firmware keeps by index.

Of the slots that qualify, the one latest on the leg's way is taken: just before the
destination, so after the DO/CONDITION block of the leg's start (ArduPilot runs those while
flying the leg that starts there, and skips unexecuted ones when the next NAV item loads). It
is earlier when the destination is also entered from elsewhere (a jump landing on one of the
leg's DO items, a landing sequence: the points go before that item), before a survey's first
item, or before a DO_JUMP that always jumps (a -1 repeat on ArduPilot: the points are flown
on every pass, the target unchanged). A finite jump, whose last pass would fly the detour too,
and an RTL leg (the autopilot flies it straight home) are only checked and reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geo.shapes import Box
from ..mission.flow import deterministic_end, resolve_jump
from ..mission.legs import Leg, LegKind, Legs
from ..mission.model import Command, Mission
from ..mission.numbering import shown
from .result import RewriteWarning, SafeZone

__all__ = [
    "Refusal",
    "acceptance_warnings",
    "camera_distances_by_seq",
    "insertion_slot",
    "jump_targets",
    "loiter_radius_m",
    "meaning_warnings",
    "placement_warnings",
]

_MAV_ROI_WPNEXT = 1
_LOITERS_RADIUS_PARAM = {
    int(Command.NAV_LOITER_UNLIM): "param3",
    int(Command.NAV_LOITER_TURNS): "param3",
    int(Command.NAV_LOITER_TIME): "param3",
    int(Command.NAV_LOITER_TO_ALT): "param2",
}
_JUMPS = (Command.DO_JUMP, Command.DO_JUMP_TAG)
_TAKEOFFS = (Command.NAV_TAKEOFF, 84)  # NAV_TAKEOFF, NAV_VTOL_TAKEOFF


def jump_targets(mission: Mission) -> dict[int, list[int]]:
    """Target seq -> the seqs of the DO_JUMP / DO_JUMP_TAG items that jump there (a tag no
    JUMP_TAG carries targets nothing)."""
    targets: dict[int, list[int]] = {}
    for index, item in enumerate(mission.items):
        if item.command in _JUMPS:
            seq = Mission.seq_of(index)
            target = resolve_jump(mission, seq)
            if target is not None:
                targets.setdefault(target, []).append(seq)
    return targets


def _inside_block(mission: Mission, slot: int) -> bool:
    if slot < 2 or slot > len(mission.items):
        return False
    block = mission.item_at(slot).block
    return block is not None and mission.item_at(slot - 1).block == block


def _preference(leg: Leg) -> list[int]:
    """The leg's slots, latest on its way first (its first path's order; others after)."""
    way = [*leg.between, leg.destination_seq]
    order = {seq: i for i, seq in enumerate(way)}
    return sorted(leg.passes, key=lambda k: (-order.get(k, -1), -k))


@dataclass(frozen=True, slots=True)
class Refusal:
    """Why a leg cannot be rewritten: the warning code and the reason, for the report."""

    code: str
    reason: str


def insertion_slot(mission: Mission, leg: Leg, legs: Legs, *, explain: bool = True) -> int | Refusal:
    """The seq the avoidance items go in front of, or why the leg cannot be rewritten
    (the rules of the module docstring). ``explain=False`` skips naming the other legs in a
    refusal (a scan of every leg): for a leg that may turn out clear."""
    if leg.kind is LegKind.RETURN:
        return Refusal("rtl-crosses", "the autopilot flies RTL straight home; it cannot be rewritten")
    if mission.item_at(leg.to_seq).command in _TAKEOFFS:
        return Refusal(
            "takeoff-crosses",
            f"item {shown(leg.to_seq)} is a takeoff: avoidance waypoints before it would be flown before the vehicle "
            "takes off (and ArduPilot takes off where it stands, ignoring the takeoff's position)",
        )
    refusals: list[Refusal] = []
    for slot in _preference(leg):
        if slot < legs.first_slot:
            refusals.append(
                Refusal(
                    "flown-part",
                    f"avoidance points before item {shown(slot)} would go into the part of the mission already flown, in "
                    f"front of the item the vehicle flies to ({shown(legs.first_slot)}), and move it",
                )
            )
            continue
        if _inside_block(mission, slot):
            block = mission.blocks[mission.item_at(slot).block or 0]
            refusals.append(
                Refusal(
                    "block-crosses",
                    f"it runs inside a {block.kind} complex item, whose items are never edited",
                )
            )
            continue
        if deterministic_end(mission, slot, legs.autopilot) != leg.to_seq:
            refusals.append(Refusal("jump-not-rewritten", _undecided(mission, slot, leg, legs.autopilot)))
            continue
        if not legs.slots.only(slot, leg.start):
            refusals.append(
                Refusal(
                    "jump-not-rewritten" if leg.kind is LegKind.JUMP else "shared-destination",
                    f"item {shown(leg.to_seq)} is also reached this way on "
                    f"{_others(legs, leg, slot) if explain else 'another leg'}, which a detour "
                    "planned for this leg would change",
                )
            )
            continue
        return slot
    if refusals:
        return refusals[0]
    return Refusal("shared-destination", f"no item before {shown(leg.to_seq)} is passed only on this leg")


def _others(legs: Legs, leg: Leg, slot: int) -> str:
    """The other legs through ``slot``, named."""
    names = [f"leg {other.label}" for other in legs.legs if slot in other.passes and other.start != leg.start]
    if legs.slots.unknown(slot):
        names.append("a leg from an unknown position (a landing sequence, an unknown start)")
    listed = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
    return listed or "another leg"


def _undecided(mission: Mission, slot: int, leg: Leg, autopilot: int | None) -> str:
    """Why a detour in ``slot`` would not always lead to the leg's destination."""
    for seq in (*leg.between, leg.to_seq):
        if seq < slot or mission.item_at(seq).command not in _JUMPS:
            continue
        repeat = mission.item_at(seq).param2
        if repeat == -1:
            return (
                f"its jump (seq {shown(seq)}) repeats forever only on ArduPilot (PX4 keeps the count in 16 bits, so -1 may "
                "fall through): a detour before it could be flown on the way to another item; rewriting it needs "
                "the mission to be known as ArduPilot's (a .plan's firmwareType, or the vehicle)"
            )
        return (
            f"its jump (seq {shown(seq)}) repeats {repeat:g} time(s): a detour before the jump would also be flown on the "
            "last pass, and one before the target would change the jump's target, so the jump keeps its "
            "meaning only if you move the waypoints"
        )
    return f"the program does not always go from seq {shown(slot)} to item {shown(leg.to_seq)}"


def camera_distances_by_seq(mission: Mission) -> list[float]:
    """``result[seq]``: the DO_SET_CAM_TRIGG_DIST distance in effect (0 = off) once every item
    up to ``seq - 1`` has run; index 0 and ``len(mission) + 1`` included."""
    distances = [0.0, 0.0]
    current = 0.0
    for item in mission.items:
        if item.command == Command.DO_SET_CAM_TRIGG_DIST and item.param1 is not None:
            current = max(item.param1, 0.0)
        distances.append(current)
    return distances


def meaning_warnings(mission: Mission, leg: Leg, camera_m: float) -> list[RewriteWarning]:
    """What a detour on ``leg`` changes: CONDITION_DISTANCE, ROI on the next waypoint, distance
    camera triggering, spline curves."""
    warnings: list[RewriteWarning] = []
    for seq in leg.between:
        item = mission.item_at(seq)
        if item.command == Command.CONDITION_DISTANCE:
            warnings.append(
                RewriteWarning(
                    code="condition-distance",
                    message=(
                        f"CONDITION_DISTANCE (seq {shown(seq)}) waits for {item.param1:g} m before the next NAV item, "
                        f"which is now the first avoidance point of leg {leg.label}, not seq {shown(leg.to_seq)}"
                    ),
                    seq=seq,
                )
            )
        if item.command == Command.DO_SET_ROI and item.param1 == _MAV_ROI_WPNEXT:
            warnings.append(
                RewriteWarning(
                    code="roi-next",
                    message=(
                        f"DO_SET_ROI (seq {shown(seq)}) points the camera at the next waypoint, which is now an "
                        f"avoidance point of leg {leg.label}"
                    ),
                    seq=seq,
                )
            )
    if camera_m > 0:
        warnings.append(
            RewriteWarning(
                code="camera-distance",
                message=(
                    f"the camera triggers every {camera_m:g} m (DO_SET_CAM_TRIGG_DIST) on leg {leg.label}, so it "
                    "also takes pictures along the detour"
                ),
                seq=leg.to_seq,
            )
        )
    spline = int(Command.NAV_SPLINE_WAYPOINT)
    ends = [seq for seq in (leg.from_seq, leg.to_seq) if seq >= 1 and mission.item_at(seq).command == spline]
    if ends:
        warnings.append(
            RewriteWarning(
                code="spline-leg",
                message=(
                    f"leg {leg.label} is a spline leg: the straight avoidance waypoints inserted into it "
                    "change the curve the autopilot flies before and after them"
                ),
                seq=ends[-1],
            )
        )
    return warnings


def acceptance_warnings(mission: Mission, leg: Leg, clearance_m: float) -> list[RewriteWarning]:
    """NAV_WAYPOINT ends of a rewritten leg whose acceptance radius (param2, used by PX4 and
    ArduPlane) is larger than the clearance: the vehicle may turn early and cut a zone."""
    warnings: list[RewriteWarning] = []
    for seq in (leg.from_seq, leg.to_seq):
        if seq < 1:
            continue
        item = mission.item_at(seq)
        radius = item.param2
        if item.command == Command.NAV_WAYPOINT and radius is not None and radius > clearance_m:
            warnings.append(
                RewriteWarning(
                    code="acceptance-radius",
                    message=(
                        f"item {shown(seq)} (NAV_WAYPOINT) has an acceptance radius of {radius:g} m, more than the "
                        f"clearance of {clearance_m:g} m: PX4 and ArduPlane count it reached that early and may "
                        f"cut the corner next to leg {leg.label}; use --clearance {radius:g}"
                    ),
                    seq=seq,
                )
            )
    return warnings


def loiter_radius_m(mission: Mission, seq: int) -> float:
    """The orbit radius of a loiter item (0 when it is not one, or uses the default)."""
    item = mission.item_at(seq)
    name = _LOITERS_RADIUS_PARAM.get(item.command)
    value = getattr(item, name) if name else None
    return abs(value) if value is not None and math.isfinite(value) else 0.0


def box_distance_m(box: Box, x: float, y: float) -> float:
    """Distance from a point to a box (0 inside), metres."""
    dx = max(box.xmin - x, 0.0, x - box.xmax)
    dy = max(box.ymin - y, 0.0, y - box.ymax)
    return math.hypot(dx, dy)


def loiter_warning(
    seq: int, radius_m: float, zones: tuple[SafeZone, ...], x: float, y: float
) -> RewriteWarning | None:
    """A warning when a loiter circle of ``radius_m`` around (x, y) reaches into a zone."""
    ids = tuple(zone.id for zone in zones if box_distance_m(zone.box, x, y) < radius_m)
    if not ids:
        return None
    return RewriteWarning(
        code="loiter-radius",
        message=(
            f"item {shown(seq)} loiters on a {radius_m:g} m circle that reaches into obstacle(s) {', '.join(ids)}; "
            "loiter circles are not rewritten: move the loiter or shrink its radius"
        ),
        seq=seq,
        obstacle_ids=ids,
    )


def placement_warnings(
    mission: Mission, leg: Leg, slot: int, targets: dict[int, list[int]]
) -> list[RewriteWarning]:
    """Warnings when the avoidance points cannot go just before the leg's destination."""
    if slot == leg.to_seq:
        return []
    if mission.item_at(slot).command in _JUMPS and leg.via_seq == slot:
        # The leg is that jump's own (it always jumps): any other jump in the slot is passed
        # through on the way (a jump done repeating, a count of 0) and is told as below.
        return [
            RewriteWarning(
                code="jump-detour",
                message=(
                    f"leg {leg.label}: the avoidance points go just before the DO_JUMP (seq {shown(slot)}), which repeats "
                    "forever, so they are flown on every pass and its target is unchanged"
                ),
                seq=slot,
            )
        ]
    if slot in targets and slot < leg.to_seq:
        return [
            RewriteWarning(
                code="jump-lands-in-leg",
                message=(
                    f"leg {leg.label}: a jump (seq {', '.join(str(shown(t)) for t in targets[slot])}) lands on seq {shown(slot)}, between "
                    f"the leg's start and its destination, so the avoidance points go before seq {shown(slot)} and the "
                    f"jump still flies straight to seq {shown(leg.to_seq)}; items {shown(slot)}..{shown(leg.to_seq - 1)} now run after the detour"
                ),
                seq=slot,
            )
        ]
    block = mission.item_at(leg.to_seq).block
    if block is not None and mission.item_at(slot).block == block:
        return [
            RewriteWarning(
                code="block-entry-moved",
                message=(
                    f"leg {leg.label} enters a complex item: its avoidance points go before the complex "
                    f"item's first item (seq {shown(slot)}), so that item's leading commands now run after the detour"
                ),
                seq=leg.to_seq,
            )
        ]
    return [
        RewriteWarning(
            code="detour-moved",
            message=(
                f"leg {leg.label}: item {shown(leg.to_seq)} is also entered from elsewhere (a landing sequence, a jump), so "
                f"the avoidance points go before seq {shown(slot)}, which only this leg passes; items "
                f"{shown(slot)}..{shown(leg.to_seq - 1)} now run after the detour"
            ),
            seq=slot,
        )
    ]
