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

import math
from bisect import bisect_left
from dataclasses import dataclass, replace

from ..errors import WaypointInObstacleError
from ..geo import LegPlan, Obstacle, Planner, Point2, make_planner
from ..geo.boxes import GridIndex
from ..geo.check import segment_enters_box
from ..geo.segment import box_interval
from ..geo.shapes import EPS_M, PLAN_EPS_M, Box
from ..mission.legs import Leg
from ..mission.model import HOME_SEQ, Mission
from ..mission.numbering import shown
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
        return f"item {shown(seq)} ({item.name} at 0, 0, i.e. where the vehicle is)"
    return f"item {shown(seq)} ({item.name})"


class PlannerPool:
    """Prepared planners, one per (set of zones, margin), built on first use.

    Which zones block a leg depends only on its altitude (zones at least that tall, or of
    unknown height) and on the zones its ends fly above; the pool keys its planners by those,
    so a mission whose legs fly at a handful of altitudes prepares a handful of planners.

    Args:
        zones: every safe zone, in input order (the planners' tie-breaking order).
        planner: the planner's name.
        clearance_m: the user's clearance, metres.
    """

    def __init__(self, zones: tuple[SafeZone, ...], *, planner: str, clearance_m: float) -> None:
        self.zones = zones
        self.planner = planner
        self.clearance_m = clearance_m
        self._pool: dict[tuple[int, frozenset[int], bool], Planner | None] = {}
        # The clearance-grown boxes, indexed, for "is this waypoint inside a zone" checks.
        grown = [zone.box.grown(clearance_m) if clearance_m else zone.box for zone in zones]
        self._grown: dict[int, Box] = dict(enumerate(grown))
        self._index = GridIndex([box.as_tuple() for box in grown])
        self._pad_m = 0.0  # how much more the boxes are grown than the index's
        # A box without interior is not indexed (``GridIndex``): grown further it would have one.
        self._every_box_indexed = all(
            b.xmax - b.xmin > 2 * EPS_M and b.ymax - b.ymin > 2 * EPS_M for b in grown
        )
        self._heights = sorted({zone.height_m for zone in zones if zone.height_m is not None})

    def grown_by(self, margin_m: float) -> PlannerPool:
        """The pool of the same zones grown ``margin_m`` further (``flyable``'s room for the
        corners). It asks this pool's index with the margin as padding, a superset of what an
        index of its own would give (the callers test each box exactly), and grows a box only
        when a query finds it: the same answers without indexing every zone again."""
        if not self._every_box_indexed:
            return PlannerPool(self.zones, planner=self.planner, clearance_m=self.clearance_m + margin_m)
        pool = object.__new__(PlannerPool)
        pool.zones = self.zones
        pool.planner = self.planner
        pool.clearance_m = self.clearance_m + margin_m
        pool._pool = {}
        pool._grown = {}
        pool._index = self._index
        pool._pad_m = self._pad_m + margin_m
        pool._every_box_indexed = True
        pool._heights = self._heights
        return pool

    def _box(self, index: int) -> Box:
        """Zone ``index`` grown by the clearance."""
        box = self._grown.get(index)
        if box is None:
            zone_box = self.zones[index].box
            box = self._grown[index] = zone_box.grown(self.clearance_m) if self.clearance_m else zone_box
        return box

    def rank(self, altitude: float | None) -> int:
        """How many distinct obstacle heights lie below ``altitude`` (0 when it is unknown):
        the zones that block at ``altitude`` are those taller than the first ``rank``."""
        return 0 if altitude is None else bisect_left(self._heights, altitude)

    def _floor(self, rank: int) -> float:
        return self._heights[rank] if rank < len(self._heights) else math.inf

    def indices(self, rank: int, excluded: frozenset[int]) -> tuple[int, ...]:
        """The zones blocking at altitude rank ``rank``, minus ``excluded``, in input order."""
        floor = self._floor(rank)
        return tuple(
            i
            for i, zone in enumerate(self.zones)
            if i not in excluded and (zone.height_m is None or zone.height_m >= floor)
        )

    def enters(self, a: Point2, b: Point2, rank: int, excluded: frozenset[int]) -> bool:
        """True when the segment a-b enters a zone (grown by the clearance) that blocks at
        altitude rank ``rank``, ``excluded`` aside: the geometric test, with the path
        checker's tolerance (``geo.check``)."""
        floor = self._floor(rank)
        for i in self._index.query_segment(a.x, a.y, b.x, b.y, pad=EPS_M + self._pad_m):
            height = self.zones[i].height_m
            if i in excluded or (height is not None and height < floor):
                continue
            if segment_enters_box(a.x, a.y, b.x, b.y, self._box(i).as_tuple()):
                return True
        return False

    def get(self, rank: int, excluded: frozenset[int], *, detour: bool) -> Planner | None:
        """The planner for that set of zones (None when the set is empty)."""
        key = (rank, excluded, detour)
        if key not in self._pool:
            indices = self.indices(rank, excluded)
            margin = ROUNDING_MARGIN_M if detour else 0.0
            self._pool[key] = (
                make_planner(
                    [Obstacle(self.zones[i].id, self.zones[i].box) for i in indices],
                    planner=self.planner,
                    clearance_m=self.clearance_m + margin,
                )
                if indices
                else None
            )
        return self._pool[key]

    def dips_into(self, index: int, a: Point2, b: Point2, alt_a: float, alt_b: float) -> bool:
        """True when the straight climb or descent from a (at ``alt_a``) to b (at ``alt_b``,
        metres above home) is inside zone ``index`` (grown by the clearance) at or below its
        top somewhere: the altitude is linear along the leg, so the lowest point inside the
        zone is where the leg enters or leaves it."""
        interval = box_interval(a.x, a.y, b.x, b.y, self._box(index).as_tuple())
        if interval is None:
            return False
        height = self.zones[index].height_m
        lowest = min(alt_a + t * (alt_b - alt_a) for t in interval)
        return height is None or lowest <= height

    def containing(self, point: Point2) -> tuple[int, ...]:
        """Indices of the zones (grown by the clearance) whose interior holds ``point``.

        Stricter than the planners (half their tolerance), so that whatever a planner would
        refuse is caught here first and reported with the item's seq.
        """
        eps = PLAN_EPS_M / 2
        pad = self._pad_m
        found = (
            self._index.query_point(point.x, point.y)
            if pad == 0
            else self._index.query_box(point.x - pad, point.y - pad, point.x + pad, point.y + pad)
        )
        return tuple(i for i in sorted(set(found)) if self._box(i).contains_point(point, eps))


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
    through_end_zone: str | None = None
    """Why the leg cannot be planned round: its climb or descent passes below the top of a zone
    one of its ends flies above (a detour cannot start or end inside a zone's footprint)."""

    @property
    def blocked(self) -> bool:
        return bool(self.detection.inserted) or self.through_end_zone is not None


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
    skip = frozenset(excluded)
    # The zones an end flies above, checked in 3D: a climb or descent through one of them below
    # its top cannot be planned round (the detour would start or end inside it): blocked.
    through = (
        ()
        if alt_start is None or alt_goal is None
        else tuple(
            pool.zones[i].id
            for i in sorted(excluded)
            if blocks(pool.zones[i].height_m, altitude)
            and pool.dips_into(i, start, goal, alt_start, alt_goal)
        )
    )
    detector = pool.get(pool.rank(altitude), skip, detour=False)
    if through:
        found = detector.plan_leg(start, goal).detected if detector is not None else ()
        detection = replace(_straight(start, goal), detected=tuple(dict.fromkeys((*through, *found))))
        reason = (
            f"its climb or descent passes through the zone of obstacle(s) {', '.join(through)} below the top, "
            "at an end that flies above them, where no detour can start or end; raise the lower end above "
            "them or move the item out of their zone"
        )
        # The leg is named as crossing them: no "not checked" note besides.
        kept = tuple(
            w for w in warnings if not (w.code == "climbs-over" and set(w.obstacle_ids) <= set(through))
        )
        return LegPlanning(detection, None, altitude, kept, through_end_zone=reason)
    if detector is None:  # nothing tall enough here: no planner needed
        return LegPlanning(_straight(start, goal), None, altitude, tuple(warnings))
    detection = detector.plan_leg(start, goal)
    if detection.inserted and not pool.enters(start, goal, pool.rank(altitude), skip):
        # QuickNav goes round merged boxes, which are a planning device: a leg through the
        # gap between two merged zones enters neither, so it is clear.
        detection = _straight(start, goal)
    if not (want_detour and detection.inserted):
        return LegPlanning(detection, None, altitude, tuple(warnings))
    # The detour may fly lower than the leg (a fixed avoidance altitude): plan it around every
    # zone that blocks its lowest part. Unknown altitudes block everything.
    detour_floor = None if altitude is None or detour_altitude_m is None else min(altitude, detour_altitude_m)
    rank = pool.rank(detour_floor)
    touching = False
    try:
        detour = _planner(pool, rank, skip, detour=True).plan_leg(start, goal)
    except WaypointInObstacleError:
        touching = True
        # An end lies within the rounding margin of a zone (but outside the zone): plan
        # around the zones themselves; the detour then touches a zone exactly.
        detour = _planner(pool, rank, skip, detour=False).plan_leg(start, goal)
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


def _planner(pool: PlannerPool, rank: int, skip: frozenset[int], *, detour: bool) -> Planner:
    planner = pool.get(rank, skip, detour=detour)
    assert planner is not None  # the detour's zones include the detection's, which are not empty
    return planner


def _grown_by(clearance_m: float) -> str:
    return f" (grown by the clearance of {clearance_m:g} m)" if clearance_m else ""
