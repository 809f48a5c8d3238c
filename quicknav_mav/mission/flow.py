"""Where a mission's program counter can go: every leg the autopilot can fly, jumps included.

Layer: core (mission). Standard library and the mission model only; never ``geo`` or I/O.

The autopilot runs a mission as a program (ArduPilot ``libraries/AP_Mission/AP_Mission.cpp``,
PX4 ``src/modules/navigator/mission_base.cpp``): after each NAV item it scans forward for the
next one (``AP_Mission::advance_current_nav_cmd``), resolving DO_JUMPs on the way
(``AP_Mission::get_next_cmd``; PX4 ``MissionBase::getNonJumpItem``) and running the DO items it
passes. This module explores that program as a finite state space, the state being where the
scan starts and where the vehicle is, and takes **both** outcomes of every jump that can go
either way, so the legs found are a superset of the legs flown whatever the jump counters
hold. The rules, each with its source (``docs/rewrite.md``, "Legs", says more):

* A jump with repeat count n > 0 is taken while it has run fewer than n times, then falls
  through (``get_next_cmd``: ``get_jump_times_run(cmd) < num_times``; PX4
  ``do_jump_current_count < do_jump_repeat_count``): both outcomes. ArduPilot tracks at most
  ``AP_MISSION_MAX_NUM_DO_JUMP_COMMANDS`` jumps and never takes the others
  (``get_jump_times_run`` returns ``AP_MISSION_JUMP_TIMES_MAX``); both outcomes cover that too.
* Repeat 0 is never taken (0 < 0 is false on both autopilots).
* Repeat -1 is ``AP_MISSION_JUMP_REPEAT_FOREVER`` on ArduPilot: always taken. PX4 stores the
  count in ``mission_item_s::do_jump_repeat_count``, a ``uint16_t`` (``navigation.h``,
  ``MavlinkMissionManager::parse_mavlink_mission_item``), so -1 is not "forever" there: unless
  the mission is known to be for ArduPilot, a -1 jump may fall through as well.
* A jump to a jump is followed in the same scan (``get_next_cmd`` loops); a jump to a DO item
  runs it and scans on to the next NAV item; a jump to a NAV item at 0, 0 (a takeoff, a
  loiter) flies nowhere: the vehicle stays where it is and the next leg starts there.
* DO_JUMP_TAG jumps to the lowest-seq JUMP_TAG with its tag (``get_index_of_jump_tag``); with
  no such tag ArduPilot ends the mission there (the target becomes 0, which ``get_next_cmd``
  refuses). A cycle of jumps that repeat forever with no NAV item in it ends the mission too
  (``get_next_cmd`` gives up after 64 jumps). Both are reported (``notes``).
* A takeoff (NAV_TAKEOFF, NAV_VTOL_TAKEOFF) with a position: ArduPilot climbs where the vehicle
  is and ignores the position (Copter ``ModeAuto::takeoff_start``, Plane ``Plane::do_takeoff``),
  PX4 flies there after climbing; unless the autopilot is known, both.
* A landing sequence (DO_LAND_START) is started from wherever the vehicle is when it lands
  (``AP_Mission::jump_to_landing_sequence``, PX4's ``land_start_index``): the leg into its
  first positioned item has an unknown start. So does an item the program never reaches in
  sequence: it flies only when the mission is set there (MISSION_SET_CURRENT).

In flight (``start``: a ``FlightStart``, the vehicle's position and the item it flies to) the
program is explored from there instead of from home: the first leg joins the vehicle to that
item, the items before it count as flown (none is reported unreached), and they are explored
again only where a jump or a landing sequence leads back to them.

Slots: inserting items in front of seq k is flown by every path that steps from item k - 1 to
item k in sequence, and by no path that jumps to k (a jump keeps pointing at the item it
targeted). ``passes`` records, per leg, the slots its paths step through.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

from ..errors import InvalidMissionError
from .jumps import (
    ARDUPILOT,
    PX4,
    TAKEOFFS,
    ScanKind,
    deterministic_end,
    integer_param,
    is_zero_zero,
    jump_outcomes,
    resolve_jump,
    scan_kind,
)
from .model import HOME_SEQ, Command, Mission, Position, is_destination
from .numbering import shown
from .validate import is_opaque_placeholder

__all__ = [
    "ARDUPILOT",
    "PX4",
    "FlightStart",
    "FlowLeg",
    "FlowNote",
    "Here",
    "SlotUsers",
    "deterministic_end",
    "position_key",
    "HOME_UNKNOWN_RTL",
    "HOME_UNKNOWN_START",
    "MissionFlow",
    "explore",
    "jump_outcomes",
    "resolve_jump",
]

HOME_UNKNOWN_START = (
    "home is unknown (the mission has no home item and the vehicle's home was not given), "
    "so the first leg starts at an unknown position"
)
HOME_UNKNOWN_RTL = "home is unknown, so the RTL leg flies to an unknown position"

_MAX_STEPS = 2_000_000
_GET_NEXT_CMD_MAX_JUMPS = 64


def position_key(position: Position) -> tuple[float, float, float | None, str]:
    """A position as plain values: hashing them is several times cheaper than the dataclass."""
    return (position.lat_deg, position.lon_deg, position.alt_m, position.alt_frame.value)


@dataclass(frozen=True, slots=True, eq=False)
class Here:
    """Where the vehicle is: at the position of item ``seq`` (0 = home); ``via`` are the jumps
    taken, in the scan that got there, to an item at 0, 0 that inherited the position (the
    next leg is then a jump leg). Equal when all three are."""

    seq: int
    position: Position
    via: tuple[int, ...] = ()
    key: tuple[object, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "key", (self.seq, *position_key(self.position), self.via))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Here) and self.key == other.key

    def __hash__(self) -> int:
        return hash(self.key)


@dataclass(frozen=True, slots=True)
class FlightStart:
    """A flying vehicle: where it is and the item it flies to (its MISSION_CURRENT).

    Attributes:
        seq: the item the vehicle heads for, in the model's numbering (home is 0).
        position: where the vehicle is (its altitude in the frame the legs compare: relative).
    """

    seq: int
    position: Position

    def __post_init__(self) -> None:
        if self.seq < 1:
            raise ValueError(f"a flying vehicle heads for an item at seq 1 or later, not {self.seq}")


@dataclass(frozen=True, slots=True)
class FlowNote:
    """A jump that ends the mission (a missing tag, a cycle with no NAV item)."""

    seq: int
    message: str


@dataclass(frozen=True, slots=True, kw_only=True)
class FlowLeg:
    """One leg the program can fly, with how its paths get there.

    Attributes:
        start: where it starts, or None when that is unknown (the leg is not checked).
        reason: why the start is unknown.
        to_seq: the item the scan stops at.
        end: that item's position (None for an RTL leg to an unknown home, or no position).
        rtl: an RTL leg (to home).
        jumps: the jumps taken on the way, in order.
        passes: the slots its paths step through (see the module docstring).
        between: the items its (first) path runs on the way, in order.
    """

    start: Here | None
    reason: str = ""
    to_seq: int
    end: Position | None
    rtl: bool = False
    jumps: tuple[int, ...] = ()
    passes: frozenset[int] = frozenset()
    between: tuple[int, ...] = ()


@dataclass(frozen=True, slots=True)
class MissionFlow:
    """Every leg the program can fly (known and unknown starts) and the notes."""

    legs: tuple[FlowLeg, ...]
    notes: tuple[FlowNote, ...]


@dataclass(frozen=True, slots=True)
class _Walk:
    end: int | None  # the seq the scan stops at; None: the mission ends
    passes: frozenset[int]
    taken: tuple[int, ...]
    between: tuple[int, ...]
    note: FlowNote | None = None


class _Explorer:
    def __init__(
        self, mission: Mission, home: Position | None, autopilot: int | None, start: FlightStart | None = None
    ) -> None:
        self.mission = mission
        self.home = home
        self.autopilot = autopilot
        self.start = start
        self.items = mission.items
        self.positions = [item.position for item in mission.items]
        self.kinds = [
            scan_kind(item, position) for item, position in zip(mission.items, self.positions, strict=True)
        ]
        # In flight the items before the vehicle's target are flown: none of them is "unreached".
        self.unreached_from = 0 if start is None else min(start.seq, len(mission.items) + 1) - 1
        self.jumps: dict[int, tuple[int | None, bool, bool]] = {}
        for index, kind in enumerate(self.kinds):
            if kind is ScanKind.JUMP:
                seq = Mission.seq_of(index)
                self.jumps[seq] = (resolve_jump(mission, seq), *jump_outcomes(mission, seq, autopilot))
        self.steps = 0
        # Where the program is and where the vehicle is: a handful per item in real missions.
        self.max_states = max(100_000, 20 * len(mission.items))
        self.walk_cache: dict[tuple[str, int], list[_Walk]] = {}
        self.legs: dict[tuple[object, ...], FlowLeg] = {}
        self.notes: dict[tuple[int, str], FlowNote] = {}
        self.reached: set[int] = set()

    # -- one scan: from an entry point to the item where the program stops ---------------------

    def walks(self, entry: tuple[str, int]) -> list[_Walk]:
        """Every path of one scan: ``("after", s)`` follows item s (0: the mission's start),
        ``("at", k)`` starts at item k as a jump or MISSION_SET_CURRENT would."""
        cached = self.walk_cache.get(entry)
        if cached is None:
            how, s = entry
            first = s + 1 if how == "after" else s
            passes = frozenset({first}) if how == "after" else frozenset()
            if first <= len(self.items) and self.kinds[first - 1] is ScanKind.STOP:
                cached = [_Walk(first, passes, (), ())]  # the common case: the next item flies
            else:
                cached = list(self._walk(first, passes))
            self.walk_cache[entry] = cached
        return cached

    def _walk(self, first: int, passes: frozenset[int]) -> Iterator[_Walk]:
        last = len(self.items)
        stack: list[tuple[int, frozenset[int], tuple[int, ...], tuple[int, ...]]] = [(first, passes, (), ())]
        while stack:
            k, passes, taken, between = stack.pop()
            self.steps += 1
            if self.steps > _MAX_STEPS:
                raise InvalidMissionError(
                    f"the mission's jumps make more than {_MAX_STEPS:,} paths to explore, too many to check "
                    "every leg the vehicle can fly; simplify its DO_JUMPs",
                    field="param1",
                )
            if k > last:
                yield _Walk(None, passes, taken, between)
                continue
            if k in between:
                note = self._cycle_note(k, between, taken)
                if note is not None:
                    yield _Walk(None, passes, taken, between, note)
                continue  # another outcome of a finite jump leaves the cycle
            kind = self.kinds[k - 1]
            if kind is ScanKind.STOP:
                yield _Walk(k, passes, taken, between)
                continue
            if kind is ScanKind.PASS:
                stack.append((k + 1, passes | {k + 1}, taken, (*between, k)))
                continue
            target, take, fall = self.jumps[k]
            if target is None:
                tag = self.items[k - 1].param1
                note = FlowNote(
                    k,
                    f"DO_JUMP_TAG (seq {k}) jumps to tag {tag:g}, which no JUMP_TAG carries: ArduPilot ends the "
                    "mission there (AP_Mission::get_next_cmd) and the vehicle holds where it is; PX4 refuses "
                    "DO_JUMP_TAG",
                )
                yield _Walk(None, passes, taken, (*between, k), note)
                continue
            if fall:
                stack.append((k + 1, passes | {k + 1}, taken, (*between, k)))
            if take:
                stack.append((target, passes, (*taken, k), (*between, k)))

    def _cycle_note(self, k: int, between: tuple[int, ...], taken: tuple[int, ...]) -> FlowNote | None:
        cycle = between[between.index(k) :]
        jumps = [seq for seq in cycle if seq in taken]
        repeats = [integer_param(self.items[seq - 1], seq, "param2") for seq in jumps]
        if not jumps or any(repeat != -1 for repeat in repeats):
            return None
        named = ", ".join(str(seq) for seq in jumps)
        return FlowNote(
            jumps[0],
            f"the jump(s) at seq {named} repeat forever around items {min(cycle)}..{max(cycle)}, which hold no NAV "
            f"item: ArduPilot gives up after {_GET_NEXT_CMD_MAX_JUMPS} jumps (AP_Mission::get_next_cmd) and ends "
            "the mission there, the vehicle holding where it is",
        )

    # -- the state space: (entry point, where the vehicle is) --------------------------------------

    def run(self) -> MissionFlow:
        home_here = Here(HOME_SEQ, self.home) if self.home is not None else None
        queue: deque[tuple[tuple[str, int], Here | None, str]] = deque(
            [(("after", HOME_SEQ), home_here, HOME_UNKNOWN_START)]
        )
        if self.start is not None:
            # The vehicle flies on from where it is to its target, stepping into slot ``seq`` as
            # a list that continued from the item before would (``advance_current_nav_cmd``).
            before = self.start.seq - 1
            queue = deque([(("after", before), Here(before, self.start.position), "")])
        for index, item in enumerate(self.items):
            if item.command == Command.DO_LAND_START:
                seq = Mission.seq_of(index)
                queue.append(
                    (
                        ("at", seq),
                        None,
                        f"a landing sequence (DO_LAND_START at seq {shown(seq)}) starts from wherever the vehicle is when it "
                        "begins to land (ArduPilot AP_Mission::jump_to_landing_sequence on RTL or a failsafe, PX4's "
                        "land start)",
                    )
                )
        seen: set[tuple[tuple[str, int], Here | None]] = set()
        while True:
            while queue:
                entry, here, reason = queue.popleft()
                if (entry, here) in seen:
                    continue
                seen.add((entry, here))
                if len(seen) > self.max_states:
                    raise InvalidMissionError(
                        f"the mission's jumps lead to more than {self.max_states:,} distinct situations, too many to "
                        "check every leg the vehicle can fly; simplify its DO_JUMPs",
                        field="param1",
                    )
                for walk in self.walks(entry):
                    queue.extend(self._arrive(walk, here, reason))
            unreached = self._first_unreached()
            if unreached is None:
                break
            seq, position = unreached
            reason = (
                f"item {shown(seq)} is never reached in sequence (it follows a jump that always jumps, or the end of "
                "the reachable mission): it flies only when the mission is set there (MISSION_SET_CURRENT), "
                "from wherever the vehicle is then"
            )
            self._add(FlowLeg(start=None, reason=reason, to_seq=seq, end=position))
            self.reached.add(seq)
            queue.append((("after", seq), Here(seq, position), ""))
        return MissionFlow(tuple(self.legs.values()), tuple(self.notes.values()))

    def _first_unreached(self) -> tuple[int, Position] | None:
        # Reached items stay reached, so the search resumes where it stopped.
        for index in range(self.unreached_from, len(self.items)):
            seq = Mission.seq_of(index)
            position = self.positions[index]
            if (
                seq not in self.reached
                and self.kinds[index] is ScanKind.STOP
                and is_destination(self.items[index].command)
                and position is not None
                and not is_zero_zero(position)
            ):
                self.unreached_from = index
                return seq, position
        self.unreached_from = len(self.items)
        return None

    def _add(self, leg: FlowLeg) -> None:
        key = (leg.start, leg.reason if leg.start is None else "", leg.to_seq, leg.rtl, leg.jumps)
        known = self.legs.get(key)
        if known is None:
            self.legs[key] = leg
        elif not leg.passes <= known.passes:
            self.legs[key] = replace(known, passes=known.passes | leg.passes)

    def _arrive(
        self, walk: _Walk, here: Here | None, reason: str
    ) -> list[tuple[tuple[str, int], Here | None, str]]:
        """Record the leg a walk flies and return the state it leaves the vehicle in."""
        if walk.note is not None:
            self.notes.setdefault((walk.note.seq, walk.note.message), walk.note)
        seq = walk.end
        if seq is None:
            return []
        self.reached.add(seq)
        item = self.items[seq - 1]
        after = ("after", seq)

        def leg(start: Here | None, why: str, end: Position | None, *, rtl: bool = False) -> None:
            self._add(
                FlowLeg(
                    start=start,
                    reason=why if start is None else "",
                    to_seq=seq,
                    end=end,
                    rtl=rtl,
                    jumps=(start.via if start is not None else ()) + walk.taken,
                    passes=walk.passes,
                    between=walk.between,
                )
            )

        if item.command == Command.NAV_RETURN_TO_LAUNCH:
            home = self.home
            if home is None:
                leg(None, f"{HOME_UNKNOWN_RTL} (RTL at seq {shown(seq)})", None, rtl=True)
                return [
                    (after, None, f"RTL at seq {shown(seq)} returns to a home this mission does not know")
                ]
            leg(here, reason, home, rtl=True)
            return [(after, Here(HOME_SEQ, home), "")]
        if is_opaque_placeholder(item):
            kind = self.mission.blocks[item.block].kind if item.block is not None else "complex"
            leg(
                None, f"item {shown(seq)} is a {kind} complex item whose flight path is not in the file", None
            )
            return [
                (
                    after,
                    None,
                    f"it follows a {kind} complex item (seq {shown(seq)}) whose flight path is not in the file",
                )
            ]
        position = self.positions[seq - 1]
        if position is None:
            why = f"item {shown(seq)} ({item.name}) has no global position (frame {item.frame})"
            leg(None, why, None)
            return [(after, None, why)]
        if is_zero_zero(position):
            # "Where the vehicle is": it climbs or circles there; the next leg starts from it.
            if here is None:
                return [(after, None, reason)]
            inherited = Position(
                here.position.lat_deg, here.position.lon_deg, position.alt_m, position.alt_frame
            )
            return [(after, Here(seq, inherited, walk.taken or here.via), "")]
        states: list[tuple[tuple[str, int], Here | None, str]] = []
        if item.command in TAKEOFFS and self.autopilot != PX4:
            # ArduPilot takes off where the vehicle is and ignores the item's latitude and
            # longitude (Copter ModeAuto::takeoff_start sets the horizontal target to the
            # current location; Plane::do_takeoff climbs out along its ground course).
            if here is None:
                states.append((after, None, reason))
            else:
                inherited = Position(
                    here.position.lat_deg, here.position.lon_deg, position.alt_m, position.alt_frame
                )
                states.append((after, Here(seq, inherited, walk.taken or here.via), ""))
            if self.autopilot == ARDUPILOT:
                return states
        # PX4 flies to the takeoff's position once it has climbed.
        leg(here, reason, position)
        return [*states, (after, Here(seq, position), "")]


def explore(
    mission: Mission,
    *,
    home: Position | None = None,
    autopilot: int | None = None,
    start: FlightStart | None = None,
) -> MissionFlow:
    """Every leg ``mission`` can fly, by the rules of the module docstring.

    Args:
        home: the vehicle's home when the mission has none (the mission's own wins).
        autopilot: MAV_AUTOPILOT of the vehicle, if known (3: ArduPilot, where a -1 repeat
            count jumps forever); otherwise a -1 jump may also fall through.
        start: a flying vehicle's position and target: the legs it can still fly from there.

    Raises:
        InvalidMissionError: a DO_JUMP targets a missing item, a jump's target or repeat
            count is not a whole number, or the jumps make too many paths to explore.
    """
    if start is not None and start.seq > len(mission.items):
        raise InvalidMissionError(
            f"the vehicle flies to item {shown(start.seq)}, but the mission has {len(mission.items)} items",
            item=start.seq,
        )
    return _Explorer(mission, mission.home_position or home, autopilot, start).run()


@dataclass(frozen=True, slots=True)
class SlotUsers:
    """Who flies through each slot: the start positions (``position_key``) of the legs whose
    paths step into it (None for a leg whose start is unknown)."""

    starts: dict[int, frozenset[tuple[float, float, float | None, str] | None]] = field(default_factory=dict)

    @classmethod
    def of(cls, legs: Iterator[FlowLeg] | tuple[FlowLeg, ...]) -> SlotUsers:
        starts: dict[int, set[tuple[float, float, float | None, str] | None]] = {}
        for leg in legs:
            start = None if leg.start is None else position_key(leg.start.position)
            for slot in leg.passes:
                found = starts.get(slot)
                if found is None:
                    starts[slot] = {start}
                else:
                    found.add(start)
        return cls({slot: frozenset(found) for slot, found in starts.items()})

    def only(self, slot: int, start: Position) -> bool:
        """True when every path through ``slot`` starts at ``start``."""
        return self.starts.get(slot, frozenset()) <= {position_key(start)}

    def unknown(self, slot: int) -> bool:
        """True when a path through ``slot`` starts at an unknown position."""
        return None in self.starts.get(slot, frozenset())
