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
  protocol error. A timeout only counts a retry: the vehicle re-requests, we do not push items
  it did not ask for.
* WAIT_ACK (last item sent): re-requests are still served; ACCEPTED ends the upload. On a
  timeout the last item is sent again, because the final ACK may be what was lost (PX4 answers
  a repeated last item with the ACK again).
* In every state: MISSION_ACK with an error result ends the upload with ``UploadRejected``
  (except INVALID_SEQUENCE when ``ignore_invalid_sequence``, ArduPilot's noise for a duplicate
  item). With ``ignore_denied_once_started``, a DENIED after the vehicle asked us for items is
  held: ArduPilot sends it for a stale duplicated download request while our upload holds its
  lock. If the vehicle goes on requesting, it was noise; if it falls silent until the retries
  are spent, the upload fails with that DENIED rather than a timeout. ACCEPTED before the last item was sent is a
  ``RemoteProtocolError``. Spending the
  retries of one step gives ``TransferTimeout``; the counters restart at every new item.
* When we give up (timeout, protocol violation) we send MISSION_ACK(OPERATION_CANCELLED), the
  spec's cancel, so the vehicle does not stay busy with our dead upload. An error result from
  the vehicle needs no cancel: it has ended the transfer itself.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import LocalProtocolError, RemoteProtocolError, TransferTimeout
from .messages import MissionAck, MissionCount, MissionItemInt, MissionRequest, MissionResult
from .protocol_base import Machine, State, Step, TransferConfig, mission_result_error, type_name

__all__ = ["UploadMachine"]


class UploadMachine(Machine):
    """Upload of one complete wire list (seq 0..n-1, from ``codec.mission_to_wire``).

    Args:
        items: the wire items, ``items[i].seq == i``.
        mission_type: MISSION, FENCE or RALLY.
        target_system: the autopilot's system id.
        target_component: the autopilot's component id.
        config: timeouts and retries.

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
    ) -> None:
        super().__init__(mission_type, config or TransferConfig())
        for index, item in enumerate(items):
            if item.seq != index:
                raise LocalProtocolError(
                    f"wire item {index} has seq {item.seq}; items must be numbered 0..n-1"
                )
            if item.mission_type != mission_type:
                raise LocalProtocolError(f"wire item {index} is of another mission type")
        self.items = tuple(items)
        self.target_system = target_system
        self.target_component = target_component
        self.next_seq = 0  # the next seq not yet sent
        self.opaque_id = 0
        self.rerequests = 0  # re-requests since the last new item
        self.pending_denied = False  # a DENIED came after the vehicle asked for items
        self.rerequest_limit = 2 * self.config.retries

    @property
    def total(self) -> int:
        return len(self.items)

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
        self.deadline = now + self.config.timeout_s
        return Step(send=(self._count(),), deadline=self.deadline, progress=(0, self.total))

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
            self.next_seq += 1
            self.rerequests = 0
            self.state = State.WAIT_ACK if self.next_seq == self.total else State.SENDING
            self._progressed(now, self.config.timeout_s)
            return Step(send=(self.items[seq],), deadline=self.deadline, progress=(self.next_seq, self.total))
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
        self.deadline = now + self.config.timeout_s
        return Step(send=(self.items[seq],), deadline=self.deadline)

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
        if not self._retry(now, self.config.timeout_s):
            if self.state is State.WAIT_ACK:
                what = "all items sent, but no final MISSION_ACK"
            else:
                what = f"the autopilot stopped requesting items after {self.next_seq} of {self.total}"
            return self._fail(self._timeout_error(what), send=(self._cancel(),))
        if self.state is State.WAIT_ACK and self.config.ask_ack_again:
            # The final ACK may have been lost: PX4 answers a repeated last item with the ACK
            # again; ArduPilot ignores it (or sends INVALID_SEQUENCE, which is noise there).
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
