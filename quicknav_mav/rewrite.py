"""Use case: mission + obstacles -> rewritten mission + what was done (the public entry point).

Layer: use case. The implementation lives in ``quicknav_mav.rewriting`` (one module per
step); this module is the stable import path::

    from quicknav_mav.rewrite import rewrite_mission
    result = rewrite_mission(plan, obstacles, planner="quicknav", altitude=10.0, clearance_m=2.0)
    result.mission        # the rewritten Mission (result.plan: the FlightPlan, if one was given)
    result.legs           # per leg: detected obstacles, inserted points, distance before/after
    result.warnings       # meanings that changed, risks left in place

A plan's geofence exclusion zones become obstacles through ``formats.fence_obstacles`` (the
CLI and the daemon call it and pass the ``ObstacleSet`` in; the rewriter never reads files).
The geofence itself (``fence=``, by default a plan's own) is checked against every flown leg:
``fence_policy`` and ``fence_rule`` say how (``rewriting.fence_check``, ``fence_guard``).
"""

from .rewriting import result
from .rewriting.engine import DEFAULT_ALTITUDE_M, rewrite_mission
from .rewriting.fence_check import FENCE_POLICIES, FENCE_RULES, FencePolicy, FenceRule
from .rewriting.planning import ROUNDING_MARGIN_M
from .rewriting.result import *  # noqa: F403  (the result types: result.__all__)

__all__ = [
    "DEFAULT_ALTITUDE_M",
    "FENCE_POLICIES",
    "FENCE_RULES",
    "ROUNDING_MARGIN_M",
    "FencePolicy",
    "FenceRule",
    "rewrite_mission",
]
__all__ += result.__all__
