"""Planning one mission leg: which safe zones block it, and the detour around them.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

Two prepared planners per set of blocking zones: a *detection* planner around the zones grown
by the user's clearance, which decides whether a leg is blocked (and is what a second rewrite
sees), and a *detour* planner around the zones grown by a further ``ROUNDING_MARGIN_M``, which
places the avoidance points. The inserted points are rounded to 1e-7 degrees, MAVLink's wire
precision (at most 8 mm on the ground); the margin keeps them, and the legs to and from them,
at least 4 cm clear of every zone after rounding, so that uploading, saving or rewriting the
result again never finds them inside a zone or a leg crossing one.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import WaypointInObstacleError
from ..geo import LegPlan, Obstacle, Planner, Point2, make_planner
from ..geo.shapes import PLAN_EPS_M
from ..mission.legs import Leg
from ..mission.model import HOME_SEQ, Mission
from .altitude import blocks, relative_alt_m
from .result import RewriteWarning, SafeZone

__all__ = ["ROUNDING_MARGIN_M", "LegPlanning", "PlannerPool", "item_label", "plan_leg"]

ROUNDING_MARGIN_M = 0.05


def item_label(mission: Mission, seq: int) -> str:
    """``"home"``, ``"item 4 (NAV_WAYPOINT)"``, or for an item at 0, 0 (which stays where the
    vehicle is) ``"item 1 (NAV_TAKEOFF at 0, 0, i.e. where the vehicle is)"``."""
    if seq == HOME_SEQ:
        return "home"
    item = mission.item_at(seq)
    if item.x == 0.0 and item.y == 0.0 and item.has_location:
        return f"item {seq} ({item.name} at 0, 0, i.e. where the vehicle is)"
    return f"item {seq} ({item.name})"


class PlannerPool:
    """Prepared planners, one per (set of zones, margin), built on first use.

    Args:
        zones: every safe zone, in input order (the planners' tie-breaking order).
        planner: the planner's name.
        clearance_m: the user's clearance, metres.
    """

    def __init__(self, zones: tuple[SafeZone, ...], *, planner: str, clearance_m: float) -> None:
        self.zones = zones
        self.planner = planner
        self.clearance_m = clearance_m
        self._pool: dict[tuple[tuple[int, ...], bool], Planner] = {}
        # The clearance-grown boxes, for "is this waypoint inside a zone" checks.
        self._grown = tuple(zone.box.grown(clearance_m) if clearance_m else zone.box for zone in zones)

    def get(self, indices: tuple[int, ...], *, detour: bool) -> Planner:
        key = (indices, detour)
        found = self._pool.get(key)
        if found is None:
            margin = ROUNDING_MARGIN_M if detour else 0.0
            found = make_planner(
                [Obstacle(self.zones[i].id, self.zones[i].box) for i in indices],
                planner=self.planner,
                clearance_m=self.clearance_m + margin,
            )
            self._pool[key] = found
        return found

    def containing(self, point: Point2) -> tuple[int, ...]:
        """Indices of the zones (grown by the clearance) whose interior holds ``point``.

        Stricter than the planners (half their tolerance), so that whatever a planner would
        refuse is caught here first and reported with the item's seq.
        """
        eps = PLAN_EPS_M / 2
        return tuple(i for i, box in enumerate(self._grown) if box.contains_point(point, eps))


@dataclass(frozen=True, slots=True)
class LegPlanning:
    """The outcome of planning one leg.

    Attributes:
        detection: the detection planner's plan (its ``inserted`` empty means clear).
        detour: the detour planner's plan, when the leg is blocked and a detour was asked for.
        altitude_m: the lowest altitude above home the straight leg flies, or None.
        warnings: climb-over and margin notes found on the way.
        touching: the detour was planned without the rounding margin (an end lies within it),
            so its points must keep full precision rather than be rounded to 1e-7 degrees.
    """

    detection: LegPlan
    detour: LegPlan | None
    altitude_m: float | None
    warnings: tuple[RewriteWarning, ...]
    touching: bool = False

    @property
    def blocked(self) -> bool:
        return bool(self.detection.inserted)


def plan_leg(
    pool: PlannerPool,
    mission: Mission,
    leg: Leg,
    start: Point2,
    goal: Point2,
    *,
    home_amsl: float | None,
    detour_altitude_m: float | None,
    want_detour: bool,
) -> LegPlanning:
    """Detect whether ``leg`` is blocked and, if asked, plan its detour.

    Args:
        start, goal: the leg's ends in the local frame, metres.
        home_amsl: home's AMSL altitude, for legs in AMSL frames.
        detour_altitude_m: the lowest altitude above home the detour flies at (None: unknown).
        want_detour: plan the detour when the leg is blocked (False for legs that cannot be
            rewritten, which are only checked).

    Raises:
        WaypointInObstacleError: an end of the leg lies inside a zone it does not fly above;
            the message names the item (seq) and the obstacles.
    """
    alt_start = relative_alt_m(leg.start, home_amsl)
    alt_goal = relative_alt_m(leg.end, home_amsl)
    altitude = None if alt_start is None or alt_goal is None else min(alt_start, alt_goal)
    warnings: list[RewriteWarning] = []
    # Zones an end sits in: an error, unless that end flies above the zone's top.
    excluded: set[int] = set()
    for seq, point, alt in ((leg.from_seq, start, alt_start), (leg.to_seq, goal, alt_goal)):
        inside = pool.containing(point)
        if not inside:
            continue
        below = tuple(i for i in inside if blocks(pool.zones[i].height_m, alt))
        if below:
            ids = tuple(pool.zones[i].id for i in below)
            raise WaypointInObstacleError(
                f"{item_label(mission, seq)} lies inside the safe zone of obstacle(s) {', '.join(ids)}"
                f"{_grown_by(pool.clearance_m)}; move the waypoint out of the zone, or the obstacle",
                obstacle_ids=ids,
                item=seq,
            )
        excluded.update(inside)
        # Only a leg whose other end is lower than the zone's top may clip it on the way.
        ids = tuple(pool.zones[i].id for i in inside if blocks(pool.zones[i].height_m, altitude))
        if not ids:
            continue
        warnings.append(
            RewriteWarning(
                code="climbs-over",
                message=(
                    f"leg {leg.label}: {item_label(mission, seq)} flies above obstacle(s) {', '.join(ids)}, "
                    "but the leg to or from it is not checked against them: check that the climb or "
                    "descent clears them"
                ),
                seq=seq,
                obstacle_ids=ids,
            )
        )
    indices = _blocking(pool, altitude, excluded)
    if not indices:  # nothing tall enough here: no planner needed
        return LegPlanning(_straight(start, goal), None, altitude, tuple(warnings))
    detection = pool.get(indices, detour=False).plan_leg(start, goal)
    if not (want_detour and detection.inserted):
        return LegPlanning(detection, None, altitude, tuple(warnings))
    # The detour may fly lower than the leg (a fixed avoidance altitude): plan it around every
    # zone that blocks its lowest part. Unknown altitudes block everything.
    detour_floor = None if altitude is None or detour_altitude_m is None else min(altitude, detour_altitude_m)
    detour_indices = _blocking(pool, detour_floor, excluded)
    touching = False
    try:
        detour = pool.get(detour_indices, detour=True).plan_leg(start, goal)
    except WaypointInObstacleError:
        touching = True
        # An end lies within the rounding margin of a zone (but outside the zone): plan
        # around the zones themselves; the detour then touches a zone exactly.
        detour = pool.get(detour_indices, detour=False).plan_leg(start, goal)
        warnings.append(
            RewriteWarning(
                code="touching-zone",
                message=(
                    f"leg {leg.label}: an end lies within {ROUNDING_MARGIN_M * 100:.0f} cm of a safe zone, so "
                    "the detour touches the zone exactly; its points keep full precision in files, but an "
                    "upload rounds them to 1e-7 degrees (up to 1 cm); move the waypoint away or add --clearance"
                ),
                seq=leg.to_seq,
            )
        )
    return LegPlanning(detection, detour, altitude, tuple(warnings), touching)


def _straight(start: Point2, goal: Point2) -> LegPlan:
    length = start.distance_to(goal)
    return LegPlan(
        start=start,
        goal=goal,
        path=(start, goal),
        inserted=(),
        detected=(),
        length_m=length,
        straight_length_m=length,
    )


def _blocking(pool: PlannerPool, altitude: float | None, excluded: set[int]) -> tuple[int, ...]:
    return tuple(
        i for i, zone in enumerate(pool.zones) if i not in excluded and blocks(zone.height_m, altitude)
    )


def _grown_by(clearance_m: float) -> str:
    return f" (grown by the clearance of {clearance_m:g} m)" if clearance_m else ""
