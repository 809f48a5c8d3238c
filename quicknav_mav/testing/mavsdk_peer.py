"""Real MAVSDK (the ``mavsdk`` 4.x package and its bundled C++ core) as a peer in tests.

Layer: testing. Imports ``mavsdk`` (a test dependency) and the pure mavlink message types.

``mavsdk`` 4.x is a ctypes binding over ``libcmavsdk.so``: no gRPC server, blocking calls, C++
threads behind them. What it takes to use it here:

* ground station: ``Mavsdk(Configuration.create_with_component_type(GROUND_STATION))``,
  ``add_any_connection("udpout://127.0.0.1:PORT")`` (or ``udpin://``), ``first_autopilot(t)``
  (it waits for a HEARTBEAT from compid 1), then ``MissionRaw(system)``;
* autopilot: ``Configuration.create_with_component_type(AUTOPILOT)`` (sysid 1, compid 1,
  heartbeats with MAV_AUTOPILOT_GENERIC), ``server_component()``, ``MissionRawServer(...)``;
* its timeout (``Mavsdk::set_timeout_s``, 0.5 s by default) is not wrapped by the Python
  binding; ``set_timeout`` calls ``mavsdk_set_timeout_s`` in the library through ctypes;
* it logs to stdout unless a ``log_subscribe`` callback returns True; ``route_logs`` sends its
  messages to Python logging instead.
"""

from __future__ import annotations

import ctypes
import logging
import math
import threading
from collections.abc import Sequence
from types import TracebackType
from typing import Any

from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe
from mavsdk.cmavsdk_loader import _cmavsdk_lib
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.plugins.mission_raw import MissionRaw
from mavsdk.plugins.mission_raw_server import MissionRawServer, MissionRawServerResult

from ..mavlink.messages import MissionItemInt
from .autopilot_items import ITEM_FIELDS

__all__ = [
    "MavsdkAutopilot",
    "MavsdkGround",
    "from_mavsdk",
    "route_logs",
    "set_timeout",
    "to_mavsdk",
]

log = logging.getLogger("mavsdk")

_cmavsdk_lib.mavsdk_set_timeout_s.argtypes = [ctypes.c_void_p, ctypes.c_double]
_cmavsdk_lib.mavsdk_set_timeout_s.restype = None
_LEVELS = {0: logging.DEBUG, 1: logging.INFO, 2: logging.WARNING, 3: logging.ERROR}
_routed = False


def route_logs() -> None:
    """Send MAVSDK's log lines to the ``mavsdk`` Python logger instead of stdout."""
    global _routed
    if _routed:
        return

    def forward(level: Any, message: str, file: str | None, line: int) -> bool:
        log.log(_LEVELS.get(int(level), logging.INFO), "%s", message)
        return True

    log_subscribe(forward)
    _routed = True


def set_timeout(mavsdk: Mavsdk, seconds: float) -> None:
    """``Mavsdk::set_timeout_s``: the timeout of every MAVSDK transfer step (default 0.5 s)."""
    _cmavsdk_lib.mavsdk_set_timeout_s(mavsdk._handle, float(seconds))


_RAW_FIELDS = ("seq", "mission_type", *ITEM_FIELDS)
"""The fields MAVSDK's ``MissionItem`` shares with MISSION_ITEM_INT (same names, same units)."""


def to_mavsdk(items: Sequence[MissionItemInt]) -> list[RawItem]:
    """Wire items as MAVSDK ``MissionRaw.MissionItem`` (same fields, same units)."""
    return [RawItem(**{name: getattr(i, name) for name in _RAW_FIELDS}) for i in items]


def from_mavsdk(items: Sequence[Any]) -> list[MissionItemInt]:
    """MAVSDK mission items (client or server plugin) as wire items."""
    return [
        MissionItemInt(
            target_system=0, target_component=0, **{name: getattr(i, name) for name in _RAW_FIELDS}
        )
        for i in items
    ]


def wire_key(item: MissionItemInt) -> tuple[object, ...]:
    """Every field of a wire item except the targets, NaN as None: for exact comparisons."""

    def f(value: float) -> float | None:
        return None if math.isnan(value) else value

    return (
        item.seq, item.frame, item.command, item.current, item.autocontinue, f(item.param1),
        f(item.param2), f(item.param3), f(item.param4), item.x, item.y, f(item.z), item.mission_type,
    )  # fmt: skip


class MavsdkGround:
    """MAVSDK as the ground station, connected to ``url``, with ``MissionRaw`` ready.

    Args:
        url: a MAVSDK connection URL, e.g. ``"udpout://127.0.0.1:14550"``.
        timeout_s: MAVSDK's transfer timeout.
        discover_s: how long to wait for the autopilot's HEARTBEAT.
    """

    def __init__(self, url: str, *, timeout_s: float = 0.5, discover_s: float = 5.0) -> None:
        route_logs()
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            set_timeout(self.mavsdk, timeout_s)
            self.mavsdk.add_any_connection_with_handle(url)
            system = self.mavsdk.first_autopilot(discover_s)
            if system is None:
                raise TimeoutError(f"MAVSDK found no autopilot on {url} in {discover_s:g} s")
            self.system = system
            self.mission = MissionRaw(system)
        except BaseException:
            self.mavsdk.destroy()
            raise

    def close(self) -> None:
        self.mavsdk.destroy()

    def __enter__(self) -> MavsdkGround:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class MavsdkAutopilot:
    """MAVSDK's ``MissionRawServer`` as the autopilot (sysid 1, compid 1) listening on ``url``.

    Attributes:
        incoming: every mission the server accepted, as wire items, oldest first.
        cleared: how many MISSION_CLEAR_ALL it received.
    """

    def __init__(self, url: str, *, timeout_s: float = 0.5) -> None:
        route_logs()
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
        self.incoming: list[list[MissionItemInt]] = []
        self.cleared = 0
        self._changed = threading.Condition()
        try:
            set_timeout(self.mavsdk, timeout_s)
            self.mavsdk.add_any_connection_with_handle(url)
            component = self.mavsdk.server_component()
            if component is None:
                raise RuntimeError("MAVSDK gave no server component")
            self.server = MissionRawServer(component)
            self.server.subscribe_incoming_mission(self._on_mission)
            self.server.subscribe_clear_all(self._on_clear)
        except BaseException:
            self.mavsdk.destroy()
            raise

    def _on_mission(self, result: MissionRawServerResult, plan: Any, _user: Any) -> None:
        if result == MissionRawServerResult.SUCCESS:
            with self._changed:
                self.incoming.append(from_mavsdk(plan.mission_items))
                self._changed.notify_all()

    def _on_clear(self, _data: Any, _user: Any) -> None:
        with self._changed:
            self.cleared += 1
            self._changed.notify_all()

    def wait_missions(self, count: int, timeout_s: float = 5.0) -> list[list[MissionItemInt]]:
        """Block until ``count`` missions have arrived (MAVSDK calls back from its own thread)."""
        with self._changed:
            self._changed.wait_for(lambda: len(self.incoming) >= count, timeout=timeout_s)
            return list(self.incoming)

    def wait_cleared(self, count: int = 1, timeout_s: float = 5.0) -> int:
        """Block until ``count`` MISSION_CLEAR_ALLs have been seen; how many were."""
        with self._changed:
            self._changed.wait_for(lambda: self.cleared >= count, timeout=timeout_s)
            return self.cleared

    def close(self) -> None:
        self.mavsdk.destroy()

    def __enter__(self) -> MavsdkAutopilot:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
