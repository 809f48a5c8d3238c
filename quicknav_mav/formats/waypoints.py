"""QGC WPL 110 (``.waypoints``, Mission Planner ``.txt``) to and from ``Mission``.

Layer: adapters (formats). Pure: works on ``str``; ``files.py`` owns paths and atomic writes.
Imports the standard library, ``errors`` and ``mission`` only.

The format: a ``QGC WPL 110`` header line, then one item per line with 12 fields
``INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 X/LAT Y/LON Z/ALT AUTOCONTINUE``.

Reading is tolerant: tabs or spaces, CRLF or LF, ``#`` comment lines and blank lines anywhere
after the header, bare ``0`` for numbers, ``nan`` for an unset param, no final newline. It is
strict where a mistake would change the mission: exactly 12 fields, INDEX contiguous from 0
(a gap or a repeat names the line), whole numbers where MAVLink has integers, finite numbers.

Home-row rule (consistent with ``mission.model``: home owns seq 0):

* Row 0 is the home row when its command is 0 (Mission Planner's empty home) or NAV_WAYPOINT
  (16). It is kept raw as ``Mission.home`` and the other rows are ``items`` with seq = INDEX.
* Otherwise the file has no home row (PX4-style files, MAVProxy fence and rally lists):
  ``home`` is None, row INDEX is the item at seq INDEX + 1, and every seq reference
  (``mission.validate.seq_references``: DO_JUMP param1...) is shifted by +1 on reading.
* Exception: a comment line ``NO_HOME_MARKER`` before row 0 followed by exactly the placeholder
  row ``0 0 0 16 0 0 0 0 0 0 0 1`` means "no home"; this is what ``dump_waypoints`` writes.

Writing: tab-separated, LF line ends, numbers as the shortest text that reads back exactly
(see ``numbers.py``). A mission whose ``home`` is None is written, so that ``parse(dump(m)) ==
m`` holds for every valid mission:

* Items from INDEX 0, seq references shifted by -1, as PX4-style files, MAVProxy fence and
  rally lists and the input itself (a file without a home row) have them: no made-up home.
* Unless the first item is a NAV_WAYPOINT (or command 0), which every reader takes for home in
  row 0: then ``NO_HOME_MARKER`` plus the placeholder home row, and the items at INDEX = seq.

Unset positions (x, y, z None: a DO_ command read from a ``.plan`` with nulls) are written as
0, as ground stations write them; they read back as 0. Unset params stay ``nan``.
* An empty mission: the header alone.

Not supported: ``QGC WPL 100``/``120`` and the protobuf variant (refused with a clear error);
fence and rally data in a mission file (a WPL file holds one list; see ``fence.py``); ComplexBlock
structure (block items are written as plain items; opaque blocks are refused).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from os import PathLike

from ..errors import InvalidMissionError, UnsupportedItemError, WaypointsFormatError
from ..mission.model import Command, Frame, Mission, MissionItem, MissionType
from ..mission.validate import is_opaque_placeholder, shift_seq_references
from .numbers import format_number, parse_float, parse_int

__all__ = ["HEADER", "NO_HOME_MARKER", "dump_waypoints", "parse_waypoints", "placeholder_home", "row_offset"]

HEADER = "QGC WPL 110"
NO_HOME_MARKER = "# quicknav-mav: no home position; row 0 is a placeholder"

# The 12 columns, in file order.
_FIELD_NAMES = (
    "seq",
    "current",
    "frame",
    "command",
    *(f"param{k}" for k in range(1, 5)),
    "x",
    "y",
    "z",
    "autocontinue",
)
_FIELD_HINTS = {"x": "x (latitude)", "y": "y (longitude)", "z": "z (altitude)"}
_HOME_COMMANDS = (0, int(Command.NAV_WAYPOINT))
_RANGES = {"current": 255, "frame": 255, "command": 65535, "autocontinue": 255}


def placeholder_home(mission_type: MissionType = MissionType.MISSION) -> MissionItem:
    """The placeholder row written for a mission without home (NAV_WAYPOINT at 0, 0, 0)."""
    # Params and coordinates 0, current 0, autocontinue 1: the model's defaults.
    return MissionItem(command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL, mission_type=mission_type)


@dataclass(frozen=True, slots=True)
class _Row:
    line: int
    item: MissionItem
    marked_no_home: bool


def _error(
    message: str, path: str | None, line: int | None, field: str | None = None
) -> WaypointsFormatError:
    return WaypointsFormatError(message, path=path, line=line, field=field)


def _lines(text: str) -> Iterator[tuple[int, str]]:
    if text.startswith("\ufeff"):
        text = text[1:]
    for number, line in enumerate(text.splitlines(), start=1):
        yield number, line.strip()


def _check_header(line: str, path: str | None, number: int) -> None:
    if line == HEADER or line.split() == HEADER.split():
        return
    if line.startswith("QGC WPL"):
        raise _error(
            f"'{line}' is not supported; only QGC WPL 110 is (re-save the file from Mission Planner or "
            "QGroundControl)",
            path,
            number,
            "header",
        )
    hint = "a QGC WPL 110 file starts with the line 'QGC WPL 110'"
    if "," in line:
        hint += "; comma-separated values are not QGC WPL"
    elif len(line.split()) == 2:
        hint += "; two numbers per line look like a legacy 'lat lon' fence list: read it as a fence file"
    elif line.upper().startswith("RALLY"):
        hint += "; RALLY lines are a MAVProxy rally file: read it as a fence/rally file"
    shown = line if len(line) <= 60 else line[:57] + "..."
    raise _error(f"not a QGC WPL 110 file: got {shown!r}; {hint}", path, number, "header")


def _number(text: str, name: str, path: str | None, number: int) -> float | None:
    try:
        return parse_float(text)
    except ValueError:
        raise _error(
            f"{_FIELD_HINTS.get(name, name)} is {text!r}, not a finite number (use nan for unset)",
            path,
            number,
            name,
        ) from None


def _integer(text: str, name: str, path: str | None, number: int) -> int:
    try:
        value = parse_int(text)
    except ValueError:
        raise _error(f"{name} is {text!r}, not a whole number", path, number, name) from None
    upper = _RANGES.get(name)
    if value < 0 or (upper is not None and value > upper):
        limit = f"0..{upper}" if upper is not None else ">= 0"
        raise _error(f"{name} {value} is out of range ({limit})", path, number, name)
    return value


def _parse_row(
    fields: list[str], number: int, path: str | None, mission_type: MissionType
) -> tuple[int, MissionItem]:
    if len(fields) != len(_FIELD_NAMES):
        hint = ""
        if len(fields) == 11:
            hint = "; check for a missing autocontinue column"
        elif len(fields) > 12:
            hint = "; check for a stray value or a comment without '#'"
        raise _error(
            f"expected 12 tab-separated fields, got {len(fields)}{hint}",
            path,
            number,
            "columns",
        )
    seq = _integer(fields[0], "seq", path, number)
    ints = {
        name: _integer(fields[i], name, path, number)
        for i, name in ((1, "current"), (2, "frame"), (3, "command"), (11, "autocontinue"))
    }
    p1, p2, p3, p4, x, y, z = (_number(fields[i], _FIELD_NAMES[i], path, number) for i in range(4, 11))
    item = MissionItem(
        command=ints["command"],
        frame=ints["frame"],
        param1=p1,
        param2=p2,
        param3=p3,
        param4=p4,
        x=x,
        y=y,
        z=z,
        current=ints["current"],
        autocontinue=ints["autocontinue"],
        mission_type=mission_type,
    )
    return seq, item


def _rows(text: str, path: str | None, mission_type: MissionType) -> list[_Row]:
    header_seen = False
    marker_pending = False
    rows: list[_Row] = []
    seen_seq: dict[int, int] = {}
    for number, line in _lines(text):
        if not line:
            continue
        if line.startswith("#"):
            if line == NO_HOME_MARKER and not rows:
                marker_pending = True
            continue
        if not header_seen:
            _check_header(line, path, number)
            header_seen = True
            continue
        seq, item = _parse_row(line.split(), number, path, mission_type)
        expected = len(rows)
        if seq != expected:
            if seq in seen_seq:
                raise _error(
                    f"seq {seq} repeats line {seen_seq[seq]}; every row needs its own INDEX, "
                    f"{expected} was expected here",
                    path,
                    number,
                    "seq",
                )
            raise _error(
                f"seq {seq} where {expected} was expected: INDEX must count up from 0 without gaps; "
                f"renumber the rows (seq {expected} is missing)",
                path,
                number,
                "seq",
            )
        seen_seq[seq] = number
        rows.append(_Row(number, item, marker_pending))
    if not header_seen:
        raise _error("empty file; a QGC WPL 110 file starts with the line 'QGC WPL 110'", path, 1, "header")
    return rows


def parse_waypoints(
    text: str,
    *,
    path: str | PathLike[str] | None = None,
    mission_type: MissionType = MissionType.MISSION,
) -> Mission:
    """Read a QGC WPL 110 text into a ``Mission`` (see the module docstring for the home rule).

    Args:
        text: the whole file.
        path: the file name, used only in error messages.
        mission_type: which list the rows belong to (WPL files do not say); MAVProxy fence and
            rally files are FENCE and RALLY lists.

    Returns:
        The mission, every number exactly as written.

    Raises:
        WaypointsFormatError: a malformed header or row; names the line and the field.
    """
    where = None if path is None else str(path)
    rows = _rows(text, where, mission_type)
    if not rows:
        return Mission(mission_type=mission_type)
    first = rows[0]
    if first.item.command in _HOME_COMMANDS:
        home: MissionItem | None = first.item
        if first.marked_no_home and first.item == placeholder_home(mission_type):
            home = None
        return Mission(items=tuple(row.item for row in rows[1:]), home=home, mission_type=mission_type)
    # No home row: row INDEX is seq INDEX + 1, and seq references move with it.
    return Mission(items=tuple(shift_seq_references(row.item, +1) for row in rows), mission_type=mission_type)


def row_offset(mission: Mission) -> int:
    """A WPL file's row INDEX minus the model seq of the item on that row, for ``mission`` as
    ``parse_waypoints`` read it (or ``dump_waypoints`` writes it): 0 with a home row or the
    placeholder row, -1 for a file without one (row 0 holds the item at seq 1). The reports of
    such a file number its items by its rows (``mission.numbering``)."""
    if mission.home is None and mission.items and mission.items[0].command not in _HOME_COMMANDS:
        return -1
    return 0


def _row_text(index: int, item: MissionItem) -> str:
    fields = (
        str(index),
        str(item.current),
        str(item.frame),
        str(item.command),
        format_number(item.param1),
        format_number(item.param2),
        format_number(item.param3),
        format_number(item.param4),
        # An unset position is 0, as QGroundControl and Mission Planner write it: MAVProxy's
        # wp load turns x and y into integers (int(nan) fails) and the upload never starts.
        format_number(0.0 if item.x is None else item.x),
        format_number(0.0 if item.y is None else item.y),
        format_number(0.0 if item.z is None else item.z),
        str(item.autocontinue),
    )
    return "\t".join(fields)


def dump_waypoints(mission: Mission) -> str:
    """Write a ``Mission`` as QGC WPL 110 text; ``parse_waypoints`` reads it back equal.

    Args:
        mission: the mission. Extras, ComplexBlock structure and the mission type are not part
            of the format and are not written.

    Returns:
        The file text, tab-separated, LF line ends, with a final newline.

    Raises:
        InvalidMissionError: the home item is neither NAV_WAYPOINT nor command 0, so no reader
            could recognise it as home.
        UnsupportedItemError: the mission holds an opaque ComplexItem kept from a ``.plan``.
    """
    for index, item in enumerate(mission.items):
        if is_opaque_placeholder(item):
            kind = mission.blocks[item.block].kind if item.block is not None else "complex item"
            raise UnsupportedItemError(
                f"a {kind} ComplexItem kept unchecked from a .plan cannot be written as QGC WPL; "
                "open the plan in QGroundControl to expand it, or write a .plan",
                item=Mission.seq_of(index),
                field="block",
            )
    lines = [HEADER]
    if mission.home is not None:
        if mission.home.command not in _HOME_COMMANDS:
            raise InvalidMissionError(
                f"home item has command {mission.home.command}; a WPL home row must be NAV_WAYPOINT (16) "
                "or 0",
                item=0,
                field="command",
            )
        lines.append(_row_text(0, mission.home))
        lines.extend(_row_text(Mission.seq_of(i), item) for i, item in enumerate(mission.items))
    elif mission.items:
        first_is_home_like = mission.items[0].command in _HOME_COMMANDS
        if first_is_home_like:  # row 0 would read as home: say there is none, with a placeholder
            lines.append(NO_HOME_MARKER)
            lines.append(_row_text(0, placeholder_home(mission.mission_type)))
            lines.extend(_row_text(Mission.seq_of(i), item) for i, item in enumerate(mission.items))
        else:
            lines.extend(_row_text(i, shift_seq_references(item, -1)) for i, item in enumerate(mission.items))
    return "\n".join(lines) + "\n"
