"""The companion-computer daemon (edge layer): watch, rewrite, upload, verify.

* ``watcher``: pure logic that decides when a new mission may have been uploaded;
* ``cycle``: one check (download, compare, rewrite, upload, verify, STATUSTEXT);
* ``service``: the ``Daemon`` loop over one link at a time (reconnects, back-off, heartbeats);
* ``config``: settings from defaults, a YAML file and flags;
* ``lifecycle``: stop requests and the guarded link; ``backoff``, ``hashing``, ``notify``.
"""

from .config import DaemonSettings, load_settings
from .cycle import Outcome
from .lifecycle import StopRequest
from .service import Daemon, DaemonStats
from .watcher import Check, MissionWatcher, Reason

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
