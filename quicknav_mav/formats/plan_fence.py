"""``.plan`` ``geoFence`` and ``rallyPoints`` to and from FENCE and RALLY item lists.

Layer: adapters (formats). Standard library, ``errors`` and ``mission`` only; no I/O.

Reading gives the lists the MAVLink mission protocol transfers, in this order: the breach
return point (NAV_FENCE_RETURN_POINT 5000, frame 3, z = its altitude), then each polygon as
vertex items (5001 inclusion / 5002 exclusion, frame 0, param1 = vertex count), then each circle
(5003 inclusion / 5004 exclusion, frame 0, param1 = radius in metres). A missing ``inclusion``
means inclusion (MAVSDK and QGroundControl agree). Rally points become NAV_RALLY_POINT (5100)
items in frame 3 (altitude relative to home).

geoFence version 2 (``polygons``, ``circles``, ``breachReturn``) and the legacy version 1
(one ``polygon`` of [lat, lon] pairs, read as an inclusion polygon, plus ``breachReturn``)
are read; version 2 is written. QGroundControl itself ignores v1 fence data; we read it so it
is not lost. rallyPoints versions 1 and 2 (``points`` of [lat, lon, alt]) are read, 2 written.

Unknown keys of a polygon or circle object ride in the extras of its first item; unknown keys
of the ``geoFence``/``rallyPoints`` objects are returned to the caller to keep.

Writing needs the canonical shapes: a return point, runs of param1 vertices, circles. A fence
command with no ``.plan`` form (5005, NAV_FENCE_HOME_CIRCLE_INCLUSION) raises
UnsupportedItemError; per-item details a ``.plan`` cannot hold (frames, z, param2 groups) are
not written: ``fence_plan_losses`` lists them so a converter can warn.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import InvalidMissionError, UnsupportedItemError
from ..mission.fence import fence_zones
from ..mission.model import Command, Extras, Frame, Mission, MissionItem, MissionType, command_name
from .plan_json import JsonObject, Where, json_number, ordered_object

__all__ = ["dump_fence", "dump_rally", "fence_plan_losses", "parse_fence", "parse_rally"]

_RETURN = int(Command.NAV_FENCE_RETURN_POINT)
_POLY_IN = int(Command.NAV_FENCE_POLYGON_VERTEX_INCLUSION)
_POLY_OUT = int(Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
_CIRCLE_IN = int(Command.NAV_FENCE_CIRCLE_INCLUSION)
_CIRCLE_OUT = int(Command.NAV_FENCE_CIRCLE_EXCLUSION)
_RALLY = int(Command.NAV_RALLY_POINT)


def _fence_item(
    command: int, frame: int, param1: float, lat: float, lon: float, z: float | None
) -> MissionItem:
    return MissionItem(
        command=command, frame=frame, param1=param1, x=lat, y=lon, z=z, mission_type=MissionType.FENCE
    )


def _return_point(value: Any, where: Where) -> MissionItem:
    triple = where.array(value, "breachReturn", 3)
    lat, lon = where.lat_lon(triple, "breachReturn")
    alt = where.number(triple[2], "breachReturn", nullable=True)
    return _fence_item(_RETURN, Frame.GLOBAL_RELATIVE_ALT, 0.0, lat, lon, alt)


def _polygon(obj: JsonObject, where: Where, *, legacy: bool) -> list[MissionItem]:
    vertices = where.array(obj["polygon"], "polygon")
    if len(vertices) < 3:
        raise where.error(f"a fence polygon needs at least 3 vertices, got {len(vertices)}", "polygon")
    inclusion = True if legacy else where.boolean(obj.get("inclusion", True), "inclusion")
    command = _POLY_IN if inclusion else _POLY_OUT
    items = []
    for index, vertex in enumerate(vertices):
        lat, lon = where.lat_lon(vertex, f"polygon[{index}]")
        items.append(_fence_item(command, Frame.GLOBAL, float(len(vertices)), lat, lon, 0.0))
    if not legacy:
        extras = {k: v for k, v in obj.items() if k not in ("inclusion", "polygon", "version")}
        if extras:
            items[0] = items[0].with_changes(extras=Extras.from_dict(extras))
    return items


def _circle(obj: JsonObject, where: Where) -> MissionItem:
    circle = where.get_obj(obj, "circle")
    lat, lon = where.lat_lon(circle.get("center"), "circle.center")
    radius = where.real(circle.get("radius"), "circle.radius")
    if radius <= 0:
        raise where.error(f"circle radius must be positive, got {radius}", "circle.radius")
    inclusion = where.boolean(obj.get("inclusion", True), "inclusion")
    item = _fence_item(_CIRCLE_IN if inclusion else _CIRCLE_OUT, Frame.GLOBAL, radius, lat, lon, 0.0)
    extras: dict[str, Any] = {k: v for k, v in obj.items() if k not in ("circle", "inclusion", "version")}
    inner = {k: v for k, v in circle.items() if k not in ("center", "radius")}
    if inner:
        extras["circle"] = inner
    return item.with_changes(extras=Extras.from_dict(extras)) if extras else item


def parse_fence(obj: JsonObject, where: Where) -> tuple[Mission, dict[str, Any]]:
    """The ``geoFence`` object as a FENCE list, and its keys the model does not know."""
    version = where.version(obj, (1, 2), "geoFence")
    items: list[MissionItem] = []
    if "breachReturn" in obj:
        items.append(_return_point(obj["breachReturn"], where))
    known = {"version", "breachReturn"}
    if version == 1:
        known.add("polygon")
        if obj.get("polygon"):
            items.extend(_polygon(obj, where, legacy=True))
    else:
        known.update(("polygons", "circles"))
        for index, value in enumerate(where.array(obj.get("polygons", []), "polygons")):
            sub = Where(where.path, f"geoFence.polygons[{index}]")
            polygon = sub.obj(value)
            sub.version(polygon, (1,), "fence polygon")
            if "polygon" not in polygon:
                raise sub.error("missing key 'polygon'", "polygon")
            items.extend(_polygon(polygon, sub, legacy=False))
        for index, value in enumerate(where.array(obj.get("circles", []), "circles")):
            sub = Where(where.path, f"geoFence.circles[{index}]")
            circle = sub.obj(value)
            sub.version(circle, (1,), "fence circle")
            items.append(_circle(circle, sub))
    unknown = {k: v for k, v in obj.items() if k not in known}
    return Mission(items=tuple(items), mission_type=MissionType.FENCE), unknown


def parse_rally(obj: JsonObject, where: Where) -> tuple[Mission, dict[str, Any]]:
    """The ``rallyPoints`` object as a RALLY list, and its keys the model does not know."""
    where.version(obj, (1, 2), "rallyPoints")
    items = []
    for index, value in enumerate(where.array(obj.get("points", []), "points")):
        field = f"points[{index}]"
        triple = where.array(value, field, 3)
        lat, lon = where.lat_lon(triple, field)
        alt = where.number(triple[2], field, nullable=True)
        items.append(
            MissionItem(
                command=_RALLY,
                frame=Frame.GLOBAL_RELATIVE_ALT,
                x=lat,
                y=lon,
                z=alt,
                mission_type=MissionType.RALLY,
            )
        )
    unknown = {k: v for k, v in obj.items() if k not in ("version", "points")}
    return Mission(items=tuple(items), mission_type=MissionType.RALLY), unknown


def _unsupported(item: MissionItem, index: int, what: str) -> UnsupportedItemError:
    return UnsupportedItemError(
        f"{command_name(item.command)} ({item.command}) {what}",
        item=Mission.seq_of(index),
        field="command",
    )


def dump_fence(fence: Mission, extras: Mapping[str, Any]) -> JsonObject:
    """The ``geoFence`` object (version 2) for a FENCE list (zones as ``mission.fence`` groups them)."""
    try:
        starts = {zone.first_seq: zone for zone in fence_zones(fence)}
    except InvalidMissionError as exc:
        raise UnsupportedItemError(exc.message, item=exc.item, field=exc.field) from exc
    out: dict[str, Any] = {}
    polygons: list[JsonObject] = []
    circles: list[JsonObject] = []
    items = fence.items
    index = 0
    while index < len(items):
        item = items[index]
        zone = starts.get(Mission.seq_of(index))
        if item.command == _RETURN:
            if "breachReturn" in out:
                raise _unsupported(item, index, "appears twice; a fence has one return point")
            out["breachReturn"] = [json_number(item.x), json_number(item.y), json_number(item.z)]
            index += 1
        elif zone is not None and item.command in (_POLY_IN, _POLY_OUT):
            count = zone.last_seq - zone.first_seq + 1
            polygon = {
                "inclusion": zone.inclusion,
                "polygon": [[json_number(v.x), json_number(v.y)] for v in items[index : index + count]],
                "version": 1,
            }
            polygons.append(ordered_object(polygon, item.extras.to_dict()))
            index += count
        elif item.command in (_CIRCLE_IN, _CIRCLE_OUT):
            extra = item.extras.to_dict()
            circle = ordered_object(
                {"center": [json_number(item.x), json_number(item.y)], "radius": json_number(item.param1)},
                extra.pop("circle", {}),
            )
            entry = {"circle": circle, "inclusion": item.command == _CIRCLE_IN, "version": 1}
            circles.append(ordered_object(entry, extra))
            index += 1
        else:
            raise _unsupported(
                item, index, "has no form in a .plan geoFence; keep the fence in a WPL fence file"
            )
    out.update({"circles": circles, "polygons": polygons, "version": 2})
    return ordered_object(out, extras)


def dump_rally(rally: Mission, extras: Mapping[str, Any]) -> JsonObject:
    """The ``rallyPoints`` object (version 2) for a RALLY list."""
    points = []
    for index, item in enumerate(rally.items):
        if item.command != _RALLY:
            raise _unsupported(item, index, "is not a rally point (5100)")
        points.append([json_number(item.x), json_number(item.y), json_number(item.z)])
    return ordered_object({"points": points, "version": 2}, extras)


def fence_plan_losses(fence: Mission, rally: Mission) -> list[str]:
    """What writing these lists into a ``.plan`` drops (frames, z, param2..4, flags, extras)."""
    reference = parse_fence(dump_fence(fence, {}), Where(None))[0]
    losses = []
    if reference.items != fence.items:
        losses.append(
            "fence: per-item frames, altitudes, group numbers (param2) or flags that a .plan geoFence "
            "cannot hold are dropped"
        )
    rally_back = parse_rally(dump_rally(rally, {}), Where(None))[0]
    if rally_back.items != rally.items:
        losses.append("rally: per-point frames, params or flags that a .plan cannot hold are dropped")
    return losses
