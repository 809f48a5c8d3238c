"""The flight envelope of a path: every place the vehicle's guidance can take it.

Layer: core (flight). Imports ``geo`` and this package only; no I/O.

A path is a sequence of :class:`PathPoint` in local metres (the positions the vehicle flies
to, in order, with the item fields its firmware honours). Its envelope is the polyline's own
legs plus, at every corner, the convex pieces the firmware's corner behaviour can occupy
(``scurve``, ``px4_mc``, ``fixed_wing``). The envelope answers two questions: does it hold a
point (the tests fly kinematic models and check every sample), and how close does it come to a
safe-zone box (the rewriter's flown clearance).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from ..geo.shapes import Box, Point2
from .fixed_wing import ROLL_LAG_S, fixed_wing_regions
from .leg_view import LegView, leg_view
from .polygons import ConvexPolygon
from .profiles import FixedWingProfile, FlightProfile, Px4McProfile, SCurveProfile
from .px4_mc import SETTLED, px4_mc_end_region, px4_mc_regions, settled, switch_radius_m
from .scurve import scurve_regions
from .skips import skipped_ahead
from .turns import STRAIGHT_RAD, Turn, turn_at
from .vehicles import Vehicle

__all__ = ["CornerEnvelope", "FlightEnvelope", "PathPoint", "cruise_speed_m_s", "flight_envelope", "stops_at"]


@dataclass(frozen=True, slots=True)
class PathPoint:
    """A position the vehicle flies to, with the fields its firmware may honour there.

    Attributes:
        point: the position, local metres.
        hold_s: NAV_WAYPOINT param1, seconds (a Copter or Rover stops when it is >= 1 s, which
            is what the firmware stores: whole seconds).
        radius_m: NAV_WAYPOINT param2, the item's acceptance radius, metres (0: the default).
        stop: the vehicle stops here whatever the fields (a landing, the end of the mission).
    """

    point: Point2
    hold_s: float = 0.0
    radius_m: float = 0.0
    stop: bool = False


def stops_at(profile: FlightProfile, waypoint: PathPoint) -> bool:
    """True when the firmware comes to a stop at ``waypoint`` (so the corner is not cut).

    ArduCopter: a hold time makes the waypoint not "fast" (``ModeAuto::do_nav_wp``); its
    ``p1`` is stored in whole seconds (``AP_Mission::mavlink_int_to_mission_cmd``), so a hold
    under 1 s is none. ArduRover likewise. PX4 counts its hold time only once it is within the
    acceptance radius, and the planes never stop: neither is taken as a stop.
    """
    if waypoint.stop:
        return True
    vehicle = profile.vehicle
    return vehicle in (Vehicle.COPTER, Vehicle.ROVER) and waypoint.hold_s >= 1.0


@dataclass(frozen=True, slots=True)
class CornerEnvelope:
    """The pieces the path may occupy around one corner, beyond the legs themselves.

    Attributes:
        index: the corner's position in the path (1 .. len - 2; len - 1 for where a PX4
            multicopter stops at the end still coming back from the last corner).
        regions: convex pieces, metres.
    """

    index: int
    regions: tuple[ConvexPolygon, ...]

    @property
    def cut(self) -> bool:
        """True when the firmware leaves the polyline at this corner."""
        return any(region.area_m2 > 0 for region in self.regions)


@dataclass(frozen=True, slots=True)
class FlightEnvelope:
    """The legs of a path and the pieces around its corners.

    Attributes:
        points: the path's positions, metres.
        corners: one entry per interior point, in order.
    """

    points: tuple[Point2, ...]
    corners: tuple[CornerEnvelope, ...]

    def leg_count(self) -> int:
        return max(len(self.points) - 1, 0)

    def corners_at(self, leg: int) -> Iterator[CornerEnvelope]:
        """The corners at both ends of leg ``leg`` (points[leg] -> points[leg + 1]).

        ``flight_envelope`` puts the corner of points[i] at ``corners[i - 1]`` (and where a
        PX4 multicopter stops, the end's after them), so this looks there first instead of
        walking every corner of a long path for every leg."""
        for index in (leg, leg + 1):
            at = index - 1
            if 0 <= at < len(self.corners) and self.corners[at].index == index:
                yield self.corners[at]
            else:
                yield from (corner for corner in self.corners if corner.index == index)

    def pieces_of_leg(self, leg: int) -> Iterator[ConvexPolygon]:
        """The corner pieces that belong to leg ``leg`` (points[leg] -> points[leg + 1]): those
        of the corners at both of its ends."""
        for corner in self.corners_at(leg):
            yield from corner.regions

    def contains(self, point: Point2, tol_m: float = 1e-6) -> bool:
        """True when ``point`` lies on a leg or in a corner piece (within ``tol_m`` metres)."""
        for i in range(self.leg_count()):
            a = self.points[i]
            b = self.points[i + 1]
            if _point_segment_m(point, a, b) <= tol_m:
                return True
        return any(region.contains(point, tol_m) for corner in self.corners for region in corner.regions)

    def leg_view(self, leg: int) -> LegView:
        """Leg ``leg`` with the corner pieces at its ends, prepared for measuring many boxes."""
        a = self.points[leg]
        b = self.points[leg + 1]
        return leg_view((a.x, a.y), (b.x, b.y), tuple(self.pieces_of_leg(leg)))

    def leg_key(self, leg: int) -> tuple[object, ...]:
        """What the distances of leg ``leg`` depend on (its ends and its corner pieces): two
        legs with equal keys are as close to every box."""
        return (self.points[leg], self.points[leg + 1], tuple(self.pieces_of_leg(leg)))

    def leg_distance_to_box(self, leg: int, box: Box) -> float:
        """How close leg ``leg``, with the corners at its ends, comes to ``box``, metres;
        negative when it enters: minus the depth of its deepest point inside."""
        return self.leg_view(leg).distance_to_box(box)

    def distance_to_box(self, box: Box) -> float:
        """How close the whole envelope comes to ``box``, metres (negative: how deep it enters)."""
        return min((self.leg_distance_to_box(i, box) for i in range(self.leg_count())), default=math.inf)

    def leg_bounds(self, leg: int) -> Box:
        """The bounding box of leg ``leg`` and its corner pieces, metres."""
        xs = [self.points[leg].x, self.points[leg + 1].x]
        ys = [self.points[leg].y, self.points[leg + 1].y]
        for region in self.pieces_of_leg(leg):
            xs.extend(x for x, _ in region.ring)
            ys.extend(y for _, y in region.ring)
        return Box(min(xs), min(ys), max(xs), max(ys))


def _point_segment_m(p: Point2, a: Point2, b: Point2) -> float:
    dx = b.x - a.x
    dy = b.y - a.y
    length_sq = dx * dx + dy * dy
    t = 0.0 if length_sq == 0.0 else max(0.0, min(1.0, ((p.x - a.x) * dx + (p.y - a.y) * dy) / length_sq))
    return math.hypot(p.x - a.x - t * dx, p.y - a.y - t * dy)


def flight_envelope(
    path: Sequence[PathPoint],
    profile: FlightProfile,
    *,
    speeds_m_s: Sequence[float] | None = None,
    scurve_corners: dict[tuple[object, ...], tuple[Turn | None, tuple[ConvexPolygon, ...]]] | None = None,
) -> FlightEnvelope:
    """The envelope of flying ``path`` with ``profile``'s firmware and parameters.

    Args:
        path: the positions in the order flown (at least one).
        profile: the vehicle's guidance numbers (``flight.profiles.profile_of``).
        speeds_m_s: the speed of each leg (``len(path) - 1`` values); by default the
            profile's cruise speed. A corner uses the faster of its two legs.
        scurve_corners: for an S-curve profile, S-curve corners already worked out, by their
            three points, speed and stop (all a corner depends on); filled as it goes. For
            envelopes of one profile only (``rewriting.flown_zones`` keeps one per rewrite).

    Raises:
        ValueError: ``speeds_m_s`` has the wrong length or a non-positive value.
    """
    points = tuple(p.point for p in path)
    legs = max(len(points) - 1, 0)
    default = cruise_speed_m_s(profile)
    speeds = list(speeds_m_s) if speeds_m_s is not None else [default] * legs
    if len(speeds) != legs or not all(math.isfinite(s) and s > 0 for s in speeds):
        raise ValueError(f"speeds_m_s needs {legs} positive speeds, got {speeds!r}")
    corners: list[CornerEnvelope] = []
    carried: tuple[ConvexPolygon, ...] = ()
    offset = 0.0  # fixed wing: how far off its leg the aircraft may still be
    run = 0.0  # how far the path has run straight into points[i]
    arrival = SETTLED  # PX4: how the vehicle may reach points[i]
    carried_turn = math.pi  # fixed wing: the heading change ``carried`` comes from
    fixed_wing = isinstance(profile, FixedWingProfile)
    for i in range(1, len(points) - 1):
        speed = max(speeds[i - 1], speeds[i])
        stops = stops_at(profile, path[i])
        key = (points[i - 1], points[i], points[i + 1], speed, stops)
        known = scurve_corners.get(key) if scurve_corners is not None else None
        turn = known[0] if known is not None else turn_at(points[i - 1], points[i], points[i + 1])
        if fixed_wing:  # only the fixed-wing return band needs how far the path ran straight
            straight_before = i > 1 and _straight(points[i - 2], points[i - 1], points[i])
            run = (run if straight_before else 0.0) + points[i - 1].distance_to(points[i])
        regions: tuple[ConvexPolygon, ...]
        if turn is None:
            regions = ()
        elif isinstance(profile, SCurveProfile):
            if known is not None:
                regions = known[1]
            else:
                regions = scurve_regions(profile, turn, speed_m_s=speed, stops=stops)
                if scurve_corners is not None:
                    scurve_corners[key] = (turn, regions)
        elif isinstance(profile, Px4McProfile):
            # The first leg starts at rest on its first point: no turn to finish there.
            arrives_settled = settled(
                profile,
                turn,
                previous_switch_m=0.0 if i == 1 else switch_radius_m(profile, path[i - 1].radius_m),
                item_radius_m=path[i].radius_m,
                speed_m_s=speed,
            )
            regions, arrival = px4_mc_regions(
                profile,
                turn,
                speed_m_s=speed,
                item_radius_m=path[i].radius_m,
                arrives_settled=arrives_settled,
                carried=carried,
                arrival=arrival,
            )
        else:
            assert isinstance(profile, FixedWingProfile)
            regions, offset = fixed_wing_regions(
                profile,
                turn,
                speed_m_s=speed,
                item_radius_m=path[i].radius_m,
                carried=carried,
                offset_in_m=offset,
                run_in_m=run,
                ahead=skipped_ahead(
                    profile, points, [p.radius_m for p in path], i, speed_m_s=speed, lag_s=ROLL_LAG_S
                ),
                carried_turn_rad=carried_turn,
            )
        # What the next corner may inherit: the whole cut (PX4), or only the turning piece
        # (fixed wing: its return band along the leg is accounted for by ``offset``).
        carried = (
            regions[:1]
            if isinstance(profile, FixedWingProfile) and turn is not None and turn.turn_rad >= STRAIGHT_RAD
            else regions
        )
        carried_turn = math.pi if turn is None else turn.turn_rad
        corners.append(CornerEnvelope(index=i, regions=regions))
    end = px4_mc_end_region(points[-1], arrival) if len(points) > 1 else None
    if end is not None:
        corners.append(CornerEnvelope(index=len(points) - 1, regions=(end,)))
    return FlightEnvelope(points=points, corners=tuple(corners))


def _straight(a: Point2, w: Point2, b: Point2) -> bool:
    turn = turn_at(a, w, b)
    return turn is not None and turn.turn_rad < STRAIGHT_RAD


def cruise_speed_m_s(profile: FlightProfile) -> float:
    """The speed the firmware flies a mission at unless told otherwise, m/s."""
    if isinstance(profile, SCurveProfile):
        return profile.speed_m_s
    if isinstance(profile, Px4McProfile):
        return profile.cruise_m_s
    return profile.airspeed_m_s
