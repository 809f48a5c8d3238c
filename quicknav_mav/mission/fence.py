"""A geofence's exclusion zones as obstacles (``--obstacles-from-fence``).

Layer: core (mission). Standard library, ``errors`` and the mission model only; pure.

This is the one fence -> obstacles conversion: the formats adapters read fence files and a
``.plan``'s ``geoFence`` into a FENCE item list (MAVLink's 5000-5005 commands), and this module
turns that list into an :class:`ObstacleSet`, so that both the CLI and the daemon (which gets
the fence over MAVLink) share it. ``formats`` should call it rather than keep its own.

* Exclusion polygons (NAV_FENCE_POLYGON_VERTEX_EXCLUSION, 5002; param1 = the polygon's vertex
  count, vertices consecutive) become :class:`PolygonShape` obstacles, ids
  ``fence-exclusion-polygon-1``, ``-2``... in list order.
* Exclusion circles (NAV_FENCE_CIRCLE_EXCLUSION, 5004; param1 = radius in metres) become
  :class:`CircleShape` obstacles, ids ``fence-exclusion-circle-1``...
* Inclusion polygons and circles (5001, 5003, 5005) and the return point (5000) are where the
  vehicle may fly, not obstacles: they are skipped.
* Fence zones are infinitely tall (``height_m`` None): a fence holds at every altitude.
"""

from __future__ import annotations

from ..errors import InvalidMissionError
from .model import Command, Mission, MissionItem, MissionType, is_global_frame
from .obstacles import CircleShape, ObstacleSet, ObstacleSpec, PolygonShape

__all__ = ["fence_obstacles"]

_POLY_OUT = int(Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
_CIRCLE_OUT = int(Command.NAV_FENCE_CIRCLE_EXCLUSION)


def _lat_lon(item: MissionItem, seq: int) -> tuple[float, float]:
    if not is_global_frame(item.frame) or item.x is None or item.y is None:
        raise InvalidMissionError(
            f"fence {item.name} needs a latitude/longitude in a global frame (frame {item.frame})",
            item=seq,
            field="x",
        )
    return item.x, item.y


def fence_obstacles(fence: Mission, *, safe_margin_m: float = 1.0, source: str = "fence") -> ObstacleSet:
    """The exclusion zones of a FENCE list as obstacles.

    Args:
        fence: a FENCE-type item list.
        safe_margin_m: the set's margin: how much each zone's bounding box grows, metres.
        source: where the fence came from, for messages (a file name, ``"vehicle"``).

    Returns:
        One obstacle per exclusion polygon and circle, in list order.

    Raises:
        InvalidMissionError: the list is not a fence, a polygon's vertex count is not a whole
            number >= 3 or its vertices are cut short, a circle's radius is not positive, or a
            zone has no global position. The message names the item (seq) and the field.
    """
    if fence.mission_type != MissionType.FENCE:
        raise InvalidMissionError(f"expected a FENCE list, got a {fence.mission_type.name} list")
    specs: list[ObstacleSpec] = []
    items = fence.items
    index = 0
    polygons = circles = 0
    while index < len(items):
        item = items[index]
        seq = Mission.seq_of(index)
        if item.command == _POLY_OUT:
            count = item.param1
            if count is None or count != int(count) or count < 3:
                raise InvalidMissionError(
                    f"exclusion polygon vertex count {count!r} must be a whole number >= 3",
                    item=seq,
                    field="param1",
                )
            vertices_items = items[index : index + int(count)]
            if len(vertices_items) < count or any(
                v.command != _POLY_OUT or v.param1 != count for v in vertices_items
            ):
                raise InvalidMissionError(
                    f"exclusion polygon starting here promises {int(count)} vertices, but the list "
                    "does not continue with that many vertices of the same polygon",
                    item=seq,
                    field="param1",
                )
            vertices = tuple(_lat_lon(v, Mission.seq_of(index + k)) for k, v in enumerate(vertices_items))
            polygons += 1
            specs.append(
                ObstacleSpec(
                    id=f"fence-exclusion-polygon-{polygons}", shape=PolygonShape(vertices), source=source
                )
            )
            index += int(count)
            continue
        if item.command == _CIRCLE_OUT:
            radius = item.param1
            if radius is None or not radius > 0:
                raise InvalidMissionError(
                    f"exclusion circle radius {radius!r} must be a positive number of metres",
                    item=seq,
                    field="param1",
                )
            lat, lon = _lat_lon(item, seq)
            circles += 1
            specs.append(
                ObstacleSpec(
                    id=f"fence-exclusion-circle-{circles}", shape=CircleShape(lat, lon, radius), source=source
                )
            )
        index += 1
    return ObstacleSet(obstacles=tuple(specs), safe_margin_m=safe_margin_m)
