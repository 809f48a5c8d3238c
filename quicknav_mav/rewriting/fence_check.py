"""Does a flown path stay inside the geofence? Geofence zones in the local frame, and the test.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

The rule, as the autopilots evaluate a position (``docs/rewrite.md`` section 7 has the sources):

* **Exclusion zones** (polygons 5002, circles 5004): the vehicle must be outside every one
  (ArduPilot, PX4 and the MAVLink spec agree).
* **Inclusion zones** (polygons 5001, circles 5003, home circles 5005): ArduPilot requires the
  vehicle inside *every* inclusion zone (``AC_PolyFence_loader::breached``: any zone it is
  outside is a breach), unless ``FENCE_OPTIONS`` sets "union", when one is enough. PX4 requires
  it inside *at least one* (``Geofence::isInsidePolygonOrCircle``). Neither reads the inclusion
  group (param2) that common.xml describes ("inside all zones of one group, inside at least one
  group"), so group numbers are kept for messages but do not change the test.
  ``FenceRule.ALL`` is ArduPilot's rule, ``FenceRule.ANY`` PX4's (and ArduPilot's union
  option); ``resolve_rule("auto", settings)`` takes ANY for a PX4 plan (firmwareType 12) and
  ALL otherwise, since inside-all is also inside-one: it is safe on either autopilot.
* A path breaches the fence where any point of it does: each straight segment is split where
  it crosses a zone boundary, and a point in every piece (and each end) is tested. A point on a
  boundary (within ``BOUNDARY_TOLERANCE_M``) counts as allowed.

Geometry: polygon vertices are projected into the mission's local frame and joined by straight
lines there; the autopilots join them by straight lines in latitude/longitude. For fences of a
few kilometres the two differ by millimetres. Circles keep their radius (the frame's scale
error is under 4e-5 within its radius). Altitude limits (FENCE_ALT_MAX, GF_MAX_VER_DIST) and
ArduPilot's home-centred FENCE_RADIUS are parameters, not fence items: they are not checked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from ..errors import ProjectionError
from ..geo.frame import LocalFrame
from ..mission.fence import FenceZone
from ..mission.model import PlanSettings
from ..mission.obstacles import CircleShape, PolygonShape

__all__ = [
    "BOUNDARY_TOLERANCE_M",
    "FENCE_POLICIES",
    "FENCE_RULES",
    "FenceExit",
    "FenceGeometry",
    "FencePolicy",
    "FenceRule",
    "resolve_rule",
]

BOUNDARY_TOLERANCE_M = 0.01
_PX4_FIRMWARE = 12  # MAV_AUTOPILOT_PX4
XY = tuple[float, float]


class FenceRule(Enum):
    """How inclusion zones combine."""

    ALL = "all"
    """Inside every inclusion zone (ArduPilot's default)."""
    ANY = "any"
    """Inside at least one inclusion zone (PX4; ArduPilot with FENCE_OPTIONS union)."""


class FencePolicy(Enum):
    """What a path that leaves the fence does to the rewrite."""

    WARN = "warn"
    """Every breach is a warning."""
    ERROR = "error"
    """A detour the rewriter made that leaves the fence is an error; legs the input mission
    already flew outside it are warnings."""
    STRICT = "strict"
    """Every breach, the input's own legs included, is an error."""


FENCE_RULES = ("auto", *(rule.value for rule in FenceRule))
FENCE_POLICIES = tuple(policy.value for policy in FencePolicy)


def resolve_rule(rule: str, settings: PlanSettings | None) -> FenceRule:
    """``"all"``/``"any"`` as they are; ``"auto"``: ANY for a PX4 plan, else ALL (safe on both)."""
    if rule == "auto":
        px4 = settings is not None and settings.firmware_type == _PX4_FIRMWARE
        return FenceRule.ANY if px4 else FenceRule.ALL
    return FenceRule(rule)


@dataclass(frozen=True, slots=True)
class _Area:
    zone: FenceZone
    polygon: tuple[XY, ...] = ()
    centre: XY = (0.0, 0.0)
    radius_m: float = 0.0

    def contains(self, p: XY, *, closed: bool) -> bool:
        """Inside the zone; ``closed``: a point on the boundary (within the tolerance) counts."""
        if not self.polygon:
            d = math.dist(p, self.centre)
            return (
                d <= self.radius_m + BOUNDARY_TOLERANCE_M
                if closed
                else d < self.radius_m - BOUNDARY_TOLERANCE_M
            )
        if _near_boundary(p, self.polygon):
            return closed
        return _inside_polygon(p, self.polygon)

    def nearest_boundary(self, p: XY) -> XY:
        """The point of the zone's boundary nearest to ``p``."""
        if not self.polygon:
            d = math.dist(p, self.centre)
            if d == 0:
                return (self.centre[0] + self.radius_m, self.centre[1])
            k = self.radius_m / d
            return (
                self.centre[0] + k * (p[0] - self.centre[0]),
                self.centre[1] + k * (p[1] - self.centre[1]),
            )
        ring = self.polygon
        return min(
            (_closest_on_segment(p, ring[i - 1], ring[i]) for i in range(len(ring))),
            key=lambda q: math.dist(p, q),
        )

    def crossings(self, a: XY, b: XY) -> list[float]:
        """Parameters t in (0, 1) where the segment a-b crosses the zone's boundary."""
        if self.polygon:
            ring = self.polygon
            found = [_segment_hit(a, b, ring[i - 1], ring[i]) for i in range(len(ring))]
            return [t for t in found if t is not None]
        return _circle_hits(a, b, self.centre, self.radius_m)


def _near_boundary(p: XY, ring: tuple[XY, ...]) -> bool:
    return any(
        _point_segment_distance(p, ring[i - 1], ring[i]) <= BOUNDARY_TOLERANCE_M for i in range(len(ring))
    )


def _closest_on_segment(p: XY, a: XY, b: XY) -> XY:
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2))
    return (a[0] + t * dx, a[1] + t * dy)


def _point_segment_distance(p: XY, a: XY, b: XY) -> float:
    return math.dist(p, _closest_on_segment(p, a, b))


def _inside_polygon(p: XY, ring: tuple[XY, ...]) -> bool:
    """Even-odd ray casting (PNPOLY, as both autopilots use)."""
    x, y = p
    inside = False
    for i in range(len(ring)):
        (x1, y1), (x2, y2) = ring[i - 1], ring[i]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _segment_hit(a: XY, b: XY, c: XY, d: XY) -> float | None:
    rx, ry = b[0] - a[0], b[1] - a[1]
    sx, sy = d[0] - c[0], d[1] - c[1]
    denominator = rx * sy - ry * sx
    if denominator == 0:
        return None  # parallel: touching along an edge is on the boundary, which is allowed
    qx, qy = c[0] - a[0], c[1] - a[1]
    t = (qx * sy - qy * sx) / denominator
    u = (qx * ry - qy * rx) / denominator
    return t if 0.0 < t < 1.0 and 0.0 <= u <= 1.0 else None


def _circle_hits(a: XY, b: XY, centre: XY, radius: float) -> list[float]:
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - centre[0], a[1] - centre[1]
    qa = dx * dx + dy * dy
    if qa == 0:
        return []
    qb = 2 * (fx * dx + fy * dy)
    qc = fx * fx + fy * fy - radius * radius
    disc = qb * qb - 4 * qa * qc
    if disc <= 0:
        return []
    root = math.sqrt(disc)
    return [t for t in ((-qb - root) / (2 * qa), (-qb + root) / (2 * qa)) if 0.0 < t < 1.0]


@dataclass(frozen=True, slots=True)
class FenceExit:
    """Where a path first breaks the fence.

    Attributes:
        index: the path vertex it happens at (``at_vertex``), else the segment from vertex
            ``index`` to ``index + 1`` along which it leaves.
        point: the first point outside the fence, local metres.
        at_vertex: the point is a vertex of the path (a waypoint), not a crossing.
        zones: the zone(s) broken: the exclusion zone entered, the inclusion zone left (rule
            ALL) or every inclusion zone (rule ANY).
        entered: True when it enters an exclusion zone, False when it leaves the inclusion area.
        forbidden: a unit vector from the nearest allowed boundary towards the forbidden side
            there (out of the inclusion zone, or into the exclusion zone), for re-planning.
    """

    index: int
    point: XY
    at_vertex: bool
    zones: tuple[FenceZone, ...]
    entered: bool
    forbidden: XY = (0.0, 0.0)

    @property
    def zone_ids(self) -> tuple[str, ...]:
        return tuple(zone.id for zone in self.zones)

    def describe(self) -> str:
        """``"inside exclusion circle fence-circle-2 (fence item 24)"`` and the like: what is
        wrong at ``point``."""
        if self.entered:
            return f"inside {self.zones[0].label}"
        if len(self.zones) == 1:
            return f"outside {self.zones[0].label}"
        return "outside every inclusion zone (" + "; ".join(zone.label for zone in self.zones) + ")"


class FenceGeometry:
    """The fence's zones in one local frame, ready to test paths against.

    Args:
        zones: the fence's zones (``mission.fence.fence_zones``).
        frame: the mission's local frame.
        rule: how inclusion zones combine.
        home: home's (lat, lon), the centre of home circles (5005); None when unknown.

    Zones that cannot be tested (a home circle without a home, a zone reaching beyond the
    frame's radius) are left out and listed in ``skipped`` with the reason.
    """

    def __init__(
        self, zones: Sequence[FenceZone], frame: LocalFrame, rule: FenceRule, home: tuple[float, float] | None
    ) -> None:
        self.rule = rule
        self.skipped: list[tuple[FenceZone, str]] = []
        areas: list[_Area] = []
        for zone in zones:
            try:
                areas.append(self._area(zone, frame, home))
            except _Skip as why:
                self.skipped.append((zone, str(why)))
        self._exclusions = tuple(area for area in areas if not area.zone.inclusion)
        self._inclusions = tuple(area for area in areas if area.zone.inclusion)
        self.areas = tuple(areas)

    @staticmethod
    def _area(zone: FenceZone, frame: LocalFrame, home: tuple[float, float] | None) -> _Area:
        shape = zone.shape
        try:
            if isinstance(shape, PolygonShape):
                for lat, lon in shape.vertices:
                    frame.check(lat, lon, f"fence zone {zone.id}")
                return _Area(zone, polygon=tuple(frame.to_local_many(list(shape.vertices))))
            assert isinstance(shape, CircleShape)
            if zone.around_home:
                if home is None:
                    raise _Skip("it is centred on home, and the mission has no home position")
                centre = home
            else:
                centre = (shape.lat_deg, shape.lon_deg)
                frame.check(*centre, f"fence zone {zone.id}")
            x, y = frame.to_local(*centre)
        except ProjectionError as exc:
            raise _Skip(exc.message) from exc
        if math.hypot(x, y) + shape.radius_m > frame.max_radius_m:
            raise _Skip(
                f"it reaches beyond the {frame.max_radius_m / 1000:.0f} km the local frame is faithful in"
            )
        return _Area(zone, centre=(x, y), radius_m=shape.radius_m)

    def bounds(self) -> tuple[float, float, float, float] | None:
        """The bounding box of every tested zone, (xmin, ymin, xmax, ymax) metres; None if none."""
        xs: list[float] = []
        ys: list[float] = []
        for area in self.areas:
            if area.polygon:
                xs.extend(x for x, _ in area.polygon)
                ys.extend(y for _, y in area.polygon)
            else:
                xs.extend((area.centre[0] - area.radius_m, area.centre[0] + area.radius_m))
                ys.extend((area.centre[1] - area.radius_m, area.centre[1] + area.radius_m))
        return (min(xs), min(ys), max(xs), max(ys)) if xs else None

    @property
    def active(self) -> bool:
        """True when there is a zone to test against."""
        return bool(self.areas)

    def violation(self, p: XY) -> tuple[tuple[FenceZone, ...], bool] | None:
        """The zones ``p`` breaks and whether it entered an exclusion zone, or None if allowed."""
        found = self._broken(p)
        return None if found is None else (tuple(area.zone for area in found[0]), found[1])

    def _broken(self, p: XY) -> tuple[tuple[_Area, ...], bool] | None:
        for area in self._exclusions:
            if area.contains(p, closed=False):
                return (area,), True
        if not self._inclusions:
            return None
        outside = tuple(area for area in self._inclusions if not area.contains(p, closed=True))
        if self.rule is FenceRule.ALL and outside:
            return outside[:1], False
        if self.rule is FenceRule.ANY and len(outside) == len(self._inclusions):
            return outside, False
        return None

    def _exit(
        self, index: int, point: XY, at_vertex: bool, bad: XY, broken: tuple[tuple[_Area, ...], bool]
    ) -> FenceExit:
        areas, entered = broken
        nearest = min((area.nearest_boundary(bad) for area in areas), key=lambda q: math.dist(bad, q))
        length = math.dist(bad, nearest)
        forbidden = (
            (0.0, 0.0) if length == 0 else ((bad[0] - nearest[0]) / length, (bad[1] - nearest[1]) / length)
        )
        return FenceExit(index, point, at_vertex, tuple(area.zone for area in areas), entered, forbidden)

    def first_exit(self, path: Sequence[XY]) -> FenceExit | None:
        """Where the polyline ``path`` (local metres, in flight order) first breaks the fence."""
        if len(path) == 1:
            broken = self._broken(path[0])
            return None if broken is None else self._exit(0, path[0], True, path[0], broken)
        for index in range(len(path) - 1):
            a, b = path[index], path[index + 1]
            cuts = sorted({t for area in self.areas for t in area.crossings(a, b)})
            stops = [0.0, *cuts, 1.0]
            samples: list[tuple[float, float]] = []  # (t to test, t to report)
            for k in range(len(stops) - 1):
                samples.append((stops[k], stops[k]))
                samples.append(((stops[k] + stops[k + 1]) / 2, stops[k]))
            samples.append((1.0, 1.0))
            for t, reported in samples:
                bad = _lerp(a, b, t)
                broken = self._broken(bad)
                if broken is None:
                    continue
                if reported == 1.0:  # the next segment starts there; report it as that vertex
                    return self._exit(index + 1, b, True, bad, broken)
                return self._exit(index, _lerp(a, b, reported), reported == 0.0, bad, broken)
        return None


class _Skip(Exception):
    """A zone that cannot be tested (private)."""


def _lerp(a: XY, b: XY, t: float) -> XY:
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
