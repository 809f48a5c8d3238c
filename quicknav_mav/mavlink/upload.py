"""``UploadMachine``: send a list to the autopilot, pull-driven by its requests. No I/O.

Layer: adapters (mavlink). Imports ``errors``, ``messages`` and ``protocol_base`` only.

Rules (MAVLink devguide "Upload a Mission", MAVSDK's transfer client, QGroundControl):

* ``start`` sends MISSION_COUNT(n). Nothing is cleared first: there is no MISSION_CLEAR_ALL.
* WAIT_FIRST_REQUEST: a request for seq 0 (MISSION_REQUEST_INT, or the legacy MISSION_REQUEST
  that ArduPilot sends, answered with MISSION_ITEM_INT all the same) starts the items. A request
  for a later seq is ignored. If nothing comes within ``timeout_s`` the COUNT is sent again, up
  to ``retries`` times. With n = 0 an ACCEPTED ACK is the answer and ends the upload.
* SENDING: the vehicle drives. A request for the next seq sends that item (progress). A request
  for a seq already sent is answered again (the vehicle lost our item, or the request was
  duplicated); such re-requests have their own budget of ``2 * retries`` per item, so that a
  lossy link is not cut short while a vehicle stuck re-requesting one item still ends. A
  request ahead of the next seq is ignored (MAVSDK does the same); a request for seq >= n is a
  protocol error. A timeout only counts a retry: the vehicle re-requests, we never push an
  item it did not ask for.
* Repeats of the answer (``item_resends``, on the adaptive item timer of
  ``protocol_base.RetryTimer``, measured from our item to the vehicle's next request): when
  the vehicle has not asked for anything new a round trip after our item, the item it asked for
  last is sent again, up to ``item_resends`` times per request. If our item was lost this saves
  the vehicle's re-request period (PX4 250 ms, ArduPilot 1 s); if its next request was lost
  instead the repeat is ignored (PX4 drops an item it does not expect; ArduPilot answers
  INVALID_SEQUENCE, noise there). The last item is repeated so only with ``ask_ack_again``.
  Repeats are not retries: they never end an upload.
* WAIT_ACK (last item sent): re-requests are still served; ACCEPTED ends the upload. On a
  timeout the last item is sent again when ``ask_ack_again``, because the final ACK may be what
  was lost (PX4 answers a repeated last item with the ACK again).
* In every state: MISSION_ACK with an error result ends the upload with ``UploadRejected``
  (except INVALID_SEQUENCE when ``ignore_invalid_sequence``, ArduPilot's noise for a duplicate
  item). With ``ignore_denied_once_started``, a DENIED after the vehicle asked us for items is
  held: ArduPilot sends it for a stale duplicated download request while our upload holds its
  lock. If the vehicle goes on requesting, it was noise; if it falls silent until the retries
  are spent, the upload fails with that DENIED rather than a timeout. ACCEPTED before the last item was sent is a
  ``RemoteProtocolError``. Spending the
  retries of one step gives ``TransferTimeout``; the counters restart at every new item.
* ``guard`` (optional, the caller's: the in-flight re-planner's commit point): asked "may I
  write item k?" before the first sending of each item. When it says no, nothing from that item
  on is sent: the upload ends with ``UploadStopped`` (and the spec's cancel, which PX4 honours
  and ArduPilot ignores: it ends the upload by its own timeout). Re-sendings of an item already
  sent are never asked about: that item is written already.
* When we give up (timeout, protocol violation) we send MISSION_ACK(OPERATION_CANCELLED), the
  spec's cancel, so the vehicle does not stay busy with our dead upload. An error result from
  the vehicle needs no cancel: it has ended the transfer itself.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..errors import LocalProtocolError, RemoteProtocolError, TransferTimeout, UploadStopped
from .messages import Message, MissionAck, MissionCount, MissionItemInt, MissionRequest, MissionResult
from .protocol_base import (
    Machine,
    RetryTimer,
    State,
    Step,
    TransferConfig,
    mission_result_error,
    type_name,
)

__all__ = ["UploadMachine"]

_SERVING = frozenset({State.WAIT_FIRST_REQUEST, State.SENDING, State.WAIT_ACK})


class UploadMachine(Machine):
    """Upload of one complete wire list (seq 0..n-1, from ``codec.mission_to_wire``).

    Args:
        items: the wire items, ``items[i].seq == i``.
        mission_type: MISSION, FENCE or RALLY.
        target_system: the autopilot's system id.
        target_component: the autopilot's component id.
        config: timeouts and retries.
        guard: asked ``guard(seq)`` before item ``seq`` is first sent; False stops the upload
            there (``UploadStopped``). None: every item may be written.

    Attributes after success:
        opaque_id: the plan id from the final ACK (0 if the autopilot sends none).
    """

    operation = "upload"
    TABLE = {
        (State.WAIT_FIRST_REQUEST, MissionRequest): "_on_request",
        (State.WAIT_FIRST_REQUEST, MissionAck): "_on_ack",
        (State.SENDING, MissionRequest): "_on_request",
        (State.SENDING, MissionAck): "_on_ack",
        (State.WAIT_ACK, MissionRequest): "_on_request",
        (State.WAIT_ACK, MissionAck): "_on_ack",
    }

    def __init__(
        self,
        items: Sequence[MissionItemInt],
        mission_type: int,
        *,
        target_system: int = 1,
        target_component: int = 1,
        config: TransferConfig | None = None,
        guard: Callable[[int], bool] | None = None,
    ) -> None:
        super().__init__(mission_type, config or TransferConfig())
        self.guard = guard
        for index, item in enumerate(items):
            if item.seq != index:
                raise LocalProtocolError(
                    f"wire item {index} has seq {item.seq}; items must be numbered 0..n-1"
                )
            if item.mission_type != mission_type:
                raise LocalProtocolError(f"wire item {index} is of another mission type")
        self.items = tuple(items)
        self.total = len(self.items)
        """How many items the list has."""
        self.target_system = target_system
        self.target_component = target_component
        self.next_seq = 0  # the next seq not yet sent
        self.opaque_id = 0
        self.rerequests = 0  # re-requests since the last new item
        self.pending_denied = False  # a DENIED came after the vehicle asked for items
        self.rerequest_limit = 2 * self.config.retries
        self._last = len(self.items) - 1
        self.timer = RetryTimer(self.config.min_item_timeout_s, self.config.item_timeout_s)
        self.timeout_at: float | None = None  # the protocol timeout (``deadline`` may be sooner)
        self.resends = 0  # repeats of the answer made so far (all requests)
        self._answered = -1  # the seq of our latest answer
        self._answered_at = 0.0
        self._clean = False  # that answer was the first sending of its item (Karn's rule)
        self._repeats = 0  # repeats of that answer so far
        self._repeat_at: float | None = None

    @property
    def all_sent(self) -> bool:
        """Every item has been asked for and sent at least once (the final ACK is what is left)."""
        return bool(self.items) and self.next_seq == len(self.items)

    def _count(self) -> MissionCount:
        return MissionCount(
            target_system=self.target_system,
            target_component=self.target_component,
            count=self.total,
            mission_type=self.mission_type,
        )

    def start(self, now: float) -> Step:
        """Begin: send MISSION_COUNT."""
        if self.state is not State.IDLE:
            raise LocalProtocolError("upload machine started twice")
        self.state = State.WAIT_FIRST_REQUEST
        self.deadline = self.timeout_at = now + self.config.timeout_s
        self._answered_at, self._clean = now, True  # COUNT -> request 0 is a round trip too
        return Step(send=(self._count(),), deadline=self.deadline, progress=(0, self.total))

    def early_reply(self, kind: type[Message], seq: int, mission_type: int) -> Message | None:
        """The item a request for ``seq`` will be answered with (``_on_request``), if any."""
        if kind is not MissionRequest or mission_type != self.mission_type or seq >= self.total:
            return None
        if self.state not in _SERVING:
            return None
        if seq == self.next_seq:
            return self.items[seq] if self._may_write(seq) else None
        if seq < self.next_seq and self.rerequests < self.rerequest_limit:
            return self.items[seq]
        return None

    def _may_write(self, seq: int) -> bool:
        return self.guard is None or self.guard(seq)

    def likely_reply(self) -> Message | None:
        """The next item: what the vehicle's next request will most likely ask for."""
        if self.state in _SERVING and self.next_seq < len(self.items):
            return self.items[self.next_seq]
        return None

    def _answer(self, seq: int, now: float, *, first: bool) -> Step:
        """Send item ``seq`` (asked for), move the timeout, and arm its repeats."""
        self.timeout_at = now + self.config.timeout_s
        self._answered, self._answered_at, self._clean, self._repeats = seq, now, first, 0
        self._arm_repeat(now)
        progress = (self.next_seq, self.total) if first else None
        return self._sending((self.items[seq],), progress)

    def _arm_repeat(self, now: float) -> None:
        timeout_at = self.timeout_at
        assert timeout_at is not None
        config = self.config
        if self._repeats < config.item_resends and (config.ask_ack_again or self._answered != self._last):
            repeat_at = now + self.timer.timeout_s(self._repeats)
            self._repeat_at = repeat_at
            self.deadline = repeat_at if repeat_at < timeout_at else timeout_at
        else:
            self._repeat_at = None
            self.deadline = timeout_at

    def _on_request(self, request: MissionRequest, now: float) -> Step:
        seq = request.seq
        self.pending_denied = False  # the vehicle is still with us
        if seq >= self.total:
            return self._fail(
                RemoteProtocolError(
                    f"upload of the {type_name(self.mission_type)} list: the autopilot requested seq {seq}, "
                    f"but the list has {self.total} items",
                    item=seq,
                ),
                send=(self._cancel(),),
            )
        if seq == self.next_seq:
            if not self._may_write(seq):
                return self._fail(
                    UploadStopped(
                        f"upload of the {type_name(self.mission_type)} list stopped before item {seq}: "
                        f"items {seq} to {self.total - 1} were not sent",
                        item=seq,
                    ),
                    send=(self._cancel(),),
                )
            if self._clean:
                self.timer.sample(now - self._answered_at)  # our item (or COUNT) -> this request
            self.next_seq += 1
            self.rerequests = 0
            self.retries_used = 0
            self.state = State.WAIT_ACK if self.next_seq == self.total else State.SENDING
            return self._answer(seq, now, first=True)
        if seq > self.next_seq:
            return self._wait()  # ahead of what we sent: not a valid request, ignore it
        # A re-request means the vehicle is alive but lost our item (or its request was
        # duplicated): answer it and move the deadline. It costs from a separate, larger budget,
        # so that a lossy link is not cut short, yet a vehicle stuck in a loop still ends.
        self.rerequests += 1
        self.total_retries += 1
        if self.rerequests > self.rerequest_limit:
            return self._fail(
                self._timeout_error(f"seq {seq} was requested again too often ({self.rerequests} times)"),
                send=(self._cancel(),),
            )
        return self._answer(seq, now, first=False)

    def _on_ack(self, ack: MissionAck, now: float) -> Step:
        last = self.next_seq - 1 if self.next_seq else None
        if ack.result == MissionResult.ACCEPTED:
            if self.next_seq < self.total:
                return self._fail(
                    RemoteProtocolError(
                        f"upload of the {type_name(self.mission_type)} list: the autopilot sent ACCEPTED "
                        f"after {self.next_seq} of {self.total} items; the upload is not trustworthy",
                        item=last,
                    ),
                    send=(self._cancel(),),
                )
            if self._clean and self.total:
                self.timer.sample(now - self._answered_at)
            self.opaque_id = ack.opaque_id
            return self._finish(progress=(self.total, self.total))
        if ack.result == MissionResult.INVALID_SEQUENCE and self.config.ignore_invalid_sequence:
            return self._wait()
        if ack.result == MissionResult.DENIED and self.next_seq and self.config.ignore_denied_once_started:
            # Most likely the answer to a stale request: go on if the vehicle does, and fail with
            # this DENIED (not a timeout) if it falls silent for good.
            self.pending_denied = True
            return self._wait()
        return self._fail(
            mission_result_error(ack.result, operation="upload", mission_type=self.mission_type, seq=last)
        )

    def on_timeout(self, now: float) -> Step:
        assert self.timeout_at is not None
        if self._repeat_at is not None and self._repeat_at <= now < self.timeout_at:
            # A round trip has passed without a new request: repeat the answer.
            self._repeats += 1
            self.resends += 1
            self.total_retries += 1
            self._clean = False
            self._arm_repeat(now)
            return Step(send=(self.items[self._answered],), deadline=self.deadline)
        self._repeat_at = None
        self._clean = False  # whatever comes next may answer a repeat: no clean round trip
        step = self._on_protocol_timeout(now)
        self.timeout_at = self.deadline
        return step

    def _on_protocol_timeout(self, now: float) -> Step:
        if self.pending_denied and self.retries_used >= self.config.retries:
            last = self.next_seq - 1
            return self._fail(
                mission_result_error(
                    MissionResult.DENIED, operation="upload", mission_type=self.mission_type, seq=last
                ),
                send=(self._cancel(),),
            )
        if self.state is State.WAIT_FIRST_REQUEST:
            if not self._retry(now, self.config.timeout_s):
                return self._fail(
                    self._timeout_error("no request for the first item after MISSION_COUNT"),
                    send=(self._cancel(),),
                )
            return Step(send=(self._count(),), deadline=self.deadline)
        if self.state is State.WAIT_ACK and not self.config.ask_ack_again:
            # ArduPilot sends the final ACK once and answers a repeat with ERROR: after one
            # timeout nothing more can come, and the caller reads the list back at once (it was
            # written in place) rather than waiting out the retries (a flying vehicle waits on it).
            return self._fail(
                TransferTimeout(
                    f"upload of the {type_name(self.mission_type)} list timed out: all items sent, but no final "
                    f"MISSION_ACK within "
                    f"{self.config.timeout_s:g} s (ArduPilot sends it once)"
                ),
                send=(self._cancel(),),
            )
        if not self._retry(now, self.config.timeout_s):
            if self.state is State.WAIT_ACK:
                what = "all items sent, but no final MISSION_ACK"
            else:
                what = f"the autopilot stopped requesting items after {self.next_seq} of {self.total}"
            return self._fail(self._timeout_error(what), send=(self._cancel(),))
        if self.state is State.WAIT_ACK and self.config.ask_ack_again:
            # The final ACK may have been lost: PX4 answers a repeated last item with the ACK
            # again (ArduPilot would answer ERROR, hence ``ask_ack_again`` off there).
            return Step(send=(self.items[-1],), deadline=self.deadline)
        return self._wait()

    def _cancel(self) -> MissionAck:
        """The spec's cancel: MISSION_ACK(OPERATION_CANCELLED), so the vehicle goes idle."""
        return MissionAck(
            target_system=self.target_system,
            target_component=self.target_component,
            result=MissionResult.OPERATION_CANCELLED,
            mission_type=self.mission_type,
        )

    def _timeout_error(self, what: str) -> TransferTimeout:
        waited = self.config.timeout_s * (self.config.retries + 1)
        return TransferTimeout(
            f"upload of the {type_name(self.mission_type)} list timed out: {what} "
            f"({self.config.retries} retries, {waited:g} s); check the link and the autopilot's target ids",
            item=self.next_seq if self.next_seq < self.total else None,
        )
