"""Where avoidance points may go in the sequence, and what inserting them changes.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

Where (ArduPilot runs the DO_ and CONDITION_ items after a NAV item while flying the leg that
starts there, and skips unexecuted ones when the next NAV item loads): avoidance points go just
before the leg's destination, so after the DO/CONDITION block of the leg's start, never
between a NAV item and its DO items.

* A transit leg: just before its destination; before the first item of a survey block when the
  leg enters one (its items are never edited); not at all when both ends are in one block.
  When a DO_JUMP lands between the leg's start and its destination (on a DO item of the leg),
  the points go before that landing item, so that the jump still flies straight to the
  destination; the DO items from the landing item on then run after the detour (warned).
* A jump leg: just before the DO_JUMP, and only when the jump repeats forever. Then the points
  run on every pass and the fall-through after the jump is never flown in sequence, so targets
  and repeat counts keep exactly their meaning. A finite jump's last pass would fly the detour
  too, and inserting before its target would make the target's normal leg fly it (or change
  the target): such a jump is only checked and reported.
* An RTL leg: never (the autopilot flies it straight home).
"""

from __future__ import annotations

import math

from ..geo.shapes import Box
from ..mission.legs import Leg, LegKind, jump_target_seq
from ..mission.model import Command, Mission
from .result import RewriteWarning, SafeZone

__all__ = [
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


def jump_targets(mission: Mission) -> dict[int, list[int]]:
    """Target seq -> the seqs of the DO_JUMP / DO_JUMP_TAG items that jump there."""
    targets: dict[int, list[int]] = {}
    for index, item in enumerate(mission.items):
        if item.command in (Command.DO_JUMP, Command.DO_JUMP_TAG):
            seq = Mission.seq_of(index)
            targets.setdefault(jump_target_seq(mission, seq), []).append(seq)
    return targets


def insertion_slot(mission: Mission, leg: Leg, targets: dict[int, list[int]] | None = None) -> int | str:
    """The seq the avoidance items go in front of, or why the leg cannot be rewritten.

    A transit leg whose DO block holds a jump target (a DO_JUMP lands between the leg's start
    and its destination) gets its points in front of that target instead, so that the jump
    still flies straight to the destination, as it did before.
    """
    slot = _slot(mission, leg)
    if isinstance(slot, str) or leg.kind is not LegKind.TRANSIT:
        return slot
    landing = [
        t for t in (targets if targets is not None else jump_targets(mission)) if leg.from_seq < t < slot
    ]
    if not landing:
        return slot
    first = min(landing)
    block = mission.item_at(first).block
    if block is not None and first > 1 and mission.item_at(first - 1).block == block:
        return "a jump lands inside the complex item before its destination"
    return first


def _slot(mission: Mission, leg: Leg) -> int | str:
    if leg.kind is LegKind.RETURN:
        return "the autopilot flies RTL straight home; it cannot be rewritten"
    if leg.kind is LegKind.JUMP:
        assert leg.via_seq is not None
        if leg.repeat != -1:
            return (
                f"its DO_JUMP (seq {leg.via_seq}) repeats {leg.repeat} time(s): a detour before the jump "
                "would also be flown on the last pass, and one before the target would change the "
                "jump's target, so the jump keeps its meaning only if you move the waypoints"
            )
        return leg.via_seq
    block = mission.item_at(leg.to_seq).block
    if block is None:
        return leg.to_seq
    if leg.from_seq >= 1 and mission.item_at(leg.from_seq).block == block:
        kind = mission.blocks[block].kind
        return f"it runs inside a {kind} complex item, whose items are never edited"
    return next(Mission.seq_of(i) for i, item in enumerate(mission.items) if item.block == block)


def _between(leg: Leg) -> range:
    """Seqs of the DO/CONDITION items that run while the leg is flown."""
    end = leg.via_seq if leg.kind is LegKind.JUMP and leg.via_seq is not None else leg.to_seq
    return range(leg.from_seq + 1, end)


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
    for seq in _between(leg):
        item = mission.item_at(seq)
        if item.command == Command.CONDITION_DISTANCE:
            warnings.append(
                RewriteWarning(
                    code="condition-distance",
                    message=(
                        f"CONDITION_DISTANCE (seq {seq}) waits for {item.param1:g} m before the next NAV item, "
                        f"which is now the first avoidance point of leg {leg.label}, not seq {leg.to_seq}"
                    ),
                    seq=seq,
                )
            )
        if item.command == Command.DO_SET_ROI and item.param1 == _MAV_ROI_WPNEXT:
            warnings.append(
                RewriteWarning(
                    code="roi-next",
                    message=(
                        f"DO_SET_ROI (seq {seq}) points the camera at the next waypoint, which is now an "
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
                        f"item {seq} (NAV_WAYPOINT) has an acceptance radius of {radius:g} m, more than the "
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
            f"item {seq} loiters on a {radius_m:g} m circle that reaches into obstacle(s) {', '.join(ids)}; "
            "loiter circles are not rewritten: move the loiter or shrink its radius"
        ),
        seq=seq,
        obstacle_ids=ids,
    )


def placement_warnings(leg: Leg, slot: int, targets: dict[int, list[int]]) -> list[RewriteWarning]:
    """Warnings when the avoidance points cannot go just before the leg's destination."""
    if leg.kind is LegKind.TRANSIT and slot in targets and leg.from_seq < slot < leg.to_seq:
        return [
            RewriteWarning(
                code="jump-lands-in-leg",
                message=(
                    f"leg {leg.label}: a jump (seq {', '.join(map(str, targets[slot]))}) lands on seq {slot}, between "
                    f"the leg's start and its destination, so the avoidance points go before seq {slot} and the "
                    f"jump still flies straight to seq {leg.to_seq}; items {slot}..{leg.to_seq - 1} now run after the detour"
                ),
                seq=slot,
            )
        ]
    if leg.kind is LegKind.TRANSIT and slot != leg.to_seq:
        return [
            RewriteWarning(
                code="block-entry-moved",
                message=(
                    f"leg {leg.label} enters a complex item: its avoidance points go before the complex "
                    f"item's first item (seq {slot}), so that item's leading commands now run after the detour"
                ),
                seq=leg.to_seq,
            )
        ]
    return []
