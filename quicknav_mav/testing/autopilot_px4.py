"""The PX4 flavour of the mock autopilot's mission protocol.

Layer: testing (pure). Standard library only.

Imitates ``src/modules/mavlink/mavlink_mission.cpp`` (``MavlinkMissionManager``, PX4 main, read
2026). PX4 runs one mission manager per MAVLink instance (per link), each with its own state
(IDLE, SENDLIST = download, GETLIST = upload) and one transfer of one type at a time; storage
and a "transfer in progress" flag are shared by all links.

* Uploads go into the inactive dataman buffer and replace the list atomically when the last item
  arrives. The plan id is a CRC32 over the items (PX4 PR #21839); an identical plan keeps its
  id. The id comes back in the final MISSION_ACK, in MISSION_COUNT on download and in
  MISSION_CURRENT (``mission_id``, ``fence_id``, ``rally_points_id``).
* No home item: seq 0 is the first item. Downloads mark ``current`` on the mission's current seq.
  The item uploaded with ``current = 1`` becomes the current one; with none flagged the old
  index stays, clamped to the new length (``mission_base.cpp``, ``updateMavlinkMission``).
* A MISSION_COUNT while another upload runs (on any link) gets MAV_MISSION_ERROR ("Busy"); a
  repeated COUNT before item 0 arrived just re-sends request 0. A wrong-seq item is ignored
  silently; the expected one is re-requested every ``item_retry_s``. After ``upload_timeout_s``
  without a message the manager goes idle without an ACK ("Operation timeout"). A MISSION_ACK
  with OPERATION_CANCELLED from the uploader ends the upload; UNSUPPORTED switches between
  MISSION_REQUEST_INT and MISSION_REQUEST.
* Downloads are stateful: a request must be for the next seq or repeat the last one, anything
  else aborts the download with MAV_MISSION_ERROR. An item repeated after the upload completed
  (the ground lost the ACK) gets the ACCEPTED ACK again.
* Every MISSION item goes through the firmware model (``firmware.model``, after
  ``parse_mavlink_mission_item``): a frame or command PX4 does not take gets its
  MAV_MISSION_RESULT (UNSUPPORTED_FRAME, UNSUPPORTED, INVALID_PARAM1, or ERROR for fence and
  rally commands) and ends the upload; what it takes is stored as ``format_mavlink_mission_item``
  returns it (frame 3 as 6, yaw wrapped into [0, 360), the params ``mission_item_s`` has). The
  plan id is the CRC of the items as sent (``crc32_for_mission_item``).
* A fence polygon vertex with fewer than 3 vertices is refused with MAV_MISSION_ERROR.

Not imitated: partial transfers (PX4 ignores them, as here), MissionFeasibility (the
navigator's checks after an accepted upload).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import Enum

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
    plan_crc32,
)
from .autopilot_storage import FENCE, MISSION, MISSION_TYPES, Engine

__all__ = ["Px4Engine"]

_FENCE_POLYGONS = (5001, 5002)


class _State(Enum):
    IDLE = "idle"
    SENDLIST = "download"
    GETLIST = "upload"


@dataclass(slots=True)
class _LinkManager:
    """One MavlinkMissionManager: the state of one link."""

    state: _State = _State.IDLE
    mission_type: int = MISSION
    partner: Peer | None = None
    transfer_seq: int = 0
    transfer_count: int = 0
    time_last_recv: float | None = None
    time_last_sent: float | None = None
    int_mode: bool = True
    staged: list[WireItem] = field(default_factory=list)
    sent: list[WireItem] = field(default_factory=list)
    staged_current: int = -1
    last_crc: int = 0


class Px4Engine(Engine):
    """PX4's autopilot side of the mission protocol (see the module docstring)."""

    flavour = Flavour.PX4

    def __init__(
        self,
        *,
        timeouts: Timeouts | None = None,
        capacity: dict[int, int] | None = None,
        failure: Failure | None = None,
        vehicle: Vehicle = Vehicle.PX4_MC,
        home: WireItem | None = None,
    ) -> None:
        super().__init__(timeouts=timeouts, capacity=capacity, failure=failure)
        self.target = Target(vehicle)
        """The firmware whose storage rules apply (``firmware.model``)."""
        self.home = home
        """The vehicle's home (HOME_POSITION); PX4 keeps none in the mission list."""
        self._links: dict[int, _LinkManager] = {}
        self._transfer_in_progress = False

    # ---- queries ----------------------------------------------------------------------------

    def items(self, mission_type: int) -> tuple[WireItem, ...]:
        stored = self.storage.items(mission_type)
        if mission_type != MISSION:
            return stored
        return tuple(replace(item, current=int(seq == self.current_seq)) for seq, item in enumerate(stored))

    def item_at(self, mission_type: int, seq: int) -> WireItem:
        item = self.storage.lists[mission_type].items[seq]
        if mission_type != MISSION:
            return item
        current = int(seq == self.current_seq)
        return item if item.current == current else replace(item, current=current)

    def load(self, mission_type: int, items: Sequence[WireItem], sent: Sequence[WireItem] | None = None) -> None:
        # The plan id is the CRC of the items as uploaded, which ``sent`` gives when they differ.
        crc_of = items if sent is None else sent
        self.storage.replace(mission_type, items, plan_crc32(crc_of) if items else 0)
        if mission_type == MISSION:
            self.current_seq = next((i for i, item in enumerate(items) if item.current), 0)

    def busy(self) -> bool:
        return self._transfer_in_progress

    def next_deadline(self) -> float | None:
        deadlines: list[float] = []
        for mgr in self._links.values():
            if mgr.state is _State.GETLIST and mgr.time_last_sent is not None:
                deadlines.append(mgr.time_last_sent + self.timeouts.item_retry_s)
            if mgr.state is not _State.IDLE and mgr.time_last_recv is not None:
                deadlines.append(mgr.time_last_recv + self.timeouts.upload_timeout_s)
        return min(deadlines, default=None)

    # ---- events -----------------------------------------------------------------------------

    def handle(self, event: Incoming, now: float) -> list[Outgoing]:
        mgr = self._links.setdefault(event.peer.link, _LinkManager())
        if isinstance(event, RequestList):
            return self._request_list(mgr, event, now)
        if isinstance(event, Request):
            mgr.int_mode = not event.legacy
            return self._request(mgr, event, now)
        if isinstance(event, Count):
            return self._count(mgr, event, now)
        if isinstance(event, Item):
            mgr.int_mode = not event.legacy
            return self._item(mgr, event, now)
        if isinstance(event, Ack):
            return self._ack_in(mgr, event, now)
        if isinstance(event, ClearAll):
            return self._clear(mgr, event, now)
        assert isinstance(event, WritePartial)
        return []  # PX4 has no handler for partial transfers

    def poll(self, now: float) -> list[Outgoing]:
        out: list[Outgoing] = []
        for mgr in self._links.values():
            retry_due = (
                mgr.time_last_sent is not None and now >= mgr.time_last_sent + self.timeouts.item_retry_s
            )
            stale = (
                mgr.time_last_recv is not None and now >= mgr.time_last_recv + self.timeouts.upload_timeout_s
            )
            if mgr.state is _State.GETLIST and retry_due and not stale:
                out.extend(self._send_request(mgr, now))
            elif mgr.state is not _State.IDLE and stale:
                assert mgr.partner is not None
                out.append(self._text(mgr.partner, Severity.CRITICAL, "Operation timeout"))
                if mgr.state is _State.GETLIST:
                    self._finished(mgr.mission_type, mgr.partner, Result.OPERATION_CANCELLED)
                mgr.state = _State.IDLE
                self._transfer_in_progress = False
            if mgr.state is _State.IDLE:
                mgr.time_last_sent = mgr.time_last_recv = None
        return out

    # ---- download ---------------------------------------------------------------------------

    def _request_list(self, mgr: _LinkManager, event: RequestList, now: float) -> list[Outgoing]:
        if mgr.state is _State.SENDLIST and mgr.transfer_seq == mgr.transfer_count:
            mgr.state = _State.IDLE  # all sent and the ACK lost: a quick reconnect may proceed
        if not (
            mgr.state is _State.IDLE
            or (mgr.state is _State.SENDLIST and mgr.mission_type == event.mission_type)
        ):
            return [self._text(event.peer, Severity.INFO, "Mission download request ignored, already active")]
        if event.mission_type not in MISSION_TYPES:
            return []
        if self._strikes(FailureMode.READ_LIST_NO_RESPONSE):
            return []
        mgr.time_last_recv = now
        mgr.state = _State.SENDLIST
        mgr.mission_type = event.mission_type
        mgr.transfer_seq = 0
        mgr.transfer_count = self.count(event.mission_type)
        mgr.partner = event.peer
        mgr.time_last_sent = now
        return [
            CountOut(event.peer, event.mission_type, mgr.transfer_count, self.opaque_id(event.mission_type))
        ]

    def _request(self, mgr: _LinkManager, event: Request, now: float) -> list[Outgoing]:
        if event.peer != mgr.partner:
            return [self._text(event.peer, Severity.CRITICAL, "WPM: REJ. CMD: partner id mismatch")]
        if mgr.state is _State.IDLE:
            return []  # "silently ignore this as some OSDs have buggy implementations"
        if mgr.state is _State.GETLIST:
            return [self._text(event.peer, Severity.CRITICAL, "WPM: REJ. CMD: Busy")]
        if event.mission_type != mgr.mission_type:
            return []
        mgr.time_last_recv = now
        seq = event.seq
        if seq == mgr.transfer_seq and mgr.transfer_seq < mgr.transfer_count:
            mgr.transfer_seq += 1
        elif seq != mgr.transfer_seq - 1:
            mgr.state = _State.IDLE
            return [
                self._ack(event.peer, mgr.mission_type, Result.ERROR),
                self._text(event.peer, Severity.CRITICAL, "WPM: REJ. CMD: Req. WP was unexpected"),
            ]
        count = self.count(mgr.mission_type)
        if seq >= count:
            mgr.state = _State.IDLE
            return [self._ack(event.peer, mgr.mission_type, Result.ERROR)]
        if self._strikes(FailureMode.READ_ITEM_NO_RESPONSE, seq):
            return []
        if self._strikes(FailureMode.READ_ITEM_ERROR_ACK, seq):
            mgr.state = _State.IDLE
            return [self._ack(event.peer, mgr.mission_type, self._failure_result())]
        mgr.time_last_sent = now
        if self._strikes(FailureMode.READ_ITEM_WRONG_SEQ, seq):
            wrong = seq + 1
            item = self.item_at(mgr.mission_type, wrong if wrong < count else seq)
            return [ItemOut(event.peer, mgr.mission_type, wrong, item, not mgr.int_mode)]
        return [
            ItemOut(event.peer, mgr.mission_type, seq, self.item_at(mgr.mission_type, seq), not mgr.int_mode)
        ]

    # ---- upload -----------------------------------------------------------------------------

    def _count(self, mgr: _LinkManager, event: Count, now: float) -> list[Outgoing]:
        peer, mission_type = event.peer, event.mission_type
        if mgr.state is _State.GETLIST:
            mgr.time_last_recv = now
            if mgr.transfer_seq == 0:
                return self._send_request(mgr, now)  # "looks like our MISSION_REQUEST was lost"
            return [
                self._text(peer, Severity.CRITICAL, "WPM: REJ. CMD: Busy"),
                self._ack(peer, mission_type, Result.ERROR),
            ]
        if mgr.state is _State.SENDLIST:
            return [
                self._text(peer, Severity.CRITICAL, "WPM: IGN MISSION_COUNT: Busy"),
                self._ack(peer, mission_type, Result.ERROR),
            ]
        mgr.time_last_recv = now
        if self._transfer_in_progress:
            return [self._ack(peer, mission_type, Result.ERROR)]
        if mission_type not in MISSION_TYPES:
            return [self._ack(peer, mission_type, Result.INVALID)]
        if self._strikes(FailureMode.WRITE_COUNT_NO_RESPONSE):
            return []
        if self._strikes(FailureMode.WRITE_COUNT_ERROR_ACK):
            return [self._ack(peer, mission_type, self._failure_result())]
        if event.count > self.storage.lists[mission_type].capacity:
            return [self._ack(peer, mission_type, Result.NO_SPACE)]
        if event.count == 0:
            self.storage.replace(mission_type, [], 0)
            if mission_type == MISSION:
                self.current_seq = 0
            self._finished(mission_type, peer, Result.ACCEPTED)
            return [self._ack(peer, mission_type, Result.ACCEPTED)]
        self._transfer_in_progress = True
        mgr.state = _State.GETLIST
        mgr.mission_type = mission_type
        mgr.partner = peer
        mgr.transfer_seq = 0
        mgr.transfer_count = event.count
        mgr.staged = []
        mgr.sent = []
        mgr.staged_current = -1
        return self._send_request(mgr, now)

    def _send_request(self, mgr: _LinkManager, now: float) -> list[Outgoing]:
        assert mgr.partner is not None
        mgr.time_last_sent = now
        seq = mgr.transfer_seq
        if self._strikes(FailureMode.WRITE_REQUEST_NO_RESPONSE, seq):
            return []
        if self._strikes(FailureMode.WRITE_REQUEST_ERROR_ACK, seq):
            result = self._failure_result()
            self._abort_upload(mgr, result)
            return [self._ack(mgr.partner, mgr.mission_type, result)]
        if self._strikes(FailureMode.WRITE_REQUEST_WRONG_SEQ, seq):
            seq += 1
        return [RequestOut(mgr.partner, mgr.mission_type, seq, legacy=not mgr.int_mode)]

    def _abort_upload(self, mgr: _LinkManager, result: int) -> None:
        assert mgr.partner is not None
        self._finished(mgr.mission_type, mgr.partner, result)
        mgr.state = _State.IDLE
        mgr.staged = []
        self._transfer_in_progress = False

    def _item(self, mgr: _LinkManager, event: Item, now: float) -> list[Outgoing]:
        peer = event.peer
        if event.mission_type != mgr.mission_type:
            return [self._ack(peer, event.mission_type, Result.ERROR)]
        if mgr.state is _State.IDLE:
            if mgr.transfer_seq == event.seq + 1 and mgr.partner == peer:
                # The ground lost our final ACK and sent the last item again.
                if self._strikes(FailureMode.WRITE_FINAL_ACK_NO_RESPONSE):
                    return []  # scripted: this vehicle never sends the final ACK
                return [self._ack(peer, mgr.mission_type, Result.ACCEPTED, mgr.last_crc)]
            return [
                self._text(peer, Severity.CRITICAL, "IGN MISSION_ITEM: No transfer"),
                self._ack(peer, event.mission_type, Result.ERROR),
            ]
        if mgr.state is _State.SENDLIST:
            return [
                self._text(peer, Severity.CRITICAL, "IGN MISSION_ITEM: Busy"),
                self._ack(peer, event.mission_type, Result.ERROR),
            ]
        mgr.time_last_recv = now
        if event.seq != mgr.transfer_seq:
            return []  # "Item sequence not expected, ignore item"
        item = event.item
        if mgr.mission_type == MISSION:
            refused = firmware.refusal(item, self.target)  # parse_mavlink_mission_item
            if refused is not None:
                self._abort_upload(mgr, refused.result)
                ack = self._ack(peer, mgr.mission_type, refused.result)
                if refused.result == Result.ERROR:  # check_failed: a fence or rally command
                    return [ack]
                return [self._text(peer, Severity.CRITICAL, "IGN MISSION_ITEM: Invalid item"), ack]
        if mgr.mission_type == FENCE and item.command in _FENCE_POLYGONS and not item.param1 >= 3:
            self._abort_upload(mgr, Result.ERROR)
            return [self._ack(peer, mgr.mission_type, Result.ERROR)]
        # The plan id is the CRC of what was sent; storage holds what a download returns.
        mgr.sent.append(item)
        mgr.staged.append(firmware.stored(item, self.target) if mgr.mission_type == MISSION else item)
        if item.current:
            mgr.staged_current = event.seq
        mgr.transfer_seq = event.seq + 1
        if (
            self._strikes(FailureMode.WRITE_MISSING_REQUESTS, mgr.transfer_seq)
            and mgr.transfer_seq < mgr.transfer_count
        ):
            mgr.transfer_count = mgr.transfer_seq  # a broken autopilot: ends early, keeps what it has
        if mgr.transfer_seq < mgr.transfer_count:
            return self._send_request(mgr, now)
        return self._complete(mgr, peer)

    def _complete(self, mgr: _LinkManager, peer: Peer) -> list[Outgoing]:
        mission_type = mgr.mission_type
        crc = plan_crc32(mgr.sent)
        mgr.state = _State.IDLE
        self._transfer_in_progress = False
        mgr.last_crc = crc
        if self._strikes(FailureMode.WRITE_FINAL_ACK_ERROR):
            result = self._failure_result()
            self._finished(mission_type, peer, result)
            return [self._ack(peer, mission_type, result)]
        if crc != self.opaque_id(mission_type):
            # "Only need to update if the mission actually changed" (by CRC alone)
            self.storage.replace(mission_type, mgr.staged, crc)
            if mission_type == MISSION:
                # No item flagged current: the navigator keeps the index it had, within the new
                # list (mission_base.cpp, MissionBase::updateMavlinkMission: current_seq < 0).
                kept = min(max(self.current_seq, 0), max(len(mgr.staged) - 1, 0))
                self.current_seq = mgr.staged_current if mgr.staged_current >= 0 else kept
        mgr.staged = []
        mgr.sent = []
        self._finished(mission_type, peer, Result.ACCEPTED)
        if self._strikes(FailureMode.WRITE_FINAL_ACK_NO_RESPONSE):
            return []
        return [self._ack(peer, mission_type, Result.ACCEPTED, crc)]

    def _ack_in(self, mgr: _LinkManager, event: Ack, now: float) -> list[Outgoing]:
        if event.peer != mgr.partner:
            return []
        if mgr.state is _State.SENDLIST and event.mission_type == mgr.mission_type:
            mgr.time_last_recv = now
            mgr.state = _State.IDLE
        elif mgr.state is _State.GETLIST:
            if event.result == Result.UNSUPPORTED:
                mgr.int_mode = not mgr.int_mode
                return self._send_request(mgr, now)
            if event.result == Result.OPERATION_CANCELLED:
                self._abort_upload(mgr, Result.OPERATION_CANCELLED)
        return []

    # ---- clear ------------------------------------------------------------------------------

    def _clear(self, mgr: _LinkManager, event: ClearAll, now: float) -> list[Outgoing]:
        if mgr.state is not _State.IDLE:
            return [self._text(event.peer, Severity.CRITICAL, "WPM: IGN CLEAR CMD: Busy")]
        mgr.time_last_recv = now
        types = MISSION_TYPES if event.mission_type == ANY_TYPE else (event.mission_type,)
        if any(t not in MISSION_TYPES for t in types):
            return [self._ack(event.peer, event.mission_type, Result.ERROR)]
        for t in types:
            self.storage.replace(t, [], 0)
            self._finished(t, event.peer, Result.ACCEPTED)
        if MISSION in types:
            self.current_seq = 0
        return [self._ack(event.peer, event.mission_type, Result.ACCEPTED)]
