"""quicknav-mav: rewrites MAVLink missions so that every leg flies around known obstacles.

The public API, re-exported here::

    from quicknav_mav import read_flight_plan, read_obstacles, rewrite_mission, write_flight_plan

    plan = read_flight_plan("missions/example.plan")
    obstacles = read_obstacles("missions/example-obstacles.yaml")
    result = rewrite_mission(plan, obstacles, clearance_m=2.0)
    write_flight_plan("out/example-rewritten.plan", result.plan)

The names are loaded on first use (PEP 562), so that ``import quicknav_mav.geo`` stays a pure
core import that pulls in no file or MAVLink adapter.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import errors
from .errors import QuicknavError

__version__ = "0.1.0"

# name -> module that defines it
_EXPORTS = {
    # mission model
    "FlightPlan": "quicknav_mav.mission",
    "Mission": "quicknav_mav.mission",
    "MissionItem": "quicknav_mav.mission",
    "MissionType": "quicknav_mav.mission",
    "Command": "quicknav_mav.mission",
    "Frame": "quicknav_mav.mission",
    "ObstacleSet": "quicknav_mav.mission.obstacles",
    "ObstacleSpec": "quicknav_mav.mission.obstacles",
    # planner core, local metres
    "Point2": "quicknav_mav.geo",
    "Box": "quicknav_mav.geo",
    "Obstacle": "quicknav_mav.geo",
    "make_planner": "quicknav_mav.geo",
    "plan_route": "quicknav_mav.geo",
    "LocalFrame": "quicknav_mav.geo.frame",
    # the use case
    "rewrite_mission": "quicknav_mav.rewrite",
    "RewriteResult": "quicknav_mav.rewrite",
    # files
    "read_flight_plan": "quicknav_mav.formats.files",
    "write_flight_plan": "quicknav_mav.formats.files",
    "read_obstacles": "quicknav_mav.formats.files",
    "read_fence": "quicknav_mav.formats.files",
    "parse_plan": "quicknav_mav.formats.plan",
    "dump_plan": "quicknav_mav.formats.plan",
    "parse_waypoints": "quicknav_mav.formats.waypoints",
    "dump_waypoints": "quicknav_mav.formats.waypoints",
    # vehicles
    "MissionClient": "quicknav_mav.mavlink.client",
    "open_link": "quicknav_mav.mavlink.link_url",
}

__all__ = ["QuicknavError", "__version__", "errors", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'quicknav_mav' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
