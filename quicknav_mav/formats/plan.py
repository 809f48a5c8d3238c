"""QGroundControl ``.plan`` (JSON) to and from ``FlightPlan``, losslessly.

Layer: adapters (formats). Pure: works on ``str``; ``files.py`` owns paths and atomic writes.
Imports the standard library, ``errors`` and ``mission`` only.

What is read and written (see ``plan_items`` and ``plan_fence`` for the details):

* Top level: ``fileType`` "Plan", ``version`` 1; ``mission`` (version 2), ``geoFence``
  (versions 1, 2), ``rallyPoints`` (versions 1, 2). A file without ``mission`` is an empty
  mission. Other versions are refused, naming the field.
* ``mission``: ``firmwareType``, ``vehicleType``, ``cruiseSpeed``, ``hoverSpeed`` go to
  ``PlanSettings``; ``plannedHomePosition`` [lat, lon, AMSL alt] becomes ``Mission.home``, a
  NAV_WAYPOINT in frame GLOBAL (0). ``items`` are SimpleItems and ComplexItems.
* Sequence numbers follow the model: the item at ``items[i]`` has seq i + 1, counting every
  expanded item of a survey/CorridorScan (as QGroundControl numbers them) and one placeholder for
  an opaque block.
* DO_JUMP ``params[0]`` (and every other seq reference, ``mission.validate.seq_references``) is
  a ``doJumpId`` in the file: on reading it is resolved among the SimpleItems, as
  QGroundControl does, to the target's seq; on writing every SimpleItem gets doJumpId = its seq
  and references are written as doJumpIds; so does every expanded item of a ComplexItem (its
  doJumpIds are renumbered to its seqs, on reading and writing), so that the ids are unique
  across the plan however many items were inserted before a survey. A reference into a
  ComplexItem has no ``.plan`` form (QGroundControl reports "Could not find doJumpId": its loader,
  ``MissionController::_loadJsonMissionFileV2``, looks among top-level SimpleItems only) and is
  refused.
* Every key the product does not know is kept and re-emitted: top-level keys and the unknown keys
  of ``mission``, ``geoFence`` and ``rallyPoints`` in ``PlanSettings.extras`` (the sections under
  the keys ``"mission"``, ``"geoFence"``, ``"rallyPoints"``), item keys in ``MissionItem.extras``.
  ``groundStation`` "QGroundControl" is the default written when none was read.
* QGroundControl requires ``plannedHomePosition`` and ``firmwareType``. When the plan has no
  home or no firmware type, ``dump_plan`` writes ``[0, 0, 0]`` (for a fence- or rally-only
  plan, the centre of its points) / ``0`` (MAV_AUTOPILOT_GENERIC), and no key of its own:
  ``parse_plan`` reads ``[0, 0, 0]`` as no home and ``0`` as no firmware type, so
  ``parse_plan(dump_plan(p)) == p`` except that a fence-only plan reads back with that centre
  as its home. (Files that list ``"quicknavUnset"``, as earlier versions wrote, still read.)
* The JSON is read by ``documents.load_json``, within ``formats.limits`` (nesting, number
  sizes; ``NaN`` and ``Infinity`` are refused).
* Output is JSON with 4-space indentation and sorted keys, like QGroundControl's; whole numbers
  are written without a fraction and other floats as the shortest exact text.

Not supported: StructureScan and unknown ComplexItems (refused unless ``allow_unsupported``);
the QGC v1 mission layout (``complexItems`` at top level, pre-2017); JSON with comments.
Not written: the ``current`` flag (a ``.plan`` has none) and, for legacy items, the
``coordinate`` layout (the current ``params`` layout is written instead).
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from os import PathLike
from typing import Any

from ..errors import InvalidMissionError, PlanFormatError, UnsupportedItemError
from ..mission.model import (
    Command,
    ComplexBlock,
    Extras,
    FlightPlan,
    Frame,
    Mission,
    MissionItem,
    MissionType,
    PlanSettings,
)
from ..mission.validate import is_opaque_placeholder, seq_references
from .documents import load_json
from .plan_fence import dump_fence, dump_rally, parse_fence, parse_rally
from .plan_items import (
    dump_simple_item,
    expand_block,
    parse_complex_item,
    parse_simple_item,
    with_item_ids,
)
from .plan_json import JsonObject, Where, json_number, ordered_object

__all__ = ["UNSET_KEY", "dump_plan", "parse_plan"]

UNSET_KEY = "quicknavUnset"
_TOP_KEYS = frozenset({"fileType", "version", "mission", "geoFence", "rallyPoints"})
_MISSION_KEYS = frozenset(
    {
        "version",
        "items",
        "plannedHomePosition",
        "firmwareType",
        "vehicleType",
        "cruiseSpeed",
        "hoverSpeed",
        UNSET_KEY,
    }
)
_DEFAULT_GROUND_STATION = "QGroundControl"
_UNSET_NAMES = ("firmwareType", "plannedHomePosition")


def _decode(text: str, where: Where) -> Any:
    return load_json(text, path=where.path, error=PlanFormatError)


def _home_item(value: Any, where: Where) -> MissionItem:
    triple = where.array(value, "plannedHomePosition", 3)
    lat = where.number(triple[0], "plannedHomePosition", nullable=True)
    lon = where.number(triple[1], "plannedHomePosition", nullable=True)
    alt = where.number(triple[2], "plannedHomePosition", nullable=True)
    return MissionItem(
        command=Command.NAV_WAYPOINT,
        frame=Frame.GLOBAL,
        x=lat,
        y=lon,
        z=alt,
        mission_type=MissionType.MISSION,
    )


def _resolve_jump_ids(
    items: list[MissionItem], jump_ids: dict[int, int], where: Where, origin: list[int]
) -> list[MissionItem]:
    resolved = []
    for index, item in enumerate(items):
        names = seq_references(item) if item.block is None else ()
        changes: dict[str, float] = {}
        for name in names:
            value = getattr(item, name)
            if value is None:
                continue
            number = int(name[-1]) - 1
            at = where.at(f"mission.items[{origin[index]}]")
            if not value.is_integer() or int(value) not in jump_ids:
                raise at.error(
                    f"{item.name} refers to doJumpId {value!r}, which no SimpleItem has; give the "
                    "doJumpId of an existing item",
                    f"params[{number}]",
                )
            changes[name] = float(jump_ids[int(value)])
        resolved.append(item.with_changes(**changes) if changes else item)
    return resolved


def _parse_items(values: list[Any], where: Where, allow_unsupported: bool) -> Mission:
    items: list[MissionItem] = []
    origin: list[int] = []
    blocks: list[ComplexBlock] = []
    jump_ids: dict[int, int] = {}
    for index, value in enumerate(values):
        at = where.at(f"mission.items[{index}]")
        obj = at.obj(value)
        kind = obj.get("type")
        if kind == "SimpleItem":
            item, jump_id = parse_simple_item(obj, at)
            if jump_id is not None:
                # QGroundControl's lookup takes the first SimpleItem with the id.
                jump_ids.setdefault(jump_id, Mission.seq_of(len(items)))
            items.append(item)
            origin.append(index)
        elif kind == "ComplexItem":
            obj = with_item_ids(obj, Mission.seq_of(len(items)))
            block, expanded = parse_complex_item(obj, len(blocks), at, allow_unsupported=allow_unsupported)
            blocks.append(block)
            items.extend(expanded)
            origin.extend([index] * len(expanded))
        else:
            raise at.error(f"item type must be 'SimpleItem' or 'ComplexItem', got {kind!r}", "type")
    resolved = _resolve_jump_ids(items, jump_ids, where, origin)
    return Mission(items=tuple(resolved), blocks=tuple(blocks))


def _settings_and_mission(
    obj: JsonObject, where: Where, allow_unsupported: bool
) -> tuple[Mission, PlanSettings, dict[str, Any]]:
    at = where.at("mission")
    at.version(obj, (2,), "mission")
    if "items" not in obj:
        raise at.error(
            "missing key 'items'; a plan's mission needs an items array (it may be empty)", "items"
        )
    unset = set(at.array(obj.get(UNSET_KEY, []), UNSET_KEY))
    if not unset <= set(_UNSET_NAMES):
        raise at.error(f"{UNSET_KEY} may list only {list(_UNSET_NAMES)}", UNSET_KEY)
    mission = _parse_items(at.array(obj["items"], "items"), where, allow_unsupported)
    if "plannedHomePosition" in obj and "plannedHomePosition" not in unset:
        home = _home_item(obj["plannedHomePosition"], at)
        if (home.x, home.y, home.z) != (0.0, 0.0, 0.0):  # Null Island at sea level: no home
            mission = Mission(items=mission.items, blocks=mission.blocks, home=home)
    firmware = None
    if "firmwareType" in obj and "firmwareType" not in unset:
        firmware = at.integer(obj["firmwareType"], "firmwareType") or None  # 0: generic, unknown
    settings = PlanSettings(
        firmware_type=firmware,
        vehicle_type=None
        if obj.get("vehicleType") is None
        else at.integer(obj["vehicleType"], "vehicleType"),
        cruise_speed_m_s=at.number(obj.get("cruiseSpeed"), "cruiseSpeed", nullable=True),
        hover_speed_m_s=at.number(obj.get("hoverSpeed"), "hoverSpeed", nullable=True),
    )
    unknown = {k: v for k, v in obj.items() if k not in _MISSION_KEYS}
    return mission, settings, unknown


def parse_plan(
    text: str, *, path: str | PathLike[str] | None = None, allow_unsupported: bool = False
) -> FlightPlan:
    """Read a QGroundControl ``.plan`` text into a ``FlightPlan``.

    Args:
        text: the whole file.
        path: the file name, used only in error messages.
        allow_unsupported: keep StructureScan and unknown ComplexItems as opaque blocks (one
            placeholder item each, see ``mission.validate``) instead of refusing them.

    Returns:
        The plan: mission (with home and blocks), fence, rally points and settings.

    Raises:
        PlanFormatError: invalid JSON (with line and column), a wrong version, a missing or
            mistyped key; names the item (a JSON path) and the field.
        UnsupportedItemError: a ComplexItem without expanded items, unless allowed.
    """
    where = Where(None if path is None else str(path))
    top = where.obj(_decode(text, where))
    if top.get("fileType") != "Plan":
        raise where.error(
            f"fileType is {top.get('fileType')!r}; a QGroundControl plan has 'Plan'", "fileType"
        )
    where.version(top, (1,), "plan file")
    extras: dict[str, Any] = {k: v for k, v in top.items() if k not in _TOP_KEYS}
    if extras.get("groundStation") == _DEFAULT_GROUND_STATION:
        del extras["groundStation"]
    mission, settings = Mission(), PlanSettings()
    if "mission" in top:
        mission, settings, unknown = _settings_and_mission(
            where.get_obj(top, "mission"), where, allow_unsupported
        )
        if unknown:
            extras["mission"] = unknown
    fence = Mission(mission_type=MissionType.FENCE)
    if "geoFence" in top:
        fence, unknown = parse_fence(where.get_obj(top, "geoFence"), where.at("geoFence"))
        if unknown:
            extras["geoFence"] = unknown
    rally = Mission(mission_type=MissionType.RALLY)
    if "rallyPoints" in top:
        rally, unknown = parse_rally(where.get_obj(top, "rallyPoints"), where.at("rallyPoints"))
        if unknown:
            extras["rallyPoints"] = unknown
    if extras:
        settings = PlanSettings(
            firmware_type=settings.firmware_type,
            vehicle_type=settings.vehicle_type,
            cruise_speed_m_s=settings.cruise_speed_m_s,
            hover_speed_m_s=settings.hover_speed_m_s,
            extras=Extras.from_dict(extras),
        )
    return FlightPlan(mission=mission, fence=fence, rally=rally, settings=settings)


@dataclass(frozen=True, slots=True)
class _Run:
    start: int
    stop: int
    block: int | None


def _runs(items: Sequence[MissionItem]) -> Iterator[_Run]:
    start = 0
    while start < len(items):
        block = items[start].block
        stop = start + 1
        if block is not None:
            while stop < len(items) and items[stop].block == block:
                stop += 1
        yield _Run(start, stop, block)
        start = stop


def _check_block(mission: Mission, run: _Run, block: ComplexBlock) -> Any:
    obj = json.loads(block.json_text)
    run_items = mission.items[run.start : run.stop]
    if len(run_items) == 1 and is_opaque_placeholder(run_items[0]):
        return obj
    expected = expand_block(obj, run.block or 0, Where(None, f"complex item {run.block}"))
    if tuple(expected) != run_items:
        raise InvalidMissionError(
            f"the items of complex item {run.block} ({block.kind}) differ from its original JSON; a "
            "ComplexItem is re-emitted verbatim, so its items must not be edited",
            item=Mission.seq_of(run.start),
            field="block",
        )
    return obj


def _jump_params(mission: Mission, index: int, item: MissionItem) -> list[float | None]:
    params = [item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z]
    for name in seq_references(item):
        value = getattr(item, name)
        if value is None:
            continue  # written as null and read back as None
        if not value.is_integer() or not 1 <= value <= len(mission.items):
            # As a doJumpId it would match nothing, and the file could not be read back.
            raise InvalidMissionError(
                f"{item.name} refers to seq {value!r}, which is not an item 1..{len(mission.items)}",
                item=Mission.seq_of(index),
                field=name,
            )
        if mission.items[int(value) - 1].block is not None:
            raise UnsupportedItemError(
                f"{item.name} refers to seq {int(value)}, inside a ComplexItem; QGroundControl resolves "
                "jump targets among SimpleItems only",
                item=Mission.seq_of(index),
                field=name,
            )
    return params


def _dump_items(mission: Mission) -> list[Any]:
    out: list[Any] = []
    seen_blocks: set[int] = set()
    for run in _runs(mission.items):
        if run.block is not None:
            if run.block in seen_blocks:
                raise InvalidMissionError(
                    f"complex item {run.block} is split; its items must be contiguous",
                    item=Mission.seq_of(run.start),
                    field="block",
                )
            seen_blocks.add(run.block)
            obj = _check_block(mission, run, mission.blocks[run.block])
            out.append(with_item_ids(obj, Mission.seq_of(run.start)))
            continue
        item = mission.items[run.start]
        seq = Mission.seq_of(run.start)
        out.append(dump_simple_item(item, seq, _jump_params(mission, run.start, item)))
    return out


def _stand_in_home(plan: FlightPlan) -> list[Any]:
    """``plannedHomePosition`` for a plan without a home: QGroundControl requires one and centres
    its map there. A plan with a mission gets [0, 0, 0], read back as "no home" (a made-up home
    would let the first and RTL legs pass as checked); a fence- or rally-only plan (a download
    of the fence) the centre of its points, at 0 m, so that it opens where the fence is."""
    if plan.mission.items:
        return [0, 0, 0]
    points = [(item.x, item.y) for item in (*plan.fence.items, *plan.rally.items) if item.x or item.y]
    if not points:
        return [0, 0, 0]
    lat = sum(p[0] or 0.0 for p in points) / len(points)
    lon = sum(p[1] or 0.0 for p in points) / len(points)
    return [json_number(round(lat, 7)), json_number(round(lon, 7)), 0]


def dump_plan(plan: FlightPlan) -> str:
    """Write a ``FlightPlan`` as ``.plan`` JSON that QGroundControl opens and ``parse_plan`` reads
    back equal.

    Raises:
        UnsupportedItemError: a fence command with no ``.plan`` form (5005), or a jump into a
            ComplexItem.
        InvalidMissionError: the items of a ComplexBlock were edited or split.
    """
    extras = plan.settings.extras.to_dict()
    settings = plan.settings
    mission = plan.mission
    body: dict[str, Any] = {}
    if mission.home is None:
        body["plannedHomePosition"] = _stand_in_home(plan)
    else:
        home = mission.home
        body["plannedHomePosition"] = [json_number(home.x), json_number(home.y), json_number(home.z)]
    body["firmwareType"] = settings.firmware_type or 0  # MAV_AUTOPILOT_GENERIC when unknown
    if settings.vehicle_type is not None:
        body["vehicleType"] = settings.vehicle_type
    if settings.cruise_speed_m_s is not None:
        body["cruiseSpeed"] = json_number(settings.cruise_speed_m_s)
    if settings.hover_speed_m_s is not None:
        body["hoverSpeed"] = json_number(settings.hover_speed_m_s)
    body["items"] = _dump_items(mission)
    body["version"] = 2
    top = {
        "fileType": "Plan",
        "geoFence": dump_fence(plan.fence, extras.pop("geoFence", {})),
        "groundStation": _DEFAULT_GROUND_STATION,
        "mission": ordered_object(body, extras.pop("mission", {})),
        "rallyPoints": dump_rally(plan.rally, extras.pop("rallyPoints", {})),
        "version": 1,
    }
    return json.dumps(ordered_object(top, extras), indent=4, allow_nan=False) + "\n"
