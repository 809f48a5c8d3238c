"""The ArduPilot flavour of the mock autopilot's mission protocol.

Layer: testing (pure). Standard library only.

Imitates ``libraries/GCS_MAVLink/MissionItemProtocol.cpp`` and ``MissionItemProtocol_Waypoints``,
``_Fence`` and ``_Rally`` (ArduPilot master, read 2026):

* One receiver per mission type, locked to the sysid/compid that sent MISSION_COUNT: another
  sender's MISSION_COUNT or items get DENIED; the same sender may restart with a new COUNT.
  While receiving, downloads of that type get DENIED.
* MISSION and RALLY are written in place: MISSION_COUNT truncates the stored list to ``count``,
  each item then replaces or appends at its seq. A failed upload leaves a mix of old and new.
  FENCE is buffered and written only when the upload completes.
* Seq 0 of MISSION is home. Reading seq 0 always returns the vehicle's home position (what
  ``AP_Mission::read_cmd_from_storage(0)`` does), whatever was uploaded there. Downloads set
  ``autocontinue`` = 1 and ``current`` = 0 (no mission is running).
* Every MISSION item goes through the firmware model (``firmware.model``, after
  ``AP_Mission::mavlink_int_to_mission_cmd``): what it refuses gets its MAV_MISSION_RESULT and
  ends the upload; what it accepts is stored in the form a download returns (``stored``: the
  15-byte record's params, centimetre altitudes, frames 0/3/10, no yaw...), per vehicle.
* DO_JUMP is checked on arrival: a target of 0, or one past both the current list and the
  upload's last seq, gets MAV_MISSION_ERROR and ends the upload.
* Items are asked for with the legacy MISSION_REQUEST, as ArduPilot does; a wrong-seq item gets
  MISSION_ACK(INVALID_SEQUENCE) and the upload goes on. The next item is re-requested after
  ``item_retry_s``; after ``upload_timeout_s`` without an accepted item the upload is cancelled
  with MISSION_ACK(OPERATION_CANCELLED). The final ACK and "Flight plan received" go only to
  the uploading link.
* MISSION_WRITE_PARTIAL_LIST rewrites seq start..end in place. Partial download is ignored, as
  are MISSION_ACKs from the ground (ArduPilot has no upload cancel).
* An item with no upload open gets MISSION_ACK(ERROR) (``GCS_MAVLINK::handle_mission_item``,
  ``!prot->receiving``); MISSION_CLEAR_ALL while receiving, or while a mission runs
  (``AP_Mission::clear`` refuses then), gets MISSION_ACK(ERROR).
* Fence and rally transfers need MAVLink 2 (MAV_MISSION_UNSUPPORTED otherwise).

Not imitated: fence and rally storage beyond what is stated (``AC_PolyFence_loader``), running a
mission (``mission_running`` is a flag a test sets).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from ..firmware import Target, Vehicle
from ..firmware import model as firmware
from .autopilot_failures import Failure, FailureMode
from .autopilot_items import (
    ANY_TYPE,
    Ack,
    ClearAll,
    Count,
    CountOut,
    Flavour,
    Incoming,
    Item,
    ItemOut,
    Outgoing,
    Peer,
    Request,
    RequestList,
    RequestOut,
    Result,
    Severity,
    Timeouts,
    WireItem,
    WritePartial,
    float_to_uint,
)
from .autopilot_storage import FENCE, MISSION, MISSION_TYPES, RALLY, Engine

__all__ = ["ArduPilotEngine", "DEFAULT_HOME"]

DO_JUMP = 177
FENCE_COMMANDS = range(5000, 5005)
RALLY_POINT = 5100
_GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}

DEFAULT_HOME = WireItem(frame=0, command=16, x=-353632620, y=1491652370, z=584.0, autocontinue=1)
"""ArduPilot SITL's default home (CMAC, Canberra), AMSL, as NAV_WAYPOINT in MAV_FRAME_GLOBAL."""


@dataclass(slots=True)
class _Receiver:
    peer: Peer
    request_i: int
    request_last: int
    last_receive: float
    last_request: float
    staged: list[WireItem | None] | None  # FENCE only: buffered until complete


class ArduPilotEngine(Engine):
    """ArduPilot's autopilot side of the mission protocol (see the module docstring)."""

    flavour = Flavour.ARDUPILOT

    def __init__(
        self,
        *,
        timeouts: Timeouts | None = None,
        capacity: dict[int, int] | None = None,
        failure: Failure | None = None,
        home: WireItem = DEFAULT_HOME,
        vehicle: Vehicle = Vehicle.COPTER,
        version: tuple[int, int] | None = None,
    ) -> None:
        super().__init__(timeouts=timeouts, capacity=capacity, failure=failure)
        self.home = home
        self.target = Target(vehicle, version)
        """The firmware whose storage rules apply (``firmware.model``)."""
        self.mission_running = False
        """True while a mission runs (AP_Mission's MISSION_RUNNING): MISSION_CLEAR_ALL is refused."""
        self._receivers: dict[int, _Receiver | None] = dict.fromkeys(MISSION_TYPES)
        self.mavlink1_peers: set[Peer] = set()
        """Peers that speak MAVLink 1 (the driver keeps this up to date)."""

    # ---- queries ----------------------------------------------------------------------------

    def items(self, mission_type: int) -> tuple[WireItem, ...]:
        stored = self.storage.items(mission_type)
        if mission_type != MISSION:
            return tuple(self._readback(mission_type, item) for item in stored)
        # Seq 0 always reads as the vehicle's home, even when the list is empty.
        return (self._home(),) + tuple(self._readback(MISSION, item) for item in stored[1:])

    def _home(self) -> WireItem:
        return self.home or DEFAULT_HOME

    def count(self, mission_type: int) -> int:
        stored = len(self.storage.lists[mission_type].items)
        return max(stored, 1) if mission_type == MISSION else stored

    def item_at(self, mission_type: int, seq: int) -> WireItem:
        if mission_type == MISSION and seq == 0:
            return self._home()
        return self._readback(mission_type, self.storage.lists[mission_type].items[seq])

    def load(self, mission_type: int, items: Sequence[WireItem], sent: Sequence[WireItem] | None = None) -> None:
        if mission_type == MISSION and items:
            self.home = replace(items[0], current=0, autocontinue=1)
        self.storage.replace(mission_type, items)

    def busy(self) -> bool:
        return any(r is not None for r in self._receivers.values())

    def next_deadline(self) -> float | None:
        deadlines = [
            min(r.last_receive + self.timeouts.upload_timeout_s, r.last_request + self.timeouts.item_retry_s)
            for r in self._receivers.values()
            if r is not None
        ]
        return min(deadlines, default=None)

    # ---- events -----------------------------------------------------------------------------

    def handle(self, event: Incoming, now: float) -> list[Outgoing]:
        if isinstance(event, Ack):
            return []  # GCS_Common ignores MISSION_ACK: no cancel, no download bookkeeping
        if isinstance(event, ClearAll):
            return self._clear(event)
        if event.mission_type not in MISSION_TYPES:
            return [self._ack(event.peer, event.mission_type, Result.UNSUPPORTED)]
        if event.mission_type != MISSION and event.peer in self.mavlink1_peers:
            return [
                self._text(event.peer, Severity.WARNING, "Need mavlink2 for item transfer"),
                self._ack(event.peer, event.mission_type, Result.UNSUPPORTED),
            ]
        if isinstance(event, RequestList):
            return self._request_list(event)
        if isinstance(event, Request):
            return self._request(event)
        if isinstance(event, Count):
            return self._count(event, now)
        if isinstance(event, Item):
            return self._item(event, now)
        if isinstance(event, WritePartial):
            return self._write_partial(event, now)
        return []

    def poll(self, now: float) -> list[Outgoing]:
        out: list[Outgoing] = []
        for mission_type, rx in self._receivers.items():
            if rx is None:
                continue
            if now >= rx.last_receive + self.timeouts.upload_timeout_s:
                self._receivers[mission_type] = None
                what = {MISSION: "Mission", FENCE: "Fence", RALLY: "Rally"}[mission_type]
                out.append(self._text(rx.peer, Severity.WARNING, f"{what} upload timeout"))
                out.append(self._ack(rx.peer, mission_type, Result.OPERATION_CANCELLED))
                self._finished(mission_type, rx.peer, Result.OPERATION_CANCELLED)
            elif now >= rx.last_request + self.timeouts.item_retry_s:
                out.extend(self._send_request(mission_type, rx, now))
        return out

    # ---- download ---------------------------------------------------------------------------

    def _request_list(self, event: RequestList) -> list[Outgoing]:
        if self._receivers[event.mission_type] is not None:
            return [self._ack(event.peer, event.mission_type, Result.DENIED)]
        if self._strikes(FailureMode.READ_LIST_NO_RESPONSE):
            return []
        return [CountOut(event.peer, event.mission_type, self.count(event.mission_type), 0)]

    def _request(self, event: Request) -> list[Outgoing]:
        # Only the _INT handler checks the upload lock; the legacy one goes straight to get_item.
        if not event.legacy and self._receivers[event.mission_type] is not None:
            return [self._ack(event.peer, event.mission_type, Result.DENIED)]
        seq, mission_type = event.seq, event.mission_type
        if self._strikes(FailureMode.READ_ITEM_NO_RESPONSE, seq):
            return []
        if self._strikes(FailureMode.READ_ITEM_ERROR_ACK, seq):
            return [self._ack(event.peer, mission_type, self._failure_result())]
        count = self.count(mission_type)
        if seq >= count:
            out: list[Outgoing] = []
            if mission_type == MISSION:
                # get_item "tries to educate the GCS on the actual size of the mission"
                out.append(CountOut(event.peer, MISSION, count, 0))
            result = Result.INVALID_SEQUENCE if mission_type == FENCE and seq > count else Result.ERROR
            return [*out, self._ack(event.peer, mission_type, result)]
        if self._strikes(FailureMode.READ_ITEM_WRONG_SEQ, seq):
            wrong = seq + 1
            item = self.item_at(mission_type, wrong if wrong < count else seq)
            return [ItemOut(event.peer, mission_type, wrong, item, event.legacy)]
        return [ItemOut(event.peer, mission_type, seq, self.item_at(mission_type, seq), event.legacy)]

    def _readback(self, mission_type: int, item: WireItem) -> WireItem:
        # Items usually read back as stored: copy only when a field changes.
        if mission_type == MISSION:
            if item.current == 0 and item.autocontinue == 1:
                return item
            return replace(item, current=0, autocontinue=1)
        if mission_type == FENCE and item.z != 0.0:
            return replace(item, z=0.0)  # AC_PolyFenceItem keeps no altitude
        return item

    # ---- upload -----------------------------------------------------------------------------

    def _count(self, event: Count, now: float) -> list[Outgoing]:
        mission_type, peer = event.mission_type, event.peer
        rx = self._receivers[mission_type]
        if rx is not None and (peer.sysid, peer.compid) != (rx.peer.sysid, rx.peer.compid):
            return [self._ack(peer, mission_type, Result.DENIED)]
        if self._strikes(FailureMode.WRITE_COUNT_NO_RESPONSE):
            return []
        if self._strikes(FailureMode.WRITE_COUNT_ERROR_ACK):
            return [self._ack(peer, mission_type, self._failure_result())]
        self._receivers[mission_type] = None  # the same sender restarts
        capacity = self.storage.lists[mission_type].capacity
        if event.count > capacity:
            return [
                self._ack(peer, mission_type, Result.NO_SPACE),
                self._text(None, Severity.WARNING, f"Only {capacity} items are supported"),
            ]
        staged: list[WireItem | None] | None = None
        if mission_type == FENCE:
            staged = [None] * event.count
        else:
            stored = self.storage.lists[mission_type]
            del stored.items[event.count :]  # truncate: the start of the non-atomic write
        if event.count == 0:
            return self._complete(mission_type, peer, staged)
        rx = _Receiver(peer, 0, event.count - 1, now, now, staged)
        self._receivers[mission_type] = rx
        return self._send_request(mission_type, rx, now)

    def _write_partial(self, event: WritePartial, now: float) -> list[Outgoing]:
        mission_type, peer = event.mission_type, event.peer
        count = len(self.storage.lists[mission_type].items)
        start, end = event.start & 0xFFFF, event.end & 0xFFFF  # ArduPilot compares them unsigned
        if start > count or end > count or end < start:
            return [
                self._text(None, Severity.WARNING, "Flight plan update rejected"),
                self._ack(peer, mission_type, Result.ERROR),
            ]
        staged: list[WireItem | None] | None = None
        if mission_type == FENCE:
            staged = list(self.storage.items(FENCE))
        rx = _Receiver(peer, start, end, now, now, staged)
        self._receivers[mission_type] = rx
        return self._send_request(mission_type, rx, now)

    def _send_request(self, mission_type: int, rx: _Receiver, now: float) -> list[Outgoing]:
        rx.last_request = now
        seq = rx.request_i
        if self._strikes(FailureMode.WRITE_REQUEST_NO_RESPONSE, seq):
            return []
        if self._strikes(FailureMode.WRITE_REQUEST_ERROR_ACK, seq):
            self._receivers[mission_type] = None
            result = self._failure_result()
            self._finished(mission_type, rx.peer, result)
            return [self._ack(rx.peer, mission_type, result)]
        if self._strikes(FailureMode.WRITE_REQUEST_WRONG_SEQ, seq):
            seq += 1
        return [RequestOut(rx.peer, mission_type, seq, legacy=True)]

    def _item(self, event: Item, now: float) -> list[Outgoing]:
        mission_type, peer = event.mission_type, event.peer
        rx = self._receivers[mission_type]
        out: list[Outgoing] = []
        if event.legacy:
            out.append(
                self._text(peer, Severity.WARNING, "got MISSION_ITEM; GCS should send MISSION_ITEM_INT")
            )
        if rx is None:
            # GCS_MAVLINK::handle_mission_item: "if (!prot->receiving)" -> MAV_MISSION_ERROR
            return [*out, self._ack(peer, mission_type, Result.ERROR)]
        if event.seq != rx.request_i:
            return [*out, self._ack(peer, mission_type, Result.INVALID_SEQUENCE)]
        if (peer.sysid, peer.compid) != (rx.peer.sysid, rx.peer.compid):
            return [*out, self._ack(peer, mission_type, Result.DENIED)]
        result = self._store(mission_type, rx, event.seq, event.item)
        if result is not Result.ACCEPTED:
            self._receivers[mission_type] = None
            self._finished(mission_type, rx.peer, result)
            return [*out, self._ack(rx.peer, mission_type, result)]
        rx.last_receive = now
        rx.request_i += 1
        if rx.request_i > rx.request_last:
            self._receivers[mission_type] = None
            return [*out, *self._complete(mission_type, rx.peer, rx.staged)]
        if self._strikes(FailureMode.WRITE_MISSING_REQUESTS, rx.request_i):
            self._receivers[mission_type] = None
            if rx.staged is not None:
                self.storage.replace(FENCE, [i for i in rx.staged[: rx.request_i] if i is not None])
            self._finished(mission_type, rx.peer, Result.ACCEPTED)
            return [*out, self._ack(rx.peer, mission_type, Result.ACCEPTED)]
        return [*out, *self._send_request(mission_type, rx, now)]

    def _store(self, mission_type: int, rx: _Receiver, seq: int, item: WireItem) -> Result:
        if mission_type == MISSION:
            refused = firmware.refusal(item, self.target)
            if refused is not None:
                return Result(refused.result)  # mavlink_int_to_mission_cmd
            item = firmware.stored(item, self.target)  # the 15-byte record, as read back
            if item.command == DO_JUMP:
                target = float_to_uint(item.param1, 16)  # a uint16_t, cast as the firmware casts
                stored_count = len(self.storage.lists[MISSION].items)
                if target == 0 or (target >= stored_count and target > rx.request_last):
                    return Result.ERROR
        elif mission_type == FENCE:
            if item.frame not in _GLOBAL_FRAMES:
                return Result.UNSUPPORTED_FRAME
            if item.command not in FENCE_COMMANDS:
                return Result.UNSUPPORTED
        elif item.command != RALLY_POINT:
            return Result.UNSUPPORTED
        if rx.staged is not None:
            if seq >= len(rx.staged):
                return Result.INVALID_SEQUENCE
            rx.staged[seq] = item
            return Result.ACCEPTED
        stored = self.storage.lists[mission_type].items
        if seq < len(stored):
            stored[seq] = item
        elif seq == len(stored):
            stored.append(item)
        else:
            return Result.ERROR
        return Result.ACCEPTED

    def _complete(
        self, mission_type: int, peer: Peer, staged: list[WireItem | None] | None
    ) -> list[Outgoing]:
        result = Result.ACCEPTED
        if self._strikes(FailureMode.WRITE_FINAL_ACK_ERROR):
            result = self._failure_result()
        elif staged is not None:
            self.storage.replace(FENCE, [item for item in staged if item is not None])
        self._finished(mission_type, peer, result)
        if self._strikes(FailureMode.WRITE_FINAL_ACK_NO_RESPONSE):
            return []
        out: list[Outgoing] = [self._ack(peer, mission_type, result)]
        if result is Result.ACCEPTED and mission_type == MISSION:
            out.insert(0, self._text(peer, Severity.INFO, "Flight plan received"))
        return out

    # ---- clear ------------------------------------------------------------------------------

    def _clear(self, event: ClearAll) -> list[Outgoing]:
        types = MISSION_TYPES if event.mission_type == ANY_TYPE else (event.mission_type,)
        if any(t not in MISSION_TYPES for t in types):
            return [self._ack(event.peer, event.mission_type, Result.UNSUPPORTED)]
        ok = all(self._receivers[t] is None for t in types)
        if MISSION in types and self.mission_running:
            ok = False  # AP_Mission::clear: "do not allow clearing the mission while it is running"
        if ok:
            for t in types:
                self.storage.replace(t, [])
        result = Result.ACCEPTED if ok else Result.ERROR
        for t in types:
            self._finished(t, event.peer, result)
        return [self._ack(event.peer, event.mission_type, result)]
