"""``send_command``: a COMMAND_LONG to the autopilot, repeated until it answers.

Layer: adapters (mavlink). Drives the client's connection and clock; no sockets of its own.

The command protocol (``mavlink.io/en/services/command.html``): the sender repeats a command
whose COMMAND_ACK did not come, with ``confirmation`` counting the repeats; the commands this
sends (MAV_CMD_DO_SET_MISSION_CURRENT, MAV_CMD_DO_SET_MODE) do the same thing twice, so a lost
ACK costs nothing but the repeat. Messages other than the ACK that arrive meanwhile are handed
to ``observe`` (the daemon keeps its vehicle state from them).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence

from ..errors import LinkTimeout
from .client import MissionClient
from .messages import CommandAck, CommandLong, Message

__all__ = ["autopilot_messages", "send_command"]

log = logging.getLogger(__name__)


def send_command(
    client: MissionClient,
    command: int,
    params: Sequence[float],
    *,
    wait_s: float = 0.5,
    attempts: int = 3,
    observe: Callable[[Message], None] | None = None,
    again: Callable[[], bool] | None = None,
) -> int | None:
    """Send ``command`` until its COMMAND_ACK comes; its MAV_RESULT, or None if none came.

    Args:
        client: the client on the vehicle's link (its target ids and trust pin are used).
        params: param1..param7 (missing ones are 0).
        wait_s: how long each attempt waits for the ACK, seconds.
        attempts: how many times it is sent.
        observe: gets every other accepted message meanwhile.
        again: asked before each repeat; False stops (the command may no longer be wanted).

    Raises:
        LinkError: the link failed.
    """
    padded = [float(p) for p in params][:7] + [0.0] * max(7 - len(params), 0)
    values = (padded[0], padded[1], padded[2], padded[3], padded[4], padded[5], padded[6])
    for attempt in range(attempts):
        if attempt and again is not None and not again():
            log.info("command %d not repeated: no longer wanted", command)
            return None
        client.connection.send(
            CommandLong(
                target_system=client.target_system,
                target_component=client.target_component,
                command=command,
                params=values,
                confirmation=attempt,
            )
        )
        for message in autopilot_messages(client, wait_s):
            if isinstance(message, CommandAck) and message.command == command:
                return message.result
            if observe is not None:
                observe(message)
    log.info("no COMMAND_ACK for command %d after %d attempts", command, attempts)
    return None


def autopilot_messages(client: MissionClient, wait_s: float) -> Iterator[Message]:
    """Every message from the autopilot (the client's trust pin) for ``wait_s`` seconds.

    Raises:
        LinkError: the link failed.
    """
    clock = client.clock
    deadline = clock.monotonic() + wait_s
    while (remaining := deadline - clock.monotonic()) > 0:
        try:
            batch = client.connection.recv(remaining)
        except LinkTimeout:
            return
        for message in batch:
            if client.autopilot.accept(message):
                yield message
