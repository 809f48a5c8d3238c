"""The obstacle YAML file to ``ObstacleSet``.

Layer: adapters (formats). Pure: works on ``str``; imports the standard library,
``formats.documents`` (PyYAML, within the limits of ``formats.limits``), ``errors`` and
``mission`` only.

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

A file can lose obstacles without a YAML error, so these are refused too:

* a file that does not end with a newline: it may have been cut short, and a cut number still
  reads (``height_m: 40`` cut by two bytes is ``height_m: 4``). Every editor and every tool of
  ours ends its files with one; the fix is to look at the end of the file and add it.
* an obstacle of no size: a point whose safe square has half-size 0 (``half_size_m: 0``, or
  ``safe_margin_m: 0`` without a ``half_size_m``), a box of zero width or depth, a circle of
  radius 0, a polygon without area (fewer than three distinct vertices, or all on one line);
  and ``height_m`` <= 0 (it would block no leg). Every number must be finite.

An empty file, or one whose ``obstacles`` list is empty, is read (a site may have none) but its
name is kept in ``ObstacleSet.empty_sources``, so that every command can warn about it: an
empty obstacle file is more often a failed copy or the wrong file than a site without obstacles.
"""

from __future__ import annotations

import difflib
import math
from os import PathLike
from typing import Any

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
from .documents import brief, load_yaml

__all__ = ["obstacle_from_entry", "parse_obstacles"]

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


class _Obstacle:
    """Error helpers for one obstacle entry."""

    def __init__(self, path: str | None, index: int, obstacle_id: str | None) -> None:
        self.path = path
        shown = obstacle_id if obstacle_id is None or len(obstacle_id) <= 40 else f"{obstacle_id[:40]}..."
        self.label = f"obstacles[{index}]" + (f" (id {shown})" if shown else "")

    def error(self, message: str, field: str | None = None) -> ObstacleFileError:
        return ObstacleFileError(message, path=self.path, item=self.label, field=field)

    def number(self, value: Any, field: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"expected a number, got {brief(value)}", field)
        result = float(value)  # documents.load_yaml keeps integers within a double's range
        if not math.isfinite(result):
            raise self.error(f"{value!r} is not a finite number", field)
        return result

    def positive(self, value: float, field: str, what: str) -> None:
        if value < 0:
            raise self.error(f"{field} {value:g} is negative; {what}", field)
        if value == 0:
            raise self.error(f"{field} is 0; {what}", field)

    def keys(
        self, mapping: dict[Any, Any], allowed: tuple[str, ...], where: str, required: tuple[str, ...] = ()
    ) -> None:
        for key in mapping:
            if key not in allowed:
                raise self.error(_unknown(key, allowed), f"{where}{_field(key)}")
        for key in required:
            if key not in mapping:
                raise self.error(f"missing {key!r}", f"{where}{key}")


def _unknown(key: Any, allowed: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(str(key)[:60], allowed, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else f"; allowed keys: {', '.join(allowed)}"
    return f"unknown key {brief(key)}{hint}"


def _field(key: Any) -> str:
    return str(key)[:60]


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
                    f"vertex {index} must be a [lat, lon] pair, got {brief(vertex)}", f"polygon[{index}]"
                )
            pairs.append(
                (at.number(vertex[0], f"polygon[{index}]"), at.number(vertex[1], f"polygon[{index}]"))
            )
        if len(set(pairs)) >= 3 and _area(pairs) == 0.0:
            raise at.error("the polygon has no area: its vertices lie on one line", "polygon")
        if 3 <= len(pairs) and len(set(pairs)) < 3:
            raise at.error(
                f"the polygon has {len(set(pairs))} distinct vertices; it needs at least 3", "polygon"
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
    xmin, ymin, xmax, ymax = (at.number(box[k], f"box.{k}") for k in _BOX_KEYS)
    if not (xmin < xmax and ymin < ymax):
        raise at.error(
            "box min corner is not below its max corner: it needs xmin < xmax and ymin < ymax "
            f"(got x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g})",
            "box",
        )
    return LocalBoxShape(xmin, ymin, xmax, ymax)


def _area(vertices: list[tuple[float, float]]) -> float:
    """Twice the signed area of a polygon in degrees (the shoelace sum); 0 when degenerate."""
    total = 0.0
    for (lat1, lon1), (lat2, lon2) in zip(vertices, vertices[1:] + vertices[:1], strict=True):
        total += lon1 * lat2 - lon2 * lat1
    return total


def _obstacle(entry: Any, index: int, path: str | None, margin_m: float) -> ObstacleSpec:
    raw_id = entry.get("id") if isinstance(entry, dict) else None
    obstacle_id = str(raw_id) if isinstance(raw_id, str | int) and not isinstance(raw_id, bool) else None
    at = _Obstacle(path, index, obstacle_id)
    if not isinstance(entry, dict):
        raise at.error(f"each obstacle must be a mapping, got {brief(entry)}")
    for key in entry:
        if key not in _OBSTACLE_KEYS:
            raise at.error(_unknown(key, _OBSTACLE_KEYS), _field(key))
    if obstacle_id is None or not obstacle_id.strip():
        raise at.error("every obstacle needs an id (text)", "id")
    shape = _shape(entry, at)
    half = None if entry.get("half_size_m") is None else at.number(entry["half_size_m"], "half_size_m")
    height = None if entry.get("height_m") is None else at.number(entry["height_m"], "height_m")
    if height is not None:
        at.positive(height, "height_m", "an obstacle's top must be above home, or it blocks no leg")
    if isinstance(shape, PointShape | LocalPointShape):
        if half is not None:
            at.positive(half, "half_size_m", "a point obstacle's safe square needs a half-size > 0 m")
        elif margin_m == 0:
            raise at.error(
                "the point's safe square has size 0 (safe_margin_m is 0 and it gives no half_size_m); "
                "give half_size_m > 0",
                "half_size_m",
            )
    try:
        return ObstacleSpec(id=obstacle_id, shape=shape, half_size_m=half, height_m=height, source=path)
    except ObstacleFileError as exc:
        raise at.error(exc.message, exc.field) from exc


def obstacle_from_entry(
    entry: Any, *, index: int = 0, path: str | None = None, margin_m: float = 1.0
) -> ObstacleSpec:
    """One obstacle entry of the schema above (a mapping, as YAML or JSON decodes it);
    ``margin_m`` is the ``safe_margin_m`` it is used with (a point needs one, or a half size).

    Raises:
        ObstacleFileError: a schema error, naming the entry and the field.
    """
    return _obstacle(entry, index, path, margin_m)


def parse_obstacles(text: str, *, path: str | PathLike[str] | None = None) -> ObstacleSet:
    """Read an obstacle YAML text (schema in the module docstring).

    Args:
        text: the whole file.
        path: the file name, for messages and each obstacle's ``source``.

    Returns:
        The obstacles with their default safe margin; an empty file's name is in
        ``empty_sources``.

    Raises:
        ObstacleFileError: invalid YAML, a duplicate key, an alias, a value beyond the limits of
            ``formats.limits`` or a missing final newline (names the line), or a schema error
            (names the obstacle index and id, and the field).
    """
    where = None if path is None else str(path)
    _check_complete(text, where)
    document = load_yaml(text, path=where, error=ObstacleFileError)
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
            f"safe_margin_m must be a number >= 0, got {brief(margin)}", path=where, field="safe_margin_m"
        )
    entries = document.get("obstacles")
    if entries is None:
        entries = []
    if not isinstance(entries, list):
        raise ObstacleFileError(
            f"obstacles must be a list, got {brief(entries)}", path=where, field="obstacles"
        )
    specs = [_obstacle(entry, index, where, float(margin)) for index, entry in enumerate(entries)]
    seen: dict[str, int] = {}
    for index, spec in enumerate(specs):
        if spec.id in seen:
            raise _Obstacle(where, index, spec.id).error(
                f"duplicate id; obstacles[{seen[spec.id]}] already uses it", "id"
            )
        seen[spec.id] = index
    empty = () if specs else (where or "obstacle text",)
    return ObstacleSet(obstacles=tuple(specs), safe_margin_m=float(margin), empty_sources=empty)


def _check_complete(text: str, path: str | None) -> None:
    """Refuse a file that may have been cut short: one whose last line has no newline."""
    if not text.strip() or text.endswith("\n"):
        return
    lines = text.splitlines()
    raise ObstacleFileError(
        f"the file does not end with a newline, so it may have been cut short (its last line is "
        f"{brief(lines[-1].strip())}); check that the file is complete, then end it with a newline",
        path=path,
        line=len(lines),
    )
