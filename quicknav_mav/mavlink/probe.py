"""``CountMachine``: ask how long a list is and which plan it is, without reading it. No I/O.

Layer: adapters (mavlink). Imports ``errors``, ``messages`` and ``protocol_base`` only.

The first exchange of a download and nothing more: MISSION_REQUEST_LIST, answered with
MISSION_COUNT (``count``, and ``opaque_id``: the plan id, PX4's CRC32 of the list; 0 where the
autopilot sends none, as ArduPilot does). It is what a poll needs to tell whether a list changed
since it was last read, for three datagrams instead of two per item.

The download is then closed, as the mission protocol lets a ground station end one: with
MISSION_ACK(OPERATION_CANCELLED) (MISSION_ACK(ACCEPTED) for an empty list, which a download
ends with too). That ACK matters on PX4: a REQUEST_LIST puts the link's mission manager into
SENDLIST, where a ground station's upload on that link is refused and which otherwise ends
only after the protocol timeout with a CRITICAL "Operation timeout"; an ACK from the download's
partner with the same mission type sends it back to IDLE whatever the result
(``mavlink_mission.cpp``: ``handle_mission_request_list``, ``handle_mission_ack``, ``send``).
ArduPilot keeps no download state and ignores a ground station's MISSION_ACK.

Rules: no MISSION_COUNT within ``timeout_s``: the REQUEST_LIST is sent again, up to
``retries`` times, then ``TransferTimeout`` (after the cancelling ACK). A MISSION_ACK with an
error result (DENIED while the vehicle receives someone else's upload) is
``MissionResultError``; an ACCEPTED one is a late duplicate of an earlier transfer and ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import LocalProtocolError, TransferTimeout
from .messages import MissionAck, MissionCount, MissionRequestList, MissionResult
from .protocol_base import Machine, State, Step, TransferConfig, mission_result_error, type_name

__all__ = ["CountMachine", "ListMark"]


@dataclass(frozen=True, slots=True)
class ListMark:
    """What MISSION_COUNT says about a list on the vehicle.

    Attributes:
        count: items on the wire (ArduPilot's home at seq 0 included).
        opaque_id: the plan id (0: the autopilot gives none).
    """

    count: int
    opaque_id: int


class CountMachine(Machine):
    """MISSION_REQUEST_LIST, its MISSION_COUNT, and the ACK that ends the download there.

    Attributes after success:
        mark: the count and plan id.
    """

    operation = "count"
    TABLE = {(State.WAIT_COUNT, MissionCount): "_on_count", (State.WAIT_COUNT, MissionAck): "_on_ack"}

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
        self.mark: ListMark | None = None

    def _targets(self) -> dict[str, int]:
        return {"target_system": self.target_system, "target_component": self.target_component}

    def _request_list(self) -> MissionRequestList:
        return MissionRequestList(mission_type=self.mission_type, **self._targets())

    def _ack(self, result: int) -> MissionAck:
        return MissionAck(result=result, mission_type=self.mission_type, **self._targets())

    def start(self, now: float) -> Step:
        """Begin: send MISSION_REQUEST_LIST."""
        if self.state is not State.IDLE:
            raise LocalProtocolError("count machine started twice")
        self.state = State.WAIT_COUNT
        self.deadline = now + self.config.timeout_s
        return Step(send=(self._request_list(),), deadline=self.deadline)

    def _on_count(self, message: MissionCount, now: float) -> Step:
        self.mark = ListMark(message.count, message.opaque_id)
        result = MissionResult.OPERATION_CANCELLED if message.count else MissionResult.ACCEPTED
        return self._finish(send=(self._ack(result),), progress=(0, 0))

    def _on_ack(self, ack: MissionAck, now: float) -> Step:
        if ack.result == MissionResult.ACCEPTED:
            return self._wait()
        return self._fail(
            mission_result_error(ack.result, operation="download", mission_type=self.mission_type)
        )

    def on_timeout(self, now: float) -> Step:
        if self._retry(now, self.config.timeout_s):
            return Step(send=(self._request_list(),), deadline=self.deadline)
        waited = self.config.timeout_s * (self.config.retries + 1)
        return self._fail(
            TransferTimeout(
                f"count of the {type_name(self.mission_type)} list timed out: no MISSION_COUNT in "
                f"answer to MISSION_REQUEST_LIST ({self.config.retries} retries, {waited:.3g} s); "
                "check the link and the target ids"
            ),
            send=(self._ack(MissionResult.OPERATION_CANCELLED),),
        )
