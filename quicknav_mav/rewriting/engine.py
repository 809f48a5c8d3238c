"""rewrite_mission: a mission and known obstacles in, the mission flying around them out.

Layer: use case (rewriting). ``mission`` and ``geo`` only; no I/O, no clock, no logging
config. Never imports ``formats``, ``mavlink`` or the CLI.

The steps, each in its own module:

1. validate the mission (``mission.validate``) and find its legs (``mission.legs``);
2. build one local frame at home (or the first positioned item) and refuse any leg end or
   obstacle beyond its faithful radius (``geo.frame``);
3. turn each obstacle into a safe zone (``zones``);
4. for every leg, find the zones that block it at its altitude and plan a detour (``planning``);
5. insert the avoidance points where they keep every other item's meaning (``semantics``,
   ``mission.edit``), and say what changed anyway (warnings);
6. check the result the way a second rewrite would: every rewritable leg of the new mission
   must be clear. That check is why rewriting a rewritten mission inserts nothing.

Items the rewrite does not insert are never re-projected: their fields are copied as they are
(only seq references are renumbered).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from ..errors import ConfigError, ProjectionError, QuicknavError
from ..firmware import Target, WaypointForm, waypoint_form
from ..geo import PLANNERS, Point2
from ..geo.frame import LocalFrame
from ..mission.edit import SeqMap, insert_items
from ..mission.legs import FlightStart, Leg, find_legs
from ..mission.model import FlightPlan, Mission, MissionItem, Position
from ..mission.obstacles import ObstacleSet
from ..mission.validate import validate_mission
from .altitude import home_altitude, relative_alt_m
from .altitude_choice import check_altitude_choice
from .detours import plan_detours, violations
from .far_obstacles import drop_far_obstacles
from .fence_check import FENCE_POLICIES, FENCE_RULES, resolve_rule
from .fence_detour import FencedDetour, detour_inside_fence
from .fence_guard import FenceGuard, fence_only_frame, fence_zones_of, make_guard
from .notes import flow_warnings, mission_warnings
from .outcomes import leg_outcome, untouched_outcome
from .planning import ROUNDING_MARGIN_M, LegPlanning, PlannerPool, item_label, plan_leg
from .points import avoidance_items
from .result import RewriteResult, RewriteSettings, RewriteWarning
from .reuse import RewriteReuse
from .speed import default_speed, speeds_by_seq
from .zones import safe_zones

__all__ = ["DEFAULT_ALTITUDE_M", "LegKey", "rewrite_mission"]

DEFAULT_ALTITUDE_M = 10.0


def _check_options(
    planner: str, altitude: float | str, clearance_m: float, speed_m_s: float | None, policy: str, rule: str
) -> None:
    if policy not in FENCE_POLICIES:
        raise ConfigError(
            f"unknown fence policy {policy!r}; choose one of {', '.join(FENCE_POLICIES)}",
            field="fence_policy",
        )
    if rule not in FENCE_RULES:
        raise ConfigError(
            f"unknown fence rule {rule!r}; choose one of {', '.join(FENCE_RULES)}", field="fence_rule"
        )
    if planner not in PLANNERS:
        raise ConfigError(
            f"unknown planner {planner!r}; choose one of {', '.join(PLANNERS)}", field="planner"
        )
    if isinstance(altitude, str):
        if altitude != "leg":
            raise ConfigError(f"altitude {altitude!r} must be metres above home or 'leg'", field="altitude")
    elif not math.isfinite(altitude):
        raise ConfigError(f"altitude {altitude!r} must be a finite number of metres", field="altitude")
    if not (math.isfinite(clearance_m) and clearance_m >= 0):
        raise ConfigError(f"clearance {clearance_m!r} must be a number of metres >= 0", field="clearance")
    if speed_m_s is not None and not (math.isfinite(speed_m_s) and speed_m_s > 0):
        raise ConfigError(f"speed {speed_m_s!r} must be a positive number of m/s", field="speed")


def _frame_for(mission: Mission, vehicle_home: Position | None) -> LocalFrame | None:
    home = mission.home_position
    if home is not None:
        return LocalFrame(home.lat_deg, home.lon_deg, origin_name="home")
    if vehicle_home is not None:
        return LocalFrame(vehicle_home.lat_deg, vehicle_home.lon_deg, origin_name="the vehicle's home")
    for index, item in enumerate(mission.items):
        position = item.position
        if position is not None and not (position.lat_deg == 0.0 and position.lon_deg == 0.0):
            return LocalFrame(position.lat_deg, position.lon_deg, origin_name=f"item {Mission.seq_of(index)}")
    return None


LegKey = tuple[int, int, str]
"""An input leg: (from_seq, to_seq, kind value)."""


@dataclass
class _Run:
    """State of one rewrite (private)."""

    mission: Mission
    frame: LocalFrame
    pool: PlannerPool
    home_amsl: float | None
    altitude: float | str
    warnings: list[RewriteWarning]
    guard: FenceGuard | None = None
    form: WaypointForm | None = None
    home: Position | None = None
    margins: dict[LegKey, float] = field(default_factory=dict)
    grown: dict[float, PlannerPool] = field(default_factory=dict)
    detected: dict[tuple[Position, Position], tuple[str, ...]] = field(default_factory=dict)
    """What the detection planner found on a straight line between two positions (what it
    finds depends on nothing else): the check of the result asks again for most legs."""
    shared: RewriteReuse | None = None
    """Plans and detours kept from an earlier rewrite of the same setting (``reuse``)."""

    def pool_for(self, leg: Leg) -> PlannerPool:
        """The planners for an input leg: the zones grown further by its margin, if it has one
        (``flyable`` asks for it when the flown path cuts the corners of its detour)."""
        margin = self.margins.get((leg.from_seq, leg.to_seq, leg.kind.value), 0.0)
        if margin <= 0:
            return self.pool
        if margin not in self.grown:
            self.grown[margin] = self.pool.grown_by(margin)
        return self.grown[margin]

    def local(self, position: Position) -> Point2:
        return Point2(*self.frame.to_local(position.lat_deg, position.lon_deg))

    def detour_floor(self, leg: Leg) -> float | None:
        if isinstance(self.altitude, float):
            return self.altitude
        ends = (relative_alt_m(leg.start, self.home_amsl), relative_alt_m(leg.end, self.home_amsl))
        return None if None in ends else min(e for e in ends if e is not None)

    def plan(
        self, mission: Mission, leg: Leg, *, want_detour: bool, pool: PlannerPool | None = None
    ) -> LegPlanning:
        # Kept only for the input mission: the labels in a planning's warnings name its items.
        kept = self.shared.plans if self.shared is not None and mission is self.mission else None
        key = (leg, want_detour, pool or self.pool)
        planning = kept.get(key) if kept is not None else None
        if planning is None:
            planning = plan_leg(
                pool or self.pool,
                mission,
                leg,
                self.local(leg.start),
                self.local(leg.end),
                home_amsl=self.home_amsl,
                detour_altitude_m=self.detour_floor(leg),
                want_detour=want_detour,
            )
            if kept is not None:
                kept[key] = planning
        if pool is None or pool is self.pool:
            self.detected[(leg.start, leg.end)] = planning.detection.detected
        return planning

    def crossed(self, mission: Mission, leg: Leg) -> tuple[str, ...]:
        """The zones (grown by the clearance) the straight leg crosses at its altitude."""
        found = self.detected.get((leg.start, leg.end))
        return found if found is not None else self.plan(mission, leg, want_detour=False).detection.detected


def rewrite_mission(
    source: FlightPlan | Mission,
    obstacles: ObstacleSet,
    *,
    planner: str = "quicknav",
    altitude: float | str = DEFAULT_ALTITUDE_M,
    clearance_m: float = 0.0,
    speed_m_s: float | None = None,
    fence: Mission | None = None,
    fence_policy: str = "error",
    fence_rule: str = "auto",
    vehicle_home: Position | None = None,
    target: Target | None = None,
    home_alt_m: float | None = None,
    autopilot: int | None = None,
    max_descent_m: float | None = None,
    leg_margins_m: Mapping[LegKey, float] | None = None,
    flight_start: FlightStart | None = None,
    reuse: RewriteReuse | None = None,
) -> RewriteResult:
    """Rewrite a mission so that every leg it can rewrite flies around the obstacles.

    Args:
        source: a ``FlightPlan`` (its mission is rewritten; fence, rally points and settings
            are kept) or a ``Mission``.
        obstacles: the known obstacles (obstacle files, a fence's exclusion zones...).
        planner: ``"quicknav"`` (the paper), ``"shortest"`` or ``"bruteforce"``.
        altitude: the avoidance waypoints' altitude above home, metres (frame
            GLOBAL_RELATIVE_ALT), or ``"leg"`` to follow each leg's climb or descent.
        clearance_m: grows every safe zone before planning, metres (e.g. the autopilot's
            turn radius at waypoints).
        speed_m_s: the speed before any DO_CHANGE_SPEED, for flight times; by default the
            plan's hover/cruise speed, else 5 m/s.
        fence: the geofence (a FENCE list) every flown leg is checked against; by default the
            plan's own fence. ``fence_check`` has the rule, ``fence_guard`` what is reported.
        fence_policy: ``"error"`` (a detour that leaves the fence is refused, legs the input
            already flew outside it are warnings), ``"warn"`` or ``"strict"`` (both refused).
        fence_rule: ``"auto"``, ``"all"`` (inside every inclusion zone: ArduPilot) or
            ``"any"`` (inside one: PX4); auto is any for a PX4 plan, else all.
        target: the firmware and vehicle the mission is for: inserted waypoints take the form
            it keeps exactly (``firmware.waypoint_form``: no NaN yaw for ArduPilot, centimetre
            altitudes); None writes them firmware-neutral (yaw NaN).
        vehicle_home: the vehicle's home (HOME_POSITION: latitude, longitude and AMSL
            altitude, ``AltFrame.AMSL``), used whenever the mission has no home of its own (a
            PX4 mission has none): the first leg starts there, RTL legs end there, AMSL legs
            are compared with obstacle heights from its altitude. Never written into the
            output. Without either, those legs are not checked (``home-unknown`` warning).
        home_alt_m: home's altitude above mean sea level, metres, as the user states it
            (``convert --home-alt``); it wins over the mission's and the vehicle's. A mission
            home row at 0 m is not a known altitude (``rewriting.altitude``).
        autopilot: MAV_AUTOPILOT of the vehicle the mission is for (3 ArduPilot, 12 PX4); by
            default ``target``'s firmware, else the plan's ``firmwareType``. It decides what a DO_JUMP repeat count of -1
            means: forever on ArduPilot; on PX4 or an unknown autopilot the jump may also fall
            through, so the legs after it are checked and a detour before it is not made.
        max_descent_m: None when ``altitude`` was chosen by the user; a number when it is the
            default: then a detour more than this far below its leg, or home-relative on a
            terrain-following leg, is refused (``altitude_choice``).
        leg_margins_m: per input leg ``(from_seq, to_seq, kind)``, metres more growth for its
            detour (``flyable``: room for the corners the firmware cuts). Only a blocked leg's
            detour uses it; the check of the result is against the clearance alone.
        flight_start: the vehicle is flying (``rewriting.inflight`` passes it): only the legs
            it can still fly from its position are planned, and nothing is inserted before
            the item it flies to.
        reuse: shared by rewrites of the same source, obstacles and options that differ only
            in ``leg_margins_m`` (``flyable``): what does not depend on the margins is kept
            and not computed again (``rewriting.reuse``). The result is the same without it.

    Returns:
        The rewritten mission (and plan) with one outcome per leg and the warnings.

    Raises:
        InvalidMissionError: the mission breaks an invariant (a jump to a missing item...).
        WaypointInObstacleError: a waypoint lies inside a safe zone (names the seq and ids).
        ProjectionError: a leg end or obstacle lies beyond the local frame's radius.
        ConfigError: an unknown planner, a negative clearance, a bad altitude.
        NoPathError, PlannerLimitError: the planner cannot do a leg.
        FenceBreachError: a flown leg leaves the fence and the policy refuses it.
        AltitudeChoiceError: with ``max_descent_m``, a detour the default altitude flies too low.
    """
    _check_options(planner, altitude, clearance_m, speed_m_s, fence_policy, fence_rule)
    shared = (
        None
        if reuse is None
        else reuse.use(
            (source, obstacles, planner, altitude, clearance_m, speed_m_s, fence, fence_policy, fence_rule,
             vehicle_home, target, home_alt_m, autopilot, max_descent_m, flight_start)
        )
    )  # fmt: skip
    if home_alt_m is not None and not math.isfinite(home_alt_m):
        raise ConfigError(f"home altitude {home_alt_m!r} must be a finite number of metres", field="home_alt")
    if not isinstance(altitude, str):
        altitude = float(altitude)
    plan = source if isinstance(source, FlightPlan) else None
    mission = source.mission if isinstance(source, FlightPlan) else source
    validate_mission(mission)
    fence = fence if fence is not None else (plan.fence if plan is not None else None)
    zones_of_fence = fence_zones_of(fence)
    home = mission.home_position or vehicle_home
    home_alt = home_altitude(mission, vehicle_home, home_alt_m)
    if autopilot is None and target is not None and target.vehicle.value != "generic":
        autopilot = 3 if target.firmware.value == "ardupilot" else 12  # the firmware it is written for
    autopilot = autopilot if autopilot is not None else (plan.settings.firmware_type if plan else None)
    legs = find_legs(mission, home=home, autopilot=autopilot, start=flight_start)
    start_speed, speed_source = default_speed(plan.settings if plan else None, speed_m_s)
    settings = RewriteSettings(
        planner=planner,
        altitude=altitude,
        clearance_m=clearance_m,
        rounding_margin_m=ROUNDING_MARGIN_M,
        default_speed_m_s=start_speed,
        speed_source=speed_source,
        fence_policy=fence_policy,
        fence_rule=resolve_rule(fence_rule, plan.settings if plan else None).value
        if zones_of_fence
        else None,
        vehicle=None if target is None else target.vehicle.value,
        autopilot=autopilot,
    )
    speeds = speeds_by_seq(mission, start_speed)
    frame = (
        _frame_for(mission, vehicle_home) if legs.legs and (obstacles.obstacles or zones_of_fence) else None
    )
    fence_notes: list[RewriteWarning] = []
    if frame is not None and obstacles.obstacles:
        # A region's obstacle file reaches far beyond one mission: what cannot touch it goes.
        obstacles, fence_notes = drop_far_obstacles(obstacles, frame, legs.legs, clearance_m)
    if frame is not None and not obstacles.obstacles:
        frame, notes_of_fence = fence_only_frame(frame, legs.legs)
        fence_notes += notes_of_fence
    guard = make_guard(zones_of_fence, frame, home, settings)
    home_notes = flow_warnings(legs) if obstacles.obstacles or zones_of_fence else []
    if frame is None or not obstacles.obstacles:
        outcomes = tuple(untouched_outcome(leg, speeds) for leg in legs.legs)
        fence_notes += home_notes
        if guard is not None:
            fence_notes += guard.skipped_warnings() + guard.outcome_warnings(outcomes)
        return RewriteResult(
            mission=mission,
            plan=plan,
            original=mission,
            legs=outcomes,
            gaps=legs.gaps,
            warnings=tuple(fence_notes),
            zones=(),
            frame=frame,
            settings=settings,
            fence=zones_of_fence,
        )
    for leg in legs.legs:
        try:
            frame.check(leg.start.lat_deg, leg.start.lon_deg, f"the start of leg {leg.label}")
            frame.check(leg.end.lat_deg, leg.end.lon_deg, item_label(mission, leg.to_seq))
        except ProjectionError as exc:
            exc.item = leg.to_seq  # the ground station's STATUSTEXT names it (daemon.notify)
            raise
    if shared is not None and shared.zones is not None:
        zones, pool = shared.zones, shared.pool
    else:
        zones = safe_zones(obstacles, frame, home_amsl_m=home_alt.amsl_m)
        pool = PlannerPool(zones, planner=planner, clearance_m=clearance_m)
        if shared is not None:
            shared.zones, shared.pool = zones, pool
    run = _Run(
        mission=mission,
        frame=frame,
        pool=pool,
        home_amsl=home_alt.amsl_m,
        altitude=altitude,
        warnings=fence_notes + list(home_notes),
        guard=guard,
        form=waypoint_form(target) if target is not None else None,
        home=home,
        margins=dict(leg_margins_m or {}),
        grown=shared.grown if shared is not None else {},
        detected=shared.detected if shared is not None else {},
        shared=shared,
    )
    attempts: dict[int, str] = {}
    for _ in range(len(legs.legs) + 1):
        insertions, planned, notes = plan_detours(
            mission,
            legs,
            plan=lambda m, leg, want: run.plan(m, leg, want_detour=want, pool=run.pool_for(leg)),
            detour_items=lambda leg, planning: _detour_items(run, leg, planning),
            clearance_m=clearance_m,
            taken_back=attempts,
        )
        rewritten = insert_items(mission, insertions) if insertions else mission

        def crossed(leg: Leg, rewritten: Mission = rewritten) -> tuple[str, ...]:
            return run.crossed(rewritten, leg)

        refused = violations(rewritten, legs, planned, insertions, home=home, blocked=crossed)
        if not refused:
            break
        attempts.update(refused)
    else:  # each attempt takes back at least one detour, so this cannot happen
        raise QuicknavError(
            "internal check failed: detours kept making other legs cross; please report this mission"
        )
    run.warnings.extend(notes)
    seq_map = SeqMap.for_insertions(insertions)
    outcomes = tuple(
        leg_outcome(
            p.leg,
            p.planning,
            None if p.slot is None else insertions[p.slot],
            0 if p.slot is None else seq_map(p.slot) - len(insertions[p.slot]),
            seq_map,
            speeds,
        )
        for p in planned
    )
    run.warnings.extend(
        mission_warnings(mission, run.frame, run.pool.zones, legs.gaps, outcomes, clearance_m, home_alt)
    )
    if guard is not None:
        run.warnings.extend(guard.skipped_warnings() + guard.outcome_warnings(outcomes))
    result = RewriteResult(
        mission=rewritten,
        plan=replace(plan, mission=rewritten) if plan is not None else None,
        original=mission,
        legs=outcomes,
        gaps=legs.gaps,
        warnings=tuple(run.warnings),
        zones=zones,
        frame=frame,
        settings=settings,
        fence=zones_of_fence,
    )
    if max_descent_m is not None:
        check_altitude_choice(result, max_descent_m)
    return result


def _detour_items(
    run: _Run, leg: Leg, planning: LegPlanning
) -> tuple[LegPlanning, list[MissionItem], list[RewriteWarning]]:
    """The avoidance items for a blocked leg and the planning they came from; with a fence, a
    detour that stays inside it when ``fence_detour`` can find one."""
    key = (leg, run.pool_for(leg))
    kept = run.shared.detours.get(key) if run.shared is not None else None
    if kept is not None and kept[0] is planning:
        return kept[1], list(kept[2]), list(kept[3])
    chosen_planning, items, notes = _fresh_detour_items(run, leg, planning)
    if run.shared is not None:
        run.shared.detours[key] = (planning, chosen_planning, tuple(items), tuple(notes))
    return chosen_planning, items, notes


def _fresh_detour_items(
    run: _Run, leg: Leg, planning: LegPlanning
) -> tuple[LegPlanning, list[MissionItem], list[RewriteWarning]]:

    def to_items(chosen: LegPlanning) -> tuple[list[MissionItem], list[RewriteWarning]]:
        assert chosen.detour is not None
        return avoidance_items(
            run.frame, chosen.detour, leg, run.altitude, run.home_amsl, rounded=not chosen.touching, form=run.form
        )

    first = FencedDetour(planning, *to_items(planning))
    if run.guard is not None:
        straight = [(leg.start.lat_deg, leg.start.lon_deg), (leg.end.lat_deg, leg.end.lon_deg)]
        chosen = detour_inside_fence(
            run.guard,
            run.pool_for(leg),
            first,
            straight,
            lambda pool: run.plan(run.mission, leg, want_detour=True, pool=pool),
            to_items,
        )
    else:
        chosen = first
    notes = list(chosen.notes)
    if chosen.walled:
        notes.append(
            RewriteWarning(
                code="fence-replanned",
                message=(
                    f"leg {leg.label}: the first detour left the geofence, so it was planned again with "
                    f"obstacle(s) {', '.join(chosen.walled)} stretched to the fence's edge on that side; "
                    "the detour now goes round the other side and stays inside the fence"
                ),
                seq=leg.to_seq,
                obstacle_ids=chosen.walled,
            )
        )
    return chosen.planning, chosen.items, notes
