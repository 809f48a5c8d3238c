"""Mission invariants, and the one list of params that hold a seq.

Layer: core (mission). Imports only the standard library, ``errors`` and ``mission.model``;
never ``geo``, pymavlink or any I/O.

Seq references (for renumbering, e.g. by the rewriter)
------------------------------------------------------
``seq_references(item)`` names the params of ``item`` whose value is a seq in the model's seq
space (home = 0, ``items[i]`` = i + 1). It is the single source of truth: the WPL adapter shifts
exactly these when a file has no home row, the ``.plan`` adapter converts exactly these to and
from ``doJumpId``, and a renumbering edit must remap exactly these through its old -> new map.

==========================  ==========  ===================================================
command                     param       when
==========================  ==========  ===================================================
DO_JUMP (177)               ``param1``  always (param2 is the repeat count, not a seq)
DO_SET_ROI (201)            ``param2``  when param1 == MAV_ROI_WPINDEX (2)
DO_SET_MISSION_CURRENT 224  ``param1``  when param1 >= 0 (-1 means "the current item")
==========================  ==========  ===================================================

JUMP_TAG (600) and DO_JUMP_TAG (601) hold tags, not seqs, and are deliberately absent: they
survive renumbering unchanged. common.xml has no other mission command whose param is a seq
(checked against pymavlink's common.xml and ardupilotmega.xml; there is no DO_CONDITION_JUMP).

Opaque blocks
-------------
A ``.plan`` ComplexItem that has no expanded items (StructureScan, unknown types), read with
``allow_unsupported=True``, is kept as a ``ComplexBlock`` plus one placeholder item
(``OPAQUE_BLOCK_COMMAND``, no position) that marks where it sits in the sequence. The
placeholder is not a flight item: it has no position, so the legs around it run from the item
before it to the item after it, which is *not* what the vehicle flies (QGroundControl expands
the block into its own items). ``is_opaque_placeholder`` finds them; a rewriter must not rewrite
a leg across one, and a WPL writer or an upload must refuse them.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from ..errors import InvalidMissionError
from .fence import fence_zones
from .model import (
    HOME_SEQ,
    Command,
    Frame,
    Mission,
    MissionItem,
    MissionType,
    command_name,
    has_location,
    is_destination,
    is_global_frame,
)

__all__ = [
    "FENCE_COMMANDS",
    "MAV_ROI_WPINDEX",
    "OPAQUE_BLOCK_COMMAND",
    "RALLY_COMMANDS",
    "is_opaque_placeholder",
    "seq_references",
    "shift_seq_references",
    "validate_mission",
    "validate_missions",
]

MAV_ROI_WPINDEX = 2
"""MAV_ROI_WPINDEX: DO_SET_ROI points at the waypoint whose seq is in param2."""

OPAQUE_BLOCK_COMMAND = 0
"""Command of the placeholder item that marks an opaque ComplexBlock (MAV_CMD 0 is unused)."""

FENCE_COMMANDS = frozenset(range(5000, 5006))
"""NAV_FENCE_RETURN_POINT .. NAV_FENCE_HOME_CIRCLE_INCLUSION (5005, development.xml)."""

RALLY_COMMANDS = frozenset({int(Command.NAV_RALLY_POINT)})

_KNOWN_FRAMES = frozenset(int(f) for f in Frame)


def seq_references(item: MissionItem) -> tuple[str, ...]:
    """Names of the params of ``item`` that hold a seq (see the module docstring).

    Args:
        item: any mission item.

    Returns:
        A tuple of field names such as ``("param1",)``; empty when the item holds no seq.
    """
    command = item.command
    if command == Command.DO_JUMP:
        return ("param1",)
    if command == Command.DO_SET_ROI and item.param1 == MAV_ROI_WPINDEX:
        return ("param2",)
    if command == 224 and item.param1 is not None and item.param1 >= 0:
        return ("param1",)
    return ()


def shift_seq_references(item: MissionItem, delta: int) -> MissionItem:
    """A copy of ``item`` with every seq reference moved by ``delta`` (None stays None)."""
    names = seq_references(item)
    if not names:
        return item
    changes: dict[str, float | None] = {}
    for name in names:
        value = getattr(item, name)
        changes[name] = None if value is None else value + delta
    return item.with_changes(**changes)


def is_opaque_placeholder(item: MissionItem) -> bool:
    """True when ``item`` only marks where an opaque (unexpanded) ComplexBlock sits."""
    return item.block is not None and item.command == OPAQUE_BLOCK_COMMAND and not item.has_location


def _is_whole(value: float) -> bool:
    return math.isfinite(value) and float(value).is_integer()


def _fail(message: str, index: int, item: MissionItem, field: str) -> InvalidMissionError:
    return InvalidMissionError(
        f"{command_name(item.command)}: {message}", item=Mission.seq_of(index), field=field
    )


def _check_seq_target(mission: Mission, index: int, item: MissionItem, field: str, what: str) -> None:
    value = getattr(item, field)
    last = len(mission.items)
    if value is None:
        raise _fail(f"{what} is unset (NaN); give the seq of an item 1..{last}", index, item, field)
    if not _is_whole(value):
        raise _fail(f"{what} {value!r} is not a whole number", index, item, field)
    target = int(value)
    if target == HOME_SEQ:
        raise _fail(
            f"{what} is 0, the home slot; ArduPilot rejects jumps to home, target an item 1..{last}",
            index,
            item,
            field,
        )
    if not 1 <= target <= last:
        raise _fail(f"{what} {target} does not exist; the mission has items 1..{last}", index, item, field)


def _check_position(index: int, item: MissionItem) -> None:
    if item.frame not in _KNOWN_FRAMES:
        raise _fail(
            f"frame {item.frame} is not a MAV_FRAME this command can use; expected one of "
            f"{sorted(_KNOWN_FRAMES)}",
            index,
            item,
            "frame",
        )
    if not is_global_frame(item.frame):
        return
    lat, lon = item.x, item.y
    if (lat is None) != (lon is None):
        missing = "latitude" if lat is None else "longitude"
        raise _fail(
            f"{missing} is unset (NaN) but the other coordinate is set",
            index,
            item,
            "x" if lat is None else "y",
        )
    if lat is None:
        if is_destination(item.command):
            raise _fail(
                "latitude/longitude are unset (NaN): the vehicle cannot fly there; give a position, "
                "or 0, 0 for 'where the vehicle is'",
                index,
                item,
                "x",
            )
        return
    assert lon is not None
    if not -90.0 <= lat <= 90.0:
        raise _fail(f"latitude {lat!r} is outside -90..90 degrees", index, item, "x")
    if not -180.0 <= lon <= 180.0:
        raise _fail(f"longitude {lon!r} is outside -180..180 degrees", index, item, "y")


def _check_blocks(mission: Mission) -> None:
    seen_done: set[int] = set()
    previous: int | None = None
    for index, item in enumerate(mission.items):
        block = item.block
        if block != previous and previous is not None:
            seen_done.add(previous)
        if block is not None and block in seen_done:
            raise _fail(
                f"belongs to complex item {block}, whose items must be contiguous", index, item, "block"
            )
        previous = block
    referenced = {item.block for item in mission.items if item.block is not None}
    for block_index in range(len(mission.blocks)):
        if block_index not in referenced:
            raise InvalidMissionError(
                f"complex item {block_index} ({mission.blocks[block_index].kind}) has no items in the mission",
                field="blocks",
            )


def _check_list_type(mission: Mission, index: int, item: MissionItem) -> None:
    command = item.command
    if mission.mission_type == MissionType.MISSION:
        if command in FENCE_COMMANDS or command in RALLY_COMMANDS:
            kind = "fence" if command in FENCE_COMMANDS else "rally"
            raise _fail(
                f"a {kind} command in a mission list; read the file as a {kind} file", index, item, "command"
            )
    elif mission.mission_type == MissionType.FENCE:
        if command not in FENCE_COMMANDS:
            raise _fail("only fence commands 5000-5005 belong in a fence list", index, item, "command")
    elif command not in RALLY_COMMANDS:
        raise _fail("only NAV_RALLY_POINT (5100) belongs in a rally list", index, item, "command")


def validate_mission(mission: Mission) -> None:
    """Check the invariants a mission must hold before it is written or uploaded.

        Checks, per item: the command belongs in the list's mission type; located commands use a
        known frame and, in global frames, latitude -90..90 and longitude -180..180, both set for
        commands the vehicle flies to; DO_JUMP targets and DO_SET_ROI (WPINDEX) indexes name an
        existing item 1..n (never 0, home, which ArduPilot rejects); a DO_JUMP repeat count is a whole
        number >= -1; the items of each ComplexBlock are contiguous; a fence list's polygons have the
    vertex count their param1 says (>= 3) and its circles a positive radius (``fence.fence_zones``). Seq contiguity holds by
        construction in the model (``items[i]`` has seq i + 1) and is checked by the parsers.

        Args:
            mission: the mission to check.

        Raises:
            InvalidMissionError: the first broken invariant, with ``item`` (seq) and ``field`` set.
    """
    if mission.home is not None and mission.home.command not in (0, Command.NAV_WAYPOINT):
        raise InvalidMissionError(
            f"home item has command {mission.home.command}; home is a NAV_WAYPOINT (16) or Mission "
            "Planner's command 0",
            item=HOME_SEQ,
            field="command",
        )
    for index, item in enumerate(mission.items):
        _check_list_type(mission, index, item)
        if has_location(item.command):
            _check_position(index, item)
        if item.command == Command.DO_JUMP:
            _check_seq_target(mission, index, item, "param1", "jump target")
            repeat = item.param2
            if repeat is None or not _is_whole(repeat) or repeat < -1:
                raise _fail(
                    f"repeat count {repeat!r} must be a whole number >= -1 (-1 repeats forever)",
                    index,
                    item,
                    "param2",
                )
        elif item.command == Command.DO_SET_ROI and item.param1 == MAV_ROI_WPINDEX:
            _check_seq_target(mission, index, item, "param2", "ROI waypoint index")
    _check_blocks(mission)
    if mission.mission_type == MissionType.FENCE:
        fence_zones(mission)  # polygons of param1 vertices (>= 3), circles with a radius


def validate_missions(missions: Iterable[Mission]) -> None:
    """``validate_mission`` on each of ``missions`` (a plan's mission, fence and rally lists)."""
    for mission in missions:
        validate_mission(mission)
