"""``CountMachine``: ask how long a list is and which plan it is, without reading it. No I/O.

Layer: adapters (mavlink). Imports ``download``, ``messages`` and ``protocol_base`` only.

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

Rules, a download's until its MISSION_COUNT: no MISSION_COUNT within ``timeout_s``: the
REQUEST_LIST is sent again, up to ``retries`` times, then ``TransferTimeout`` (after the
cancelling ACK). A MISSION_ACK with an error result (DENIED while the vehicle receives someone
else's upload) is ``MissionResultError``; an ACCEPTED one is a late duplicate of an earlier
transfer and ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

from .download import DownloadMachine
from .messages import MissionAck, MissionCount, MissionResult
from .protocol_base import State, Step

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


class CountMachine(DownloadMachine):
    """A download that ends at its MISSION_COUNT: MISSION_REQUEST_LIST, the count, the ACK.

    Retries, timeouts and error ACKs are the download's own (``DownloadMachine`` in state
    WAIT_COUNT); only the answer to MISSION_COUNT differs.

    Attributes after success:
        mark: the count and plan id.
    """

    operation = "count"
    TABLE = {(State.WAIT_COUNT, MissionCount): "_on_count", (State.WAIT_COUNT, MissionAck): "_on_ack"}

    mark: ListMark | None = None

    def _on_count(self, message: MissionCount, now: float) -> Step:
        self.mark = ListMark(message.count, message.opaque_id)
        self.opaque_id = message.opaque_id
        result = MissionResult.OPERATION_CANCELLED if message.count else MissionResult.ACCEPTED
        return self._finish(send=(self._ack(result),), progress=(0, 0))
