"""The mission model: immutable, lossless items and missions.

Layer: core (mission). Imports only the standard library, ``errors`` and the generated
``commands_table``; never ``geo``, pymavlink or any I/O.

Conventions, decided once here so no adapter has to guess:

* **Seq numbering.** Home always owns seq 0, whether or not the mission knows a home.
  ``Mission.items[i]`` has seq ``i + 1``. DO_JUMP targets (param1) and DO_SET_ROI waypoint
  indexes in the model are in this seq space. This is ArduPilot's wire numbering, the QGC WPL 110
  file numbering and QGroundControl's internal numbering; the PX4 codec and a WPL file without a
  home row shift by one at their boundary, nowhere else.
* **Home.** ``Mission.home`` is the raw seq-0 item (ArduPilot's home, a WPL file's row 0, or a
  NAV_WAYPOINT built from a ``.plan``'s ``plannedHomePosition``), kept exactly as read so it can be
  written back bit for bit. ``Mission.home_position`` gives the usable home position, if any.
* **Fields mirror MISSION_ITEM_INT.** ``x``/``y``/``z`` are latitude (deg), longitude (deg) and
  altitude (m) in the global frames, metres in local frames and raw values in MAV_FRAME_MISSION.
  The codec does the degE7 and metre*1e4 scaling. ``frame`` and ``command`` are plain ints so that
  unknown values survive; ``Frame`` and ``Command`` name the known ones.
* **Unset is None.** A NaN param or coordinate (a ``null`` in ``.plan``) is ``None`` here, so that
  equality works; the codec and the formats turn it into NaN and back.
* **Extras.** Keys a file format carries that the model does not know (``.plan``'s
  ``AltitudeMode``, ``MISSION_ITEM_ID``...) ride along in ``MissionItem.extras`` as JSON text and
  are re-emitted unchanged. They take part in equality but never in ``wire_fields()``.
* **Complex items.** A ``.plan`` ComplexItem (survey, CorridorScan) is flattened into ordinary
  items that each carry ``block`` = the index of a ``ComplexBlock`` that keeps the original JSON.
  Items in a block are never edited.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from enum import Enum, IntEnum
from typing import Any

from ..errors import InvalidMissionError
from .commands_table import COMMANDS

__all__ = [
    "AltFrame",
    "Command",
    "ComplexBlock",
    "Extras",
    "FlightPlan",
    "Frame",
    "HOME_SEQ",
    "Mission",
    "MissionItem",
    "MissionType",
    "NO_EXTRAS",
    "PlanSettings",
    "Position",
    "alt_frame_of",
    "command_name",
    "has_location",
    "is_destination",
    "is_global_frame",
]

HOME_SEQ = 0
"""Seq of the home slot. ``Mission.items[i]`` has seq ``i + 1``."""


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: the three independent item lists an autopilot stores."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


class Frame(IntEnum):
    """MAV_FRAME values that appear in missions. Items store the raw int."""

    GLOBAL = 0
    LOCAL_NED = 1
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    LOCAL_ENU = 4
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6
    LOCAL_OFFSET_NED = 7
    BODY_NED = 8
    BODY_OFFSET_NED = 9
    GLOBAL_TERRAIN_ALT = 10
    GLOBAL_TERRAIN_ALT_INT = 11


class AltFrame(Enum):
    """What an altitude is measured from. The _INT frame variants are synonyms."""

    AMSL = "amsl"
    RELATIVE = "relative"
    TERRAIN = "terrain"


_ALT_FRAMES: dict[int, AltFrame] = {
    Frame.GLOBAL: AltFrame.AMSL,
    Frame.GLOBAL_INT: AltFrame.AMSL,
    Frame.GLOBAL_RELATIVE_ALT: AltFrame.RELATIVE,
    Frame.GLOBAL_RELATIVE_ALT_INT: AltFrame.RELATIVE,
    Frame.GLOBAL_TERRAIN_ALT: AltFrame.TERRAIN,
    Frame.GLOBAL_TERRAIN_ALT_INT: AltFrame.TERRAIN,
}


def alt_frame_of(frame: int) -> AltFrame | None:
    """The altitude reference of a global frame, or None for local and unknown frames."""
    return _ALT_FRAMES.get(frame)


def is_global_frame(frame: int) -> bool:
    """True when x/y are latitude/longitude in degrees."""
    return frame in _ALT_FRAMES


class Command(IntEnum):
    """MAV_CMD values the product treats specially. Items store the raw int."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TURNS = 18
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_LOITER_TO_ALT = 31
    NAV_ARC_WAYPOINT = 36
    NAV_SPLINE_WAYPOINT = 82
    NAV_VTOL_TAKEOFF = 84
    NAV_VTOL_LAND = 85
    NAV_DELAY = 93
    CONDITION_DELAY = 112
    CONDITION_CHANGE_ALT = 113
    CONDITION_DISTANCE = 114
    CONDITION_YAW = 115
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_LAND_START = 189
    DO_SET_ROI_LOCATION = 195
    DO_SET_ROI = 201
    DO_SET_CAM_TRIGG_DIST = 206
    DO_RETURN_PATH_START = 188
    JUMP_TAG = 600
    DO_JUMP_TAG = 601
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


def command_name(command: int) -> str:
    """MAVLink's name for a command without the MAV_CMD_ prefix, or ``"CMD_<n>"``."""
    entry = COMMANDS.get(command)
    return entry[0] if entry else f"CMD_{command}"


def has_location(command: int) -> bool:
    """MAVLink's ``hasLocation``: params 5-7 are a position. Unknown commands: False."""
    entry = COMMANDS.get(command)
    return bool(entry and entry[1])


def is_destination(command: int) -> bool:
    """MAVLink's ``isDestination`` together with ``hasLocation``: the vehicle flies there."""
    entry = COMMANDS.get(command)
    return bool(entry and entry[1] and entry[2])


@dataclass(frozen=True, slots=True)
class Extras:
    """Immutable, hashable key -> JSON value map for format keys the model does not know.

    Values are stored as canonical JSON text so that equality and hashing are exact.
    """

    pairs: tuple[tuple[str, str], ...] = ()

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Extras:
        """Build from a mapping of JSON-serialisable values, keeping the mapping's key order."""
        return cls(tuple((str(k), json.dumps(v, allow_nan=True)) for k, v in values.items()))

    def to_dict(self) -> dict[str, Any]:
        """The values as Python objects, in their original order."""
        return {k: json.loads(v) for k, v in self.pairs}

    def get(self, key: str, default: Any = None) -> Any:
        for k, v in self.pairs:
            if k == key:
                return json.loads(v)
        return default

    def __bool__(self) -> bool:
        return bool(self.pairs)

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self.pairs)


NO_EXTRAS = Extras()


@dataclass(frozen=True, slots=True)
class Position:
    """A WGS84 position. ``alt_m`` is None when the item leaves altitude unset."""

    lat_deg: float
    lon_deg: float
    alt_m: float | None
    alt_frame: AltFrame


def _check_number(name: str, value: float | None) -> None:
    if value is not None and not math.isfinite(value):
        raise InvalidMissionError(f"{name} is {value!r}; use None for an unset value")


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItem:
    """One mission item, as lossless as MISSION_ITEM_INT plus file-format extras.

    Args:
        command: MAV_CMD value.
        frame: MAV_FRAME value.
        param1..param4: command parameters; None means NaN (unset).
        x: latitude in degrees for global frames (see the module docstring).
        y: longitude in degrees for global frames.
        z: altitude in metres, relative to what ``frame`` says.
        current: the MISSION_ITEM_INT ``current`` flag, as read.
        autocontinue: the ``autocontinue`` flag, as read.
        mission_type: which of the three lists the item belongs to.
        extras: file-format keys kept for output.
        block: index of the ``ComplexBlock`` this item was expanded from, if any.
    """

    command: int
    frame: int = Frame.GLOBAL_RELATIVE_ALT
    param1: float | None = 0.0
    param2: float | None = 0.0
    param3: float | None = 0.0
    param4: float | None = 0.0
    x: float | None = 0.0
    y: float | None = 0.0
    z: float | None = 0.0
    current: int = 0
    autocontinue: int = 1
    mission_type: MissionType = MissionType.MISSION
    extras: Extras = field(default=NO_EXTRAS)
    block: int | None = None

    def __post_init__(self) -> None:
        for name in ("param1", "param2", "param3", "param4", "x", "y", "z"):
            _check_number(name, getattr(self, name))

    @property
    def name(self) -> str:
        """MAVLink's command name, e.g. ``"NAV_WAYPOINT"``."""
        return command_name(self.command)

    @property
    def params(self) -> tuple[float | None, float | None, float | None, float | None]:
        return (self.param1, self.param2, self.param3, self.param4)

    @property
    def has_location(self) -> bool:
        """True when MAVLink says params 5-7 of this command are a position."""
        return has_location(self.command)

    @property
    def is_destination(self) -> bool:
        """True when the vehicle flies to this item's position (NAV_WAYPOINT, LAND...)."""
        return is_destination(self.command)

    @property
    def position(self) -> Position | None:
        """The item's WGS84 position, or None when it has none in a global frame.

        A latitude/longitude of exactly 0, 0 is returned as is; for many NAV commands it means
        "where the vehicle is when the item starts", which the rewriter interprets.
        """
        alt_frame = alt_frame_of(self.frame)
        if alt_frame is None or not self.has_location or self.x is None or self.y is None:
            return None
        return Position(self.x, self.y, self.z, alt_frame)

    def wire_fields(self) -> tuple[object, ...]:
        """The fields a MISSION_ITEM_INT carries (without seq and targets), for comparisons."""
        return (
            self.command,
            self.frame,
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.x,
            self.y,
            self.z,
            self.autocontinue,
            int(self.mission_type),
        )

    def with_changes(self, **changes: Any) -> MissionItem:
        """A copy with some fields replaced (``dataclasses.replace``)."""
        return replace(self, **changes)


@dataclass(frozen=True, slots=True)
class ComplexBlock:
    """A ``.plan`` ComplexItem kept verbatim.

    Args:
        kind: its ``complexItemType`` (``"survey"``, ``"CorridorScan"``...).
        json_text: the original JSON object, re-emitted unchanged on output.
    """

    kind: str
    json_text: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Mission:
    """An ordered list of items of one mission type, with the home slot.

    Args:
        items: the items at seq 1, 2, ...
        home: the raw seq-0 item, or None when the source had no home.
        mission_type: MISSION, FENCE or RALLY; every item must match.
        blocks: ComplexItems that some items were expanded from.
    """

    items: tuple[MissionItem, ...] = ()
    home: MissionItem | None = None
    mission_type: MissionType = MissionType.MISSION
    blocks: tuple[ComplexBlock, ...] = ()

    def __post_init__(self) -> None:
        for index, item in enumerate(self.items):
            if item.mission_type != self.mission_type:
                raise InvalidMissionError(
                    f"mission type {item.mission_type.name} in a {self.mission_type.name} list",
                    item=index + 1,
                    field="mission_type",
                )
            if item.block is not None and not 0 <= item.block < len(self.blocks):
                raise InvalidMissionError(
                    f"refers to complex item {item.block}, but there are {len(self.blocks)}",
                    item=index + 1,
                    field="block",
                )

    def __len__(self) -> int:
        return len(self.items)

    def __iter__(self) -> Iterator[MissionItem]:
        return iter(self.items)

    @staticmethod
    def seq_of(index: int) -> int:
        """Seq of ``items[index]``."""
        return index + 1

    @staticmethod
    def index_of(seq: int) -> int:
        """Index in ``items`` of the item at ``seq`` (seq 0 is home and has no index)."""
        if seq < 1:
            raise IndexError(f"seq {seq} is the home slot, not an item")
        return seq - 1

    def item_at(self, seq: int) -> MissionItem:
        """The item at ``seq``; seq 0 gives the home item."""
        if seq == HOME_SEQ:
            if self.home is None:
                raise IndexError("this mission has no home item")
            return self.home
        return self.items[self.index_of(seq)]

    @property
    def home_position(self) -> Position | None:
        """The home position, or None when there is no home or it is the 0, 0 placeholder."""
        if self.home is None or self.home.x is None or self.home.y is None:
            return None
        if self.home.x == 0.0 and self.home.y == 0.0:
            return None
        alt_frame = alt_frame_of(self.home.frame) or AltFrame.AMSL
        return Position(self.home.x, self.home.y, self.home.z, alt_frame)

    def with_items(self, items: tuple[MissionItem, ...]) -> Mission:
        """A copy with ``items`` replaced."""
        return replace(self, items=items)


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanSettings:
    """Plan-wide settings a ``.plan`` carries (and a WPL file does not).

    Args:
        firmware_type: MAV_AUTOPILOT (3 ArduPilot, 12 PX4), if known.
        vehicle_type: MAV_TYPE, if known.
        cruise_speed_m_s: fixed-wing/VTOL cruise speed.
        hover_speed_m_s: multicopter speed.
        extras: keys of the file the model does not know, kept for output.
    """

    firmware_type: int | None = None
    vehicle_type: int | None = None
    cruise_speed_m_s: float | None = None
    hover_speed_m_s: float | None = None
    extras: Extras = field(default=NO_EXTRAS)


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightPlan:
    """A mission with its geofence and rally points, as a ``.plan`` file holds them.

    The fence is a FENCE-type item list (5000-5004) and the rally points a RALLY-type list
    (5100), exactly as the MAVLink mission protocol transfers them.
    """

    mission: Mission = field(default_factory=Mission)
    fence: Mission = field(default_factory=lambda: Mission(mission_type=MissionType.FENCE))
    rally: Mission = field(default_factory=lambda: Mission(mission_type=MissionType.RALLY))
    settings: PlanSettings = field(default_factory=PlanSettings)

    def __post_init__(self) -> None:
        for name, expected in (
            ("mission", MissionType.MISSION),
            ("fence", MissionType.FENCE),
            ("rally", MissionType.RALLY),
        ):
            got = getattr(self, name).mission_type
            if got != expected:
                raise InvalidMissionError(f"{name} list has mission type {got.name}", field=name)
