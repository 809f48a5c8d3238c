"""Known obstacles as the operator describes them: WGS84 shapes with a safe margin.

Layer: core (mission). Standard library and ``errors`` only. These are descriptions, not
geometry: ``rewrite`` projects them into the local frame and turns each into an axis-aligned
safe box (``geo``), because only there is the frame known.

How each shape becomes a safe box (the paper's square safe zone of half-size p):

* ``PointShape``: a square of half-size ``half_size_m`` (default: the set's ``safe_margin_m``)
  centred on the point.
* ``PolygonShape`` and ``CircleShape``: the bounding box of the footprint in the local frame,
  grown on every side by ``half_size_m`` (default ``safe_margin_m``).
* ``LocalPointShape``/``LocalBoxShape``: the same, in local metres (x east, y north) of the
  mission's frame, centred on home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ObstacleFileError

__all__ = [
    "CircleShape",
    "LocalBoxShape",
    "LocalPointShape",
    "ObstacleSet",
    "ObstacleSpec",
    "PointShape",
    "PolygonShape",
    "Shape",
]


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


Shape = PointShape | PolygonShape | CircleShape | LocalPointShape | LocalBoxShape


def _finite(value: float, what: str, obstacle_id: str) -> None:
    if not math.isfinite(value):
        raise ObstacleFileError(f"{what} is {value!r}; give a finite number", item=obstacle_id)


@dataclass(frozen=True, slots=True, kw_only=True)
class ObstacleSpec:
    """One known obstacle.

    Args:
        id: a name unique in its set, used in reports and warnings.
        shape: where it is.
        half_size_m: half-size of a point's square, or the growth of a footprint's box;
            None means the set's ``safe_margin_m``.
        height_m: top of the obstacle above home, metres; None means infinitely tall. A leg
            flown above it is not blocked.
        source: where it was read from (a file name, ``"fence"``), for messages.
    """

    id: str
    shape: Shape
    half_size_m: float | None = None
    height_m: float | None = None
    source: str | None = None

    def __post_init__(self) -> None:
        if not self.id:
            raise ObstacleFileError("an obstacle needs a non-empty id")
        if self.half_size_m is not None:
            _finite(self.half_size_m, "half_size_m", self.id)
            if self.half_size_m < 0:
                raise ObstacleFileError("half_size_m must not be negative", item=self.id, field="half_size_m")
        if self.height_m is not None:
            _finite(self.height_m, "height_m", self.id)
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
        if isinstance(shape, PolygonShape):
            if len(shape.vertices) < 3:
                raise ObstacleFileError(
                    f"a polygon needs at least 3 vertices, got {len(shape.vertices)}",
                    item=self.id,
                    field="polygon",
                )
            for lat, lon in shape.vertices:
                _finite(lat, "polygon latitude", self.id)
                _finite(lon, "polygon longitude", self.id)
                if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
                    raise ObstacleFileError(
                        f"vertex ({lat}, {lon}) is outside the valid latitude/longitude range",
                        item=self.id,
                        field="polygon",
                    )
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
    """

    obstacles: tuple[ObstacleSpec, ...] = ()
    safe_margin_m: float = 1.0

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
        return ObstacleSet(obstacles=mine + theirs, safe_margin_m=self.safe_margin_m)


def _with_half_size(spec: ObstacleSpec, half_size_m: float) -> ObstacleSpec:
    return ObstacleSpec(
        id=spec.id, shape=spec.shape, half_size_m=half_size_m, height_m=spec.height_m, source=spec.source
    )
