"""Mission model <-> MISSION_ITEM_INT wire items, and the per-autopilot numbering (the flavour).

Layer: adapters (mavlink). Pure: imports the standard library, ``errors``, ``mission.model``,
``firmware.item`` and ``mavlink.messages``; never pymavlink, never I/O. ``codec.py`` re-exports the public names.

Decided once here, nowhere else:

* **Scaling.** Global frames (0, 3, 5, 6, 10, 11): ``x_e7 = round(lat_deg * 1e7)`` and back
  ``x_e7 / 1e7``, so any latitude given to 7 decimals survives exactly. MAV_FRAME_MISSION (2):
  x/y are raw integers ("not a coordinate frame"); a fractional value cannot be carried and is
  refused. Every other frame is treated as local: ``round(metres * 1e4)``.
* **Unset.** ``None`` in the model is NaN in a float field and INT32_MAX in x/y.
* **float32.** params and z are float32 on the wire. A decoded float32 becomes the shortest
  decimal that rounds to the same float32 (0.1 stays 0.1, not 0.10000000149011612), so a value
  typed in a planner survives a round trip through the vehicle unchanged.
* **Numbering (MISSION lists only; FENCE and RALLY never carry a home).**
  ``Flavour.ARDUPILOT``: home on the wire at seq 0, ``items[i]`` at seq ``i + 1``: the model's
  numbering, so DO_JUMP targets go out as they are. ``Flavour.PX4`` (and every autopilot that is
  not ArduPilot, as the MAVLink spec numbers missions): no home on the wire, ``items[i]`` at seq
  ``i``; DO_JUMP param1 and DO_SET_ROI's waypoint index (param2 when param1 is
  MAV_ROI_WPINDEX) are shifted down by one on upload and up by one on download.
* **current.** On upload the first wire item of a MISSION list has ``current = 1`` and all others
  0 (QGroundControl does this; MAVSDK insists on exactly one). FENCE and RALLY send 0. To a PX4
  vehicle in flight the flag goes on the item it should fly to next, or on none
  (``current_seq``; PX4 flies to the flagged item, so seq 0 would send it back to the start).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from enum import Enum

from ..errors import InvalidMissionError
from ..firmware.item import ITEM_FIELDS, WireItem
from ..mission.model import (
    Command,
    Frame,
    Mission,
    MissionItem,
    MissionType,
    is_global_frame,
)
from .messages import INT32_UNSET, MavAutopilot, MissionItemInt, positional_builder

__all__ = [
    "Flavour",
    "f32",
    "item_from_wire",
    "item_to_wire",
    "mission_from_wire",
    "mission_to_wire",
    "quantize_item",
    "quantized_fields",
    "shortest_f32",
    "wire_item_of",
    "with_item_fields",
]

_INT32_MIN = -(2**31)
_INT32_MAX = 2**31 - 1
_MAV_ROI_WPINDEX = 2
_F32 = struct.Struct("<f")


class Flavour(Enum):
    """How an autopilot numbers a mission on the wire."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"

    @classmethod
    def from_autopilot(cls, autopilot: int) -> Flavour:
        """The flavour for a HEARTBEAT.autopilot value: 3 is ArduPilot, anything else follows
        the MAVLink spec's numbering, which is PX4's."""
        return cls.ARDUPILOT if autopilot == MavAutopilot.ARDUPILOTMEGA else cls.PX4

    @property
    def home_on_wire(self) -> bool:
        return self is Flavour.ARDUPILOT


def f32(value: float) -> float:
    """``value`` rounded to the nearest float32 (NaN stays NaN).

    Raises:
        OverflowError: the value is too large for a float32.
    """
    result: float = _F32.unpack(_F32.pack(value))[0]
    return result


_SHORTEST: dict[float, float] = {}
_SHORTEST_MAX = 4096  # distinct float32 values remembered (params and altitudes repeat a lot)
_F32_INTEGERS = 2.0**24  # every integer up to this magnitude is a float32, and its own shortest
_F32_MAX = 3.4028234663852886e38  # the largest float32: anything within packs without overflow


def shortest_f32(value: float) -> float:
    """The shortest decimal that rounds to the same float32 as ``value``."""
    if type(value) is float and value.is_integer() and -_F32_INTEGERS <= value <= _F32_INTEGERS:
        return value  # a float32 already, and its own shortest (the usual 0 and 1 params)
    known = _SHORTEST.get(value)
    if known is not None:  # a float32 seen before (every key is one): a value off the wire
        return known
    if not math.isfinite(value):
        return value
    target = f32(value)
    if target.is_integer() and -_F32_INTEGERS <= target <= _F32_INTEGERS:
        return target  # a whole float32 below 2**24: no shorter decimal names another value
    known = _SHORTEST.get(target)
    if known is None:
        known = _shortest_f32(target)
        if len(_SHORTEST) >= _SHORTEST_MAX:
            _SHORTEST.clear()
        _SHORTEST[target] = known
    return known


def _shortest_f32(target: float) -> float:
    for digits in range(1, 10):
        candidate = float(f"{target:.{digits}g}")
        try:
            if f32(candidate) == target:
                return candidate
        except OverflowError:  # rounding up past FLT_MAX: more digits needed
            continue
    return target  # pragma: no cover - 9 significant digits always identify a float32


def _float_out(name: str, value: float | None, seq: int) -> float:
    if value is None:
        return math.nan
    if -_F32_MAX <= value <= _F32_MAX:
        return float(value)  # fits a float32 (only the rounding is left to the wire)
    try:
        f32(value)
    except OverflowError:
        raise InvalidMissionError(
            f"{value!r} does not fit the float32 a MISSION_ITEM_INT carries", item=seq, field=name
        ) from None
    return float(value)


def _float_in(value: float) -> float | None:
    return None if math.isnan(value) else shortest_f32(value)


def _scale_of(frame: int) -> float | None:
    """Multiplier from model units to the wire int, or None for raw MAV_FRAME_MISSION ints."""
    if is_global_frame(frame):
        return 1e7
    if frame == Frame.MISSION:
        return None
    return 1e4


def _int_out(name: str, value: float | None, frame: int, seq: int) -> int:
    if value is None:
        return INT32_UNSET
    scale = _scale_of(frame)
    if scale is None:
        if value != int(value):
            raise InvalidMissionError(
                f"{value!r} is not a whole number; MAV_FRAME_MISSION carries x/y as raw integers",
                item=seq,
                field=name,
            )
        wire = int(value)
    else:
        wire = round(value * scale)
    if not _INT32_MIN <= wire <= _INT32_MAX or wire == INT32_UNSET:
        raise InvalidMissionError(
            f"{value!r} is out of range for MISSION_ITEM_INT in frame {frame}", item=seq, field=name
        )
    return wire


def _int_in(wire: int, frame: int) -> float | None:
    if wire == INT32_UNSET:
        return None
    scale = _scale_of(frame)
    return float(wire) if scale is None else wire / scale


def float_to_wire_int(value: float, frame: int) -> int:
    """A legacy MISSION_ITEM float x/y as the MISSION_ITEM_INT integer (NaN -> INT32_MAX)."""
    if not math.isfinite(value):
        return INT32_UNSET
    scale = _scale_of(frame)
    wire = round(value) if scale is None else round(value * scale)
    return max(_INT32_MIN, min(_INT32_MAX - 1, wire))


def wire_int_to_float(wire: int, frame: int) -> float:
    """A MISSION_ITEM_INT x/y as the legacy MISSION_ITEM float (INT32_MAX -> NaN)."""
    if wire == INT32_UNSET:
        return math.nan
    scale = _scale_of(frame)
    return float(wire) if scale is None else wire / scale


def item_to_wire(
    item: MissionItem,
    seq: int,
    *,
    target_system: int,
    target_component: int,
    current: int = 0,
) -> MissionItemInt:
    """One model item as the MISSION_ITEM_INT at wire ``seq``.

    Raises:
        InvalidMissionError: a value the wire cannot carry (naming ``seq`` and the field).
    """
    frame = item.frame
    return _new_wire_item(
        target_system,
        target_component,
        seq,
        frame,
        item.command,
        current,
        item.autocontinue,
        _float_out("param1", item.param1, seq),
        _float_out("param2", item.param2, seq),
        _float_out("param3", item.param3, seq),
        _float_out("param4", item.param4, seq),
        _int_out("x", item.x, frame, seq),
        _int_out("y", item.y, frame, seq),
        _float_out("z", item.z, seq),
        item.mission_type,
        False,  # legacy: we send MISSION_ITEM_INT
        0,  # src_system, src_component: the codec stamps its own
        0,
        2,  # mavlink_version (the codec's choice decides what is sent)
    )


# Positional (``messages.positional_builder``): one per item of every upload, twice as fast as
# the keyword ``__init__``.
_new_wire_item = positional_builder(
    MissionItemInt,
    ("target_system", "target_component", "seq", "frame", "command", "current", "autocontinue",
     "param1", "param2", "param3", "param4", "x", "y", "z", "mission_type", "legacy", "src_system",
     "src_component", "mavlink_version"),
)  # fmt: skip


def with_item_fields(message: MissionItemInt, item: WireItem) -> MissionItemInt:
    """``message`` (seq, targets, mission type kept) with the item fields of ``item``.

    What a firmware returns for ``message`` when ``item`` is what it stores (the verification's
    expected read-back, one per item of every upload).
    """
    return _new_wire_item(
        message.target_system, message.target_component, message.seq, item.frame, item.command,
        item.current, item.autocontinue, item.param1, item.param2, item.param3, item.param4,
        item.x, item.y, item.z, message.mission_type, message.legacy, message.src_system,
        message.src_component, message.mavlink_version,
    )  # fmt: skip


def wire_item_of(message: MissionItemInt) -> WireItem:
    """The item fields of ``message`` as the firmware model's ``WireItem``."""
    return _new_item(
        message.frame, message.command, message.current, message.autocontinue, message.param1,
        message.param2, message.param3, message.param4, message.x, message.y, message.z,
    )  # fmt: skip


_new_item = positional_builder(WireItem, ITEM_FIELDS)


def item_from_wire(wire: MissionItemInt) -> MissionItem:
    """A received MISSION_ITEM_INT as a model item (seq numbering is the caller's business)."""
    return _item_from_wire(wire, MissionType(wire.mission_type))


def _item_from_wire(wire: MissionItemInt, mission_type: MissionType) -> MissionItem:
    frame = wire.frame
    return MissionItem(
        command=wire.command,
        frame=frame,
        param1=_float_in(wire.param1),
        param2=_float_in(wire.param2),
        param3=_float_in(wire.param3),
        param4=_float_in(wire.param4),
        x=_int_in(wire.x, frame),
        y=_int_in(wire.y, frame),
        z=_float_in(wire.z),
        current=wire.current,
        autocontinue=wire.autocontinue,
        mission_type=mission_type,
    )


def _quantize_float(name: str, value: float | None) -> float | None:
    return _float_in(_float_out(name, value, 0))


def _quantize_int(name: str, value: float | None, frame: int) -> float | None:
    return _int_in(_int_out(name, value, frame, 0), frame)


def quantize_item(item: MissionItem) -> MissionItem:
    """``item`` as it comes back after a trip over the wire (float32 params, degE7 x/y).

    Raises:
        InvalidMissionError: a value the wire cannot carry.
    """
    frame = item.frame
    return MissionItem(
        command=item.command,
        frame=frame,
        param1=_quantize_float("param1", item.param1),
        param2=_quantize_float("param2", item.param2),
        param3=_quantize_float("param3", item.param3),
        param4=_quantize_float("param4", item.param4),
        x=_quantize_int("x", item.x, frame),
        y=_quantize_int("y", item.y, frame),
        z=_quantize_float("z", item.z),
        current=item.current,
        autocontinue=item.autocontinue,
        mission_type=MissionType(item.mission_type),
        extras=item.extras,
        block=item.block,
    )


def quantized_fields(item: MissionItem) -> tuple[object, ...]:
    """``quantize_item(item).wire_fields()``, without building the item (for comparisons).

    Raises:
        InvalidMissionError: a value the wire cannot carry.
    """
    frame = item.frame
    return (
        item.command,
        frame,
        _quantize_float("param1", item.param1),
        _quantize_float("param2", item.param2),
        _quantize_float("param3", item.param3),
        _quantize_float("param4", item.param4),
        _quantize_int("x", item.x, frame),
        _quantize_int("y", item.y, frame),
        _quantize_float("z", item.z),
        item.autocontinue,
        int(MissionType(item.mission_type)),
    )


def _shift_seq_refs(item: MissionItem, delta: int, wire_seq: int) -> MissionItem:
    """Shift the seq a DO_JUMP or DO_SET_ROI(WPINDEX) points at by ``delta``."""
    if item.command == Command.DO_JUMP and item.param1 is not None:
        target = item.param1 + delta
        if target < 0:
            raise InvalidMissionError(
                "DO_JUMP to the home slot (seq 0) cannot be sent to an autopilot without home",
                item=wire_seq,
                field="param1",
            )
        return item.with_changes(param1=target)
    if item.command == Command.DO_SET_ROI and item.param1 == _MAV_ROI_WPINDEX and item.param2 is not None:
        return item.with_changes(param2=max(item.param2 + delta, 0.0))
    return item


_PLACEHOLDER_HOME = MissionItem(command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL, x=0.0, y=0.0, z=0.0)


def mission_to_wire(
    mission: Mission,
    flavour: Flavour,
    *,
    target_system: int,
    target_component: int,
    home: MissionItem | None = None,
    current_seq: int | None = 0,
) -> tuple[MissionItemInt, ...]:
    """The complete wire list for an upload, validated before anything is sent.

    Args:
        mission: the mission to send.
        flavour: the autopilot's numbering.
        target_system: the autopilot's system id.
        target_component: the autopilot's component id.
        home: seq-0 item to send to ArduPilot when ``mission.home`` is None (the vehicle's own
            home, downloaded before the upload); a 0, 0 placeholder when both are None.
        current_seq: the wire seq of a MISSION list sent with ``current = 1`` (0, as ground
            stations do; None: none, so that PX4 keeps its own index; see
            ``MissionClient.upload`` for a vehicle in flight).

    Raises:
        InvalidMissionError: an item the wire cannot carry.
    """
    is_mission = mission.mission_type == MissionType.MISSION
    items: list[MissionItem] = []
    if is_mission and flavour.home_on_wire:
        home_item = mission.home or home or _PLACEHOLDER_HOME
        items.append(home_item.with_changes(mission_type=MissionType.MISSION))
        items.extend(mission.items)
    elif is_mission:
        items.extend(_shift_seq_refs(item, -1, index) for index, item in enumerate(mission.items))
    else:
        items.extend(mission.items)
    return tuple(
        item_to_wire(
            item,
            seq,
            target_system=target_system,
            target_component=target_component,
            current=1 if (is_mission and seq == current_seq) else 0,
        )
        for seq, item in enumerate(items)
    )


def mission_from_wire(
    wire_items: Sequence[MissionItemInt], flavour: Flavour, mission_type: MissionType
) -> Mission:
    """A downloaded wire list (seq 0..n-1, in order) as a model mission."""
    mission_type = MissionType(mission_type)
    items = [_item_from_wire(wire, mission_type) for wire in wire_items]
    if mission_type != MissionType.MISSION:
        return Mission(items=tuple(items), mission_type=mission_type)
    if flavour.home_on_wire:
        if not items:
            return Mission(mission_type=mission_type)
        return Mission(home=items[0], items=tuple(items[1:]), mission_type=mission_type)
    return Mission(
        items=tuple(_shift_seq_refs(item, +1, seq) for seq, item in enumerate(items)),
        mission_type=mission_type,
    )
