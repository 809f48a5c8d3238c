"""File adapters: QGC .plan, QGC WPL 110, fence/rally files, obstacle YAML, GeoJSON.

``parse_*``/``dump_*`` work on text and are pure; ``read_*``/``write_*`` in ``files.py`` own the
path and the atomic write. ``docs/formats.md`` says what each adapter supports.
"""

from . import files
from .fence import fence_obstacles, parse_fence_text
from .files import *  # noqa: F403  (paths to and from missions: files.__all__)
from .geojson import dump_geojson
from .obstacles import parse_obstacles
from .plan import dump_plan, parse_plan
from .waypoints import dump_waypoints, parse_waypoints

__all__ = [
    "dump_geojson",
    "dump_plan",
    "dump_waypoints",
    "fence_obstacles",
    "parse_fence_text",
    "parse_obstacles",
    "parse_plan",
    "parse_waypoints",
]
__all__ += files.__all__
