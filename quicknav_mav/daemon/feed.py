"""``ObstacleFeed``: the obstacles a local process reported, with their lifetimes.

Layer: edge (daemon), but pure: commands (``formats.obstacle_feed``) and the time in, the
current ``ObstacleSet`` and a JSON answer out; no sockets (``feed_socket``) and no clock.

Every change (an add, a move, a removal, an expiry) moves ``version`` and records when it was
reported (``reported_at``): the daemon re-plans at once and logs the latency from that moment
to the mission updated on the vehicle.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace

from ..errors import ObstacleFileError
from ..formats.obstacle_feed import FeedCommand, parse_feed_message
from ..mission.obstacles import ObstacleSet, ObstacleSpec

__all__ = ["FeedEvent", "ObstacleFeed"]

MAX_FEED_OBSTACLES = 1000


@dataclass(frozen=True, slots=True)
class FeedEvent:
    """What happened to an obstacle, when (clock seconds): ``add``, ``move``, ``remove``,
    ``expire`` or ``clear`` (for the flight record and the log)."""

    op: str
    obstacle_id: str | None
    at: float
    obstacle: ObstacleSpec | None = None


@dataclass(slots=True)
class _Held:
    spec: ObstacleSpec
    expires_at: float | None


@dataclass(slots=True)
class ObstacleFeed:
    """The feed's obstacles (ids prefixed ``feed:`` in reports would clash with nothing: the
    ids are the sender's, and a clash with a file's obstacle is refused).

    Args:
        safe_margin_m: the half-size of a point obstacle given without ``half_size_m``.
        reserved_ids: ids the obstacle files use (a feed obstacle may not take one).
    """

    safe_margin_m: float = 1.0
    reserved_ids: frozenset[str] = frozenset()
    version: int = 0
    reported_at: float | None = None
    events: list[FeedEvent] = field(default_factory=list)
    _held: dict[str, _Held] = field(default_factory=dict)

    def handle(self, data: bytes, now: float) -> bytes:
        """Apply one datagram; the JSON answer to send back."""
        try:
            command = parse_feed_message(data)
            answer = self.apply(command, now)
        except ObstacleFileError as exc:
            return json.dumps({"ok": False, "error": str(exc)}).encode()
        return json.dumps(answer).encode()

    def apply(self, command: FeedCommand, now: float) -> dict[str, object]:
        """Apply ``command``.

        Raises:
            ObstacleFileError: ``move`` or ``remove`` of an id the feed does not hold, an id an
                obstacle file uses, or more than ``MAX_FEED_OBSTACLES``.
        """
        op, obstacle_id = command.op, command.obstacle_id
        if op == "clear":
            self._held.clear()
            self._changed(FeedEvent("clear", None, now), now)
        elif op == "remove":
            assert obstacle_id is not None
            if self._held.pop(obstacle_id, None) is None:
                raise ObstacleFileError(
                    f"no obstacle {obstacle_id!r} to remove", path="obstacle feed", field="id"
                )
            self._changed(FeedEvent("remove", obstacle_id, now), now)
        else:
            spec = command.obstacle
            assert spec is not None and obstacle_id is not None
            if obstacle_id in self.reserved_ids:
                raise ObstacleFileError(
                    f"obstacle {obstacle_id!r} is an obstacle file's; give the feed's its own ids",
                    path="obstacle feed", field="obstacle.id",
                )  # fmt: skip
            held = self._held.get(obstacle_id)
            if op == "move" and held is None:
                raise ObstacleFileError(
                    f"no obstacle {obstacle_id!r} to move", path="obstacle feed", field="obstacle.id"
                )
            if held is None and len(self._held) >= MAX_FEED_OBSTACLES:
                raise ObstacleFileError(
                    f"the feed holds at most {MAX_FEED_OBSTACLES} obstacles", path="obstacle feed"
                )
            expires = (
                now + command.lifetime_s
                if command.lifetime_s is not None
                else (held.expires_at if held is not None and op == "move" else None)
            )
            self._held[obstacle_id] = _Held(replace(spec, source="obstacle feed"), expires)
            self._changed(FeedEvent("move" if held is not None else "add", obstacle_id, now, spec), now)
        return {
            "ok": True,
            "op": op,
            "id": obstacle_id,
            "obstacles": len(self._held),
            "version": self.version,
        }

    def expire(self, now: float) -> list[str]:
        """Drop the obstacles whose lifetime ran out; their ids."""
        gone = [i for i, held in self._held.items() if held.expires_at is not None and now >= held.expires_at]
        for obstacle_id in gone:
            del self._held[obstacle_id]
            self._changed(FeedEvent("expire", obstacle_id, now), now)
        return gone

    def next_expiry(self) -> float | None:
        """When the next obstacle expires (None: none will)."""
        return min((h.expires_at for h in self._held.values() if h.expires_at is not None), default=None)

    def obstacles(self) -> ObstacleSet:
        """The obstacles held now."""
        return ObstacleSet(
            obstacles=tuple(h.spec for h in self._held.values()), safe_margin_m=self.safe_margin_m
        )

    def _changed(self, event: FeedEvent, now: float) -> None:
        self.version += 1
        self.reported_at = now
        self.events.append(event)
