"""The live obstacle feed's messages: one JSON object per datagram, to a feed command.

Layer: adapters (formats). Pure: text in, a frozen command out; the standard library, the
obstacle YAML schema (``formats.obstacles``) and ``errors``.

A process on the companion (a detection system, a NOTAM poller) reports obstacles to the daemon
(``daemon --obstacle-feed udp:127.0.0.1:14600`` or ``unix:/run/quicknav/feed.sock``)::

    {"op": "add", "obstacle": {"id": "crane-1", "lat": -35.3629, "lon": 149.1651,
                               "half_size_m": 10, "height_m": 60}, "lifetime_s": 600}
    {"op": "move", "obstacle": {"id": "crane-1", "lat": -35.3631, "lon": 149.1652}}
    {"op": "remove", "id": "crane-1"}
    {"op": "clear"}

``obstacle`` takes every key and shape of an obstacle file entry (``missions/obstacles-
schema.yaml``: ``lat``/``lon``, ``polygon``, ``circle``, ``x``/``y``, ``box``, ``half_size_m``,
``height_m``). ``add`` of an id the feed holds replaces it, as ``move`` does; ``move`` of an
id it does not hold is an error. ``lifetime_s`` (0.1 to 86,400 s, optional on ``add`` and
``move``) makes the obstacle expire on its own; without it, it stays until removed. Every
message gets one JSON answer (``{"ok": true, ...}`` or ``{"ok": false, "error": "..."}``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from ..errors import ObstacleFileError
from ..mission.obstacles import ObstacleSpec
from .obstacles import obstacle_from_entry

__all__ = ["FEED_OPS", "MAX_LIFETIME_S", "FeedCommand", "parse_feed_message"]

FEED_OPS = ("add", "move", "remove", "clear")
MAX_LIFETIME_S = 86_400.0
MIN_LIFETIME_S = 0.1
MAX_MESSAGE_BYTES = 65_000
_KEYS = {"add": ("op", "obstacle", "lifetime_s"), "move": ("op", "obstacle", "lifetime_s"),
         "remove": ("op", "id"), "clear": ("op",)}  # fmt: skip


@dataclass(frozen=True, slots=True)
class FeedCommand:
    """One feed message: ``op``, the obstacle (add, move), the id (move, remove), the lifetime."""

    op: str
    obstacle: ObstacleSpec | None = None
    obstacle_id: str | None = None
    lifetime_s: float | None = None


def _error(message: str, field: str | None = None) -> ObstacleFileError:
    return ObstacleFileError(message, path="obstacle feed", field=field)


def parse_feed_message(data: bytes) -> FeedCommand:
    """The command one datagram holds.

    Raises:
        ObstacleFileError: not JSON, not an object, an unknown op or key, a bad obstacle or
            lifetime (the message names the field).
    """
    if len(data) > MAX_MESSAGE_BYTES:
        raise _error(f"a message may hold at most {MAX_MESSAGE_BYTES} bytes, this one {len(data)}")
    try:
        document: Any = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _error(f"not a JSON object: {exc}") from None
    if not isinstance(document, dict):
        raise _error("a message must be a JSON object with an 'op'")
    op = document.get("op")
    if op not in FEED_OPS:
        raise _error(f"op must be one of {', '.join(FEED_OPS)}, not {op!r}", "op")
    for key in document:
        if key not in _KEYS[op]:
            raise _error(f"{op} takes {', '.join(_KEYS[op])}, not {key!r}", str(key))
    if op == "clear":
        return FeedCommand("clear")
    if op == "remove":
        obstacle_id = document.get("id")
        if not isinstance(obstacle_id, str) or not obstacle_id.strip():
            raise _error("remove needs the obstacle's id (text)", "id")
        return FeedCommand("remove", obstacle_id=obstacle_id)
    entry = document.get("obstacle")
    if not isinstance(entry, dict):
        raise _error(f"{op} needs an 'obstacle' object (an obstacle file entry)", "obstacle")
    try:
        spec = obstacle_from_entry(entry, path="obstacle feed")
    except ObstacleFileError as exc:
        raise _error(exc.message, f"obstacle.{exc.field}" if exc.field else "obstacle") from exc
    lifetime = document.get("lifetime_s")
    if lifetime is not None:
        if isinstance(lifetime, bool) or not isinstance(lifetime, int | float) or not math.isfinite(lifetime):
            raise _error(f"lifetime_s must be a number of seconds, not {lifetime!r}", "lifetime_s")
        if not MIN_LIFETIME_S <= lifetime <= MAX_LIFETIME_S:
            raise _error(
                f"lifetime_s must be {MIN_LIFETIME_S:g} to {MAX_LIFETIME_S:g} s, not {lifetime:g}",
                "lifetime_s",
            )
        lifetime = float(lifetime)
    return FeedCommand(op, obstacle=spec, obstacle_id=spec.id, lifetime_s=lifetime)
