"""Hypothesis strategies for mission items, missions and flight plans.

Shared by the format, validation and rewriter tests; the names and keyword arguments below are a
stable interface:

* ``mission_items(mission_type=..., float32=False, extras=False)``: one item, never a DO_JUMP.
* ``missions(mission_type=..., min_items=0, max_items=12, home=None, jumps=True, float32=False)``:
  a mission that passes ``validate_mission``: located items in global frames have lat/lon in
  range, DO_JUMP targets and DO_SET_ROI waypoint indexes name existing items (never home).
  ``home=None`` draws with or without a home; True/False forces it.
* ``flight_plans()``: a ``FlightPlan`` that a ``.plan`` file can hold (so ``parse_plan(dump_plan(p))
  == p``): no ``current`` flags, unknown keys in extras, survey blocks, canonical fence and rally.

Numbers are drawn to stress exactness: degE7 values, 8-decimal values, arbitrary doubles, None
(NaN), -0.0 and whole numbers. ``float32=True`` keeps params float32-representable (MISSION_ITEM
carries float32 params) and lat/lon on the degE7 grid (MISSION_ITEM_INT).
"""

from __future__ import annotations

import json
import struct
from collections.abc import Collection
from typing import Any

from hypothesis import strategies as st

from quicknav_mav.formats.plan_items import dump_simple_item, with_item_ids
from quicknav_mav.mission.model import (
    ComplexBlock,
    Extras,
    FlightPlan,
    Frame,
    Mission,
    MissionItem,
    MissionType,
    PlanSettings,
)

__all__ = ["flight_plans", "mission_items", "missions"]

LOCATED_COMMANDS = (16, 17, 18, 19, 21, 22, 31, 36, 82, 84, 85, 189, 195)
PLAIN_COMMANDS = (20, 93, 112, 113, 114, 115, 178, 183, 203, 206, 211, 218, 600, 601, 2000)
UNKNOWN_COMMANDS = (31337, 45000, 1)
GLOBAL_FRAMES = (0, 3, 5, 6, 10, 11)
FENCE_COMMANDS = (5000, 5001, 5002, 5003, 5004)

# Keys a .plan SimpleItem writes itself (or derives); extras never use them.
_PLAN_ITEM_KEYS = {"type", "command", "frame", "autoContinue", "params", "doJumpId", "coordinate"}
_DERIVED_KEYS = {"AMSLAltAboveTerrain", "Altitude", "AltitudeMode"}


def _to_float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def _doubles(float32: bool) -> st.SearchStrategy[float]:
    if float32:
        return st.floats(width=32, allow_nan=False, allow_infinity=False)
    return st.floats(allow_nan=False, allow_infinity=False)


def params(*, float32: bool = False) -> st.SearchStrategy[float | None]:
    """A param value: None (NaN), whole numbers, -0.0, short decimals or any finite double."""
    decimals = st.integers(-(10**9), 10**9).map(lambda n: n / 10**6)
    if float32:
        decimals = decimals.map(_to_float32)
    return st.one_of(
        st.none(),
        st.sampled_from([0.0, -0.0, 1.0, -1.0, 2.0, 15.0]),
        st.integers(-100_000, 100_000).map(float),
        decimals,
        _doubles(float32),
    )


def latitudes(*, float32: bool = False) -> st.SearchStrategy[float]:
    """Latitudes in degrees: degE7 grid values, and unless ``float32`` 8-decimal and any doubles."""
    grid = st.integers(-900_000_000, 900_000_000).map(lambda n: n / 1e7)
    if float32:
        return grid
    return st.one_of(
        grid,
        st.integers(-9_000_000_000, 9_000_000_000).map(lambda n: n / 1e8),
        st.floats(-90.0, 90.0),
        st.just(0.0),
    )


def longitudes(*, float32: bool = False) -> st.SearchStrategy[float]:
    grid = st.integers(-1_800_000_000, 1_800_000_000).map(lambda n: n / 1e7)
    if float32:
        return grid
    return st.one_of(
        grid,
        st.integers(-18_000_000_000, 18_000_000_000).map(lambda n: n / 1e8),
        st.floats(-180.0, 180.0),
        st.just(0.0),
    )


_json_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**40), 2**40),
    st.floats(allow_nan=False, allow_infinity=False),
    st.text(max_size=8),
)
_json_values = st.recursive(
    _json_scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(min_size=1, max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


def extras(forbidden: Collection[str] = ()) -> st.SearchStrategy[Extras]:
    """Unknown format keys with JSON values; never a key in ``forbidden``."""
    keys = st.text(st.characters(codec="ascii", categories=("L", "N")), min_size=1, max_size=12).filter(
        lambda k: k not in forbidden
    )
    return st.dictionaries(keys, _json_values, max_size=3).map(Extras.from_dict)


@st.composite
def mission_items(
    draw: st.DrawFn,
    mission_type: MissionType = MissionType.MISSION,
    *,
    float32: bool = False,
    extras_keys: bool = False,
    current: bool = True,
) -> MissionItem:
    """One item of ``mission_type``; never a DO_JUMP or a seq-holding command."""
    if mission_type == MissionType.FENCE:
        command = draw(st.sampled_from(FENCE_COMMANDS))
    elif mission_type == MissionType.RALLY:
        command = 5100
    else:
        command = draw(st.sampled_from(LOCATED_COMMANDS + PLAIN_COMMANDS + UNKNOWN_COMMANDS))
    located = command in LOCATED_COMMANDS or mission_type != MissionType.MISSION
    if located:
        frame = draw(st.sampled_from(GLOBAL_FRAMES))
        x: float | None = draw(latitudes(float32=float32))
        y: float | None = draw(longitudes(float32=float32))
    else:
        frame = draw(st.sampled_from((Frame.MISSION, Frame.GLOBAL_RELATIVE_ALT, 0, 42)))
        x = draw(params(float32=float32))
        y = draw(params(float32=float32))
    p = params(float32=float32)
    return MissionItem(
        command=command,
        frame=int(frame),
        param1=draw(p),
        param2=draw(p),
        param3=draw(p),
        param4=draw(p),
        x=x,
        y=y,
        z=draw(p),
        current=draw(st.sampled_from((0, 0, 0, 1))) if current else 0,
        autocontinue=draw(st.sampled_from((1, 1, 0))),
        mission_type=mission_type,
        extras=draw(extras(_PLAN_ITEM_KEYS | _DERIVED_KEYS)) if extras_keys else Extras(),
    )


@st.composite
def home_items(
    draw: st.DrawFn, mission_type: MissionType = MissionType.MISSION, *, float32: bool = False
) -> MissionItem:
    """A raw home item as ArduPilot or a WPL row 0 holds it (NAV_WAYPOINT, or Mission Planner's 0)."""
    return MissionItem(
        command=draw(st.sampled_from((16, 16, 0))),
        frame=draw(st.sampled_from((0, 0, 3))),
        param1=draw(params(float32=float32)),
        param2=0.0,
        param3=0.0,
        param4=0.0,
        x=draw(latitudes(float32=float32)),
        y=draw(longitudes(float32=float32)),
        z=draw(params(float32=float32)),
        current=draw(st.sampled_from((0, 1))),
        autocontinue=1,
        mission_type=mission_type,
    )


def _seq_holders(
    draw: st.DrawFn, count: int, *, float32: bool, current: bool
) -> list[tuple[int, MissionItem]]:
    """DO_JUMP / DO_SET_ROI(WPINDEX) items to insert, with their final targets."""
    holders = []
    for _ in range(draw(st.integers(0, 2))):
        repeat = float(draw(st.integers(-1, 5)))
        holders.append(
            (
                draw(st.integers(0, count)),
                MissionItem(
                    command=177,
                    frame=Frame.MISSION,
                    param1=None,  # target filled in once the final length is known
                    param2=repeat,
                    current=draw(st.sampled_from((0, 1))) if current else 0,
                    autocontinue=1,
                ),
            )
        )
    if draw(st.booleans()):
        holders.append(
            (
                draw(st.integers(0, count)),
                MissionItem(
                    command=201,
                    frame=Frame.GLOBAL_RELATIVE_ALT,
                    param1=2.0,
                    param2=None,
                    x=draw(latitudes(float32=float32)),
                    y=draw(longitudes(float32=float32)),
                    z=10.0,
                ),
            )
        )
    return holders


def _insert_references(draw: st.DrawFn, items: list[MissionItem], *, float32: bool) -> list[MissionItem]:
    holders = _seq_holders(draw, len(items), float32=float32, current=True)
    for offset, (position, holder) in enumerate(sorted(holders, key=lambda h: h[0])):
        items.insert(position + offset, holder)
    targets = list(range(1, len(items) + 1))
    result = []
    for item in items:
        if item.command == 177 and item.param1 is None:
            item = item.with_changes(param1=float(draw(st.sampled_from(targets))))
        elif item.command == 201 and item.param1 == 2.0 and item.param2 is None:
            item = item.with_changes(param2=float(draw(st.sampled_from(targets))))
        result.append(item)
    return result


@st.composite
def missions(
    draw: st.DrawFn,
    mission_type: MissionType = MissionType.MISSION,
    *,
    min_items: int = 0,
    max_items: int = 12,
    home: bool | None = None,
    jumps: bool = True,
    float32: bool = False,
) -> Mission:
    """A valid mission (``validate_mission`` accepts it) of ``mission_type``."""
    items = draw(
        st.lists(mission_items(mission_type, float32=float32), min_size=min_items, max_size=max_items)
    )
    if jumps and mission_type == MissionType.MISSION and items:
        items = _insert_references(draw, items, float32=float32)
    with_home = draw(st.booleans()) if home is None else home
    home_item = draw(home_items(mission_type, float32=float32)) if with_home else None
    return Mission(items=tuple(items), home=home_item, mission_type=mission_type)


# --- flight plans -----------------------------------------------------------------------------

_TOP_KNOWN = {"fileType", "version", "mission", "geoFence", "rallyPoints", "groundStation"}
_MISSION_KNOWN = {
    "version",
    "items",
    "plannedHomePosition",
    "firmwareType",
    "vehicleType",
    "cruiseSpeed",
    "hoverSpeed",
    "quicknavUnset",
}


@st.composite
def _survey_block(draw: st.DrawFn, block: int, first_seq: int) -> tuple[ComplexBlock, list[MissionItem]]:
    inner = draw(st.lists(mission_items(current=False), min_size=1, max_size=5))
    inner = [item.with_changes(block=block) for item in inner]
    items_json = [
        dump_simple_item(
            item, first_seq + i, [item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z]
        )
        for i, item in enumerate(inner)
    ]
    obj: dict[str, Any] = {
        "TransectStyleComplexItem": {"Items": items_json, "version": draw(st.sampled_from((1, 2)))},
        "angle": draw(st.integers(0, 359)),
        "complexItemType": "survey",
        "polygon": [[47.0, 8.0], [47.001, 8.0], [47.001, 8.001]],
        "type": "ComplexItem",
        "version": draw(st.sampled_from((4, 5))),
    }
    return ComplexBlock(kind="survey", json_text=json.dumps(obj)), inner


@st.composite
def _plan_mission(draw: st.DrawFn) -> Mission:
    simple = draw(st.lists(mission_items(current=False, extras_keys=True), max_size=8))
    pieces: list[MissionItem] = []
    blocks: list[ComplexBlock] = []
    cut = draw(st.integers(0, len(simple)))
    pieces.extend(simple[:cut])
    if draw(st.booleans()):
        block, inner = draw(_survey_block(len(blocks), len(pieces) + 1))
        blocks.append(block)
        pieces.extend(inner)
    pieces.extend(simple[cut:])
    allowed = [i + 1 for i, item in enumerate(pieces) if item.block is None]
    # References are inserted later; targets among SimpleItems only (QGC's rule), shifted below.
    if allowed and draw(st.booleans()):
        jumps = []
        for _ in range(draw(st.integers(1, 2))):
            jumps.append(
                MissionItem(command=177, frame=2, param1=None, param2=float(draw(st.integers(-1, 3))))
            )
        position = draw(st.integers(0, len(pieces)))
        # Insert at a block boundary only, so blocks stay contiguous.
        while (
            0 < position < len(pieces)
            and pieces[position - 1].block is not None
            and pieces[position].block is not None
        ):
            position += 1
        pieces[position:position] = jumps
    targets = [i + 1 for i, item in enumerate(pieces) if item.block is None and item.command != 177]
    final = []
    for item in pieces:
        if item.command == 177 and item.param1 is None:
            item = item.with_changes(param1=float(draw(st.sampled_from(targets))) if targets else 1.0)
        final.append(item)
    if not targets:
        final = [item for item in final if item.command != 177]
    home = None
    if draw(st.booleans()):
        home = MissionItem(
            command=16,
            frame=0,
            x=draw(latitudes()),
            y=draw(longitudes()),
            z=draw(st.one_of(st.none(), params())),
        )
    # A block's inner doJumpIds are its items' seqs (as QGroundControl writes them and the
    # reader renumbers them), also after the jumps were inserted before it.
    for number, block in enumerate(blocks):
        first = next(i for i, item in enumerate(final) if item.block == number) + 1
        text = json.dumps(with_item_ids(json.loads(block.json_text), first))
        blocks[number] = ComplexBlock(kind=block.kind, json_text=text)
    return Mission(items=tuple(final), home=home, blocks=tuple(blocks))


@st.composite
def _fence(draw: st.DrawFn) -> Mission:
    items: list[MissionItem] = []
    fence = MissionType.FENCE
    if draw(st.booleans()):
        items.append(
            MissionItem(
                command=5000,
                frame=3,
                param1=0.0,
                x=draw(latitudes()),
                y=draw(longitudes()),
                z=draw(params()),
                mission_type=fence,
            )
        )
    for _ in range(draw(st.integers(0, 2))):
        command = draw(st.sampled_from((5001, 5002)))
        count = draw(st.integers(3, 5))
        for _ in range(count):
            items.append(
                MissionItem(
                    command=command,
                    frame=0,
                    param1=float(count),
                    x=draw(latitudes()),
                    y=draw(longitudes()),
                    z=0.0,
                    mission_type=fence,
                )
            )
    for _ in range(draw(st.integers(0, 2))):
        radius = draw(st.floats(0.5, 5000.0))
        items.append(
            MissionItem(
                command=draw(st.sampled_from((5003, 5004))),
                frame=0,
                param1=radius,
                x=draw(latitudes()),
                y=draw(longitudes()),
                z=0.0,
                mission_type=fence,
            )
        )
    return Mission(items=tuple(items), mission_type=fence)


@st.composite
def _rally(draw: st.DrawFn) -> Mission:
    points = draw(st.lists(st.tuples(latitudes(), longitudes(), st.one_of(st.none(), params())), max_size=3))
    return Mission(
        items=tuple(
            MissionItem(command=5100, frame=3, x=lat, y=lon, z=alt, mission_type=MissionType.RALLY)
            for lat, lon, alt in points
        ),
        mission_type=MissionType.RALLY,
    )


@st.composite
def _plan_settings(draw: st.DrawFn) -> PlanSettings:
    top = draw(extras(_TOP_KNOWN)).to_dict()
    if draw(st.booleans()):
        top["groundStation"] = draw(st.sampled_from(["LiniaGenerator", "MissionPlanner"]))
    section = draw(extras(_MISSION_KNOWN)).to_dict()
    if section:
        top["mission"] = section
    speed = st.one_of(st.none(), st.floats(0.1, 100.0))
    return PlanSettings(
        firmware_type=draw(st.sampled_from((None, 0, 3, 12))),
        vehicle_type=draw(st.sampled_from((None, 1, 2, 20))),
        cruise_speed_m_s=draw(speed),
        hover_speed_m_s=draw(speed),
        extras=Extras.from_dict(top),
    )


@st.composite
def flight_plans(draw: st.DrawFn) -> FlightPlan:
    """A ``FlightPlan`` that a ``.plan`` file can hold exactly."""
    return FlightPlan(
        mission=draw(_plan_mission()),
        fence=draw(_fence()),
        rally=draw(_rally()),
        settings=draw(_plan_settings()),
    )
