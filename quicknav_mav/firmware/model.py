"""The firmware model's public functions: ``stored``, ``refusal``, ``changes``, ``waypoint_form``.

Layer: core (firmware). Standard library and the sibling modules; no I/O.

Everything here works on ``WireItem`` (a MISSION_ITEM_INT's fields) and a ``Target`` (vehicle
and firmware version), so the mock autopilot, the client and the rewriter ask the same
questions of the same table:

* ``stored(item, target)`` -> the item a download returns after the upload of ``item``;
* ``refusal(item, target)`` -> the MAV_MISSION_RESULT and field the upload gets instead, or None;
* ``changes(item, target)`` -> what the firmware drops or changes, field by field, with why;
* ``waypoint_form(target)`` -> the params and altitude rounding of a NAV_WAYPOINT the firmware
  keeps exactly (what the rewriter inserts).

Only MISSION lists are modelled (FENCE and RALLY storage is the mock's, ``docs/firmware.md``).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field

from . import ardupilot, px4
from .item import WireItem
from .numbers import f32
from .vehicle import Firmware, Vehicle

__all__ = [
    "ARDUPILOT_VERSION",
    "PX4_VERSION",
    "Change",
    "Refusal",
    "Target",
    "WaypointForm",
    "changes",
    "refusal",
    "stored",
    "waypoint_form",
]

ARDUPILOT_VERSION = (4, 6)
"""The ArduPilot release the model describes unless told otherwise."""
PX4_VERSION = (1, 15)
"""The PX4 release the model describes."""

_RESULT_NAMES = {
    1: "ERROR", 2: "UNSUPPORTED_FRAME", 3: "UNSUPPORTED", 5: "INVALID", 6: "INVALID_PARAM1",
    7: "INVALID_PARAM2", 8: "INVALID_PARAM3", 9: "INVALID_PARAM4", 10: "INVALID_PARAM5_X",
    11: "INVALID_PARAM6_Y", 12: "INVALID_PARAM7",
}  # fmt: skip


@dataclass(frozen=True, slots=True)
class Target:
    """The firmware a mission is for.

    Args:
        vehicle: the vehicle build (its firmware follows).
        version: (major, minor); None is the model's current release of that firmware.
    """

    vehicle: Vehicle
    version: tuple[int, int] | None = None
    firmware: Firmware = field(init=False, repr=False, compare=False)
    """The vehicle's firmware, worked out once (every per-item rule asks for it)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "firmware", self.vehicle.firmware)

    @property
    def release(self) -> tuple[int, int]:
        """The version the rules are applied for."""
        if self.version is not None:
            return self.version
        return PX4_VERSION if self.firmware is Firmware.PX4 else ARDUPILOT_VERSION

    def describe(self) -> str:
        """``ArduCopter 4.6``, ``PX4 1.15 (multicopter)``: for messages."""
        major, minor = self.release
        names = {
            Vehicle.COPTER: "ArduCopter", Vehicle.PLANE: "ArduPlane", Vehicle.ROVER: "ArduRover",
            Vehicle.PX4_MC: "PX4", Vehicle.PX4_FW: "PX4",
        }  # fmt: skip
        if self.vehicle is Vehicle.GENERIC:
            return "a generic autopilot"
        suffix = {Vehicle.PX4_MC: " (multicopter)", Vehicle.PX4_FW: " (fixed wing)"}.get(self.vehicle, "")
        return f"{names[self.vehicle]} {major}.{minor}{suffix}"


@dataclass(frozen=True, slots=True)
class Refusal:
    """An item the firmware refuses.

    Attributes:
        result: the MAV_MISSION_RESULT it answers.
        field: the MISSION_ITEM_INT field at fault (``param4``, ``frame``, ``command``...).
        why: one phrase, for the error message.
    """

    result: int
    field: str
    why: str

    @property
    def result_name(self) -> str:
        return _RESULT_NAMES.get(self.result, str(self.result))


@dataclass(frozen=True, slots=True)
class Change:
    """One field the firmware keeps differently from how it was sent.

    Attributes:
        field: the MISSION_ITEM_INT field.
        sent: the value sent (NaN as is).
        kept: the value a download returns.
        why: the firmware's reason, for the warning.
    """

    field: str
    sent: float
    kept: float
    why: str


def stored(item: WireItem, target: Target, mission_type: int = 0) -> WireItem:
    """The item a download returns after ``item`` was uploaded (and accepted) to ``target``.

    ``current`` follows each firmware's download (ArduPilot 0 while no mission runs, PX4 as
    uploaded). Only MISSION lists are modelled: FENCE and RALLY items come back as sent.
    """
    if mission_type != 0 or target.firmware is Firmware.GENERIC:
        return item
    if target.firmware is Firmware.ARDUPILOT:
        return ardupilot.stored(item, target.vehicle, target.release)
    return px4.stored(item)


def refusal(item: WireItem, target: Target, mission_type: int = 0) -> Refusal | None:
    """The MAV_MISSION_RESULT and field ``target`` answers instead of storing ``item``, or None."""
    if mission_type != 0 or target.firmware is Firmware.GENERIC:
        return None
    if target.firmware is Firmware.ARDUPILOT:
        found: ardupilot.Refused | px4.Refused | None = ardupilot.refusal(
            item, target.vehicle, target.release
        )
    else:
        found = px4.refusal(item, mission_type)
    return None if found is None else Refusal(found.result, found.field, found.why)


_FRAME_SYNONYMS = {5: 0, 6: 3, 11: 10}


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _why(item: WireItem, name: str, target: Target) -> str:
    if target.firmware is Firmware.PX4:
        if name == "param4" and item.command in (16, 17, 21, 22, 84, 85):
            return "is stored as yaw in radians, wrapped to [0, 360) degrees"
        if name == "command":
            return "is stored as DO_SET_ROI"
        if name == "autocontinue":
            return "is stored as one bit"
        return "is not kept (mission_item_s has no field for it)"
    spec = ardupilot.COMMANDS.get(item.command)
    if name == "z" and spec is not None and spec.location:
        return "is stored in whole centimetres (truncated)"
    if name == "frame":
        return (
            "reads back as 0: no position is stored"
            if spec is not None and not spec.location
            else "reads back as 0, 3 or 10"
        )
    if spec is not None and name.startswith("param"):
        params = spec.plane if (target.vehicle is Vehicle.PLANE and spec.plane is not None) else spec.params
        return params[int(name[-1]) - 1].value
    if name in ("x", "y", "z"):
        return "is not stored: no position for this command"
    return "reads back as 1"  # fmt: skip


_CHANGE_NAMES = ("command", "frame", "param1", "param2", "param3", "param4", "x", "y", "z", "autocontinue")
_CHANGED_FIELDS = operator.attrgetter(*_CHANGE_NAMES)


def changes(item: WireItem, target: Target, mission_type: int = 0) -> list[Change]:
    """Every field ``target`` keeps differently from ``item`` (frame synonyms 0/5, 3/6, 10/11 are
    not a change; neither is ``current``)."""
    kept = stored(item, target, mission_type)
    sent_fields, kept_fields = _CHANGED_FIELDS(item), _CHANGED_FIELDS(kept)
    if sent_fields == kept_fields:
        # Equal field by field (NaN only when it is the very same object): nothing changed, the
        # usual item; the loop below looks only at what differs (run per item before upload).
        return []
    out: list[Change] = []
    for name, sent, kept_field in zip(_CHANGE_NAMES, sent_fields, kept_fields, strict=True):
        if sent == kept_field:
            continue
        sent_value, kept_value = float(sent), float(kept_field)
        if name == "frame" and _FRAME_SYNONYMS.get(int(sent_value), int(sent_value)) == _FRAME_SYNONYMS.get(
            int(kept_value), int(kept_value)
        ):
            continue
        if not _same(sent_value, kept_value):
            out.append(Change(name, sent_value, kept_value, _why(item, name, target)))
    return out


@dataclass(frozen=True, slots=True)
class WaypointForm:
    """A NAV_WAYPOINT the firmware keeps exactly: the params to send and the altitude rounding.

    Attributes:
        param1: hold time, s (0 where it is kept; 0 where it is dropped, which reads back 0).
        param2: acceptance radius, m.
        param3: pass radius, m.
        param4: yaw, deg; None (NaN) only where the firmware keeps NaN (PX4).
        centimetres: altitudes are stored in whole centimetres (ArduPilot).
    """

    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float | None = None
    centimetres: bool = False
    honoured: tuple[str, ...] = field(default=())
    """The params the vehicle keeps for a waypoint (for the report)."""

    def altitude_m(self, z_m: float) -> float:
        """``z_m`` as the float32 the firmware reads back exactly (to the cm on ArduPilot)."""
        if self.centimetres:
            return ardupilot.kept_altitude_m(z_m)
        return f32(z_m)


def waypoint_form(target: Target | None) -> WaypointForm:
    """How to write an inserted NAV_WAYPOINT for ``target`` (None: no firmware known, NaN yaw)."""
    if target is None or target.firmware is Firmware.GENERIC:
        return WaypointForm()
    if target.firmware is Firmware.PX4:
        return WaypointForm(honoured=("param1", "param2", "param4"))
    honoured = ("param2", "param3") if target.vehicle is Vehicle.PLANE else ("param1",)
    return WaypointForm(param4=0.0, centimetres=True, honoured=honoured)
