"""The companion-computer daemon (edge layer): watch, rewrite, upload, verify.

* ``watcher``: pure logic that decides when a new mission may have been uploaded;
* ``cycle``: one check (download, compare, rewrite, upload, verify, STATUSTEXT);
* ``service``: the ``Daemon`` loop over one link at a time (reconnects, back-off, heartbeats);
* ``config``: settings from defaults, a YAML file and flags;
* ``lifecycle``: stop requests and the guarded link; ``backoff``, ``hashing``, ``notify``.
"""

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .config import DaemonSettings, load_settings
    from .cycle import Outcome
    from .lifecycle import StopRequest
    from .service import Daemon, DaemonStats
    from .watcher import Check, MissionWatcher, Reason

# Loaded when first used: ``daemon.config`` alone (for --help and the settings) must not bring
# in the planner, the MAVLink client and pyproj.
_WHERE = {
    "Check": "watcher", "Daemon": "service", "DaemonSettings": "config", "DaemonStats": "service",
    "MissionWatcher": "watcher", "Outcome": "cycle", "Reason": "watcher", "StopRequest": "lifecycle",
    "load_settings": "config",
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)


__all__ = [
    "Check",
    "Daemon",
    "DaemonSettings",
    "DaemonStats",
    "MissionWatcher",
    "Outcome",
    "Reason",
    "StopRequest",
    "load_settings",
]
