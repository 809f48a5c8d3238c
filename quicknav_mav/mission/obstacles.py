"""Known obstacles as the operator describes them: WGS84 shapes with a safe margin.

Layer: core (mission). Standard library and ``errors`` only. These are descriptions, not
geometry: ``rewrite`` projects them into the local frame and turns each into an axis-aligned
safe box (``geo``), because only there is the frame known.

How each shape becomes a safe box (the paper's square safe zone of half-size p):

* ``PointShape``: a square of half-size ``half_size_m`` (default: the set's ``safe_margin_m``)
  centred on the point.
* ``PolygonShape`` and ``CircleShape``: the bounding box of the footprint in the local frame,
  grown on every side by ``half_size_m`` (default ``safe_margin_m``).
* ``LineShape`` (a power line, a cable): cut into pieces of at most ``LINE_PIECE_M`` metres,
  each piece's bounding box grown the same way, so that a long diagonal line does not become
  one huge box.
* ``LocalPointShape``/``LocalBoxShape``: the same, in local metres (x east, y north) of the
  mission's frame, centred on home.

Every box also grows by the obstacle's horizontal accuracy (``accuracy_m``, e.g. the FAA's
±250 ft for code 4): the obstacle may be anywhere inside that circle around where it is said
to be. Heights carry their reference (``HeightRef``): above home (the YAML's), above the
ground under the obstacle (AGL) or above mean sea level (AMSL), and a vertical accuracy that
raises the top. Geozones carry their restriction class and when they apply (``schedule``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from enum import Enum

from ..errors import ObstacleFileError
from .schedule import Schedule

__all__ = [
    "BLOCK_CLASSES",
    "DEFAULT_BLOCK",
    "FLAGS",
    "LINE_PIECE_M",
    "CircleShape",
    "HeightRef",
    "LineShape",
    "LocalBoxShape",
    "LocalPointShape",
    "ObstacleSet",
    "ObstacleSpec",
    "PointShape",
    "PolygonShape",
    "Restriction",
    "Shape",
    "block_classes",
]

LINE_PIECE_M = 50.0
"""The longest piece a line obstacle is cut into before each piece becomes a box, metres."""

FLAGS = {
    "unverified": "the publisher has not verified its position and height (FAA DOF 'U')",
    "height-unknown": "no height is known: it blocks at every altitude",
    "height-from-levels": "height estimated from building:levels x 3 m",
    "height-from-parts": "height taken from the structure's tallest part",
    "accuracy-unknown": "the publisher gives no accuracy (or says unknown): the loosest its format allows is taken",
    "flight-level": "a limit given as a flight level, converted with the standard atmosphere",
    "lower-limit": "the zone starts above the ground; it is treated as reaching down to it",
    "schedule-widened": "a window bounded by sunrise/sunset is taken as the whole day",
}
"""Every flag an obstacle may carry, with what it means (reports and ``obstacles list``)."""


class HeightRef(Enum):
    """What an obstacle's ``height_m`` is measured from."""

    HOME = "home"
    """Metres above home (the obstacle YAML's ``height_m``, comparable with relative altitudes)."""
    AGL = "agl"
    """Metres above the ground under the obstacle, taken as ground at home's level."""
    AMSL = "amsl"
    """Metres above mean sea level; needs home's AMSL altitude to compare with a leg."""


class Restriction(Enum):
    """A UAS geozone's restriction (ED-269; ED-318 spells the second REQ_AUTHORIZATION)."""

    PROHIBITED = "PROHIBITED"
    REQ_AUTHORISATION = "REQ_AUTHORISATION"
    CONDITIONAL = "CONDITIONAL"
    NO_RESTRICTION = "NO_RESTRICTION"


DEFAULT_BLOCK = frozenset({Restriction.PROHIBITED})
BLOCK_CLASSES = ("PROHIBITED", "REQ_AUTHORISATION", "CONDITIONAL", "NO_RESTRICTION", "all")
"""The names ``--block-class`` and the daemon's ``block_class`` take (``all``: every class)."""


def block_classes(names: Iterable[str]) -> frozenset[Restriction]:
    """The restriction classes named (any case; REQ_AUTHORIZATION, the ED-318 spelling, too);
    none named: ``DEFAULT_BLOCK``.

    Raises:
        ValueError: a name that is no class, with the accepted names.
    """
    chosen: set[Restriction] = set()
    for name in names:
        if name.lower() == "all":
            return frozenset(Restriction)
        value = name.upper().replace("AUTHORIZATION", "AUTHORISATION")
        if value not in BLOCK_CLASSES:
            raise ValueError(f"expected one of {', '.join(BLOCK_CLASSES)}, got {name!r}")
        chosen.add(Restriction(value))
    return frozenset(chosen) or DEFAULT_BLOCK


@dataclass(frozen=True, slots=True)
class PointShape:
    """A point obstacle (a mast, a tree) at a WGS84 position, degrees."""

    lat_deg: float
    lon_deg: float


@dataclass(frozen=True, slots=True)
class PolygonShape:
    """A footprint polygon; ``vertices`` are (lat_deg, lon_deg) pairs, at least three."""

    vertices: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class CircleShape:
    """A circular footprint: centre in degrees, radius in metres."""

    lat_deg: float
    lon_deg: float
    radius_m: float


@dataclass(frozen=True, slots=True)
class LineShape:
    """A line obstacle (a wire, a cable car); ``vertices`` are (lat_deg, lon_deg), at least two."""

    vertices: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class LocalPointShape:
    """A point obstacle in local metres (x east, y north of home)."""

    x_m: float
    y_m: float


@dataclass(frozen=True, slots=True)
class LocalBoxShape:
    """An axis-aligned footprint in local metres."""

    xmin_m: float
    ymin_m: float
    xmax_m: float
    ymax_m: float


Shape = PointShape | PolygonShape | CircleShape | LineShape | LocalPointShape | LocalBoxShape


def _finite(value: float, what: str, obstacle_id: str) -> None:
    if not math.isfinite(value):
        raise ObstacleFileError(f"{what} is {value!r}; give a finite number", item=obstacle_id)


def _check_vertices(vertices: tuple[tuple[float, float], ...], obstacle_id: str, what: str) -> None:
    for lat, lon in vertices:
        _finite(lat, f"{what} latitude", obstacle_id)
        _finite(lon, f"{what} longitude", obstacle_id)
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise ObstacleFileError(
                f"vertex ({lat}, {lon}) is outside the valid latitude/longitude range",
                item=obstacle_id,
                field=what,
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class ObstacleSpec:
    """One known obstacle.

    Args:
        id: a name unique in its set, used in reports and warnings.
        shape: where it is.
        half_size_m: half-size of a point's square, or the growth of a footprint's box;
            None means the set's ``safe_margin_m``.
        height_m: top of the obstacle, metres, from ``height_ref``; None means infinitely
            tall. A leg flown above it (and its vertical accuracy) is not blocked.
        source: where it was read from (a file name, ``"fence"``), for messages.
        height_ref: what ``height_m`` is measured from (default: home, as in the YAML).
        accuracy_m: the publisher's horizontal accuracy, metres; the safe zone grows by it.
        vertical_accuracy_m: the publisher's vertical accuracy, metres; the top rises by it.
        lower_m, lower_ref: a geozone's lower limit, for reports; the rewriter treats every
            zone as reaching down to the ground (passing under a zone is never planned).
        restriction: a geozone's class; None for a physical obstacle (always blocks).
        schedule: when it applies (geozones); permanent by default.
        flags: notes from ``FLAGS`` (unverified, height unknown...).
        kind: what it is, as the source says (``TOWER``, ``building``, ``PROHIBITED``).
        name: its name in the source, if any.
    """

    id: str
    shape: Shape
    half_size_m: float | None = None
    height_m: float | None = None
    source: str | None = None
    height_ref: HeightRef = HeightRef.HOME
    accuracy_m: float = 0.0
    vertical_accuracy_m: float = 0.0
    lower_m: float | None = None
    lower_ref: HeightRef | None = None
    restriction: Restriction | None = None
    schedule: Schedule = field(default_factory=Schedule)
    flags: frozenset[str] = frozenset()
    kind: str | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if not self.id:
            raise ObstacleFileError("an obstacle needs a non-empty id")
        if self.half_size_m is not None:
            _finite(self.half_size_m, "half_size_m", self.id)
            if self.half_size_m < 0:
                raise ObstacleFileError("half_size_m must not be negative", item=self.id, field="half_size_m")
        if self.height_m is not None:
            _finite(self.height_m, "height_m", self.id)
        for what, value in (
            ("accuracy_m", self.accuracy_m),
            ("vertical_accuracy_m", self.vertical_accuracy_m),
        ):
            _finite(value, what, self.id)
            if value < 0:
                raise ObstacleFileError(f"{what} must not be negative", item=self.id, field=what)
        unknown = self.flags - FLAGS.keys()
        if unknown:
            raise ObstacleFileError(
                f"unknown flag(s) {', '.join(sorted(unknown))}", item=self.id, field="flags"
            )
        shape = self.shape
        if isinstance(shape, PointShape | CircleShape):
            _finite(shape.lat_deg, "lat", self.id)
            _finite(shape.lon_deg, "lon", self.id)
            if not -90.0 <= shape.lat_deg <= 90.0:
                raise ObstacleFileError(f"lat {shape.lat_deg} is outside -90..90", item=self.id, field="lat")
            if not -180.0 <= shape.lon_deg <= 180.0:
                raise ObstacleFileError(
                    f"lon {shape.lon_deg} is outside -180..180", item=self.id, field="lon"
                )
        if isinstance(shape, CircleShape) and not (math.isfinite(shape.radius_m) and shape.radius_m > 0):
            raise ObstacleFileError("radius_m must be a positive number", item=self.id, field="radius_m")
        if isinstance(shape, LineShape):
            if len(shape.vertices) < 2:
                raise ObstacleFileError(
                    f"a line needs at least 2 vertices, got {len(shape.vertices)}", item=self.id, field="line"
                )
            _check_vertices(shape.vertices, self.id, "line")
        if isinstance(shape, PolygonShape):
            if len(shape.vertices) < 3:
                raise ObstacleFileError(
                    f"a polygon needs at least 3 vertices, got {len(shape.vertices)}",
                    item=self.id,
                    field="polygon",
                )
            _check_vertices(shape.vertices, self.id, "polygon")
        if isinstance(shape, LocalPointShape):
            _finite(shape.x_m, "x", self.id)
            _finite(shape.y_m, "y", self.id)
        if isinstance(shape, LocalBoxShape):
            for value in (shape.xmin_m, shape.ymin_m, shape.xmax_m, shape.ymax_m):
                _finite(value, "box corner", self.id)
            if shape.xmin_m > shape.xmax_m or shape.ymin_m > shape.ymax_m:
                raise ObstacleFileError("box min corner is above its max corner", item=self.id, field="box")


@dataclass(frozen=True, slots=True, kw_only=True)
class ObstacleSet:
    """The obstacles of one or more files, with the default safe margin.

    Args:
        obstacles: the obstacles; ids are unique.
        safe_margin_m: the paper's p, the default half-size of a point's safe square and the
            growth of footprints, metres.
        attributions: what the data's licences require the report to say (OpenStreetMap's
            ODbL notice...), once each.
        empty_sources: the sources (file names) that held no obstacle at all. An empty obstacle
            file is more often a failed copy or the wrong file than a site without obstacles,
            so the commands warn about each one rather than report the route clear in silence.
    """

    obstacles: tuple[ObstacleSpec, ...] = ()
    safe_margin_m: float = 1.0
    attributions: tuple[str, ...] = ()
    empty_sources: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.safe_margin_m) and self.safe_margin_m >= 0):
            raise ObstacleFileError(f"safe_margin_m must be a number >= 0, got {self.safe_margin_m!r}")
        seen: set[str] = set()
        for spec in self.obstacles:
            if spec.id in seen:
                raise ObstacleFileError(
                    "duplicate obstacle id; every id must be unique", item=spec.id, field="id"
                )
            seen.add(spec.id)

    def half_size_of(self, spec: ObstacleSpec) -> float:
        """The half-size (or growth) that applies to ``spec``, metres."""
        return self.safe_margin_m if spec.half_size_m is None else spec.half_size_m

    def merged_with(self, other: ObstacleSet) -> ObstacleSet:
        """Both sets' obstacles (ids must stay unique); this set's margin applies to its own."""
        mine = tuple(
            spec if spec.half_size_m is not None else _with_half_size(spec, self.safe_margin_m)
            for spec in self.obstacles
        )
        theirs = tuple(
            spec if spec.half_size_m is not None else _with_half_size(spec, other.safe_margin_m)
            for spec in other.obstacles
        )
        credits = self.attributions + tuple(a for a in other.attributions if a not in self.attributions)
        return ObstacleSet(
            obstacles=mine + theirs,
            safe_margin_m=self.safe_margin_m,
            attributions=credits,
            empty_sources=self.empty_sources + other.empty_sources,
        )


def _with_half_size(spec: ObstacleSpec, half_size_m: float) -> ObstacleSpec:
    return replace(spec, half_size_m=half_size_m)
