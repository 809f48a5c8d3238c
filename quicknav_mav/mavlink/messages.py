"""The MAVLink messages quicknav-mav speaks, as frozen value objects.

Layer: adapters (mavlink). Pure data: imports only the standard library and ``mission.model``;
never pymavlink (``codec.py`` is the one place that maps these to and from pymavlink classes).

Every message carries ``src_system``/``src_component``: on a decoded message they come from the
frame header; on a message we build they are ignored (the codec stamps its own ids). Fields keep
their wire meaning and wire units (``x``/``y`` of ``MissionItemInt`` are the int32 values,
degE7 or metres*1e4 or raw). Floats may be NaN here, because they are wire values; the mission
model turns NaN into None.

Anything not typed here decodes to ``OtherMessage`` (name and fields), and an ``OtherMessage``
can be encoded by name, so the mock autopilot can send any message without this module growing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from enum import IntEnum
from typing import TYPE_CHECKING, Any, TypeVar

from ..mission.model import MissionType

__all__ = [
    "AutopilotVersion",
    "CommandAck",
    "CommandLong",
    "Heartbeat",
    "INT32_UNSET",
    "Message",
    "MavAutopilot",
    "MissionAck",
    "MissionClearAll",
    "MissionCount",
    "MissionCurrent",
    "MissionItemInt",
    "MissionItemReached",
    "MissionRequest",
    "MissionRequestList",
    "MissionResult",
    "OtherMessage",
    "StatusText",
    "is_for",
    "positional_builder",
]

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

_M = TypeVar("_M", bound="DataclassInstance")

INT32_UNSET = 2**31 - 1
"""INT32_MAX: MISSION_ITEM_INT's "unset" value for x/y (the float fields use NaN)."""


class MissionResult(IntEnum):
    """MAV_MISSION_RESULT, the ``type`` field of MISSION_ACK."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


class MavAutopilot(IntEnum):
    """The MAV_AUTOPILOT values that change how missions are numbered."""

    GENERIC = 0
    ARDUPILOTMEGA = 3
    INVALID = 8
    PX4 = 12


@dataclass(frozen=True, slots=True, kw_only=True)
class Message:
    """Base of every message: the sender's ids (from the frame header on decode)."""

    src_system: int = 0
    src_component: int = 0
    mavlink_version: int = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class Heartbeat(Message):
    """HEARTBEAT (0). ``autopilot`` is MAV_AUTOPILOT, ``type`` MAV_TYPE."""

    type: int = 2
    autopilot: int = MavAutopilot.GENERIC
    base_mode: int = 0
    custom_mode: int = 0
    system_status: int = 4
    mavlink_version_field: int = 3


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionRequestList(Message):
    """MISSION_REQUEST_LIST (43): start a download."""

    target_system: int
    target_component: int
    mission_type: int = MissionType.MISSION


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionCount(Message):
    """MISSION_COUNT (44): the number of items (download answer, or upload start)."""

    target_system: int
    target_component: int
    count: int
    mission_type: int = MissionType.MISSION
    opaque_id: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionRequest(Message):
    """MISSION_REQUEST_INT (51), or the legacy MISSION_REQUEST (40) when ``legacy``."""

    target_system: int
    target_component: int
    seq: int
    mission_type: int = MissionType.MISSION
    legacy: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItemInt(Message):
    """MISSION_ITEM_INT (73) in wire units; a legacy MISSION_ITEM (39) decodes to this too.

    ``x``/``y`` are int32: degE7 in global frames, metres*1e4 in local frames, raw values in
    MAV_FRAME_MISSION; ``INT32_UNSET`` means unset. ``legacy`` says the peer sent the float
    MISSION_ITEM (its floats were converted to these ints on decode).
    """

    target_system: int
    target_component: int
    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = MissionType.MISSION
    legacy: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionAck(Message):
    """MISSION_ACK (47). ``result`` is the message's ``type`` field (MAV_MISSION_RESULT)."""

    target_system: int
    target_component: int
    result: int = MissionResult.ACCEPTED
    mission_type: int = MissionType.MISSION
    opaque_id: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionClearAll(Message):
    """MISSION_CLEAR_ALL (45)."""

    target_system: int
    target_component: int
    mission_type: int = MissionType.MISSION


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionCurrent(Message):
    """MISSION_CURRENT (42) with its extension fields (0 when the sender omits them)."""

    seq: int
    total: int = 0
    mission_state: int = 0
    mission_mode: int = 0
    mission_id: int = 0
    fence_id: int = 0
    rally_points_id: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItemReached(Message):
    """MISSION_ITEM_REACHED (46)."""

    seq: int


@dataclass(frozen=True, slots=True, kw_only=True)
class CommandLong(Message):
    """COMMAND_LONG (76)."""

    target_system: int
    target_component: int
    command: int
    confirmation: int = 0
    params: tuple[float, float, float, float, float, float, float] = (0.0,) * 7


@dataclass(frozen=True, slots=True, kw_only=True)
class CommandAck(Message):
    """COMMAND_ACK (77)."""

    command: int
    result: int
    progress: int = 0
    result_param2: int = 0
    target_system: int = 0
    target_component: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class AutopilotVersion(Message):
    """AUTOPILOT_VERSION (148). ``capabilities`` is a MAV_PROTOCOL_CAPABILITY bitmask."""

    capabilities: int
    flight_sw_version: int = 0
    middleware_sw_version: int = 0
    os_sw_version: int = 0
    board_version: int = 0
    vendor_id: int = 0
    product_id: int = 0
    uid: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class StatusText(Message):
    """STATUSTEXT (253). ``severity`` is MAV_SEVERITY; ``text`` at most 50 characters."""

    severity: int
    text: str


@dataclass(frozen=True, slots=True, kw_only=True)
class OtherMessage(Message):
    """Any message not typed above: its MAVLink name and its fields in wire units."""

    name: str
    fields: tuple[tuple[str, object], ...] = field(default=())

    def get(self, key: str, default: object = None) -> object:
        for name, value in self.fields:
            if name == key:
                return value
        return default


def is_for(message: Message, system: int, component: int) -> bool:
    """True when a message's target fields (if it has any) address ``system``/``component``.

    Target 0 is a broadcast and matches anyone, as the MAVLink routing rules say.
    """
    target_system = getattr(message, "target_system", 0)
    target_component = getattr(message, "target_component", 0)
    return target_system in (0, system) and target_component in (0, component)


def positional_builder(cls: type[_M], names: Sequence[str]) -> Callable[..., _M]:
    """A constructor of ``cls`` taking every field positionally, in the order of ``names``.

    For the codec's decoders, which build one message per received frame: a frozen dataclass's
    ``__init__`` parses keywords and sets each field through ``object.__setattr__``, about
    3 us for a MISSION_ITEM_INT; this one sets the slots directly (about 1.3 us). The object is
    the same in every way (equality, hash, repr), and it does no validation, exactly like
    ``__init__``. ``names`` must list every field once.

    Raises:
        ValueError: ``names`` is not a permutation of the class's fields.
    """
    known = [f.name for f in fields(cls)]
    if sorted(names) != sorted(known):
        raise ValueError(f"{cls.__name__}: fields {sorted(known)}, not {sorted(names)}")
    namespace: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    lines = [f"def build({', '.join(names)}):", "    obj = _new(_cls)"]
    for index, name in enumerate(names):
        namespace[f"_set{index}"] = getattr(cls, name).__set__  # the slot's member descriptor
        lines.append(f"    _set{index}(obj, {name})")
    lines.append("    return obj")
    exec("\n".join(lines), namespace)  # noqa: S102 - generated from field names only, as dataclasses does
    builder: Callable[..., _M] = namespace["build"]
    return builder
