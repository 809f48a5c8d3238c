"""The obstacle YAML file to ``ObstacleSet``.

Layer: adapters (formats). Pure: works on ``str``; imports the standard library, PyYAML,
``errors`` and ``mission`` only.

Schema (every key not listed here is an error, so that a typo such as ``heigth_m`` cannot
silently drop an obstacle's height)::

    safe_margin_m: 1.0          # optional, default 1.0: the paper's p, metres
    obstacles:                  # a list; may be empty
      - id: mast-1              # required, unique text
        lat: -35.3629           # a point: lat + lon (degrees, WGS84)
        lon: 149.1651
        half_size_m: 5.0        # optional: half-size of a point's square / growth of a box
        height_m: 40            # optional: top above home, metres; legs above it are clear
      - id: hangar
        polygon: [[-35.3631, 149.1660], [-35.3631, 149.1664], [-35.3634, 149.1664]]
      - id: tree
        circle: {lat: -35.3640, lon: 149.1655, radius_m: 8}
      - id: crane               # local metres: x east, y north of home (the mission frame)
        x: 12.5
        y: -40
      - id: depot
        box: {xmin: 30, ymin: 10, xmax: 55, ymax: 22}

Each obstacle gives exactly one shape: ``lat``/``lon``, ``polygon``, ``circle``, ``x``/``y``
or ``box``. YAML syntax errors and duplicate keys name the line; schema errors name the
obstacle (``obstacles[2] (id tree)``) and the field.
"""

from __future__ import annotations

import difflib
import math
from os import PathLike
from typing import Any

import yaml

from ..errors import ObstacleFileError
from ..mission.obstacles import (
    CircleShape,
    LocalBoxShape,
    LocalPointShape,
    ObstacleSet,
    ObstacleSpec,
    PointShape,
    PolygonShape,
    Shape,
)

__all__ = ["parse_obstacles"]

_TOP_KEYS = ("safe_margin_m", "obstacles")
_COMMON_KEYS = ("id", "half_size_m", "height_m")
_SHAPE_KEYS = {
    "lat": "point",
    "lon": "point",
    "polygon": "polygon",
    "circle": "circle",
    "x": "local point",
    "y": "local point",
    "box": "box",
}
_OBSTACLE_KEYS = _COMMON_KEYS + tuple(_SHAPE_KEYS)
_CIRCLE_KEYS = ("lat", "lon", "radius_m")
_BOX_KEYS = ("xmin", "ymin", "xmax", "ymax")


class _StrictLoader(yaml.SafeLoader):  # type: ignore[misc]  # PyYAML ships no type hints
    """SafeLoader that refuses duplicate keys (PyYAML keeps the last one silently)."""


def _mapping_without_duplicates(loader: _StrictLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        line = key_node.start_mark.line + 1
        if key in seen:
            raise ObstacleFileError(
                f"duplicate key {key!r} (first on line {seen[key]}); give each key once",
                line=line,
                field=str(key),
            )
        seen[key] = line
    mapping: dict[Any, Any] = loader.construct_mapping(node)
    return mapping


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_duplicates)


class _Obstacle:
    """Error helpers for one obstacle entry."""

    def __init__(self, path: str | None, index: int, obstacle_id: str | None) -> None:
        self.path = path
        self.label = f"obstacles[{index}]" + (f" (id {obstacle_id})" if obstacle_id else "")

    def error(self, message: str, field: str | None = None) -> ObstacleFileError:
        return ObstacleFileError(message, path=self.path, item=self.label, field=field)

    def number(self, value: Any, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"expected a number, got {value!r}", field)
        result = float(value)
        if not math.isfinite(result):
            raise self.error(f"{value!r} is not a finite number", field)
        return result

    def keys(
        self, mapping: dict[Any, Any], allowed: tuple[str, ...], where: str, required: tuple[str, ...] = ()
    ) -> None:
        for key in mapping:
            if key not in allowed:
                raise self.error(_unknown(key, allowed), f"{where}{key}")
        for key in required:
            if key not in mapping:
                raise self.error(f"missing {key!r}", f"{where}{key}")


def _unknown(key: Any, allowed: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(str(key), allowed, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else f"; allowed keys: {', '.join(allowed)}"
    return f"unknown key {key!r}{hint}"


def _shape(entry: dict[Any, Any], at: _Obstacle) -> Shape:
    kinds = sorted({_SHAPE_KEYS[k] for k in entry if k in _SHAPE_KEYS})
    if len(kinds) != 1:
        found = f"found {' and '.join(kinds)}" if kinds else "found none"
        raise at.error(
            f"give exactly one shape: lat/lon, polygon, circle, x/y (local metres) or box; {found}", "shape"
        )
    kind = kinds[0]
    if kind == "point":
        at.keys(entry, _OBSTACLE_KEYS, "", ("lat", "lon"))
        return PointShape(at.number(entry["lat"], "lat"), at.number(entry["lon"], "lon"))
    if kind == "local point":
        at.keys(entry, _OBSTACLE_KEYS, "", ("x", "y"))
        return LocalPointShape(at.number(entry["x"], "x"), at.number(entry["y"], "y"))
    if kind == "polygon":
        vertices = entry["polygon"]
        if not isinstance(vertices, list):
            raise at.error("polygon must be a list of [lat, lon] pairs", "polygon")
        pairs = []
        for index, vertex in enumerate(vertices):
            if not isinstance(vertex, list) or len(vertex) != 2:
                raise at.error(
                    f"vertex {index} must be a [lat, lon] pair, got {vertex!r}", f"polygon[{index}]"
                )
            pairs.append(
                (at.number(vertex[0], f"polygon[{index}]"), at.number(vertex[1], f"polygon[{index}]"))
            )
        return PolygonShape(tuple(pairs))
    if kind == "circle":
        circle = entry["circle"]
        if not isinstance(circle, dict):
            raise at.error("circle must be a mapping {lat, lon, radius_m}", "circle")
        at.keys(circle, _CIRCLE_KEYS, "circle.", _CIRCLE_KEYS)
        return CircleShape(
            at.number(circle["lat"], "circle.lat"),
            at.number(circle["lon"], "circle.lon"),
            at.number(circle["radius_m"], "circle.radius_m"),
        )
    box = entry["box"]
    if not isinstance(box, dict):
        raise at.error("box must be a mapping {xmin, ymin, xmax, ymax} in metres", "box")
    at.keys(box, _BOX_KEYS, "box.", _BOX_KEYS)
    return LocalBoxShape(*(at.number(box[k], f"box.{k}") for k in _BOX_KEYS))


def _obstacle(entry: Any, index: int, path: str | None) -> ObstacleSpec:
    raw_id = entry.get("id") if isinstance(entry, dict) else None
    obstacle_id = str(raw_id) if isinstance(raw_id, str | int) and not isinstance(raw_id, bool) else None
    at = _Obstacle(path, index, obstacle_id)
    if not isinstance(entry, dict):
        raise at.error(f"each obstacle must be a mapping, got {entry!r}")
    for key in entry:
        if key not in _OBSTACLE_KEYS:
            raise at.error(_unknown(key, _OBSTACLE_KEYS), str(key))
    if obstacle_id is None or not obstacle_id.strip():
        raise at.error("every obstacle needs an id (text)", "id")
    shape = _shape(entry, at)
    half = None if entry.get("half_size_m") is None else at.number(entry["half_size_m"], "half_size_m")
    height = None if entry.get("height_m") is None else at.number(entry["height_m"], "height_m")
    try:
        return ObstacleSpec(id=obstacle_id, shape=shape, half_size_m=half, height_m=height, source=path)
    except ObstacleFileError as exc:
        raise at.error(exc.message, exc.field) from exc


def parse_obstacles(text: str, *, path: str | PathLike[str] | None = None) -> ObstacleSet:
    """Read an obstacle YAML text (schema in the module docstring).

    Args:
        text: the whole file.
        path: the file name, for messages and each obstacle's ``source``.

    Returns:
        The obstacles with their default safe margin.

    Raises:
        ObstacleFileError: invalid YAML or a duplicate key (names the line), or a schema error
            (names the obstacle index and id, and the field).
    """
    where = None if path is None else str(path)
    try:
        document = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except ObstacleFileError as exc:
        raise ObstacleFileError(exc.message, path=where, line=exc.line, field=exc.field) from exc
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = None if mark is None else mark.line + 1
        column = "" if mark is None else f" column {mark.column + 1}"
        raise ObstacleFileError(
            f"invalid YAML{column}: {exc.problem or exc.context}", path=where, line=line
        ) from exc
    except yaml.YAMLError as exc:
        raise ObstacleFileError(f"invalid YAML: {exc}", path=where) from exc
    if document is None:
        document = {}
    if not isinstance(document, dict):
        raise ObstacleFileError(
            "the file must be a mapping with 'obstacles' (and 'safe_margin_m')", path=where
        )
    for key in document:
        if key not in _TOP_KEYS:
            raise ObstacleFileError(_unknown(key, _TOP_KEYS), path=where, field=str(key))
    margin = document.get("safe_margin_m", 1.0)
    if (
        isinstance(margin, bool)
        or not isinstance(margin, int | float)
        or not math.isfinite(margin)
        or margin < 0
    ):
        raise ObstacleFileError(
            f"safe_margin_m must be a number >= 0, got {margin!r}", path=where, field="safe_margin_m"
        )
    entries = document.get("obstacles") or []
    if not isinstance(entries, list):
        raise ObstacleFileError("obstacles must be a list", path=where, field="obstacles")
    specs = [_obstacle(entry, index, where) for index, entry in enumerate(entries)]
    seen: dict[str, int] = {}
    for index, spec in enumerate(specs):
        if spec.id in seen:
            raise _Obstacle(where, index, spec.id).error(
                f"duplicate id; obstacles[{seen[spec.id]}] already uses it", "id"
            )
        seen[spec.id] = index
    return ObstacleSet(obstacles=tuple(specs), safe_margin_m=float(margin))
