"""``StreamRequest``: asking the autopilot for MISSION_CURRENT (and, in flight, GLOBAL_POSITION_INT)
on the daemon's own port.

Layer: edge (daemon), but pure: fed the time and COMMAND_ACKs, it says what to send and logs
what it got. The service sends and routes messages.

ArduCopter (and Heli, Blimp) streams nothing on a port nobody asked
(``GCS_MAVLink_Parameters.cpp``: SRn_EXT_STAT defaults to 0), and a ground station's requests
change only its own port: a companion that does not ask never hears MISSION_CURRENT, and
notices a new mission only at its next poll. So on every (re)connection the daemon asks:

1. MAV_CMD_SET_MESSAGE_INTERVAL (511) for MISSION_CURRENT (42) at ``rate_hz``, up to
   ``attempts`` times, each waiting ``timeout_s`` for the COMMAND_ACK;
2. if that is not ACCEPTED (or never acknowledged: older firmware, PX4, which has no
   MISSION_CURRENT stream to configure and sends it at 1 Hz anyway), REQUEST_DATA_STREAM for
   MAV_DATA_STREAM_EXTENDED_STATUS (the group that holds MISSION_CURRENT on ArduPilot) at the
   same rate. That message has no answer.

The log says which one the autopilot took (event ``stream_request``). HEARTBEAT, and the armed
state the daemon reads from it, is sent by both firmwares at 1 Hz unasked.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

from ..mavlink.messages import CommandAck, CommandLong, Message, OtherMessage

__all__ = ["StreamRequest"]

log = logging.getLogger("quicknav_mav.daemon")

MAV_CMD_SET_MESSAGE_INTERVAL = 511
MISSION_CURRENT_ID = 42
MAV_DATA_STREAM_EXTENDED_STATUS = 2
MAV_RESULT_ACCEPTED = 0
_RESULT_NAMES = {1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED", 5: "IN_PROGRESS"}


@dataclass(slots=True)
class StreamRequest:
    """One connection's request for MISSION_CURRENT (see the module docstring).

    Args:
        target: (sysid, compid) of the autopilot.
        rate_hz: the rate asked for.
        timeout_s: how long to wait for each COMMAND_ACK.
        attempts: SET_MESSAGE_INTERVAL tries before falling back.
    """

    target: tuple[int, int]
    rate_hz: float = 2.0
    timeout_s: float = 1.0
    attempts: int = 2
    message_id: int = MISSION_CURRENT_ID
    """The message asked for (in flight also GLOBAL_POSITION_INT, 33)."""
    stream_id: int = MAV_DATA_STREAM_EXTENDED_STATUS
    """Its REQUEST_DATA_STREAM group on ArduPilot (POSITION, 6, for GLOBAL_POSITION_INT)."""
    name: str = "MISSION_CURRENT"
    outcome: str | None = field(default=None, init=False)
    """None while asking; then ``set_message_interval`` or ``request_data_stream``."""
    _sent: int = field(default=0, init=False)
    _deadline: float | None = field(default=None, init=False)

    def start(self, now: float) -> list[Message]:
        """The first request to send."""
        return self._ask(now)

    def _ask(self, now: float) -> list[Message]:
        self._sent += 1
        self._deadline = now + self.timeout_s
        interval_us = 1_000_000.0 / self.rate_hz
        system, component = self.target
        return [
            CommandLong(
                command=MAV_CMD_SET_MESSAGE_INTERVAL,
                params=(float(self.message_id), interval_us, 0.0, 0.0, 0.0, 0.0, 0.0),
                target_system=system,
                target_component=component,
                confirmation=self._sent - 1,
            )
        ]

    def deadline(self) -> float | None:
        """When ``poll`` has something to do (None: done)."""
        return None if self.outcome is not None else self._deadline

    def poll(self, now: float) -> list[Message]:
        """Ask again, or fall back, when the ACK is overdue."""
        if self.outcome is not None or self._deadline is None or now < self._deadline:
            return []
        if self._sent < self.attempts:
            return self._ask(now)
        return self._fall_back("no COMMAND_ACK")

    def handle(self, message: Message) -> list[Message]:
        """Take a COMMAND_ACK (anything else is ignored)."""
        if self.outcome is not None or not isinstance(message, CommandAck):
            return []
        if (
            message.command != MAV_CMD_SET_MESSAGE_INTERVAL
            or (message.src_system, message.src_component) != self.target
        ):
            return []
        if message.result == MAV_RESULT_ACCEPTED:
            self.outcome = "set_message_interval"
            log.info(
                "%s requested at %g Hz with MAV_CMD_SET_MESSAGE_INTERVAL: accepted",
                self.name,
                self.rate_hz,
                extra={
                    "event": "stream_request",
                    "method": self.outcome,
                    "rate_hz": self.rate_hz,
                    "stream": self.name,
                    "attempts": self._sent,
                },
            )
            return []
        return self._fall_back(
            f"SET_MESSAGE_INTERVAL answered {_RESULT_NAMES.get(message.result, message.result)}"
        )

    def _fall_back(self, why: str) -> list[Message]:
        self.outcome = "request_data_stream"
        log.info(
            "%s: %s; asked with REQUEST_DATA_STREAM (group %d at %g Hz, which has no answer); the poll "
            "every poll_interval still catches what the stream misses",
            self.name,
            why,
            self.stream_id,
            self.rate_hz,
            extra={
                "event": "stream_request",
                "method": self.outcome,
                "rate_hz": self.rate_hz,
                "why": why,
                "stream": self.name,
                "attempts": self._sent,
            },
        )
        system, component = self.target
        fields = (
            ("target_system", system),
            ("target_component", component),
            ("req_stream_id", self.stream_id),
            ("req_message_rate", max(1, round(self.rate_hz))),
            ("start_stop", 1),
        )
        return [OtherMessage(name="REQUEST_DATA_STREAM", fields=fields)]
