"""The mock autopilot's item storage and the engine base class both flavours share.

Layer: testing (pure). Standard library only; time comes in as ``now`` (monotonic seconds).

Storage is one list per mission type (MISSION, FENCE, RALLY), each with a capacity and an
opaque plan id, in wire seq order. What differs between firmwares (when a list is replaced,
what seq 0 means, who may write) lives in the engines built on ``Engine``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from ..firmware import Target
from .autopilot_failures import Failure, FailureMode
from .autopilot_items import (
    AckOut,
    Flavour,
    Incoming,
    Outgoing,
    Peer,
    Result,
    Severity,
    TextOut,
    Timeouts,
    WireItem,
)

__all__ = ["DEFAULT_CAPACITY", "Engine", "ItemList", "Storage"]

MISSION, FENCE, RALLY = 0, 1, 2
MISSION_TYPES = (MISSION, FENCE, RALLY)

DEFAULT_CAPACITY: dict[Flavour, dict[int, int]] = {
    # ArduPilot: ~700 commands on Pixhawk-class boards (FRAM/flash, 15 B each); fence points are
    # counted in a uint8 (``num_stored_items``); RALLY_TOTAL is limited by storage.
    Flavour.ARDUPILOT: {MISSION: 700, FENCE: 255, RALLY: 100},
    # PX4: NUM_MISSIONS_SUPPORTED is 500 on NuttX (PR #18827); dataman fence and safe points.
    Flavour.PX4: {MISSION: 500, FENCE: 64, RALLY: 8},
}


@dataclass(slots=True)
class ItemList:
    """One mission type's stored items, in wire seq order, with its plan id."""

    capacity: int
    items: list[WireItem] = field(default_factory=list)
    opaque_id: int = 0


@dataclass(slots=True)
class Storage:
    """Per-type item lists. ``replace`` is atomic; in-place writes go through ``items``."""

    lists: dict[int, ItemList]

    @classmethod
    def empty(cls, capacity: dict[int, int]) -> Storage:
        return cls({t: ItemList(capacity[t]) for t in MISSION_TYPES})

    def items(self, mission_type: int) -> tuple[WireItem, ...]:
        return tuple(self.lists[mission_type].items)

    def replace(self, mission_type: int, items: Iterable[WireItem], opaque_id: int = 0) -> None:
        stored = self.lists[mission_type]
        stored.items = list(items)
        stored.opaque_id = opaque_id


class Engine:
    """Shared parts of the flavour engines: storage, settings, scripted failures, log of results.

    Subclasses implement ``handle(event, now)``, ``poll(now)`` and ``next_deadline()``; each
    returns the messages to send, so the engines stay free of I/O and of the clock.
    """

    flavour: Flavour
    target: Target
    """The firmware whose storage rules apply (``firmware.model``); set by the subclass."""
    home: WireItem | None
    """The vehicle's home: ArduPilot's seq 0, HOME_POSITION."""

    def __init__(
        self,
        *,
        timeouts: Timeouts | None = None,
        capacity: dict[int, int] | None = None,
        failure: Failure | None = None,
    ) -> None:
        self.timeouts = timeouts or Timeouts.for_flavour(self.flavour)
        caps = dict(DEFAULT_CAPACITY[self.flavour])
        caps.update(capacity or {})
        self.storage = Storage.empty(caps)
        self.failure = failure
        self.completed: list[tuple[int, Peer, int]] = []
        """Finished uploads and clears: (mission_type, peer, MAV_MISSION_RESULT), oldest first."""
        self.current_seq = 0

    # ---- public API -------------------------------------------------------------------------

    def handle(self, event: Incoming, now: float) -> list[Outgoing]:
        raise NotImplementedError

    def poll(self, now: float) -> list[Outgoing]:
        raise NotImplementedError

    def next_deadline(self) -> float | None:
        raise NotImplementedError

    def items(self, mission_type: int) -> tuple[WireItem, ...]:
        """What a download would return, item by item (seq 0 first)."""
        raise NotImplementedError

    def load(self, mission_type: int, items: Sequence[WireItem], sent: Sequence[WireItem] | None = None) -> None:
        """Preload a list as if it had been uploaded (no transfer, no messages).

        ``items`` are stored as given; ``sent`` are the items as uploaded, when they differ
        (PX4's plan id is their CRC).
        """
        raise NotImplementedError

    def busy(self) -> bool:
        """True while any upload is in progress."""
        raise NotImplementedError

    def opaque_id(self, mission_type: int) -> int:
        return self.storage.lists[mission_type].opaque_id

    def count(self, mission_type: int) -> int:
        """How many items a download of ``mission_type`` has."""
        return len(self.storage.lists[mission_type].items)

    def item_at(self, mission_type: int, seq: int) -> WireItem:
        """The item a download returns at ``seq`` (0 <= seq < count)."""
        return self.items(mission_type)[seq]

    # ---- helpers for subclasses ------------------------------------------------------------

    def _strikes(self, mode: FailureMode, seq: int | None = None) -> bool:
        return self.failure is not None and self.failure.strikes(mode, seq)

    def _failure_result(self) -> Result:
        assert self.failure is not None
        return self.failure.result

    def _finished(self, mission_type: int, peer: Peer, result: int) -> None:
        self.completed.append((mission_type, peer, result))

    @staticmethod
    def _ack(peer: Peer, mission_type: int, result: int, opaque_id: int = 0) -> AckOut:
        return AckOut(peer, mission_type, int(result), opaque_id)

    @staticmethod
    def _text(peer: Peer | None, severity: Severity, text: str) -> TextOut:
        return TextOut(peer, severity, text)
