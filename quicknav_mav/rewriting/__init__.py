"""The mission rewriter (use case layer): missions and obstacles in, rewritten missions out.

Imports ``mission`` and ``geo`` (and ``errors``); never ``formats``, ``mavlink``, the CLI, or
any I/O. The public entry point is re-exported by ``quicknav_mav.rewrite``.
"""

from .engine import DEFAULT_ALTITUDE_M, rewrite_mission
from .planning import ROUNDING_MARGIN_M
from .result import (
    InsertedPoint,
    LegOutcome,
    LegStatus,
    RewriteResult,
    RewriteSettings,
    RewriteWarning,
    SafeZone,
)

__all__ = [
    "DEFAULT_ALTITUDE_M",
    "ROUNDING_MARGIN_M",
    "InsertedPoint",
    "LegOutcome",
    "LegStatus",
    "RewriteResult",
    "RewriteSettings",
    "RewriteWarning",
    "SafeZone",
    "rewrite_mission",
]
