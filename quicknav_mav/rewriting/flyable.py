"""Planning for the path the vehicle flies: the levers that keep its envelope out of every zone.

Layer: use case (rewriting). ``flight``, ``mission``, ``geo`` and this package; pure.

``rewrite_flyable`` rewrites as ``rewrite_mission`` does, measures every leg's flown clearance
(``flown``), and for each *rewritten* leg that flies closer than the clearance pulls a lever,
then measures again:

* **grow**: plan that leg's detour round zones grown by the shortfall (plus 10 cm) more. The
  corners move out; the firmware still cuts them, by about as much, now outside the clearance.
  Costs distance, never a stop. Stops when a grown zone would cover one of the leg's own
  waypoints or leave no path (the shortfall cannot be had by moving the detour).
* **fields**: write the item field the firmware honours on the leg's avoidance points:
  ArduCopter and ArduRover a 1 s hold time (param1; the vehicle stops on the point, so the
  corner is the polyline's: ``ModeAuto::do_nav_wp``), ArduPlane a 1 m acceptance radius
  (param2; it turns after flying over the point instead of up to ``WP_RADIUS`` before it,
  ``Plane::verify_nav_wp``). PX4 has none that helps: its switch is at ``NAV_ACC_RAD`` whatever
  the item says in current releases. Costs time (a stop per point), never distance; kept only
  when it improves the leg.

* **move** (``placement``, ``move_rounds``): move each avoidance point of the leg outward from
  the zone it rounds by the depth the turn cuts there plus the shortfall, doubling per round;
  kept only where it brings the leg to the clearance and leaves no leg worse. The mission's
  own waypoints never move.

``auto`` grows first, falls back to the fields, then (PX4 multicopters and the planes) moves
the points of what is still too close (measured against moving first, and per vehicle:
``docs/flight.md`` section 6); ``grow`` and ``fields`` use one lever (``fields`` also falls
back to growing), ``move`` only moves, ``none`` only measures. Every leg still too close says why (``flight_why``). Legs the rewriter did not
rewrite (the input's own corners) are measured and warned about, never changed. What no lever
brings to the clearance is warned about (``flown-clearance``, naming the leg, the zone and the
distance), or refused with ``FlightClearanceError`` under ``policy="error"``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from ..errors import FenceBreachError, FlightClearanceError, NoPathError, WaypointInObstacleError
from ..flight import FlightProfile, Vehicle, VehicleParams, profile_of
from ..flight.envelope import cruise_speed_m_s
from ..mission.model import FlightPlan, Mission
from ..mission.obstacles import ObstacleSet
from .engine import LegKey, rewrite_mission
from .flight_why import explain_too_close, why_words
from .flown import FlownMemo, flown_clearances
from .move_rounds import move_for_turns
from .result import FlightSummary, LegFlight, LegOutcome, LegStatus, RewriteResult, RewriteWarning
from .reuse import RewriteReuse
from .speed import speeds_by_seq

__all__ = ["FLIGHT_LEVERS", "FLIGHT_POLICIES", "FlightOptions", "rewrite_flyable"]

FLIGHT_LEVERS = ("auto", "grow", "fields", "move", "none")
FLIGHT_POLICIES = ("warn", "error")

GROW_STEP_M = 0.1
MAX_GROWTH_M = 64.0
MAX_ROUNDS = 8

# Rounds in a row that growing may not help a leg before it stops growing. A plane's cut comes
# from turns tens of metres wide: a detour grown by less moves the corners without clearing
# them (the example's hangar detour clears at 50 m, after 14 and 28 m did nothing), so the
# growth keeps doubling once more.
_STALLS = 2
_STALLS_FIXED_WING = 3
_FIXED_WING = (Vehicle.PLANE, Vehicle.PX4_FW)
_NOT_HERE = ("none", "move")  # levers the growth and field rounds do not pull
# The vehicles whose ``auto`` also moves points: over the benchmark's scenes (docs/flight.md
# section 6) a move cleared legs growth had left for PX4 multicopters and both planes, and
# none for ArduCopter or ArduRover, whose cuts are metres (their rounds would only cost time).
_MOVES_IN_AUTO = (Vehicle.PX4_MC, Vehicle.PLANE, Vehicle.PX4_FW)

# The field each firmware honours at a waypoint that stops the cut: (param, value, lever name).
_FIELD_LEVER: dict[Vehicle, tuple[str, float, str]] = {
    Vehicle.COPTER: ("param1", 1.0, "hold"),
    Vehicle.ROVER: ("param1", 1.0, "hold"),
    Vehicle.PLANE: ("param2", 1.0, "radius"),
}


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightOptions:
    """How to plan for the flown path.

    Args:
        params: the vehicle's parameters (a file, the vehicle itself, or the defaults).
        lever: ``auto``, ``grow``, ``fields`` or ``none`` (module docstring).
        policy: ``warn`` (say which legs fly too close) or ``error`` (refuse the rewrite).
    """

    params: VehicleParams
    lever: str = "auto"
    policy: str = "warn"

    def __post_init__(self) -> None:
        if self.lever not in FLIGHT_LEVERS:
            raise ValueError(f"unknown flight lever {self.lever!r}; choose one of {', '.join(FLIGHT_LEVERS)}")
        if self.policy not in FLIGHT_POLICIES:
            raise ValueError(
                f"unknown flight policy {self.policy!r}; choose one of {', '.join(FLIGHT_POLICIES)}"
            )


def _key(outcome: LegOutcome) -> LegKey:
    return (outcome.from_seq, outcome.to_seq, outcome.kind.value)


def _apply_fields(result: RewriteResult, fields: dict[LegKey, tuple[str, float, str]]) -> RewriteResult:
    if not fields:
        return result
    items = list(result.mission.items)
    for outcome in result.legs:
        lever = fields.get(_key(outcome))
        if lever is None:
            continue
        param, value, _ = lever
        for point in outcome.inserted:
            index = Mission.index_of(point.seq)
            items[index] = items[index].with_changes(**{param: value})
    mission = result.mission.with_items(tuple(items))
    plan = replace(result.plan, mission=mission) if result.plan is not None else None
    return replace(result, mission=mission, plan=plan)


def _measure(
    result: RewriteResult, profile: FlightProfile, speed_m_s: float, memo: FlownMemo
) -> tuple[LegFlight | None, ...]:
    if result.frame is None or not result.zones:
        return tuple(
            LegFlight(min_clearance_m=None, zone_id=None, ok=True, corners_cut=0) for _ in result.legs
        )
    return flown_clearances(
        result.mission,
        result.legs,
        result.frame,
        result.zones,
        profile,
        clearance_m=result.settings.clearance_m,
        speed_m_s=speed_m_s,
        memo=memo,
    )


def _cruise(profile: FlightProfile, mission: Mission) -> float:
    """The speed the corners are sized for: the firmware's own, or faster where a
    DO_CHANGE_SPEED asks for it (a corner flown faster is cut deeper)."""
    fastest = max(speeds_by_seq(mission, cruise_speed_m_s(profile)), default=0.0)
    return max(cruise_speed_m_s(profile), fastest)


def rewrite_flyable(
    source: FlightPlan | Mission,
    obstacles: ObstacleSet,
    *,
    flight: FlightOptions,
    rewrite: Callable[..., RewriteResult] = rewrite_mission,
    **options: object,
) -> RewriteResult:
    """Rewrite ``source`` so that the path its vehicle flies keeps the clearance.

    Args:
        source, obstacles: as ``rewrite_mission``.
        flight: the vehicle's parameters, the lever and the policy.
        rewrite: the rewriter (``rewrite_mission``; replaceable in tests).
        options: ``rewrite_mission``'s keyword arguments (``clearance_m``, ``planner``...).

    Returns:
        The rewrite, its ``flight`` summary filled in and a ``flown-clearance`` warning per leg
        that flies closer than the clearance.

    Raises:
        ConfigError: a parameter the flight model needs is unusable (names it).
        FlightClearanceError: ``policy="error"`` and a leg flies too close (names the first).
        And whatever ``rewrite_mission`` raises.
    """
    profile = profile_of(flight.params)
    margins: dict[LegKey, float] = {}
    exhausted: set[LegKey] = set()
    fields: dict[LegKey, tuple[str, float, str]] = {}
    tried: set[LegKey] = set()
    grown_last: dict[LegKey, float] = {}
    best_growth: dict[LegKey, float] = {}  # the most growth tried per leg
    stalls: dict[LegKey, int] = {}  # rounds in a row growing did not improve a leg
    field_lever = _FIELD_LEVER.get(flight.params.vehicle)
    stall_limit = _STALLS_FIXED_WING if flight.params.vehicle in _FIXED_WING else _STALLS
    if rewrite is rewrite_mission:  # the rounds differ only in margins: share the rest
        options = {**options, "reuse": RewriteReuse()}
    result = rewrite(source, obstacles, leg_margins_m=margins, **options)
    speed = _cruise(profile, result.original)
    memo = FlownMemo()  # the legs a round leaves as they were are not measured again
    measured = _measure(result, profile, speed, memo)
    best: dict[LegKey, tuple[float, float]] = {}  # leg -> (best flown clearance, its margin)
    _remember(best, result, measured, margins)
    for _ in range(MAX_ROUNDS):
        before = dict(margins)
        fresh: set[LegKey] = set()
        for outcome, leg in zip(result.legs, measured, strict=True):
            if (
                leg is None
                or leg.ok
                or outcome.status is not LegStatus.REWRITTEN
                or flight.lever in _NOT_HERE
            ):
                continue
            key = _key(outcome)
            now = leg.min_clearance_m or 0.0
            margin = margins.get(key, 0.0)
            if key in grown_last:
                stalls[key] = stalls.get(key, 0) + 1 if now <= grown_last[key] + 1e-6 else 0
                if stalls[key] >= stall_limit or margin >= MAX_GROWTH_M:
                    exhausted.add(key)  # growing does not help: the cut is not where the detour is
            may_field = field_lever is not None and key not in tried
            may_grow = key not in exhausted and (flight.lever != "fields" or key in tried)
            if (
                flight.lever == "fields"
                and may_field
                or (flight.lever == "auto" and not may_grow and may_field)
            ):
                assert field_lever is not None
                fields[key] = field_lever
                tried.add(key)
                fresh.add(key)
            elif may_grow and flight.lever != "none":
                shortfall = result.settings.clearance_m - now + GROW_STEP_M
                # No better after growing: the cut is not yet where the detour moves; double.
                margins[key] = margin + (max(shortfall, margin) if stalls.get(key, 0) else shortfall)
                grown_last[key] = now
                best_growth[key] = max(best_growth.get(key, 0.0), margins[key])
        if margins == before and not fresh:
            break
        result = _rewrite_within(rewrite, source, obstacles, margins, before, exhausted, options)
        candidate = _measure(_apply_fields(result, fields), profile, speed, memo)
        measured = candidate
        if fresh:
            without = _measure(
                _apply_fields(result, {k: v for k, v in fields.items() if k not in fresh}),
                profile,
                speed,
                memo,
            )
            # A field lever stays only where it made its leg better.
            before_pop = len(fields)
            for outcome, plain, fielded in zip(result.legs, without, candidate, strict=True):
                key = _key(outcome)
                if key in fresh and plain is not None and fielded is not None and not _better(fielded, plain):
                    fields.pop(key)
            if len(fields) != before_pop:
                measured = _measure(_apply_fields(result, fields), profile, speed, memo)
        _remember(best, result, measured, margins)
    # A leg no lever brought to the clearance keeps the growth that came closest (none, when
    # growing never helped): a longer detour that still cuts in is no better.
    settled = dict(margins)
    for outcome, leg in zip(result.legs, measured, strict=True):
        key = _key(outcome)
        if leg is not None and not leg.ok and key in best:
            if best[key][1] > 0:
                settled[key] = best[key][1]
            else:
                settled.pop(key, None)
    if settled != margins:
        margins = settled
        result = _rewrite_within(rewrite, source, obstacles, margins, {}, exhausted, options)
        measured = _measure(_apply_fields(result, fields), profile, speed, memo)
    final = _apply_fields(result, fields)
    moved: dict[LegKey, float] = {}
    move_tried: dict[LegKey, float] = {}
    if flight.lever == "move" or (flight.lever == "auto" and flight.params.vehicle in _MOVES_IN_AUTO):
        rounds = move_for_turns(
            final,
            measured,
            profile=profile,
            speed_m_s=speed,
            measure=lambda r: _measure(r, profile, speed, memo),
        )
        final, measured, moved, move_tried = rounds.result, rounds.measured, rounds.moved_m, rounds.tried_m
    legs = tuple(
        None
        if leg is None
        else replace(
            leg,
            lever=fields[_key(o)][2]
            if _key(o) in fields
            else ("move" if _key(o) in moved else ("grow" if margins.get(_key(o), 0.0) > 0 else "none")),
            grown_m=round(margins.get(_key(o), 0.0), 3),
            moved_m=round(moved.get(_key(o), 0.0), 3),
        )
        for o, leg in zip(final.legs, measured, strict=True)
    )
    legs = explain_too_close(final, legs, profile, speed)
    summary = FlightSummary(
        vehicle=flight.params.vehicle.value,
        parameters=flight.params.describe(),
        source=flight.params.source,
        lever=flight.lever,
        policy=flight.policy,
        legs=legs,
    )
    attempts = {key: (best_growth.get(key, 0.0), key in tried) for key in {*best_growth, *tried}}
    warnings = _warnings(final, legs, attempts, field_lever, move_tried)
    if flight.policy == "error" and warnings:
        raise FlightClearanceError(
            warnings[0].message + "; refused (--flight-policy error)", item=warnings[0].seq
        )
    # The turns are planned for here, so the reminder that a small clearance leaves them out
    # (``clearance-small``) no longer applies; what the flown path does is in ``warnings``.
    kept = tuple(w for w in final.warnings if w.code != "clearance-small")
    return replace(final, warnings=kept + tuple(warnings), flight=summary)


def _remember(
    best: dict[LegKey, tuple[float, float]],
    result: RewriteResult,
    measured: tuple[LegFlight | None, ...],
    margins: dict[LegKey, float],
) -> None:
    for outcome, leg in zip(result.legs, measured, strict=True):
        if leg is None or outcome.status is not LegStatus.REWRITTEN:
            continue
        key = _key(outcome)
        value = leg.min_clearance_m if leg.min_clearance_m is not None else float("inf")
        if key not in best or value > best[key][0] + 1e-9:
            best[key] = (value, margins.get(key, 0.0))


def _better(after: LegFlight, before: LegFlight) -> bool:
    a = after.min_clearance_m if after.min_clearance_m is not None else float("inf")
    b = before.min_clearance_m if before.min_clearance_m is not None else float("inf")
    return a > b + 1e-9


def _rewrite_within(
    rewrite: Callable[..., RewriteResult],
    source: FlightPlan | Mission,
    obstacles: ObstacleSet,
    margins: dict[LegKey, float],
    before: dict[LegKey, float],
    exhausted: set[LegKey],
    options: dict[str, object],
) -> RewriteResult:
    """Rewrite with ``margins``. A leg whose grown zones now cover one of its waypoints, leave
    no path or leave the fence goes back to its margin ``before`` this round and grows no more;
    ``before`` itself planned, so this ends."""
    while True:
        try:
            return rewrite(source, obstacles, leg_margins_m=margins, **options)
        except (WaypointInObstacleError, NoPathError, FenceBreachError) as exc:
            grown = [k for k in margins if margins[k] != before.get(k, 0.0)]
            if not grown:
                raise
            named = [k for k in grown if exc.item in (k[0], k[1])]
            for key in named or grown:
                exhausted.add(key)
                if before.get(key, 0.0) > 0:
                    margins[key] = before[key]
                else:
                    margins.pop(key)


def _warnings(
    result: RewriteResult,
    legs: tuple[LegFlight | None, ...],
    attempts: dict[LegKey, tuple[float, bool]],
    field_lever: tuple[str, float, str] | None,
    move_tried: dict[LegKey, float],
) -> list[RewriteWarning]:
    out: list[RewriteWarning] = []
    clearance = result.settings.clearance_m
    field_words = {
        "hold": "a 1 s hold on its avoidance points",
        "radius": "a 1 m acceptance radius on its avoidance points",
    }
    for outcome, leg in zip(result.legs, legs, strict=True):
        if leg is None or leg.ok or leg.min_clearance_m is None:
            continue
        grew, fielded = attempts.get(_key(outcome), (0.0, False))
        tried = []
        if grew > 0:
            tried.append(f"growing its detour's zones by up to {grew:.1f} m")
        if fielded and field_lever is not None:
            tried.append(field_words[field_lever[2]])
        if move_tried.get(_key(outcome), 0.0) > 0:
            tried.append(f"moving its avoidance points by up to {move_tried[_key(outcome)]:.1f} m")
        if outcome.status is LegStatus.REWRITTEN:
            where = "the detour as the firmware flies it comes"
            after = f"; tried {' and '.join(tried)}" if tried else ""
            kept = {
                "grow": f" (kept: zones grown by {leg.grown_m:.2f} m)",
                "move": f" (kept: avoidance points moved by up to {leg.moved_m:.2f} m)",
                "none": "",
            }.get(leg.lever, f" (kept: {field_words.get(leg.lever, leg.lever)})")
        else:
            where = "its path as the firmware flies it comes"
            after = kept = ""
        distance = leg.min_clearance_m
        how = (
            f"within {distance:.2f} m of safe zone {leg.zone_id}, less than the clearance of {clearance:g} m"
            if distance >= 0
            else f"{-distance:.2f} m into safe zone {leg.zone_id}"
        )
        out.append(
            RewriteWarning(
                code="flown-clearance",
                message=f"leg {outcome.label}: {where} {how}{after}{kept}{why_words(leg)}",
                seq=outcome.to_seq,
                obstacle_ids=(leg.zone_id,) if leg.zone_id else (),
            )
        )
    return out
