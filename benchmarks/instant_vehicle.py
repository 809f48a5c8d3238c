"""A vehicle that answers at once, in the client's own thread: the client's CPU and nothing else.

``InstantVehicle`` is a ``Link`` (no socket, no thread, no clock): each frame the client sends is
answered by frames the vehicle encoded in advance, queued for the client's next ``recv``. It
speaks just enough of the mission protocol for a clean upload and download (MISSION_COUNT ->
requests -> ACK; REQUEST_LIST -> COUNT -> items on request), as the mock autopilot does without
faults, so a run of the transfer client against it measures the client's own work per message:
deterministic, with no wake-ups, sockets or other process, which ``valgrind --tool=callgrind``
counts the same whatever else the machine is doing.

Its own work per frame is a few byte reads and a list append (no decoding): the same for every
version of the client, so a difference between two versions is the client's.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

from quicknav_mav.errors import LinkClosed, LinkTimeout
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.messages import (
    MissionAck,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionResult,
)

__all__ = ["InstantVehicle"]

_V2, _V1 = 0xFD, 0xFE
_COUNT, _REQUEST_INT, _REQUEST, _ITEM_INT, _LIST, _ACK = 44, 51, 40, 73, 43, 47


class InstantVehicle:
    """The vehicle's end of a link, answering each frame as it is sent.

    Args:
        stored: the wire list it holds (``mission_to_wire`` numbering), served on download.
        client: (system, component) of the client, the target of every answer.
    """

    def __init__(self, stored: tuple[MissionItemInt, ...], client: tuple[int, int] = (255, 190)) -> None:
        codec = MavCodec(1, 1)
        system, component = client
        to = {"target_system": system, "target_component": component}
        self._items = [codec.encode(replace(item, target_system=system, target_component=component)) for item in stored]
        self._count = codec.encode(MissionCount(count=len(stored), **to))
        self._requests: list[bytes] = []
        self._to = to
        self._codec = codec
        self._ack = codec.encode(MissionAck(result=MissionResult.ACCEPTED, **to))
        self._upload_count = 0
        self._expected = 0  # the seq of the upload item it asked for last
        self._queue: deque[bytes] = deque()
        self._closed = False
        self.frames_in = 0
        for seq in range(len(stored)):
            self._request(seq)

    def reset(self) -> None:
        """Forget the last run (open again, nothing queued), keeping the frames encoded."""
        self._queue.clear()
        self._closed = False
        self._upload_count = 0
        self._expected = 0
        self.frames_in = 0

    def _request(self, seq: int) -> bytes:
        while len(self._requests) <= seq:
            self._requests.append(self._codec.encode(MissionRequest(seq=len(self._requests), target_system=self._to["target_system"], target_component=self._to["target_component"])))
        return self._requests[seq]

    @property
    def closed(self) -> bool:
        return self._closed

    def send(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosed("instant vehicle: closed")
        self.frames_in += 1
        if data[0] == _V2:
            msgid, payload = data[7] | (data[8] << 8) | (data[9] << 16), data[10:-2]
        elif data[0] == _V1:
            msgid, payload = data[5], data[6:-2]
        else:
            return
        payload = payload + bytes(40)  # MAVLink 2 trims trailing zeros
        if msgid == _COUNT:
            self._upload_count = payload[0] | (payload[1] << 8)
            self._expected = 0
            self._queue.append(self._request(0) if self._upload_count else self._ack)
        elif msgid == _ITEM_INT:
            seq = payload[28] | (payload[29] << 8)
            if seq != self._expected:
                return  # a repeat of an item it has (the client's timer fired): PX4 ignores it
            self._expected = seq + 1
            self._queue.append(self._request(seq + 1) if seq + 1 < self._upload_count else self._ack)
        elif msgid == _LIST:
            self._queue.append(self._count)
        elif msgid in (_REQUEST_INT, _REQUEST):
            seq = payload[0] | (payload[1] << 8)
            if seq < len(self._items):
                self._queue.append(self._items[seq])
        # HEARTBEAT, the final ACK of a download: nothing to answer

    def recv(self, timeout_s: float) -> bytes:
        if self._closed:
            raise LinkClosed("instant vehicle: closed")
        if not self._queue:
            raise LinkTimeout(f"instant vehicle: nothing to say in {timeout_s:g} s")
        return self._queue.popleft()

    def close(self) -> None:
        self._closed = True

