"""Re-plan the part of a mission a flying vehicle has not flown yet.

Layer: use case (rewriting). ``mission``, ``geo``, ``firmware`` and the rewriter; pure: no I/O,
no clock. The daemon (``daemon.inflight``) decides when, times and uploads; this decides what.

The vehicle holds ``vehicle_list`` and flies from where it is (``VehicleFix``) to the item at
``target_seq`` (its MISSION_CURRENT). The re-plan:

1. takes back the avoidance points an earlier in-flight re-plan inserted that are not flown yet
   (``own_seqs`` at or after the target): the route is planned afresh from the operator's items,
   so a removed or moved obstacle leaves no detour behind;
2. refuses at once when the vehicle itself is inside a safe zone (``vehicle-inside``): no
   mission change can get it out;
3. plans what the vehicle can still fly, from its position (``rewrite_mission(...,
   flight_start=...)``): the leg into its target and every leg the program can reach from
   there, jumps and landing sequences included. Nothing is inserted before the target, so
   every item already flown keeps its seq, and the item the vehicle should fly to is always at
   ``target_seq`` in the new list (the first avoidance point when the current leg is blocked,
   else the target itself);
4. refuses a change when a DO_JUMP whose loop holds the vehicle may have counted passes
   already (``jump-counter``): PX4 uploads items with fresh counters and ArduPilot counts per
   index, so either would fly the loop again from its first pass;
5. names every leg it cannot make clear (an RTL leg, a waypoint inside a zone...) as a problem:
   the ground station is told, never a silent pass.

The distances it returns (vehicle to its target, to the new target, to the first new zone on its
current straight leg) are what the daemon times the upload against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from ..errors import (
    AltitudeChoiceError,
    FenceBreachError,
    FlightClearanceError,
    PlannerLimitError,
    PlanningError,
    ProjectionError,
    QuicknavError,
    WaypointInObstacleError,
)
from ..geo import Box, Point2
from ..geo.frame import LocalFrame
from ..mission.edit import remove_items
from ..mission.flow import resolve_jump
from ..mission.legs import ARDUPILOT, FlightStart
from ..mission.model import AltFrame, Command, Mission, MissionItem, Position
from ..mission.numbering import shown
from ..mission.obstacles import ObstacleSet
from ..mission.validate import seq_references
from .altitude import blocks, home_altitude
from .engine import rewrite_mission
from .flyable import FlightOptions, rewrite_flyable
from .result import LegStatus, RewriteResult, SafeZone
from .zones import safe_zones

__all__ = ["InFlightPlan", "InFlightProblem", "InFlightStatus", "VehicleFix", "replan_in_flight"]

_JUMPS = (Command.DO_JUMP, Command.DO_JUMP_TAG)


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleFix:
    """Where a flying vehicle is and what it flies to.

    Args:
        lat_deg, lon_deg: its position (GLOBAL_POSITION_INT), degrees.
        alt_m: its altitude above home, metres (``relative_alt``).
        target_seq: the item it flies to, in the model's numbering (home is 0): ArduPilot's
            MISSION_CURRENT seq, PX4's plus one.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float
    target_seq: int

    @property
    def position(self) -> Position:
        return Position(self.lat_deg, self.lon_deg, self.alt_m, AltFrame.RELATIVE)


class InFlightStatus(Enum):
    """What the re-plan found."""

    UNCHANGED = "unchanged"
    """The route still to fly is what it should be: nothing to upload."""
    REPLANNED = "replanned"
    """A new list (``mission``) keeps the rest of the route clear, or clearer."""
    BLOCKED = "blocked"
    """Nothing can be changed safely: the vehicle keeps its list; ``problems`` say why."""


@dataclass(frozen=True, slots=True)
class InFlightProblem:
    """A leg or item the re-plan cannot make clear.

    Attributes:
        code: ``vehicle-inside``, ``waypoint-inside``, ``no-path``, ``jump-counter``,
            ``fence``, ``altitude`` (the default altitude flies too low), ``no-target``, or a rewriter code (``rtl-crosses``...).
        message: what and why, for logs.
        seq: the item concerned, in the vehicle's list (None: none in particular).
        obstacle_ids: the obstacles involved.
    """

    code: str
    message: str
    seq: int | None = None
    obstacle_ids: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class InFlightPlan:
    """The outcome of ``replan_in_flight``.

    Attributes:
        status: unchanged, replanned or blocked.
        vehicle_list: what the vehicle holds.
        mission: what it should hold (``vehicle_list`` unless replanned).
        target_seq: the item the vehicle flies to now, in ``vehicle_list``; it is also the seq
            of the item it should fly to in ``mission``.
        first_changed_seq: the first seq at or after the target where ``mission`` differs from
            ``vehicle_list`` (None: they do not differ there).
        own_seqs: the avoidance points of ``mission`` that are this re-plan's (not yet flown).
        inserted: avoidance points in ``mission`` that the vehicle list did not have.
        removed: earlier avoidance points taken back.
        problems: what could not be made clear.
        result: the rewriter's result for the route still to fly (None when it did not run).
        to_target_m: straight distance from the vehicle to its target now, metres.
        to_new_target_m: straight distance to the item it should fly to in ``mission``.
        to_zone_m: along the straight line to its target, how far the first zone it would enter
            is, metres (None: that line enters none).
    """

    status: InFlightStatus
    vehicle_list: Mission
    mission: Mission
    target_seq: int
    first_changed_seq: int | None = None
    own_seqs: frozenset[int] = frozenset()
    inserted: int = 0
    removed: int = 0
    problems: tuple[InFlightProblem, ...] = ()
    result: RewriteResult | None = None
    to_target_m: float | None = None
    to_new_target_m: float | None = None
    to_zone_m: float | None = None
    obstacle_ids: tuple[str, ...] = field(default=())
    """Every obstacle a problem or an inserted point names."""


def _blocked(vehicle_list: Mission, target: int, *problems: InFlightProblem) -> InFlightPlan:
    ids = tuple(dict.fromkeys(i for p in problems for i in p.obstacle_ids))
    return InFlightPlan(
        status=InFlightStatus.BLOCKED,
        vehicle_list=vehicle_list,
        mission=vehicle_list,
        target_seq=target,
        problems=problems,
        obstacle_ids=ids,
    )


def replan_in_flight(
    vehicle_list: Mission,
    obstacles: ObstacleSet,
    *,
    fix: VehicleFix,
    own_seqs: frozenset[int] = frozenset(),
    vehicle_home: Position | None = None,
    clearance_m: float = 0.0,
    flight: FlightOptions | None = None,
    **options: Any,
) -> InFlightPlan:
    """Re-plan what ``vehicle_list`` has left to fly from ``fix``, around ``obstacles``.

    Args:
        vehicle_list: the list the vehicle holds (model numbering).
        obstacles: every obstacle known now (files and the live feed).
        fix: the vehicle's position and target.
        own_seqs: seqs in ``vehicle_list`` of avoidance points an earlier in-flight re-plan
            inserted (taken back when not flown yet).
        vehicle_home: the vehicle's home, when the list has none (PX4).
        clearance_m: extra growth of every zone, metres.
        flight: the flight model (the vehicle's parameters, lever, policy): the legs still to
            fly are planned for the path the vehicle flies (``rewriting.flyable``), as before
            take-off; None: straight legs.
        options: passed to ``rewrite_mission`` (planner, altitude, target, autopilot, fence,
            fence_policy, fence_rule, home_alt_m).

    Returns:
        The plan; ``problems`` name what cannot be made clear (never raised for geometry).

    Raises:
        InvalidMissionError: the list breaks an invariant (a jump to a missing item...).
        ConfigError: an option out of range (an unknown planner...).
    """
    target = fix.target_seq
    count = len(vehicle_list.items)
    if not 1 <= target <= count:
        return _blocked(
            vehicle_list,
            target,
            InFlightProblem(
                "no-target", f"the vehicle reports item {target}, but its list has items 1..{count}", target
            ),
        )
    unflown = frozenset(seq for seq in own_seqs if target <= seq <= count)
    base = remove_items(vehicle_list, unflown) if unflown else vehicle_list
    home = vehicle_list.home_position or vehicle_home
    frame = _frame(vehicle_list, home, fix)
    home_amsl = home_altitude(vehicle_list, vehicle_home, options.get("home_alt_m")).amsl_m
    zones = safe_zones(obstacles, frame, home_amsl_m=home_amsl) if obstacles.obstacles else ()
    here = Point2(*frame.to_local(fix.lat_deg, fix.lon_deg))
    inside = tuple(
        zone.id
        for zone in zones
        if zone.box.grown(clearance_m).contains_point(here) and blocks(zone.height_m, fix.alt_m)
    )
    if inside:
        return _blocked(
            vehicle_list,
            target,
            InFlightProblem(
                "vehicle-inside",
                f"the vehicle, flying to item {target}, is inside the safe zone of obstacle(s) {', '.join(inside)}: "
                "no change to the mission can take it out",
                target,
                inside,
            ),
        )
    to_seq = _base_to_vehicle(count, unflown)
    try:
        flight_start = FlightStart(target, fix.position)
        if flight is None:
            result = rewrite_mission(
                base, obstacles, clearance_m=clearance_m, vehicle_home=vehicle_home,
                flight_start=flight_start, **options,
            )  # fmt: skip
        else:
            result = rewrite_flyable(
                base, obstacles, flight=flight, clearance_m=clearance_m, vehicle_home=vehicle_home,
                flight_start=flight_start, **options,
            )  # fmt: skip
    except FlightClearanceError as exc:  # ``flight_policy: error``: a leg ahead flies too close
        seq = to_seq.get(exc.item) if isinstance(exc.item, int) else None
        return _blocked(vehicle_list, target, InFlightProblem("flown-clearance", exc.message, seq))
    except WaypointInObstacleError as exc:
        seq = to_seq.get(exc.item) if isinstance(exc.item, int) else None
        return _blocked(
            vehicle_list, target, InFlightProblem("waypoint-inside", exc.message, seq, exc.obstacle_ids)
        )
    except FenceBreachError as exc:
        seq = to_seq.get(exc.item) if isinstance(exc.item, int) else None
        return _blocked(vehicle_list, target, InFlightProblem("fence", exc.message, seq))
    except AltitudeChoiceError as exc:  # the default altitude flies a detour too low: unchanged
        seq = to_seq.get(exc.item) if isinstance(exc.item, int) else None
        return _blocked(vehicle_list, target, InFlightProblem("altitude", exc.message, seq))
    except (PlanningError, PlannerLimitError, ProjectionError) as exc:
        seq = to_seq.get(exc.item) if isinstance(exc.item, int) else None
        return _blocked(vehicle_list, target, InFlightProblem("no-path", exc.message, seq))
    problems = _leg_problems(result, to_seq)
    mission = result.mission
    first = _first_difference(vehicle_list, mission, target)
    new_own = frozenset(point.seq for leg in result.legs for point in leg.inserted)
    to_target, to_new, to_zone = _distances(frame, zones, clearance_m, fix, vehicle_list, mission, target)
    if first is None:
        status = InFlightStatus.BLOCKED if problems else InFlightStatus.UNCHANGED
        return InFlightPlan(
            status=status,
            vehicle_list=vehicle_list,
            mission=vehicle_list,
            target_seq=target,
            own_seqs=frozenset(own_seqs) & frozenset(range(target, count + 1)),
            problems=problems,
            result=result,
            obstacle_ids=_ids(problems, result),
            to_target_m=to_target,
            to_new_target_m=to_new,
            to_zone_m=to_zone,
        )
    loops = _loops_around(base, target, options.get("autopilot"))
    if loops:
        jump, start = loops[0]
        return _blocked(
            vehicle_list,
            target,
            InFlightProblem(
                "jump-counter",
                f"the DO_JUMP at item {to_seq.get(jump, jump)} loops back to item {to_seq.get(start, start)} around "
                f"the vehicle (flying to item {target}) and may have counted passes already: an upload would start "
                "its count again (PX4 uploads fresh counters, ArduPilot counts per item index)",
                to_seq.get(jump, jump),
                _ids(problems, result),
            ),
            *problems,
        )
    _check_flown_part(vehicle_list, mission, target)
    return InFlightPlan(
        status=InFlightStatus.REPLANNED,
        vehicle_list=vehicle_list,
        mission=mission,
        target_seq=target,
        first_changed_seq=first,
        own_seqs=new_own,
        inserted=len(new_own),
        removed=len(unflown),
        problems=problems,
        result=result,
        obstacle_ids=_ids(problems, result),
        to_target_m=to_target,
        to_new_target_m=to_new,
        to_zone_m=to_zone,
    )


def _frame(mission: Mission, home: Position | None, fix: VehicleFix) -> LocalFrame:
    if home is not None:
        return LocalFrame(home.lat_deg, home.lon_deg, origin_name="home")
    return LocalFrame(fix.lat_deg, fix.lon_deg, origin_name="the vehicle")


def _base_to_vehicle(count: int, removed: frozenset[int]) -> dict[int, int]:
    """Seq in the list without ``removed`` -> seq in the vehicle's list (home: 0)."""
    mapping = {0: 0}
    kept = 0
    for seq in range(1, count + 1):
        if seq not in removed:
            kept += 1
            mapping[kept] = seq
    return mapping


def _leg_problems(result: RewriteResult, to_seq: dict[int, int]) -> tuple[InFlightProblem, ...]:
    """Every leg the rewrite left crossing a zone, named by the warning that says why."""
    why = {w.seq: w for w in result.warnings if w.obstacle_ids}
    problems: list[InFlightProblem] = []
    for leg in result.legs:
        if leg.status is not LegStatus.BLOCKED:
            continue
        anchor = leg.via_seq if leg.via_seq is not None else leg.to_seq
        warning = why.get(anchor)
        code = warning.code if warning is not None else "leg-crosses"
        message = (
            warning.message if warning is not None else f"leg {leg.label} crosses {', '.join(leg.detected)}"
        )
        problems.append(InFlightProblem(code, message, to_seq.get(anchor, anchor), leg.detected))
    return tuple(problems)


def _ids(problems: tuple[InFlightProblem, ...], result: RewriteResult) -> tuple[str, ...]:
    ids = [i for p in problems for i in p.obstacle_ids]
    ids += [i for leg in result.legs for point in leg.inserted for i in point.obstacle_ids]
    return tuple(dict.fromkeys(ids))


def _first_difference(before: Mission, after: Mission, target: int) -> int | None:
    """The first seq at or after ``target`` where the two lists differ."""
    for seq in range(target, max(len(before.items), len(after.items)) + 1):
        if seq > len(before.items) or seq > len(after.items):
            return seq
        if before.item_at(seq).wire_fields() != after.item_at(seq).wire_fields():
            return seq
    return None


def _check_flown_part(before: Mission, after: Mission, target: int) -> None:
    """Items before the target may differ only in a seq they refer to (renumbered, so that
    they keep pointing at the same item)."""
    for seq in range(1, target):
        old, new = before.item_at(seq), after.item_at(seq)
        if old == new:
            continue
        refs = seq_references(old)
        if not refs or old.with_changes(**{name: getattr(new, name) for name in refs}) != new:
            raise QuicknavError(
                f"internal check failed: the in-flight re-plan changed item {shown(seq)}, which the vehicle has flown; "
                "please report this mission"
            )


def _loops_around(mission: Mission, target: int, autopilot: int | None) -> list[tuple[int, int]]:
    """(jump seq, loop start) of every counting jump at or after ``target`` that loops back to
    or before it: its counter may already hold passes."""
    loops: list[tuple[int, int]] = []
    for index in range(target - 1, len(mission.items)):
        item: MissionItem = mission.items[index]
        if item.command not in _JUMPS:
            continue
        seq = Mission.seq_of(index)
        start = resolve_jump(mission, seq)
        repeat = item.param2
        if start is None or start > target or repeat == 0:
            continue
        if repeat == -1 and autopilot == ARDUPILOT:
            continue  # repeats forever on ArduPilot: no counter
        loops.append((seq, start))
    return loops


def _distances(
    frame: LocalFrame,
    zones: tuple[SafeZone, ...],
    clearance_m: float,
    fix: VehicleFix,
    before: Mission,
    after: Mission,
    target: int,
) -> tuple[float | None, float | None, float | None]:
    """(to the target, to the new target, to the first zone on the straight line), metres."""
    here = Point2(*frame.to_local(fix.lat_deg, fix.lon_deg))

    def to(mission: Mission) -> tuple[Point2 | None, float | None]:
        position = mission.item_at(target).position
        if position is None or (position.lat_deg == 0.0 and position.lon_deg == 0.0):
            return None, None
        point = Point2(*frame.to_local(position.lat_deg, position.lon_deg))
        return point, here.distance_to(point)

    old_point, to_target = to(before)
    _, to_new = to(after)
    to_zone: float | None = None
    if old_point is not None:
        for zone in zones:
            if not blocks(zone.height_m, fix.alt_m):
                continue
            entry = _entry_distance(here, old_point, zone.box.grown(clearance_m))
            if entry is not None and (to_zone is None or entry < to_zone):
                to_zone = entry
    return to_target, to_new, to_zone


def _entry_distance(start: Point2, end: Point2, box: Box) -> float | None:
    """How far along the segment ``start``-``end`` it first enters ``box`` (Liang-Barsky)."""
    dx, dy = end.x - start.x, end.y - start.y
    low, high = 0.0, 1.0
    for delta, offset_low, offset_high in (
        (dx, box.xmin - start.x, box.xmax - start.x),
        (dy, box.ymin - start.y, box.ymax - start.y),
    ):
        if delta == 0.0:
            if offset_low > 0.0 or offset_high < 0.0:
                return None
            continue
        t1, t2 = offset_low / delta, offset_high / delta
        low, high = max(low, min(t1, t2)), min(high, max(t1, t2))
        if low > high:
            return None
    return low * math.hypot(dx, dy)
