"""Geofence zones: the polygons and circles a FENCE list tells the vehicle to stay in or out of.

Layer: core (mission). Standard library, ``errors`` and the mission model only; pure.

A FENCE list (MAV_MISSION_TYPE_FENCE, a ``.plan``'s ``geoFence``, an ArduPilot fence file) is
a flat sequence of items; ``fence_zones`` groups it into zones:

======  ==========================================  =======================================
item    zone                                         params
======  ==========================================  =======================================
5001    inclusion polygon: one vertex per item       p1 vertex count (>= 3), p2 group
5002    exclusion polygon: one vertex per item       p1 vertex count (>= 3)
5003    inclusion circle                             p1 radius (m), p2 group
5004    exclusion circle                             p1 radius (m)
5005    inclusion circle around home (development)   p1 radius (m), p2 group; x/y ignored
5000    the return point: not a zone, skipped
======  ==========================================  =======================================

Consecutive vertices of one command form polygons of ``param1`` vertices each. Mission Planner
writes an inclusion polygon's count including its home row (count = vertices + 1 in a list
with a home row); that is read as the vertices that follow.

Zone ids: exclusion zones are ``fence-poly-<k>`` / ``fence-circle-<k>``, k counting exclusion
zones from 1 in fence order (the ids ``formats.fence_obstacles`` gives their obstacles);
inclusion zones are ``inclusion-poly-<k>`` / ``inclusion-circle-<k>`` / ``home-circle-<k>``,
k counting inclusion zones. ``first_seq``/``last_seq`` number the fence items as the model
numbers every list (``Mission.seq_of``: the first item is seq 1, seq 0 is the home slot), as
the formats' error messages do.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidMissionError
from .model import Command, Mission, MissionItem, command_name
from .obstacles import CircleShape, PolygonShape

__all__ = ["NAV_FENCE_HOME_CIRCLE_INCLUSION", "FenceZone", "fence_zones"]

NAV_FENCE_HOME_CIRCLE_INCLUSION = 5005
"""development.xml: a circle of radius param1 centred on home (it moves with home)."""

_POLYGONS = {
    int(Command.NAV_FENCE_POLYGON_VERTEX_INCLUSION): True,
    int(Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION): False,
}
_CIRCLES = {
    int(Command.NAV_FENCE_CIRCLE_INCLUSION): True,
    int(Command.NAV_FENCE_CIRCLE_EXCLUSION): False,
    NAV_FENCE_HOME_CIRCLE_INCLUSION: True,
}


@dataclass(frozen=True, slots=True, kw_only=True)
class FenceZone:
    """One geofence zone, in WGS84.

    Args:
        id: see the module docstring.
        inclusion: True when the vehicle must stay inside, False when it must stay out.
        shape: a polygon ((lat, lon) vertices) or a circle (centre, radius in metres). For a
            home circle the centre is the item's x/y, which the autopilot ignores.
        around_home: a 5005 circle: its centre is wherever home is.
        group: the inclusion group (param2; 0 for exclusion zones).
        first_seq, last_seq: the zone's items in the fence list (model seqs, first item 1).
    """

    id: str
    inclusion: bool
    shape: PolygonShape | CircleShape
    around_home: bool = False
    group: int = 0
    first_seq: int
    last_seq: int

    @property
    def label(self) -> str:
        """``"inclusion polygon inclusion-poly-1 (fence items 0-18)"`` for messages."""
        kind = "inclusion" if self.inclusion else "exclusion"
        form = "polygon" if isinstance(self.shape, PolygonShape) else "circle"
        if self.around_home:
            form = "circle around home"
        where = (
            f"fence item {self.first_seq}"
            if self.first_seq == self.last_seq
            else f"fence items {self.first_seq}-{self.last_seq}"
        )
        return f"{kind} {form} {self.id} ({where})"


def _fail(message: str, index: int, field: str) -> InvalidMissionError:
    return InvalidMissionError(message, item=Mission.seq_of(index), field=field)


def _located(item: MissionItem, index: int) -> tuple[float, float]:
    lat, lon = item.x, item.y
    if lat is None or lon is None or not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise _fail(
            f"{command_name(item.command)}: position ({lat}, {lon}) is not a latitude/longitude",
            index,
            "x",
        )
    return lat, lon


def _polygon_count(fence: Mission, start: int) -> int:
    items = fence.items
    item = items[start]
    run = 0
    while start + run < len(items) and items[start + run].command == item.command:
        run += 1
    count = item.param1
    if count is not None and count.is_integer() and 3 <= count <= run:
        return int(count)
    inclusion = _POLYGONS[item.command]
    if inclusion and fence.home is not None and count == run + 1 and run >= 3:
        return run  # Mission Planner counts its home row in the vertex count
    raise _fail(
        f"{command_name(item.command)}: vertex count (param1) is {count!r} but "
        f"{run} such vertices follow; param1 must be the polygon's vertex count (>= 3)",
        start,
        "param1",
    )


def _group(item: MissionItem) -> int:
    value = item.param2
    return int(value) if value is not None and value.is_integer() else 0


def fence_zones(fence: Mission) -> tuple[FenceZone, ...]:
    """The zones of a FENCE list, in fence order (other lists have none).

    Raises:
        InvalidMissionError: a polygon whose vertex count does not match the vertices that
            follow, a circle without a positive radius, or a zone without a valid position;
            ``item`` is the fence item's seq, ``field`` the param.
    """
    zones: list[FenceZone] = []
    counts = {True: 0, False: 0}
    items = fence.items
    index = 0
    while index < len(items):
        item = items[index]
        if item.command in _POLYGONS:
            inclusion = _POLYGONS[item.command]
            count = _polygon_count(fence, index)
            vertices = tuple(_located(items[i], i) for i in range(index, index + count))
            counts[inclusion] += 1
            zones.append(
                FenceZone(
                    id=f"{'inclusion' if inclusion else 'fence'}-poly-{counts[inclusion]}",
                    inclusion=inclusion,
                    shape=PolygonShape(vertices),
                    group=_group(item) if inclusion else 0,
                    first_seq=Mission.seq_of(index),
                    last_seq=Mission.seq_of(index + count - 1),
                )
            )
            index += count
            continue
        if item.command in _CIRCLES:
            inclusion = _CIRCLES[item.command]
            around_home = item.command == NAV_FENCE_HOME_CIRCLE_INCLUSION
            radius = item.param1
            if radius is None or not radius > 0:
                raise _fail(
                    f"{command_name(item.command)}: radius (param1) is {radius!r}; "
                    "it must be positive metres",
                    index,
                    "param1",
                )
            lat, lon = (item.x or 0.0, item.y or 0.0) if around_home else _located(item, index)
            counts[inclusion] += 1
            prefix = "home-circle" if around_home else ("inclusion-circle" if inclusion else "fence-circle")
            zones.append(
                FenceZone(
                    id=f"{prefix}-{counts[inclusion]}",
                    inclusion=inclusion,
                    shape=CircleShape(lat, lon, radius),
                    around_home=around_home,
                    group=_group(item) if inclusion else 0,
                    first_seq=Mission.seq_of(index),
                    last_seq=Mission.seq_of(index),
                )
            )
        index += 1
    return tuple(zones)
