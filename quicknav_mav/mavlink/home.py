"""The vehicle's home: HOME_POSITION, asked for the way each firmware answers.

Layer: adapters (mavlink). Imports ``errors``, ``messages``, the mission model's ``Position``
and the client (for its connection and its idea of who the autopilot is); no sockets or clock
of its own.

A PX4 mission has no home item, and neither has a WPL file without its home row: the first leg
(from home to the first waypoint) and every RTL leg (back to home) cannot be checked without the
vehicle's home. ``request_home`` asks for it:

1. MAV_CMD_REQUEST_MESSAGE (512) with param1 = 242 (HOME_POSITION), the current way.
   ArduPilot (``GCS_MAVLINK::handle_command_request_message``) ACKs ACCEPTED for any message it
   knows and sends the message afterwards, from its deferred queue; ``send_home_position``
   sends nothing while home is not set, so an ACCEPTED ACK alone proves nothing. PX4
   (``MavlinkReceiver::handle_request_message_command``) sends the message first, then
   ACCEPTED, or DENIED when it sent nothing (no valid home).
2. If nothing came within ``wait_s``: MAV_CMD_GET_HOME_POSITION (410), the deprecated command
   older firmware knows. ArduPilot (``handle_command_get_home_position``) answers FAILED
   without a home, else sends HOME_POSITION, then ACCEPTED; PX4 handles it as step 1.

``None`` means the vehicle did not say where home is (no GPS fix yet, or a firmware that
answers neither): the caller must then treat the legs from and to home as unchecked.
"""

from __future__ import annotations

import logging

from ..mission.model import AltFrame, Position
from .client import MissionClient
from .commands import autopilot_messages
from .messages import CommandAck, CommandLong, OtherMessage

__all__ = ["CMD_GET_HOME_POSITION", "CMD_REQUEST_MESSAGE", "MSG_HOME_POSITION", "request_home"]

log = logging.getLogger(__name__)

CMD_REQUEST_MESSAGE = 512
CMD_GET_HOME_POSITION = 410
MSG_HOME_POSITION = 242
MAV_RESULT_ACCEPTED = 0
_NO_HOME = {2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED"}


def request_home(client: MissionClient, *, wait_s: float = 1.0) -> Position | None:
    """The vehicle's home (AMSL altitude), or None when it does not give one.

    Args:
        client: the client on the vehicle's link (its target ids say who the autopilot is).
        wait_s: how long each of the two requests waits for HOME_POSITION, seconds.

    Raises:
        LinkError: the link failed (a timeout is not an error: it gives None).
    """
    for command, param1 in ((CMD_REQUEST_MESSAGE, float(MSG_HOME_POSITION)), (CMD_GET_HOME_POSITION, 0.0)):
        client.connection.send(
            CommandLong(
                target_system=client.target_system,
                target_component=client.target_component,
                command=command,
                params=(param1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            )
        )
        home = _wait_home(client, command, wait_s)
        if home is not None:
            return home
    log.info("the vehicle sent no HOME_POSITION (no home set yet, or not supported)")
    return None


def _wait_home(client: MissionClient, command: int, wait_s: float) -> Position | None:
    """HOME_POSITION from the autopilot within ``wait_s``; None on a refusing ACK or silence."""
    for message in autopilot_messages(client, wait_s):
        if isinstance(message, OtherMessage) and message.name == "HOME_POSITION":
            home = _position(message)
            if home is not None:
                return home
        elif isinstance(message, CommandAck) and message.command == command:
            if message.result in _NO_HOME:
                log.info("HOME_POSITION request answered %s", _NO_HOME[message.result])
                return None
            # ACCEPTED: PX4 sent it already, ArduPilot sends it next; keep waiting.
    return None


def _position(message: OtherMessage) -> Position | None:
    lat, lon, alt = (message.get(name) for name in ("latitude", "longitude", "altitude"))
    if not all(isinstance(value, int) for value in (lat, lon, alt)):
        return None
    assert isinstance(lat, int) and isinstance(lon, int) and isinstance(alt, int)
    if (lat, lon) == (0, 0) or not (
        -900_000_000 <= lat <= 900_000_000 and -1_800_000_000 <= lon <= 1_800_000_000
    ):
        return None  # not a position (ArduPilot never sends 0, 0; a hostile frame might)
    return Position(lat / 1e7, lon / 1e7, alt / 1000.0, AltFrame.AMSL)
