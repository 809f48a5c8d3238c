"""GeoJSON export of a mission, its obstacles and safe zones, and the rewritten route.

Layer: adapters (formats). Pure: builds text from already-geodetic inputs; it never projects
(projection lives in ``geo``), so callers pass safe boxes and other local-frame shapes as WGS84
(lat, lon) outlines. Imports the standard library and ``mission`` only.

Output is an RFC 7946 FeatureCollection: positions are [lon, lat] (altitude is a property, since
its reference differs per item), polygon rings are closed and counter-clockwise. Every feature
has a ``role`` property so a map tool can style it:

=================  ==========  ==========================================================
role               geometry    properties
=================  ==========  ==========================================================
home               Point       seq 0, command, alt_m
mission-item       Point       seq, command, name, frame, alt_m (items with a position)
mission-route      LineString  the destinations in order (jumps are not unrolled)
rewritten-item     Point       as mission-item, for the rewritten mission
rewritten-route    LineString  the rewritten route
obstacle           Polygon     id, source, height_m (polygon footprints)
obstacle           Point       id, radius_m for circles, half_size_m for points
obstacle           LineString  id (line obstacles: wires, cables); every obstacle feature may
                               also carry height_ref, accuracy_m, vertical_accuracy_m,
                               restriction, flags and kind (docs/obstacles.md)
safe-zone          Polygon     id (the grown box each obstacle became, given by the caller)
fence-inclusion    Polygon     id, group, seqs (a geofence zone the vehicle must stay in)
fence-inclusion    Point       id, group, seqs, radius_m for circles (centre; home for 5005)
fence-exclusion    as above    id, seqs (a zone it must stay out of)

obstacle-circle    Polygon     id, radius_m: a circle obstacle's outline (64 vertices), beside
fence-inclusion-circle, fence-exclusion-circle  its centre Point above (GeoJSON has no circle)
=================  ==========  ==========================================================

Every feature also carries simplestyle properties (``stroke``, ``stroke-width``, ``fill``,
``fill-opacity``, ``marker-color``, ``marker-symbol``, ``title``; mapbox simplestyle-spec 1.1.0),
so geojson.io, GitHub and QGIS with its plugin draw the roles apart without a style file.

Items at latitude/longitude 0, 0 ("where the vehicle is") are left out of the points and the
route. Obstacles given in local metres are not drawn unless the caller passes their outline.
A circle's outline is computed on the sphere (radius 6,371,008.8 m): within 0.6 % of its radius,
for drawing only; the rewriter plans with the circle itself (``geo``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from ..mission.fence import FenceZone
from ..mission.model import Mission, MissionItem, Position
from ..mission.obstacles import CircleShape, HeightRef, LineShape, ObstacleSet, PointShape, PolygonShape

__all__ = [
    "LatLon",
    "circle_outline",
    "dump_geojson",
    "fence_features",
    "line_feature",
    "mission_features",
    "obstacle_features",
    "point_feature",
    "polygon_feature",
]

LatLon = tuple[float, float]
Feature = dict[str, Any]


def _position(lat: float, lon: float) -> list[float]:
    return [lon, lat]


def _feature(geometry: Mapping[str, Any], properties: Mapping[str, Any]) -> Feature:
    return {"type": "Feature", "geometry": dict(geometry), "properties": dict(properties)}


def polygon_feature(vertices: Sequence[LatLon], properties: Mapping[str, Any]) -> Feature:
    """A Polygon from (lat, lon) vertices; the ring is closed and made counter-clockwise."""
    ring = [_position(lat, lon) for lat, lon in vertices]
    if ring and ring[0] != ring[-1]:
        ring.append(ring[0])
    area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:], strict=False))
    if area2 < 0:
        ring.reverse()
    return _feature({"type": "Polygon", "coordinates": [ring]}, properties)


def line_feature(points: Sequence[LatLon], properties: Mapping[str, Any]) -> Feature:
    """A LineString through (lat, lon) points."""
    return _feature(
        {"type": "LineString", "coordinates": [_position(lat, lon) for lat, lon in points]}, properties
    )


def point_feature(lat: float, lon: float, properties: Mapping[str, Any]) -> Feature:
    """A Point at (lat, lon)."""
    return _feature({"type": "Point", "coordinates": _position(lat, lon)}, properties)


def _located(item: MissionItem) -> LatLon | None:
    position = item.position
    if position is None or (position.lat_deg == 0.0 and position.lon_deg == 0.0):
        return None
    return position.lat_deg, position.lon_deg


def mission_features(mission: Mission, *, prefix: str = "mission") -> list[Feature]:
    """Points for home and every positioned item, and the route through the destinations.

    Args:
        mission: the mission.
        prefix: ``"mission"`` or ``"rewritten"``: the role prefix of the features.
    """
    features: list[Feature] = []
    route: list[LatLon] = []
    home = mission.home_position
    if home is not None and prefix == "mission":
        features.append(
            point_feature(home.lat_deg, home.lon_deg, {"role": "home", "seq": 0, "alt_m": home.alt_m})
        )
    if home is not None:
        route.append((home.lat_deg, home.lon_deg))
    for index, item in enumerate(mission.items):
        where = _located(item)
        if where is None:
            continue
        features.append(
            point_feature(
                *where,
                {
                    "role": f"{prefix}-item",
                    "seq": Mission.seq_of(index),
                    "command": item.command,
                    "name": item.name,
                    "frame": item.frame,
                    "alt_m": item.z,
                },
            )
        )
        if item.is_destination:
            route.append(where)
    if len(route) >= 2:
        features.append(line_feature(route, {"role": f"{prefix}-route", "points": len(route)}))
    return features


_EARTH_RADIUS_M = 6_371_008.8
_CIRCLE_VERTICES = 64


def circle_outline(lat_deg: float, lon_deg: float, radius_m: float) -> list[LatLon]:
    """(lat, lon) vertices of a circle on the sphere, counter-clockwise (for drawing only)."""
    lat1, lon1 = math.radians(lat_deg), math.radians(lon_deg)
    angle = radius_m / _EARTH_RADIUS_M
    vertices: list[LatLon] = []
    for k in range(_CIRCLE_VERTICES):
        bearing = -2 * math.pi * k / _CIRCLE_VERTICES  # counter-clockwise seen from above
        lat2 = math.asin(math.sin(lat1) * math.cos(angle) + math.cos(lat1) * math.sin(angle) * math.cos(bearing))
        lon2 = lon1 + math.atan2(
            math.sin(bearing) * math.sin(angle) * math.cos(lat1), math.cos(angle) - math.sin(lat1) * math.sin(lat2)
        )
        vertices.append((math.degrees(lat2), (math.degrees(lon2) + 540.0) % 360.0 - 180.0))
    return vertices


def _circle(lat: float, lon: float, radius_m: float, properties: Mapping[str, Any]) -> list[Feature]:
    """A circle as its centre Point (``radius_m``) and its outline Polygon (role ``...-circle``)."""
    centre = point_feature(lat, lon, {**properties, "radius_m": radius_m})
    outline = {**properties, "role": f"{properties['role']}-circle", "radius_m": radius_m}
    return [centre, polygon_feature(circle_outline(lat, lon, radius_m), outline)]


def obstacle_features(obstacles: ObstacleSet) -> list[Feature]:
    """The footprints of the obstacles given in WGS84 (local-metre ones are skipped)."""
    features: list[Feature] = []
    for spec in obstacles.obstacles:
        common: dict[str, Any] = {
            "role": "obstacle",
            "id": spec.id,
            "source": spec.source,
            "height_m": spec.height_m,
        }
        if spec.height_ref is not HeightRef.HOME:
            common["height_ref"] = spec.height_ref.value
        if spec.accuracy_m:
            common["accuracy_m"] = spec.accuracy_m
        if spec.vertical_accuracy_m:
            common["vertical_accuracy_m"] = spec.vertical_accuracy_m
        if spec.restriction is not None:
            common["restriction"] = spec.restriction.value
        if spec.flags:
            common["flags"] = sorted(spec.flags)
        if spec.kind:
            common["kind"] = spec.kind
        shape = spec.shape
        if isinstance(shape, PolygonShape):
            features.append(polygon_feature(shape.vertices, common))
        elif isinstance(shape, LineShape):
            features.append(line_feature(shape.vertices, common))
        elif isinstance(shape, CircleShape):
            features.extend(_circle(shape.lat_deg, shape.lon_deg, shape.radius_m, common))
        elif isinstance(shape, PointShape):
            features.append(
                point_feature(
                    shape.lat_deg, shape.lon_deg, {**common, "half_size_m": obstacles.half_size_of(spec)}
                )
            )
    return features


def fence_features(zones: Iterable[FenceZone], home: Position | None) -> list[Feature]:
    """The geofence's zones: polygons as Polygons, circles as a centre Point with ``radius_m``
    (GeoJSON has no circle); a home circle (5005) is centred on ``home`` and left out without one."""
    features: list[Feature] = []
    for zone in zones:
        properties = {
            "role": "fence-inclusion" if zone.inclusion else "fence-exclusion",
            "id": zone.id,
            "group": zone.group,
            "seqs": [zone.first_seq, zone.last_seq],
        }
        shape = zone.shape
        if isinstance(shape, PolygonShape):
            features.append(polygon_feature(shape.vertices, properties))
        elif not zone.around_home:
            features.extend(_circle(shape.lat_deg, shape.lon_deg, shape.radius_m, properties))
        elif home is not None:
            features.extend(_circle(home.lat_deg, home.lon_deg, shape.radius_m, properties))
    return features


def dump_geojson(
    *,
    mission: Mission | None = None,
    rewritten: Mission | None = None,
    obstacles: ObstacleSet | None = None,
    safe_zones: Iterable[tuple[str, Sequence[LatLon]]] = (),
    route: Sequence[LatLon] | None = None,
    features: Iterable[Feature] = (),
) -> str:
    """A GeoJSON FeatureCollection of whatever is given (see the module docstring for roles).

    Args:
        mission: the original mission.
        rewritten: the rewritten mission (its items and route, role prefix ``rewritten``).
        obstacles: obstacles; WGS84 footprints are drawn.
        safe_zones: (obstacle id, outline) pairs: each safe box as (lat, lon) corners, already
            projected back from the local frame by the caller.
        route: an explicit rewritten route as (lat, lon) points, drawn as ``rewritten-route``
            (instead of the one derived from ``rewritten``).
        features: further ready-made features, appended as they are.

    Returns:
        The JSON text, with a final newline.

    Raises:
        ValueError: a coordinate is not a finite number (GeoJSON has no NaN).
    """
    collected: list[Feature] = []
    if mission is not None:
        collected.extend(mission_features(mission))
    if rewritten is not None:
        derived = mission_features(rewritten, prefix="rewritten")
        if route is not None:
            derived = [f for f in derived if f["properties"]["role"] != "rewritten-route"]
        collected.extend(derived)
    if route is not None and len(route) >= 2:
        collected.append(line_feature(route, {"role": "rewritten-route", "points": len(route)}))
    if obstacles is not None:
        collected.extend(obstacle_features(obstacles))
    for obstacle_id, outline in safe_zones:
        collected.append(polygon_feature(outline, {"role": "safe-zone", "id": obstacle_id}))
    collected.extend(features)
    for feature in collected:
        _check_finite(feature["geometry"]["coordinates"])
        _style(feature)
    return json.dumps({"type": "FeatureCollection", "features": collected}, indent=1, allow_nan=False) + "\n"


# role -> simplestyle properties (red: obstacles; orange: the zones grown around them; green:
# the rewritten route; grey: the original; blue: the geofence, dashed red: what it excludes).
_STYLES: dict[str, dict[str, Any]] = {
    "home": {"marker-color": "#000000", "marker-symbol": "building"},
    "mission-item": {"marker-color": "#7f7f7f", "marker-size": "small"},
    "mission-route": {"stroke": "#7f7f7f", "stroke-width": 2, "stroke-opacity": 0.8},
    "rewritten-item": {"marker-color": "#2ca02c", "marker-size": "small"},
    "rewritten-route": {"stroke": "#2ca02c", "stroke-width": 3},
    "avoidance-point": {"marker-color": "#ff7f0e", "marker-symbol": "triangle"},
    "obstacle": {"stroke": "#d62728", "fill": "#d62728", "fill-opacity": 0.35, "marker-color": "#d62728"},
    "obstacle-circle": {"stroke": "#d62728", "fill": "#d62728", "fill-opacity": 0.35},
    "safe-zone": {"stroke": "#ff7f0e", "stroke-width": 1, "fill": "#ff7f0e", "fill-opacity": 0.15},
    "fence-inclusion": {"stroke": "#1f77b4", "stroke-width": 2, "fill-opacity": 0.0, "marker-color": "#1f77b4"},
    "fence-inclusion-circle": {"stroke": "#1f77b4", "stroke-width": 2, "fill-opacity": 0.0},
    "fence-exclusion": {"stroke": "#9467bd", "fill": "#9467bd", "fill-opacity": 0.25, "marker-color": "#9467bd"},
    "fence-exclusion-circle": {"stroke": "#9467bd", "fill": "#9467bd", "fill-opacity": 0.25},
}


def _style(feature: Feature) -> None:
    """Add the role's simplestyle properties and a ``title`` (never overriding one given)."""
    properties = feature["properties"]
    role = properties.get("role", "")
    for key, value in _STYLES.get(role, {}).items():
        properties.setdefault(key, value)
    label = properties.get("id") if properties.get("id") is not None else properties.get("seq")
    properties.setdefault("title", role if label is None else f"{role} {label}")


def _check_finite(coordinates: Any) -> None:
    if isinstance(coordinates, list):
        for value in coordinates:
            _check_finite(value)
    elif not math.isfinite(coordinates):
        raise ValueError(f"GeoJSON coordinate {coordinates!r} is not a finite number")
