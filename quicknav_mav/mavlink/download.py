"""``DownloadMachine`` and ``ClearMachine``: read or clear a list on the autopilot. No I/O.

Layer: adapters (mavlink). Imports ``errors``, ``messages`` and ``protocol_base`` only.

Download rules (devguide "Download a Mission", MAVSDK, QGroundControl, MAVProxy); we drive the
retries:

* ``start`` sends MISSION_REQUEST_LIST. WAIT_COUNT: MISSION_COUNT(n) answers it; with n = 0 we
  send MISSION_ACK(ACCEPTED) and are done, otherwise we request seq 0. No answer within
  ``timeout_s``: the REQUEST_LIST is sent again, up to ``retries`` times.
* RECEIVING: we request items with MISSION_REQUEST_INT, in seq order, ``download_window`` at a
  time (1 unless told: one request, its item, the next request; the client gives ArduPilot 5,
  see ``TransferConfig`` and ``link_peer.download_config``). An item we asked for and do not have yet (MISSION_ITEM_INT, or the legacy
  float MISSION_ITEM) is kept and the next unrequested seq asked for; after the last we send
  MISSION_ACK(ACCEPTED). An item we have already is a duplicate and is ignored; one we did not
  ask for is ignored too (ArduPilot pushes seq 0 when home moves). A request whose item does
  not come is sent again on the adaptive item timer (``protocol_base.RetryTimer``: the round
  trips measured so far, doubled per retry, between ``min_item_timeout_s`` and
  ``item_timeout_s``), up to ``retries`` times for that item (each item has its own count).
  One request at a time falls back to the fixed ``item_timeout_s`` at the first copy of an
  item we already have: PX4 ends a download when a repeated request arrives after the next one,
  which only a link that reorders can do, and such a link shows itself by delivering late or
  double copies. A
  repeated MISSION_COUNT with the same n (the answer to a repeated REQUEST_LIST) is ignored; a
  different n means the list changed on the vehicle mid-read: ``RemoteProtocolError``.
* Any state: MISSION_ACK with an error result (DENIED while the vehicle receives someone
  else's upload...) ends it with ``MissionResultError``; an ACCEPTED ACK is not part of a
  download and is ignored (a late duplicate of an earlier upload's ACK). When the retries are
  spent we tell the vehicle with MISSION_ACK(OPERATION_CANCELLED) and fail with
  ``TransferTimeout``.

Clear rules: ``start`` sends MISSION_CLEAR_ALL; MISSION_ACK(ACCEPTED) ends it; an error result
gives ``MissionResultError``; no answer within ``timeout_s``: sent again, up to ``retries``.
"""

from __future__ import annotations

from ..errors import LocalProtocolError, RemoteProtocolError, TransferTimeout
from .messages import (
    Message,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    MissionResult,
    positional_builder,
)
from .protocol_base import (
    Machine,
    RetryTimer,
    State,
    Step,
    TransferConfig,
    mission_result_error,
    type_name,
)

__all__ = ["ClearMachine", "DownloadMachine"]

# One request per item: built positionally (``messages.positional_builder``), with the defaults
# of ``MissionRequest`` for the rest (not legacy; the codec stamps our own ids).
_new_request = positional_builder(
    MissionRequest,
    ("target_system", "target_component", "seq", "mission_type", "legacy", "src_system",
     "src_component", "mavlink_version"),
)  # fmt: skip


class DownloadMachine(Machine):
    """Download of one list.

    Args:
        mission_type: MISSION, FENCE or RALLY.
        target_system: the autopilot's system id.
        target_component: the autopilot's component id.
        config: timeouts, retries and the request window.

    Attributes after success:
        items: the wire items, seq 0..n-1.
        opaque_id: the plan id from MISSION_COUNT (0 if the autopilot sends none).
        legacy_items: how many items came as the float MISSION_ITEM.
    """

    operation = "download"
    TABLE = {
        (State.WAIT_COUNT, MissionCount): "_on_count",
        (State.WAIT_COUNT, MissionAck): "_on_ack",
        (State.RECEIVING, MissionCount): "_on_count",
        (State.RECEIVING, MissionItemInt): "_on_item",
        (State.RECEIVING, MissionAck): "_on_ack",
    }

    def __init__(
        self,
        mission_type: int,
        *,
        target_system: int = 1,
        target_component: int = 1,
        config: TransferConfig | None = None,
    ) -> None:
        super().__init__(mission_type, config or TransferConfig())
        self.target_system = target_system
        self.target_component = target_component
        self.count: int | None = None
        self.received: list[MissionItemInt | None] = []
        self.done_count = 0
        self.opaque_id = 0
        self.legacy_items = 0
        # A repeated request that arrives after the next one ends a PX4 download (it takes only
        # the next seq or the last one again). That needs a link that reorders packets, which
        # also shows as a copy of an item we already have (the link delayed or duplicated
        # something). So one request at a time is repeated on the adaptive timer only until
        # the first such copy, then on the devguide's fixed item timeout; a window (a vehicle
        # that answers each request on its own) keeps the adaptive timer throughout.
        self.timer = RetryTimer(self.config.min_item_timeout_s, self.config.item_timeout_s)
        self.link_reorders = False
        self._next_seq = 0  # the lowest seq never requested
        self._window = self.config.download_window or 1
        # Outstanding requests: seq -> [first sent, retries so far, due]; in request order.
        self._pending: dict[int, list[float]] = {}
        self._started_at = 0.0
        self._early: MissionRequest | None = None  # announced by ``early_reply``, not booked yet

    @property
    def items(self) -> tuple[MissionItemInt, ...]:
        if self.state is not State.DONE:
            raise LocalProtocolError("download not finished")
        return tuple(item for item in self.received if item is not None)

    def _targets(self) -> dict[str, int]:
        return {"target_system": self.target_system, "target_component": self.target_component}

    def _request_list(self) -> MissionRequestList:
        return MissionRequestList(mission_type=self.mission_type, **self._targets())

    def _request(self, seq: int) -> MissionRequest:
        early = self._early
        if early is not None and early.seq == seq:
            self._early = None
            return early  # already sent by the driver (``early_reply``)
        return _new_request(self.target_system, self.target_component, seq, self.mission_type, False, 0, 0, 2)

    def early_reply(self, kind: type[Message], seq: int, mission_type: int) -> Message | None:
        """The request that item ``seq`` arriving will send (``_on_item``), if any.

        An item we asked for and do not have frees one place in the window, which the next
        unrequested seq takes; the last item is answered with the final ACK instead, and an
        item we did not ask for (or have already) with nothing.
        """
        if kind is not MissionItemInt or mission_type != self.mission_type or seq not in self._pending:
            return None
        return self.likely_reply()

    def likely_reply(self) -> MissionRequest | None:
        """The request that the next item we asked for will send (items come in request order)."""
        count = self.count
        pending = self._pending
        if self.state is not State.RECEIVING or count is None or not pending or self.done_count + 1 >= count:
            return None
        following = self._next_seq
        if following >= count or len(pending) - 1 >= self._window:
            return None
        early = self._early
        if early is None or early.seq != following:
            early = self._early = self._request(following)
        return early

    def _ack(self, result: int) -> MissionAck:
        return MissionAck(result=result, mission_type=self.mission_type, **self._targets())

    def start(self, now: float) -> Step:
        """Begin: send MISSION_REQUEST_LIST."""
        if self.state is not State.IDLE:
            raise LocalProtocolError("download machine started twice")
        self.state = State.WAIT_COUNT
        self.deadline = now + self.config.timeout_s
        self._started_at = now
        return Step(send=(self._request_list(),), deadline=self.deadline)

    def _on_count(self, message: MissionCount, now: float) -> Step:
        if self.state is State.RECEIVING:
            if message.count == self.count:
                return self._wait()
            return self._fail(
                RemoteProtocolError(
                    f"download of the {type_name(self.mission_type)} list: the count changed from "
                    f"{self.count} to {message.count} during the download; the list changed on the "
                    "vehicle, download again"
                ),
                send=(self._ack(MissionResult.OPERATION_CANCELLED),),
            )
        if self.retries_used == 0:
            self.timer.sample(now - self._started_at)  # REQUEST_LIST -> COUNT: a first round trip
        self.count = message.count
        self.opaque_id = message.opaque_id
        if message.count == 0:
            return self._finish(send=(self._ack(MissionResult.ACCEPTED),), progress=(0, 0))
        self.state = State.RECEIVING
        self.retries_used = 0
        self.received = [None] * message.count
        send = self._fill_window(now)
        return Step(send=send, deadline=self.deadline, progress=(0, message.count))

    def _fill_window(self, now: float) -> tuple[MissionRequest, ...]:
        """Requests for the next seqs, up to the window; moves the deadline."""
        assert self.count is not None
        pending = self._pending
        due = now + self.timer.timeout_s()
        seq = self._next_seq
        if not pending and seq < self.count and self._window == 1:  # one at a time: the usual case
            self._next_seq = seq + 1
            pending[seq] = [now, 0.0, due]
            self.deadline = due
            return (self._request(seq),)
        sent: list[MissionRequest] = []
        while len(pending) < self._window and self._next_seq < self.count:
            seq = self._next_seq
            self._next_seq += 1
            pending[seq] = [now, 0.0, due]
            sent.append(self._request(seq))
        self.deadline = min(entry[2] for entry in pending.values()) if pending else None
        return tuple(sent)

    def _on_item(self, item: MissionItemInt, now: float) -> Step:
        assert self.count is not None
        entry = self._pending.pop(item.seq, None)
        if entry is None:
            if not self.link_reorders and item.seq < self.count and self.received[item.seq] is not None:
                self._saw_a_copy()
            return self._wait()  # a duplicate, or an item we did not ask for
        if entry[1] == 0:
            self.timer.sample(now - entry[0])  # Karn: only a request sent once is a clean sample
        self.received[item.seq] = item
        self.done_count += 1
        self.legacy_items += item.legacy
        done = self.done_count
        if done == self.count:
            return self._finish(send=(self._ack(MissionResult.ACCEPTED),), progress=(done, self.count))
        send = self._fill_window(now)
        return self._sending(send, (done, self.count))

    def _saw_a_copy(self) -> None:
        """A copy of an item we have: this link delays or duplicates, so it may reorder."""
        self.link_reorders = True
        if self._window == 1:
            self.timer.fix(self.config.item_timeout_s)

    def _on_ack(self, ack: MissionAck, now: float) -> Step:
        if ack.result == MissionResult.ACCEPTED:
            return self._wait()
        seq = self._lowest_missing() if self.state is State.RECEIVING else None
        return self._fail(
            mission_result_error(ack.result, operation="download", mission_type=self.mission_type, seq=seq)
        )

    def _lowest_missing(self) -> int:
        return min(self._pending, default=self.done_count)

    def on_timeout(self, now: float) -> Step:
        if self.state is State.WAIT_COUNT:
            if self._retry(now, self.config.timeout_s):
                return Step(send=(self._request_list(),), deadline=self.deadline)
            what = "no MISSION_COUNT in answer to MISSION_REQUEST_LIST"
            waited = self.config.timeout_s * (self.config.retries + 1)
            return self._give_up(what, waited, None)
        resend: list[MissionRequest] = []
        for seq, entry in self._pending.items():
            if entry[2] > now:
                continue
            entry[1] += 1
            self.total_retries += 1
            if entry[1] > self.config.retries:
                return self._give_up(f"item {seq} of {self.count} never arrived", now - entry[0], seq)
            entry[2] = now + self.timer.timeout_s(int(entry[1]))
            resend.append(self._request(seq))
        self.deadline = min(entry[2] for entry in self._pending.values())
        return Step(send=tuple(resend), deadline=self.deadline)

    def _give_up(self, what: str, waited_s: float, item: int | None) -> Step:
        return self._fail(
            TransferTimeout(
                f"download of the {type_name(self.mission_type)} list timed out: {what} "
                f"({self.config.retries} retries, {waited_s:.3g} s); check the link and the target ids",
                item=item,
            ),
            send=(self._ack(MissionResult.OPERATION_CANCELLED),),
        )


class ClearMachine(Machine):
    """MISSION_CLEAR_ALL for one list, until the autopilot acknowledges it."""

    operation = "clear"
    TABLE = {(State.WAIT_ACK, MissionAck): "_on_ack"}

    def __init__(
        self,
        mission_type: int,
        *,
        target_system: int = 1,
        target_component: int = 1,
        config: TransferConfig | None = None,
    ) -> None:
        super().__init__(mission_type, config or TransferConfig())
        self.target_system = target_system
        self.target_component = target_component

    def _clear(self) -> MissionClearAll:
        return MissionClearAll(
            target_system=self.target_system,
            target_component=self.target_component,
            mission_type=self.mission_type,
        )

    def start(self, now: float) -> Step:
        """Begin: send MISSION_CLEAR_ALL."""
        if self.state is not State.IDLE:
            raise LocalProtocolError("clear machine started twice")
        self.state = State.WAIT_ACK
        self.deadline = now + self.config.timeout_s
        return Step(send=(self._clear(),), deadline=self.deadline)

    def _on_ack(self, ack: MissionAck, now: float) -> Step:
        if ack.result == MissionResult.ACCEPTED:
            return self._finish(progress=(0, 0))
        return self._fail(mission_result_error(ack.result, operation="clear", mission_type=self.mission_type))

    def on_timeout(self, now: float) -> Step:
        if self._retry(now, self.config.timeout_s):
            return Step(send=(self._clear(),), deadline=self.deadline)
        waited = self.config.timeout_s * (self.config.retries + 1)
        return self._fail(
            TransferTimeout(
                f"clear of the {type_name(self.mission_type)} list timed out: no MISSION_ACK "
                f"({self.config.retries} retries, {waited:g} s)"
            )
        )
