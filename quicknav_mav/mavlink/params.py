"""Reading a vehicle's parameters: PARAM_REQUEST_READ out, PARAM_VALUE back.

Layer: adapters (mavlink). Drives a ``MavConnection`` (through a ``MissionClient``'s) with its
clock; encodes with ``messages.OtherMessage`` (pymavlink stays in ``codec``).

The parameter protocol (MAVLink devguide "Parameter Protocol"; ArduPilot
``libraries/GCS_MAVLink/GCS_Param.cpp`` ``handle_param_request_read`` / ``param_io_timer``;
PX4 ``src/modules/mavlink/mavlink_parameters.cpp`` ``MavlinkParametersManager::handle_message``):

* a read by name is PARAM_REQUEST_READ with ``param_index`` -1; the answer is PARAM_VALUE with
  the name, the value, its MAV_PARAM_TYPE, the count and the index;
* a name the vehicle does not have is **not answered** (ArduPilot returns when
  ``AP_Param::find`` fails; PX4's ``send_param(PARAM_INVALID)`` sends nothing): the reader asks
  again a few times, then takes it as absent, never as an error;
* PX4 puts integer parameters into the float field **byte for byte**
  (``MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE``: ``param_get`` copies the int32's bits);
  ArduPilot sends their value converted to float (``GCS_MAVLINK::mav_param_type``). The
  reader decodes by the autopilot's flavour.
* answers may come on their own (another ground station's PARAM_SET is broadcast); any
  PARAM_VALUE from the target with a wanted name counts.

Requests are sent in one burst and re-sent for the names still missing, so reading the five or
six parameters the flight model needs costs one round trip on a good link.
"""

from __future__ import annotations

import logging
import math
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from ..errors import LinkTimeout
from ..flight import DEFAULTS, Vehicle, VehicleParams, alias_names, vehicle_from_heartbeat, vehicle_label
from .client import MissionClient
from .messages import Message, OtherMessage
from .wire_items import Flavour

__all__ = ["ParamReading", "decode_param_value", "read_parameters", "read_vehicle_params"]

log = logging.getLogger(__name__)

# MAV_PARAM_TYPE values that hold integers.
_INTEGER_TYPES = {1: "<B", 2: "<b", 3: "<H", 4: "<h", 5: "<I", 6: "<i"}
_REAL32 = 9


@dataclass(frozen=True, slots=True)
class ParamReading:
    """What the vehicle answered.

    Attributes:
        values: name -> value for every name it answered.
        missing: names it did not answer after every retry (absent on this firmware).
        requests: PARAM_REQUEST_READ messages sent.
    """

    values: dict[str, float]
    missing: tuple[str, ...]
    requests: int


def _name_of(raw: object) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return str(raw).split("\0", 1)[0].strip()


def decode_param_value(message: OtherMessage, flavour: Flavour) -> tuple[str, float] | None:
    """(name, value) of a PARAM_VALUE, or None when it is something else or unusable.

    PX4 integers are the float field's bytes reinterpreted; ArduPilot's are plain floats.
    """
    if message.name != "PARAM_VALUE":
        return None
    name = _name_of(message.get("param_id", ""))
    value = message.get("param_value")
    kind = message.get("param_type", _REAL32)
    if not name or not isinstance(value, int | float) or not isinstance(kind, int):
        return None
    number = float(value)
    if flavour is Flavour.PX4 and kind in _INTEGER_TYPES:
        bits = struct.pack("<f", number)
        number = float(struct.unpack(_INTEGER_TYPES[kind], bits[: struct.calcsize(_INTEGER_TYPES[kind])])[0])
    if not math.isfinite(number):
        return None
    return name, number


def _request(name: str, target_system: int, target_component: int) -> Message:
    return OtherMessage(
        name="PARAM_REQUEST_READ",
        fields=(
            ("target_system", target_system),
            ("target_component", target_component),
            ("param_id", name.encode("ascii")),
            ("param_index", -1),
        ),
    )


def read_parameters(
    client: MissionClient,
    names: Iterable[str],
    *,
    either: Iterable[tuple[str, ...]] = (),
    timeout_s: float = 1.0,
    attempts: int = 3,
    on_message: Callable[[Message], None] | None = None,
) -> ParamReading:
    """Read ``names`` from the vehicle behind ``client`` (a ``MissionClient``).

    Args:
        client: the connected client (its connection, autopilot, clock, target ids and
            flavour are used).
        names: the parameters to read (at most 16 characters each).
        either: groups of names of which the vehicle has one (a parameter under its old and
            its new name): once one of a group is answered, the others are not waited for.
        timeout_s: how long to wait for answers after each burst of requests, seconds.
        attempts: bursts before a name counts as missing.
        on_message: given every other message that arrives meanwhile (a daemon must not lose
            what the link shows while it reads).

    Raises:
        LinkTimeout: no HEARTBEAT from the vehicle (to learn its flavour), before any request.
        LinkClosed, LinkError: the transport failed.
    """
    flavour = client.flavour
    wanted = list(dict.fromkeys(n.strip().upper() for n in names))
    for name in wanted:
        if not 0 < len(name) <= 16:
            raise ValueError(f"parameter name {name!r} must be 1 to 16 characters")
    partners: dict[str, tuple[str, ...]] = {}
    for group in either:
        members = tuple(n.strip().upper() for n in group)
        for member in members:
            partners[member] = members
    values: dict[str, float] = {}

    def settled(name: str) -> bool:
        return any(n in values for n in partners.get(name, (name,)))

    requests = 0
    for attempt in range(attempts):
        missing = [n for n in wanted if not settled(n)]
        if not missing:
            break
        if attempt:
            log.info("asking again for %s", ", ".join(missing))
        for name in missing:
            client.connection.send(_request(name, client.target_system, client.target_component))
            requests += 1
        deadline = client.clock.monotonic() + timeout_s
        while not all(settled(n) for n in wanted):
            left = deadline - client.clock.monotonic()
            if left <= 0:
                break
            try:
                batch = client.connection.recv(left)
            except LinkTimeout:
                break
            for message in batch:
                decoded = (
                    decode_param_value(message, flavour)
                    if isinstance(message, OtherMessage) and client.autopilot.accept(message)
                    else None
                )
                if decoded is not None and decoded[0] in wanted:
                    values[decoded[0]] = decoded[1]
                elif on_message is not None:
                    on_message(message)
    missing_names = tuple(n for n in wanted if not settled(n))
    if missing_names:
        log.info(
            "the vehicle has no %s (no PARAM_VALUE after %d requests)", ", ".join(missing_names), attempts
        )
    return ParamReading(values=values, missing=missing_names, requests=requests)


def read_vehicle_params(
    client: MissionClient,
    vehicle: Vehicle | None = None,
    *,
    timeout_s: float = 1.0,
    on_message: Callable[[Message], None] | None = None,
) -> VehicleParams | None:
    """The flight model's parameters as the vehicle has them (defaults for any it lacks).

    Args:
        client: the connected client.
        vehicle: the vehicle type; None learns it from the HEARTBEAT (autopilot and type).
        timeout_s: how long to wait for each burst's answers, seconds.
        on_message: given every other message meanwhile (``read_parameters``).

    Returns:
        The parameters, with ``source`` "the vehicle"; None when the HEARTBEAT names an
        autopilot the flight model does not know (neither ArduPilot nor PX4).
    """
    if vehicle is None:
        heartbeat = client.heartbeat or client.wait_heartbeat()
        vehicle = vehicle_from_heartbeat(heartbeat.autopilot, heartbeat.type)
        if vehicle is None:
            log.warning(
                "HEARTBEAT autopilot %d type %d: no flight model for it; legs are checked as straight lines",
                heartbeat.autopilot,
                heartbeat.type,
            )
            return None
    # A firmware has a parameter under its old name or its new one: ask for both, wait for one.
    aliases = alias_names(vehicle)
    names = [row.name for row in DEFAULTS[vehicle]] + list(aliases)
    either = [(alias, target) for alias, target in aliases.items()]
    reading = read_parameters(client, names, either=either, timeout_s=timeout_s, on_message=on_message)
    absent = [n for n in reading.missing if n not in aliases]
    if absent:
        log.warning("%s has no %s: the firmware defaults are used for them", vehicle_label(vehicle), ", ".join(absent))
    return VehicleParams.from_mapping(vehicle, reading.values, source="the vehicle")
