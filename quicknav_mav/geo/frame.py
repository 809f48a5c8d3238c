"""WGS84 <-> local metres around one origin, through one pyproj Transformer pair.

Layer: core (geo). The only module that imports pyproj; imports nothing else from the package
but ``errors``. No I/O.

**Projection: azimuthal equidistant (``+proj=aeqd``) on the WGS84 ellipsoid, centred on the
origin.** x is metres east, y metres north. We chose it over a tangent-plane ENU because

* distances and bearings *from the origin* are exact (PROJ computes them with GeographicLib's
  geodesics), so the frame has no "dip below the plane" error that grows like d^3/R^2, and
  ``hypot(x, y)`` is the geodesic distance from home;
* it is 2-D, like the planner: ENU would add an up axis we would only have to drop, and its
  horizontal coordinates shrink with distance (R sin(d/R) instead of d).

**Where it is faithful.** Away from the origin the scale across the radial direction grows like
``1 + d^2 / (6 R^2)``: 4e-7 at 10 km, 1.0e-5 at 50 km, 4.1e-5 at 100 km (4 cm per km), 0.2 at
7,000 km. We therefore accept positions up to ``MAX_RADIUS_M`` = 100 km from the origin: there
a 20 m safe zone is off by less than 1 mm and a straight 10 km leg bends from its geodesic by
less than 2 cm (measured in ``tests/geo/test_frame.py``). Beyond it :meth:`LocalFrame.check`
raises :class:`~quicknav_mav.errors.ProjectionError` naming the position and the distance: a
mission that spans a continent is refused, never silently distorted.

lon/lat order (what pyproj wants with ``always_xy=True``) stays inside this module; every API here
takes and returns latitude first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from types import ModuleType
from typing import TYPE_CHECKING

from ..errors import ProjectionError

if TYPE_CHECKING:
    from pyproj import Transformer

__all__ = ["MAX_RADIUS_M", "LocalFrame", "geodesic_distance_m"]

MAX_RADIUS_M = 100_000.0
"""How far from the origin (metres, geodesic) a position may lie and still be projected."""



@lru_cache(maxsize=1)
def _pyproj() -> ModuleType:
    """pyproj, imported on first use: it is the largest import of the package (70-110 ms), and a
    command that projects nothing (``--help``, ``download``) need not pay for it."""
    import pyproj
    import pyproj.exceptions

    return pyproj


def _proj_error() -> type[Exception]:
    error: type[Exception] = _pyproj().exceptions.ProjError
    return error


@lru_cache(maxsize=1)
def _geod() -> object:
    return _pyproj().Geod(ellps="WGS84")


def _check_lat_lon(lat_deg: float, lon_deg: float, what: str) -> None:
    # pyproj lets NaN through silently (it returns NaN), so check before calling it.
    if not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
        raise ProjectionError(f"{what}: latitude/longitude ({lat_deg}, {lon_deg}) is not a finite number")
    if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
        raise ProjectionError(f"{what}: latitude/longitude ({lat_deg}, {lon_deg}) is out of range")


def _wrap_lon(lon_deg: float) -> float:
    # The inverse projection may return 180.000000000009 next to the antimeridian.
    if lon_deg > 180.0:
        return lon_deg - 360.0
    if lon_deg < -180.0:
        return lon_deg + 360.0
    return lon_deg


def geodesic_distance_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Geodesic distance on the WGS84 ellipsoid between two positions, metres.

    Raises:
        ProjectionError: a coordinate is not finite or out of range.
    """
    _check_lat_lon(lat1_deg, lon1_deg, "first position")
    _check_lat_lon(lat2_deg, lon2_deg, "second position")
    try:
        _, _, distance = _geod().inv(lon1_deg, lat1_deg, lon2_deg, lat2_deg)  # type: ignore[attr-defined]
    except _proj_error() as exc:  # pragma: no cover - Geod.inv does not fail on valid input
        raise ProjectionError(f"cannot measure the distance: {exc}") from exc
    return float(distance)


@lru_cache(maxsize=32)
def _transformers(lat_deg: float, lon_deg: float) -> tuple[Transformer, Transformer]:
    # Building a pair costs tens of milliseconds, and one rewrite (planning for the flown path
    # re-plans several times) builds frames on the same origin over and over. pyproj keeps a
    # Transformer's PROJ object per thread, so a shared pair is safe.
    #
    # The pipelines are the ones ``Transformer.from_crs(EPSG:4326, aeqd, always_xy=True)``
    # builds (its ``definition``), written out: from_crs looks both CRSs up in PROJ's proj.db,
    # which keeps about 2 MB resident in the daemon for the rest of its life, and it prints the
    # origin with a fixed number of decimals, where ``repr`` keeps every digit of the float
    # given. On a degE7 origin (every mission's) the two are the same frame
    # (``tests/geo/test_frame_pipeline.py``); on others the lookup moved the origin, this does not.
    pyproj = _pyproj()
    aeqd = f"+proj=aeqd +lat_0={lat_deg!r} +lon_0={lon_deg!r} +x_0=0 +y_0=0 +ellps=WGS84"
    return (
        pyproj.Transformer.from_pipeline(
            f"+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad +step {aeqd}"
        ),
        pyproj.Transformer.from_pipeline(
            f"+proj=pipeline +step +inv {aeqd} +step +proj=unitconvert +xy_in=rad +xy_out=deg"
        ),
    )


@dataclass(frozen=True, slots=True)
class LocalFrame:
    """A local metric frame (x east, y north, metres) centred on an origin.

    Args:
        origin_lat_deg: latitude of the origin (home, or the first positioned item), degrees.
        origin_lon_deg: longitude of the origin, degrees.
        origin_name: how messages call the origin (``"home"``, ``"item 1"``).
        max_radius_m: the largest distance from the origin accepted by :meth:`check`.

    Raises:
        ProjectionError: the origin is not a valid position, or PROJ cannot build the frame.
    """

    origin_lat_deg: float
    origin_lon_deg: float
    origin_name: str = "the origin"
    max_radius_m: float = MAX_RADIUS_M
    _forward: Transformer = field(init=False, repr=False, compare=False)
    _inverse: Transformer = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check_lat_lon(self.origin_lat_deg, self.origin_lon_deg, f"frame origin ({self.origin_name})")
        try:
            forward, inverse = _transformers(self.origin_lat_deg, self.origin_lon_deg)
        except _proj_error() as exc:  # pragma: no cover - valid lat/lon always builds
            raise ProjectionError(f"cannot build a local frame at {self.origin_name}: {exc}") from exc
        # A frozen dataclass: the transformers are derived state, set once here.
        object.__setattr__(self, "_forward", forward)
        object.__setattr__(self, "_inverse", inverse)

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """Project a WGS84 position to (x east, y north) metres.

        Raises:
            ProjectionError: the position is not finite, out of range, or PROJ rejects it.
        """
        _check_lat_lon(lat_deg, lon_deg, "position")
        try:
            x, y = self._forward.transform(lon_deg, lat_deg, errcheck=True)
        except _proj_error() as exc:
            raise ProjectionError(f"cannot project ({lat_deg}, {lon_deg}): {exc}") from exc
        return float(x), float(y)

    def to_geodetic(self, x_m: float, y_m: float) -> tuple[float, float]:
        """The WGS84 (latitude, longitude) in degrees of a local point.

        Raises:
            ProjectionError: the point is not finite, or farther than ``max_radius_m`` from the
                origin (the inverse is not faithful there), or PROJ rejects it.
        """
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            raise ProjectionError(f"local point ({x_m}, {y_m}) is not finite")
        if math.hypot(x_m, y_m) > self.max_radius_m:
            raise ProjectionError(
                f"local point ({x_m:.1f}, {y_m:.1f}) m lies {math.hypot(x_m, y_m) / 1000:.1f} km from "
                f"{self.origin_name}, beyond the {self.max_radius_m / 1000:.0f} km the frame is faithful in"
            )
        try:
            lon, lat = self._inverse.transform(x_m, y_m, errcheck=True)
        except _proj_error() as exc:  # pragma: no cover - every point inside the radius inverts
            raise ProjectionError(f"cannot unproject ({x_m}, {y_m}): {exc}") from exc
        return float(lat), _wrap_lon(float(lon))

    def to_local_many(self, positions: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
        """:meth:`to_local` for many (lat, lon) pairs at once (one PROJ call)."""
        if not positions:
            return []
        for lat, lon in positions:
            _check_lat_lon(lat, lon, "position")
        lats = [lat for lat, _ in positions]
        lons = [lon for _, lon in positions]
        try:
            xs, ys = self._forward.transform(lons, lats, errcheck=True)
        except _proj_error() as exc:
            raise ProjectionError(f"cannot project {len(positions)} positions: {exc}") from exc
        return [(float(x), float(y)) for x, y in zip(xs, ys, strict=True)]

    def to_geodetic_many(self, points: Sequence[tuple[float, float]]) -> list[tuple[float, float]]:
        """:meth:`to_geodetic` for many (x, y) points at once (one PROJ call)."""
        if not points:
            return []
        for x, y in points:
            if not (math.isfinite(x) and math.isfinite(y)) or math.hypot(x, y) > self.max_radius_m:
                return [self.to_geodetic(x, y) for x, y in points]  # raises the precise error
        try:
            lons, lats = self._inverse.transform(
                [x for x, _ in points], [y for _, y in points], errcheck=True
            )
        except _proj_error() as exc:  # pragma: no cover - every point inside the radius inverts
            raise ProjectionError(f"cannot unproject {len(points)} points: {exc}") from exc
        return [(float(lat), _wrap_lon(float(lon))) for lat, lon in zip(lats, lons, strict=True)]

    def distance_from_origin_m(self, lat_deg: float, lon_deg: float) -> float:
        """Geodesic distance of a position from the origin, metres."""
        return geodesic_distance_m(self.origin_lat_deg, self.origin_lon_deg, lat_deg, lon_deg)

    def check(self, lat_deg: float, lon_deg: float, what: str) -> None:
        """Refuse a position the frame cannot represent faithfully.

        Args:
            what: how the message names the position (``"item 4 (NAV_WAYPOINT)"``).

        Raises:
            ProjectionError: the position is invalid or farther than ``max_radius_m`` from the
                origin; the message names it, its distance and what to do.
        """
        _check_lat_lon(lat_deg, lon_deg, what)
        distance = self.distance_from_origin_m(lat_deg, lon_deg)
        if distance > self.max_radius_m:
            raise ProjectionError(
                f"{what} at ({lat_deg:.7f}, {lon_deg:.7f}) lies {_km(distance)} from {self.origin_name}; "
                f"one local frame is faithful only within {self.max_radius_m / 1000:.0f} km of its origin, "
                "so the mission cannot be checked against obstacles as one piece; split it into "
                f"missions that each stay within {self.max_radius_m / 1000:.0f} km of their home"
            )


def _km(distance_m: float) -> str:
    return f"{distance_m / 1000:,.1f} km"
