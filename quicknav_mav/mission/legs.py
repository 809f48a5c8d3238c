"""Which stretches of a mission the vehicle flies in a straight line: its legs.

Layer: core (mission). Standard library and the mission model only; never ``geo`` or I/O.

The legs are every leg the autopilot's program can fly (``mission.flow`` explores it, jumps
and all; ``docs/rewrite.md`` gives each rule with its firmware source):

* A leg joins the vehicle's position to the next item that flies to a position: MAVLink's
  ``isDestination`` commands (NAV_WAYPOINT, SPLINE_WAYPOINT, LOITER_*, LAND, TAKEOFF, their VTOL
  variants...), from the generated command table, never a hand-kept list.
* The first leg starts at home (the mission's, else the vehicle's). Without either, the legs
  into the first positioned item and every RTL leg are not checked (gaps).
* Latitude and longitude both 0 mean "where the vehicle is": a TAKEOFF at 0, 0 climbs over the
  vehicle's position, a LOITER_TURNS at 0, 0 circles where it is. Such an item changes the
  altitude, not the position, and the next leg starts from it, wherever the program came from
  (after a jump back to a takeoff at 0, 0 the next leg starts where the jump was taken).
* DO_JUMP and DO_JUMP_TAG are followed as the autopilot follows them: a jump that can be taken
  and not adds the legs of both; a jump to a jump, to a DO item or to an item at 0, 0 flies on
  to the next positioned item (a jump leg, ``via_seq`` the first jump taken).
* NAV_RETURN_TO_LAUNCH adds a leg straight home; the vehicle is at home after it.
* After a LAND the vehicle stands where it landed; a leg follows only if the mission goes on.
* DO_LAND_START, DO_SET_ROI_LOCATION and other non-destination items carry a position but do not
  fly there. A landing sequence is entered from wherever the vehicle is: the leg into its first
  positioned item is a gap, and so is the leg into an item the program never reaches.
* A destination item with no global position (a local frame, a missing coordinate) leaves the
  vehicle somewhere unknown: the legs into it and out of it are gaps. So are those of an opaque
  ComplexItem (a StructureScan passed through unchecked): its path is not in the file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from ..errors import InvalidMissionError
from .flow import (
    ARDUPILOT,
    HOME_UNKNOWN_RTL,
    HOME_UNKNOWN_START,
    PX4,
    FlightStart,
    FlowLeg,
    FlowNote,
    SlotUsers,
    explore,
    resolve_jump,
)
from .model import HOME_SEQ, Mission, MissionItem, Position
from .numbering import offset, shown

__all__ = [
    "ARDUPILOT",
    "PX4",
    "FlightStart",
    "HOME_UNKNOWN_RTL",
    "HOME_UNKNOWN_START",
    "Leg",
    "LegGap",
    "LegKind",
    "Legs",
    "find_legs",
    "jump_target_seq",
]


class LegKind(Enum):
    """Why the vehicle flies a leg."""

    TRANSIT = "transit"
    """From one position to the next positioned item, in mission order."""
    JUMP = "jump"
    """Through a DO_JUMP or DO_JUMP_TAG that is taken, back (or forward) to its target."""
    RETURN = "rtl"
    """NAV_RETURN_TO_LAUNCH: straight home."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Leg:
    """One straight leg.

    Args:
        kind: transit, jump or return.
        from_seq: the item whose position the leg starts at (0 = home).
        to_seq: the item the leg flies to (0 = home, for a return).
        start: where the leg starts (for a 0, 0 item, the position it inherited).
        end: where the leg ends.
        via_seq: the first jump taken on the way (jump legs) or the RTL item (return legs).
        repeat: that jump's repeat count (-1 = forever).
        jumps: every jump taken on the way, in order (a jump to a jump takes two).
        passes: the slots the program steps through on the way (``mission.flow``): items
            inserted in front of one of these seqs are flown on this leg.
        between: the items the program runs on the way (DO items, jumps), in order.
    """

    kind: LegKind
    from_seq: int
    to_seq: int
    start: Position
    end: Position
    via_seq: int | None = None
    repeat: int | None = None
    jumps: tuple[int, ...] = ()
    passes: frozenset[int] = frozenset()
    between: tuple[int, ...] = ()

    @property
    def label(self) -> str:
        """``"2 -> 3"``, ``"5 -> 2 (jump 6)"``, ``"4 -> 2 (jump 5 -> 7)"``, ``"8 -> home (RTL 9)"``."""
        # Numbers as the mission's source gives them (``mission.numbering``), home by name.
        to = "home" if self.to_seq == HOME_SEQ and self.kind is LegKind.RETURN else str(shown(self.to_seq))
        start = "home" if self.from_seq == HOME_SEQ and offset() else str(shown(self.from_seq))
        base = f"{start} -> {to}"
        if self.kind is LegKind.JUMP:
            jumps = self.jumps or ((self.via_seq,) if self.via_seq is not None else ())
            return f"{base} (jump {' -> '.join(str(shown(seq)) for seq in jumps)})"
        if self.kind is LegKind.RETURN and self.via_seq is not None:
            return f"{base} (RTL {shown(self.via_seq)})"
        return base

    @property
    def destination_seq(self) -> int:
        """The item the program stops at: ``to_seq``, or the RTL item for a return."""
        if self.kind is LegKind.RETURN and self.via_seq is not None:
            return self.via_seq
        return self.to_seq


@dataclass(frozen=True, slots=True)
class LegGap:
    """A leg the vehicle can fly that cannot be checked: the item it leads into, and why."""

    seq: int
    reason: str


@dataclass(frozen=True, slots=True)
class Legs:
    """The legs of a mission in mission order, the legs that cannot be checked, the jumps that
    end the mission, and who flies through each slot."""

    legs: tuple[Leg, ...]
    gaps: tuple[LegGap, ...]
    notes: tuple[FlowNote, ...] = ()
    slots: SlotUsers = field(default_factory=SlotUsers)
    autopilot: int | None = None
    start: FlightStart | None = None
    """A flying vehicle's position and target: the legs are those it can still fly, and no
    slot before its target may take items (that would move the item it flies to)."""

    @property
    def first_slot(self) -> int:
        """The first slot that may take inserted items (the vehicle's target in flight)."""
        return 1 if self.start is None else self.start.seq


def jump_target_seq(mission: Mission, seq: int) -> int:
    """The seq a DO_JUMP or DO_JUMP_TAG at ``seq`` continues at.

    Raises:
        InvalidMissionError: the target is missing: a seq outside ``1..len(mission)`` (ArduPilot
            rejects a jump to home, seq 0), or a tag no JUMP_TAG carries.
    """
    target = resolve_jump(mission, seq)
    if target is None:
        tag = mission.item_at(seq).param1
        raise InvalidMissionError(
            f"DO_JUMP_TAG jumps to tag {tag!r}, but no JUMP_TAG item carries it", item=seq, field="param1"
        )
    return target


def _repeat(item: MissionItem) -> int:
    return int(item.param2) if item.param2 is not None else 0


def _leg(mission: Mission, flow: FlowLeg) -> Leg:
    assert flow.start is not None and flow.end is not None
    if flow.rtl:
        kind, to_seq, via = LegKind.RETURN, HOME_SEQ, flow.to_seq
    elif flow.jumps:
        kind, to_seq, via = LegKind.JUMP, flow.to_seq, flow.jumps[0]
    else:
        kind, to_seq, via = LegKind.TRANSIT, flow.to_seq, None
    return Leg(
        kind=kind,
        from_seq=flow.start.seq,
        to_seq=to_seq,
        start=flow.start.position,
        end=flow.end,
        via_seq=via,
        repeat=_repeat(mission.item_at(via)) if kind is LegKind.JUMP and via is not None else None,
        jumps=flow.jumps,
        passes=flow.passes,
        between=flow.between,
    )


def _order(leg: Leg) -> tuple[int, int, int, int, tuple[int, ...]]:
    anchor = leg.via_seq if leg.via_seq is not None else leg.to_seq
    rank = {LegKind.TRANSIT: 0, LegKind.JUMP: 1, LegKind.RETURN: 2}[leg.kind]
    return (anchor, rank, leg.from_seq, leg.to_seq, leg.jumps)


def find_legs(
    mission: Mission,
    *,
    home: Position | None = None,
    autopilot: int | None = None,
    start: FlightStart | None = None,
) -> Legs:
    """Every leg ``mission`` can fly, in mission order (jump and return legs where their item
    is), and every leg that cannot be checked.

    Args:
        home: the vehicle's home, used when the mission has no home of its own (a PX4
            mission, a file without a home row): the first leg starts there and RTL legs end
            there. The mission's own home wins when it has one.
        autopilot: MAV_AUTOPILOT of the vehicle, if known: 3 (ArduPilot) makes a repeat count
            of -1 jump forever; otherwise (PX4, unknown) a -1 jump may also fall through.
        start: a flying vehicle (``mission.flow.FlightStart``): only the legs it can still fly,
            the first from where it is to the item it flies to.

    Raises:
        InvalidMissionError: a DO_JUMP targets a missing item, or a jump's target or repeat
            count is not a whole number; ``start`` beyond the mission.
    """
    flow = explore(mission, home=home, autopilot=autopilot, start=start)
    legs = sorted(
        (_leg(mission, leg) for leg in flow.legs if leg.start is not None and leg.end is not None), key=_order
    )
    gaps: dict[int, str] = {}
    for leg in flow.legs:
        if leg.start is None:
            gaps.setdefault(leg.to_seq, leg.reason)
    return Legs(
        legs=tuple(legs),
        gaps=tuple(LegGap(seq, reason) for seq, reason in sorted(gaps.items())),
        notes=flow.notes,
        slots=SlotUsers.of(flow.legs),
        autopilot=autopilot,
        start=start,
    )
