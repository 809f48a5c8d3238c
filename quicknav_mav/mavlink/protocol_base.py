"""Shared pieces of the transfer machines: config, events, ``Step``, result errors, base class.

Layer: adapters (mavlink). Imports only the standard library, ``errors``, ``mission.model`` and
``mavlink.messages``: no pymavlink, no sockets, no clock. Import the public names from
``mavlink.protocol``; the machines live in ``upload.py`` and ``download.py``.

How a machine is driven (``client.MissionClient`` does exactly this)::

    machine = UploadMachine(wire_items, mission_type, config=TransferConfig())
    step = machine.start(now)
    while not step.done:
        send every message in step.send
        wait for a message until step.deadline
        step = machine.handle(message, now)   # or machine.handle(TIMEOUT, now) at the deadline
    if step.error: raise step.error

Every call returns a ``Step``: the messages to send, the next deadline (monotonic seconds, None
when finished), progress ``(done, total)``, and, when finished, either success or the typed
error. A machine never raises for anything the peer does; it raises ``LocalProtocolError`` only
when it is driven wrongly (a call after it finished). Peer misbehaviour is a
``RemoteProtocolError``: a ``TransferTimeout`` when the retries are spent, a
``MissionResultError`` (``UploadRejected`` for an upload) for a MISSION_ACK with an error result.

Messages for another mission type, and every message the machine has no use for, are ignored:
they cannot change the state.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from ..errors import LocalProtocolError, MissionResultError, ProtocolError, UploadRejected
from ..mission.model import MissionType
from .messages import Message, MissionResult, positional_builder

__all__ = [
    "Machine",
    "RESULT_TEXT",
    "RetryTimer",
    "State",
    "Step",
    "TIMEOUT",
    "Timeout",
    "TransferConfig",
    "mission_result_error",
    "type_name",
]


@dataclass(frozen=True, slots=True)
class TransferConfig:
    """Timeouts and retries of one transfer. The defaults are the MAVLink devguide's.

    Attributes:
        timeout_s: the "default" timeout: for MISSION_COUNT, the first request, the gap between
            requests on upload, the final ACK and the clear ACK (devguide 1500 ms, QGC the same).
        item_timeout_s: wait before re-requesting an item on download (devguide 250 ms).
        retries: resends (or passive waits) allowed per step before giving up (devguide 5).
        ignore_invalid_sequence: treat MISSION_ACK(INVALID_SEQUENCE) during an upload as noise.
            ArduPilot sends it for a duplicated item and keeps going (QGC ignores it too); PX4
            aborts, so there it is an error.
        ignore_denied_once_started: treat MISSION_ACK(DENIED) as noise once the vehicle has
            requested an item of our upload. ArduPilot takes its single-writer lock at
            MISSION_COUNT, so a DENIED after it asked us for items answers something else: a
            duplicated request of our previous download, which it refuses while receiving.
        ask_ack_again: send the last item again when the final ACK is late (PX4 answers a
            repeated last item with the ACK again). ArduPilot answers an item once its upload is
            over with MISSION_ACK(ERROR) (``GCS_MAVLINK::handle_mission_item``: not receiving),
            which would end a good upload, so the client turns this off for ArduPilot.
        min_item_timeout_s: the floor of the adaptive item timer. The answer to the vehicle's
            last request is repeated (upload), and items are re-requested (download), after ``srtt + 4 * rttvar`` of the round trips measured on
            this transfer (RFC 6298), doubled per retry, never sooner than this floor
            (scheduling jitter on a busy computer) and never later than ``item_timeout_s``.
            One request at a time goes back to the fixed ``item_timeout_s`` once the link
            shows it delays or duplicates packets (see ``download.py``). Set it to
            ``item_timeout_s`` for the fixed devguide timer everywhere.
        download_window: requests outstanding at once on download; None (the default) lets
            the client choose by flavour (``link_peer.download_config``: 5 for ArduPilot, 1 for
            PX4), and a machine given None uses 1. 1 (one at a time) is what every autopilot
            accepts; PX4 ends a download with ERROR when a request arrives out of order
            (``MavlinkMissionManager::handle_mission_request_both``), which a lost or
            reordered request in a window would be. ArduPilot answers every request on its own
            (``MissionItemProtocol::handle_mission_request_int``: any seq below the count), so
            a window of 5, as MAVProxy keeps, is safe there.
        item_resends: on upload, how many times the item the vehicle asked for last is sent
            again on the adaptive item timer, before the vehicle asks again. PX4 ignores an
            item it does not expect (``handle_mission_item``: "Item sequence not expected") and
            ArduPilot answers it with INVALID_SEQUENCE and goes on, so a repeat is harmless,
            and when our item was lost it saves the vehicle's re-request period (PX4 250 ms,
            ArduPilot 1 s). 0 turns it off. The last item is repeated only with
            ``ask_ack_again``.
        busy_poll_s: during a transfer, how long a socket link (UDP, TCP) looks for the
            vehicle's next message in a loop before its ``recv`` sleeps (``link.BusyPoll``).
            Waking a sleeping receiver costs tens of microseconds, more than a vehicle on the
            same computer or network takes to answer, and a transfer is a chain of round trips:
            polling halves a 1,000-item transfer against such a vehicle (README, Performance).
            It costs CPU only while the vehicle answers within the window; a slower vehicle (a
            radio link, a simulator that reads MAVLink once per loop) turns it off after one
            window. 0 turns it off. Only the machines' driver reads it.
    """

    timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    retries: int = 5
    ignore_invalid_sequence: bool = False
    ask_ack_again: bool = True
    ignore_denied_once_started: bool = False
    min_item_timeout_s: float = 0.02
    download_window: int | None = None
    item_resends: int = 2
    busy_poll_s: float = 0.0005

    def __post_init__(self) -> None:
        if self.timeout_s <= 0 or self.item_timeout_s <= 0 or self.min_item_timeout_s <= 0:
            raise ValueError("timeouts must be positive")
        if self.busy_poll_s < 0:
            raise ValueError("the busy-poll window must be zero or more")
        if self.retries < 0 or self.item_resends < 0:
            raise ValueError("retries must be zero or more")
        if self.download_window is not None and self.download_window < 1:
            raise ValueError("the download window must be at least 1")


class RetryTimer:
    """RFC 6298's retransmission timer over measured request/answer round trips.

    ``sample`` only round trips whose request was sent once (Karn's rule: the answer to a
    repeated request cannot be matched to one sending). Before the first sample the timer is
    ``ceiling_s``, the devguide's fixed item timeout.
    """

    __slots__ = ("floor_s", "ceiling_s", "srtt_s", "rttvar_s", "_first")

    def __init__(self, floor_s: float, ceiling_s: float) -> None:
        self.floor_s = min(floor_s, ceiling_s)
        self.ceiling_s = ceiling_s
        self.srtt_s: float | None = None
        self.rttvar_s = 0.0
        self._first = ceiling_s  # timeout_s(0), kept up to date by sample()

    def sample(self, rtt_s: float) -> None:
        """Add one measured round trip (seconds)."""
        if rtt_s < 0:
            return
        srtt = self.srtt_s
        if srtt is None:
            srtt, rttvar = rtt_s, rtt_s / 2
        else:
            rttvar = 0.75 * self.rttvar_s + 0.25 * abs(srtt - rtt_s)
            srtt = 0.875 * srtt + 0.125 * rtt_s
        self.srtt_s, self.rttvar_s = srtt, rttvar
        self._first = min(self.ceiling_s, max(self.floor_s, srtt + 4 * rttvar))

    def fix(self, timeout_s: float) -> None:
        """From now on wait ``timeout_s`` (at most the ceiling) whatever is measured."""
        self.floor_s = min(timeout_s, self.ceiling_s)
        self._first = max(self._first, self.floor_s)

    def timeout_s(self, retry: int = 0) -> float:
        """How long to wait for an answer before the ``retry``-th repeat (0: the first wait)."""
        if not retry or self.srtt_s is None:
            return self._first
        return min(self.ceiling_s, self._first * (1 << min(retry, 16)))


@dataclass(frozen=True, slots=True)
class Timeout:
    """Event: the machine's deadline has passed."""


TIMEOUT = Timeout()


class State(Enum):
    """States of the transfer machines (each machine uses its own subset)."""

    IDLE = "idle"
    WAIT_COUNT = "wait-count"  # download: REQUEST_LIST sent
    RECEIVING = "receiving"  # download: requesting items one by one
    WAIT_FIRST_REQUEST = "wait-first-request"  # upload: COUNT sent
    SENDING = "sending"  # upload: serving requests
    WAIT_ACK = "wait-ack"  # upload: last item sent; clear: CLEAR_ALL sent
    DONE = "done"
    FAILED = "failed"

    # Members are singletons compared by identity: hashing by identity too (rather than Enum's
    # own ``hash(self._name_)``, a Python call) keeps the machines' transition-table lookups,
    # several per message, in C.
    __hash__ = object.__hash__


@dataclass(frozen=True, slots=True)
class Step:
    """What the driver must do next.

    Attributes:
        send: messages to send now, in order.
        deadline: when to call ``handle(TIMEOUT, now)``; None once finished.
        progress: (items done, items total), when it changed or at the end.
        done: the transfer is over (successfully unless ``error`` is set).
        error: the typed error, when the transfer failed.
    """

    send: tuple[Message, ...] = ()
    deadline: float | None = None
    progress: tuple[int, int] | None = None
    done: bool = False
    error: ProtocolError | None = None


# The machines return a ``Step`` for every message; built positionally (``positional_builder``),
# as the keyword ``__init__`` of a frozen dataclass costs twice as much.
_new_step = positional_builder(Step, ("send", "deadline", "progress", "done", "error"))


RESULT_TEXT: dict[int, str] = {
    MissionResult.ACCEPTED: "accepted",
    MissionResult.ERROR: "the autopilot reported a generic error (see its STATUSTEXT)",
    MissionResult.UNSUPPORTED_FRAME: "an item uses a coordinate frame the autopilot does not support",
    MissionResult.UNSUPPORTED: "the autopilot does not support an item's command, or this mission type",
    MissionResult.NO_SPACE: "the list has more items than the autopilot can store",
    MissionResult.INVALID: "an item has an invalid parameter",
    MissionResult.INVALID_PARAM1: "param1 of an item is invalid",
    MissionResult.INVALID_PARAM2: "param2 of an item is invalid",
    MissionResult.INVALID_PARAM3: "param3 of an item is invalid",
    MissionResult.INVALID_PARAM4: "param4 of an item is invalid",
    MissionResult.INVALID_PARAM5_X: "x (param5, latitude) of an item is invalid",
    MissionResult.INVALID_PARAM6_Y: "y (param6, longitude) of an item is invalid",
    MissionResult.INVALID_PARAM7: "z (param7, altitude) of an item is invalid",
    MissionResult.INVALID_SEQUENCE: "items arrived out of sequence",
    MissionResult.DENIED: "the autopilot refuses transfers now (another transfer is in progress, or "
    "it is busy); try again later",
    MissionResult.OPERATION_CANCELLED: "the autopilot cancelled the transfer",
}


def type_name(mission_type: int) -> str:
    """MISSION, FENCE, RALLY (or the number)."""
    try:
        return MissionType(mission_type).name
    except ValueError:
        return str(mission_type)


def mission_result_error(
    result: int, *, operation: str, mission_type: int, seq: int | None = None
) -> MissionResultError:
    """The typed error for a MISSION_ACK with a non-ACCEPTED result.

    Args:
        result: the MAV_MISSION_RESULT received.
        operation: "upload", "download" or "clear"; an upload gives ``UploadRejected``.
        mission_type: the list being transferred.
        seq: the last item sent or received when the ACK came, if any.
    """
    try:
        name = MissionResult(result).name
    except ValueError:
        name = "unknown MAV_MISSION_RESULT"
    text = RESULT_TEXT.get(result, "the autopilot gave a result this protocol version does not define")
    where = "" if seq is None else f" at seq {seq}"
    message = f"{operation} of the {type_name(mission_type)} list refused{where}: {name} ({result}): {text}"
    cls = UploadRejected if operation == "upload" else MissionResultError
    return cls(message, result=result, item=seq)


class Machine:
    """Shared driving logic: the transition table lookup, retries and the finished states."""

    operation = "transfer"
    # (state, event class) -> method name. Subclasses fill it; anything else is ignored.
    TABLE: dict[tuple[State, type], str] = {}

    def __init__(self, mission_type: int, config: TransferConfig) -> None:
        self.mission_type = mission_type
        self.config = config
        self.state = State.IDLE
        self.retries_used = 0
        self.total_retries = 0
        self.deadline: float | None = None
        self.error: ProtocolError | None = None

    @property
    def finished(self) -> bool:
        return self.state in (State.DONE, State.FAILED)

    def handle(self, event: Message | Timeout, now: float) -> Step:
        """Feed one received message, or ``TIMEOUT`` once ``now`` has reached the deadline."""
        state = self.state
        if state is State.DONE or state is State.FAILED or state is State.IDLE:
            raise LocalProtocolError(
                f"{self.operation} machine got {type(event).__name__} in state {state.value}"
            )
        if event is TIMEOUT or isinstance(event, Timeout):
            if self.deadline is not None and now < self.deadline:
                return self._wait()  # early wake-up: nothing is due yet
            return self.on_timeout(now)
        if getattr(event, "mission_type", self.mission_type) != self.mission_type:
            return self._wait()  # a stale message of another list
        method = self.TABLE.get((state, type(event)))
        if method is None:
            return self._wait()
        step: Step = getattr(self, method)(event, now)
        return step

    def early_reply(self, kind: type[Message], seq: int, mission_type: int) -> Message | None:
        """What ``handle`` will send first if the next message is a ``kind`` with this seq.

        A driver that sees an item or a request arrive (``frames.FramePeek``) may send this
        before decoding the message; it must then pass the message to ``handle`` all the same,
        and not send the object ``handle`` returns first again (it is the same object). None
        when the answer is not certain or there is none. Changes nothing.
        """
        return None

    def likely_reply(self) -> Message | None:
        """The ``early_reply`` to the message this machine most likely gets next, or None.

        The item or request it is waiting for is the likely next message; a driver may encode
        the answer ahead, while the vehicle is busy, and send those bytes when ``early_reply``
        returns this same object. Changes nothing the transfer depends on.
        """
        return None

    def on_timeout(self, now: float) -> Step:  # pragma: no cover - every machine overrides
        raise NotImplementedError

    def _wait(self, progress: tuple[int, int] | None = None) -> Step:
        return _new_step((), self.deadline, progress, False, None)

    def _sending(self, send: tuple[Message, ...], progress: tuple[int, int] | None = None) -> Step:
        """Send these, then wait until ``deadline`` (the usual step of a transfer under way)."""
        return _new_step(send, self.deadline, progress, False, None)

    def _retry(self, now: float, timeout_s: float) -> bool:
        """Count one retry and move the deadline; False when the retries are spent."""
        self.retries_used += 1
        self.total_retries += 1
        if self.retries_used > self.config.retries:
            return False
        self.deadline = now + timeout_s
        return True

    def _progressed(self, now: float, timeout_s: float) -> None:
        self.retries_used = 0
        self.deadline = now + timeout_s

    def _finish(self, send: tuple[Message, ...] = (), progress: tuple[int, int] | None = None) -> Step:
        self.state = State.DONE
        self.deadline = None
        return Step(send=send, progress=progress, done=True)

    def _fail(self, error: ProtocolError, send: tuple[Message, ...] = ()) -> Step:
        self.state = State.FAILED
        self.deadline = None
        self.error = error
        return Step(send=send, done=True, error=error)
