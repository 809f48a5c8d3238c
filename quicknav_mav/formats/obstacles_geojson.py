"""GeoJSON (RFC 7946) obstacles: points, lines, polygons and their multi- forms.

Layer: adapters (formats). Pure; standard library, ``errors``, ``mission`` and the shared
reader pieces only.

A FeatureCollection, a single Feature or a bare geometry. Positions are ``[lon, lat(, alt)]``
(RFC 7946 §3.1.1). Each Point, LineString and Polygon (its outer ring: holes lie inside the box
anyway) becomes one obstacle; a Multi* geometry or GeometryCollection one per part (``id#2``).
Properties (``missions/obstacles-schema.yaml`` documents them; others are kept out of the way,
except that an unknown one ending in ``_m`` is refused as a likely typo):

* ``height_m`` (the top; without it the obstacle blocks at every altitude, flag
  ``height-unknown``) and ``height_ref``: ``home`` (default), ``agl`` or ``amsl``;
* ``half_size_m`` (a point's square, a footprint's growth), ``radius_m`` (a Point is then a
  circle), ``accuracy_m`` and ``vertical_accuracy_m``;
* ``restriction``: a geozone class (``PROHIBITED``...), which ``--block-class`` filters;
* the id is the feature's ``id``, else ``properties.id``, else ``properties.name``;
* ``role`` ending in ``-circle``: the outline polygon ``obstacles export`` and ``--geojson`` draw
  beside a circle's centre Point; it is skipped (the Point, with ``radius_m``, is the circle).

With a route to filter by, a file none of whose features is near it but whose swapped
coordinates would be is refused: it was written ``[lat, lon]``.
"""

from __future__ import annotations

import difflib
from typing import Any

from ..mission.nearby import Area, spec_bounds
from ..mission.obstacles import (
    CircleShape,
    HeightRef,
    LineShape,
    ObstacleSpec,
    PointShape,
    PolygonShape,
    Restriction,
    Shape,
)
from .obstacle_geometry import At, load_json, lonlat_ring, spec_or_error, unique_id
from .obstacle_scan import Near, ScanResult

__all__ = ["PROPERTIES", "geojson_features", "scan_geojson"]

PROPERTIES = (
    "height_m",
    "height_ref",
    "half_size_m",
    "radius_m",
    "accuracy_m",
    "vertical_accuracy_m",
    "restriction",
)
_GEOMETRIES = (
    "Point",
    "MultiPoint",
    "LineString",
    "MultiLineString",
    "Polygon",
    "MultiPolygon",
    "GeometryCollection",
)


def geojson_features(document: Any, at: At) -> list[tuple[Any, dict[str, Any], Any, At]]:
    """(geometry, properties, feature id, location) for every feature of a GeoJSON document."""
    if not isinstance(document, dict) or "type" not in document:
        raise at.error("not a GeoJSON object (no 'type')", "type")
    kind = document["type"]
    if kind == "FeatureCollection":
        features = document.get("features")
        if not isinstance(features, list):
            raise at.error("'features' must be a list", "features")
        found = []
        for index, feature in enumerate(features):
            where = at.sub(f"features[{index}]")
            if not isinstance(feature, dict) or feature.get("type") != "Feature":
                raise where.error('each feature must be an object with "type": "Feature"', "type")
            found.append(_feature(feature, where))
        return found
    if kind == "Feature":
        return [_feature(document, at.sub("feature"))]
    if kind in _GEOMETRIES:
        return [(document, {}, None, at.sub("geometry"))]
    raise at.error(f"unknown GeoJSON type {kind!r}", "type")


def _feature(feature: dict[str, Any], at: At) -> tuple[Any, dict[str, Any], Any, At]:
    properties = feature.get("properties") or {}
    if not isinstance(properties, dict):
        raise at.error("'properties' must be an object or null", "properties")
    return feature.get("geometry"), properties, feature.get("id"), at


def _parts(geometry: Any, at: At) -> list[tuple[Shape, float | None]]:
    """Each simple part's shape and highest z."""
    if not isinstance(geometry, dict):
        raise at.error(f"expected a geometry object, got {geometry!r:.40}", "geometry")
    kind = geometry.get("type")
    coords = geometry.get("coordinates")
    if kind == "Point":
        (vertex,), z = lonlat_ring([coords], at, "geometry.coordinates")
        return [(PointShape(*vertex), z)]
    if kind == "LineString":
        vertices, z = lonlat_ring(coords, at, "geometry.coordinates", minimum=2)
        return [(LineShape(vertices), z)]
    if kind == "Polygon":
        if not isinstance(coords, list) or not coords:
            raise at.error("a Polygon needs a list of rings", "geometry.coordinates")
        vertices, z = lonlat_ring(coords[0], at, "geometry.coordinates[0]", minimum=3)
        return [(PolygonShape(vertices), z)]
    if kind in ("MultiPoint", "MultiLineString", "MultiPolygon"):
        if not isinstance(coords, list):
            raise at.error(f"a {kind} needs a list", "geometry.coordinates")
        simple = kind[5:]
        return [
            part
            for index, member in enumerate(coords)
            for part in _parts({"type": simple, "coordinates": member}, at.sub(f"part[{index}]"))
        ]
    if kind == "GeometryCollection":
        members = geometry.get("geometries")
        if not isinstance(members, list):
            raise at.error("a GeometryCollection needs 'geometries'", "geometry.geometries")
        return [
            part for i, member in enumerate(members) for part in _parts(member, at.sub(f"geometries[{i}]"))
        ]
    raise at.error(f"unknown geometry type {kind!r}; use one of {', '.join(_GEOMETRIES)}", "geometry.type")


def _properties(properties: dict[str, Any], at: At) -> dict[str, Any]:
    for key in properties:
        if isinstance(key, str) and key.endswith("_m") and key not in PROPERTIES:
            close = difflib.get_close_matches(key, PROPERTIES, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(PROPERTIES)}"
            raise at.error(f"unknown property {key!r}{hint}", f"properties.{key}")
    fields: dict[str, Any] = {}
    for key in ("height_m", "half_size_m", "radius_m", "accuracy_m", "vertical_accuracy_m"):
        if properties.get(key) is not None:
            fields[key] = at.number(properties[key], f"properties.{key}")
    ref = properties.get("height_ref", "home")
    try:
        fields["height_ref"] = HeightRef(str(ref).lower())
    except ValueError:
        raise at.error(f"height_ref {ref!r} must be home, agl or amsl", "properties.height_ref") from None
    restriction = properties.get("restriction")
    if restriction is not None:
        try:
            fields["restriction"] = Restriction(
                str(restriction).upper().replace("AUTHORIZATION", "AUTHORISATION")
            )
        except ValueError:
            names = ", ".join(r.value for r in Restriction)
            raise at.error(
                f"restriction {restriction!r} must be one of {names}", "properties.restriction"
            ) from None
    return fields


def scan_geojson(data: bytes, *, path: str | None = None, near: Near | None = None) -> ScanResult:
    """Read a GeoJSON obstacle file, keeping the obstacles ``near`` the route.

    Raises:
        ObstacleFileError: invalid JSON (names the line), a bad feature or position (names the
            feature and field), or coordinates that look swapped (see the module docstring).
    """
    at = At(path)
    result = ScanResult(format="GeoJSON")
    seen: dict[str, int] = {}
    swapped_near = 0
    for geometry, properties, feature_id, where in geojson_features(load_json(data, at), at):
        result.read += 1
        if geometry is None:
            result.drop("no geometry")
            continue
        if isinstance(properties.get("role"), str) and properties["role"].endswith("-circle"):
            # The outline this product draws beside a circle's centre Point (``formats.geojson``),
            # for tools that cannot draw circles: the Point is the obstacle, read once.
            result.drop("a circle's drawn outline (its centre Point is read)")
            continue
        fields = _properties(properties, where)
        radius = fields.pop("radius_m", None)
        name = properties.get("name")
        base = next(
            (
                str(v)
                for v in (feature_id, properties.get("id"), name)
                if isinstance(v, str | int) and not isinstance(v, bool)
            ),
            f"feature-{result.read}",
        )
        parts = _parts(geometry, where)
        for index, (shape, _) in enumerate(parts):
            if radius is not None:
                if not isinstance(shape, PointShape):
                    raise where.error("radius_m applies to a Point only", "properties.radius_m")
                shape = CircleShape(shape.lat_deg, shape.lon_deg, radius)
            spec = spec_or_error(
                where,
                id=unique_id(base if len(parts) == 1 else f"{base}#{index + 1}", seen),
                shape=shape,
                source=path,
                name=str(name) if name is not None else None,
                kind=str(properties.get("type")) if properties.get("type") is not None else None,
                flags=frozenset() if "height_m" in fields else frozenset({"height-unknown"}),
                **fields,
            )
            if near is not None and not near.keeps(spec):
                result.drop("far from the route")
                swapped_near += _swapped_touches(spec, near.area)
                continue
            result.keep(spec)
    if near is not None and not result.obstacles and swapped_near:
        raise at.error(
            f"none of the {result.read} features is near the route, but {swapped_near} would be with "
            "latitude and longitude exchanged: GeoJSON positions are [lon, lat] (RFC 7946 §3.1.1); "
            "the file looks written [lat, lon]",
            "coordinates",
        )
    return result


def _swapped_touches(spec: ObstacleSpec, area: Area) -> int:
    bounds = spec_bounds(spec)
    if bounds is None:
        return 0
    south, west, north, east = bounds
    if not (-90.0 <= west and east <= 90.0):
        return 0
    return int(area.touches((west, south, east, north)))
