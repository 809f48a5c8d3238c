"""Vehicle parameter files as users save them: ArduPilot ``.param`` and QGroundControl ``.params``.

Layer: adapter (formats). ``parse_params`` works on text and is pure; ``read_params`` owns the
path (through ``files.read_text``). Imports ``errors``, ``flight.vehicles`` and the standard
library only.

Two layouts are read, and told apart by their lines:

* **ArduPilot** (Mission Planner "Save", MAVProxy ``param save``, the autotest ``.parm``
  files): one parameter a line, ``NAME,VALUE`` (Mission Planner) or ``NAME VALUE`` (MAVProxy,
  any run of spaces or tabs); ``#`` starts a comment, at the start of a line or after the
  value; blank lines are ignored.
* **QGroundControl** ("Save to file"): tab-separated ``vehicle-id component-id name value type``
  lines under ``#`` header comments (``# Stack: PX4 Pro``, ``# Vehicle: Multi-Rotor``), type
  being a MAV_PARAM_TYPE (1 uint8 ... 9 real32, 10 real64). Only the autopilot's own
  parameters are kept: component 1 of the first vehicle id in the file.

Not supported, and refused with the line: MAVProxy's ``@include`` and ``@READONLY`` markers,
names longer than MAVLink's 16 characters, values that are not finite numbers, and the same
name twice with different values.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike

from ..errors import ParamFileError
from ..flight.vehicles import Vehicle
from .files import read_text

__all__ = ["ParamFile", "guess_vehicle", "parse_params", "read_params"]

_NAME = re.compile(r"^[A-Za-z0-9_]+$")
_MAX_NAME = 16  # PARAM_VALUE.param_id is char[16]
_MAX_LINES = 100_000  # an autopilot has ~1,500 parameters; a file 60x that is not a param file
_QGC_TYPES = {
    1: "uint8",
    2: "int8",
    3: "uint16",
    4: "int16",
    5: "uint32",
    6: "int32",
    7: "uint64",
    8: "int64",
    9: "real32",
    10: "real64",
}
_AUTOPILOT_COMPONENT = 1  # MAV_COMP_ID_AUTOPILOT1


@dataclass(frozen=True, slots=True)
class ParamFile:
    """What a parameter file holds.

    Attributes:
        values: parameter name (upper case) -> value.
        layout: ``"ardupilot"`` or ``"qgc"``.
        stack: QGroundControl's ``# Stack:`` header (``"PX4 Pro"``, ``"ArduPilot"``), or None.
        vehicle_kind: QGroundControl's ``# Vehicle:`` header (``"Multi-Rotor"``, ``"Fixed Wing"``), or None.
        source: the file name, for messages and the report.
    """

    values: Mapping[str, float]
    layout: str
    stack: str | None = None
    vehicle_kind: str | None = None
    source: str = "<text>"


def _fail(message: str, source: str, line: int | None, field: str | None = None) -> ParamFileError:
    return ParamFileError(message, path=source, line=line, field=field)


def _number(text: str, source: str, line: int, name: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _fail(f"value {text!r} of {name} is not a number", source, line, "value") from None
    if not math.isfinite(value):
        raise _fail(f"value {text!r} of {name} is not a finite number", source, line, "value")
    return value


def _check_name(name: str, source: str, line: int) -> str:
    if not _NAME.match(name):
        raise _fail(
            f"{name!r} is not a parameter name (letters, digits and underscores only)", source, line, "name"
        )
    if len(name) > _MAX_NAME:
        raise _fail(
            f"parameter name {name!r} is {len(name)} characters; MAVLink names are at most {_MAX_NAME}",
            source,
            line,
            "name",
        )
    return name.upper()


def _is_qgc_line(fields: list[str]) -> bool:
    return len(fields) == 5 and fields[0].isdigit() and fields[1].isdigit() and fields[4].isdigit()


def parse_params(text: str, *, source: str = "<text>") -> ParamFile:
    """Parse a parameter file's text (either layout).

    Args:
        text: the whole file.
        source: its name, for messages.

    Raises:
        ParamFileError: a malformed line (the message names the file, the line and the field),
            no parameter at all, or one name given twice with different values.
    """
    lines = text.lstrip("\ufeff").splitlines()
    if len(lines) > _MAX_LINES:
        raise _fail(f"{len(lines):,} lines is not a parameter file (at most {_MAX_LINES:,})", source, None)
    values: dict[str, float] = {}
    seen_at: dict[str, int] = {}
    stack = kind = None
    layout: str | None = None
    vehicle_id: str | None = None
    for number, raw in enumerate(lines, start=1):
        stripped = raw.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            header = stripped.lstrip("#").strip()
            if header.lower().startswith("stack:"):
                stack = header.split(":", 1)[1].strip() or None
            elif header.lower().startswith("vehicle:"):
                kind = header.split(":", 1)[1].strip() or None
            continue
        if stripped.startswith("@"):
            raise _fail(
                f"{stripped.split()[0]!r}: MAVProxy directives are not supported; save the parameters "
                "themselves (param save)",
                source,
                number,
            )
        tabbed = raw.strip().split("\t")
        if _is_qgc_line([f.strip() for f in tabbed]):
            if layout == "ardupilot":
                raise _fail("a QGroundControl line in an ArduPilot parameter file", source, number)
            layout = "qgc"
            vid, cid, name_text, value_text, type_text = (f.strip() for f in tabbed)
            vehicle_id = vehicle_id or vid
            name = _check_name(name_text, source, number)
            type_code = int(type_text)
            if type_code not in _QGC_TYPES:
                raise _fail(
                    f"type {type_code} of {name} is not a MAV_PARAM_TYPE (1 to 10)", source, number, "type"
                )
            value = _number(value_text, source, number, name)
            if type_code <= 8 and value != int(value):
                raise _fail(
                    f"value {value_text} of {name} is not a whole number, but its type is "
                    f"{_QGC_TYPES[type_code]}",
                    source,
                    number,
                    "value",
                )
            if vid != vehicle_id or int(cid) != _AUTOPILOT_COMPONENT:
                continue  # another vehicle's, or a camera's or gimbal's, parameter
        else:
            if layout == "qgc":
                raise _fail(
                    "expected 5 tab-separated fields (vehicle-id, component-id, name, value, type)",
                    source,
                    number,
                )
            layout = "ardupilot"
            body = stripped.split("#", 1)[0].strip()
            fields = [f for f in re.split(r"[,\s]+", body) if f]
            if len(fields) != 2:
                raise _fail(
                    f"expected NAME,VALUE or NAME VALUE, got {len(fields)} field(s): {stripped[:60]!r}",
                    source,
                    number,
                )
            name = _check_name(fields[0], source, number)
            value = _number(fields[1], source, number, name)
        if name in values and values[name] != value:
            raise _fail(
                f"{name} is set twice, to {values[name]:g} on line {seen_at[name]} and to {value:g}; keep one",
                source,
                number,
                "name",
            )
        values[name] = value
        seen_at.setdefault(name, number)
    if not values or layout is None:
        raise _fail("no parameters in the file; is it a parameter file?", source, None)
    return ParamFile(values=values, layout=layout, stack=stack, vehicle_kind=kind, source=source)


def read_params(path: str | PathLike[str]) -> ParamFile:
    """Read and parse a parameter file.

    Raises:
        UserInputError: the file cannot be read (missing, a directory, not UTF-8).
        ParamFileError: it is not a parameter file (see ``parse_params``).
    """
    return parse_params(read_text(path), source=str(path))


# A parameter each firmware has and the others do not.
_MARKERS: tuple[tuple[str, Vehicle], ...] = (
    ("WPNAV_RADIUS", Vehicle.COPTER),
    ("WPNAV_SPEED", Vehicle.COPTER),
    ("NAVL1_PERIOD", Vehicle.PLANE),
    ("ROLL_LIMIT_DEG", Vehicle.PLANE),
    ("LIM_ROLL_CD", Vehicle.PLANE),
    ("TURN_RADIUS", Vehicle.ROVER),
    ("WP_PIVOT_ANGLE", Vehicle.ROVER),
    ("MPC_XY_CRUISE", Vehicle.PX4_MC),
    ("MPC_ACC_HOR", Vehicle.PX4_MC),
    ("NPFG_PERIOD", Vehicle.PX4_FW),
    ("FW_AIRSPD_TRIM", Vehicle.PX4_FW),
)


def guess_vehicle(params: ParamFile) -> Vehicle | None:
    """The vehicle a parameter file is for, when its parameters (or QGroundControl's header)
    say so unambiguously; None otherwise.

    A PX4 VTOL has both multicopter and fixed-wing parameters: it is ambiguous on purpose.
    """
    found = {vehicle for name, vehicle in _MARKERS if name in params.values}
    if params.vehicle_kind and params.stack and "px4" in params.stack.lower():
        kind = params.vehicle_kind.lower()
        if "fixed" in kind and "vtol" not in kind:
            found = {Vehicle.PX4_FW}
        elif "multi" in kind:
            found = {Vehicle.PX4_MC}
    return found.pop() if len(found) == 1 else None
