"""``.plan`` mission items: SimpleItem and ComplexItem JSON to and from ``MissionItem``.

Layer: adapters (formats). Standard library, ``errors`` and ``mission`` only; no I/O.

* SimpleItem, current layout: ``params`` holds 7 values (p1..p4, lat, lon, alt). Legacy layout:
  4 ``params`` plus a ``coordinate`` ``[lat, lon, alt]``. Both are read; the current one is
  written. ``null`` is None in the model.
* Keys the model does not know ride in ``MissionItem.extras``. ``AMSLAltAboveTerrain``,
  ``Altitude`` and ``AltitudeMode`` are *derived* for located items in global frames: on
  writing, an item gets the values QGroundControl itself would write for its frame (Altitude =
  z; AltitudeMode 1 relative for frames 3/6, 2 absolute for 0/5, 4 terrain for 10/11;
  AMSLAltAboveTerrain null) unless its extras say otherwise; on reading, a derived key whose value
  equals that default is not stored. So items inserted by an edit (no extras) get the keys QGC
  needs, read back without extras, and a file's own non-default values (AltitudeMode 3...) are
  kept exactly.
* ComplexItem ``survey`` (versions 4, 5) and ``CorridorScan`` (version 2): their
  ``TransectStyleComplexItem.Items`` are read as ordinary items with ``block`` set, and the
  ComplexItem JSON is kept verbatim in a ``ComplexBlock`` and re-emitted unchanged, except that
  the doJumpIds of its items are their seqs (``with_item_ids``, on reading and on writing), as
  QGroundControl writes them. Seq references inside a block are kept raw (QGroundControl
  regenerates those items anyway).
* Other ComplexItems (``StructureScan``, unknown types) have no expanded items: refused with
  UnsupportedItemError, or with ``allow_unsupported`` kept as an opaque block marked by one
  placeholder item (see ``mission.validate``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from ..errors import UnsupportedItemError
from ..mission.model import (
    AltFrame,
    ComplexBlock,
    Extras,
    Frame,
    MissionItem,
    MissionType,
    alt_frame_of,
    command_name,
    has_location,
)
from ..mission.validate import OPAQUE_BLOCK_COMMAND
from .plan_json import JsonObject, Where, json_number, ordered_object

__all__ = [
    "EXPANDED_KINDS",
    "derived_keys",
    "dump_simple_item",
    "expand_block",
    "parse_complex_item",
    "parse_simple_item",
    "with_item_ids",
]

_SIMPLE_KEYS = frozenset({"type", "command", "frame", "autoContinue", "params", "doJumpId", "coordinate"})
_ALTITUDE_MODES = {AltFrame.RELATIVE: 1, AltFrame.AMSL: 2, AltFrame.TERRAIN: 4}
# QGroundControl: SurveyComplexItem loads v4/v5 with expanded items (v2/v3 have none);
# CorridorScanComplexItem loads only v2; TransectStyleComplexItem 0 (unstamped), 1, 2.
EXPANDED_KINDS: dict[str, tuple[int, ...]] = {"survey": (4, 5), "CorridorScan": (2,)}
_TRANSECT_VERSIONS = (0, 1, 2)


def derived_keys(item: MissionItem) -> dict[str, Any]:
    """The altitude keys QGroundControl writes for ``item``, from its frame and z."""
    alt_frame = alt_frame_of(item.frame)
    if alt_frame is None or not has_location(item.command):
        return {}
    return {
        "AMSLAltAboveTerrain": None,
        "Altitude": json_number(item.z),
        "AltitudeMode": _ALTITUDE_MODES[alt_frame],
    }


def _same_json(a: Any, b: Any) -> bool:
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, bool) or isinstance(b, bool):
        return False
    if isinstance(a, int | float) and isinstance(b, int | float):
        return float(a) == float(b)
    return False


def parse_simple_item(
    obj: Mapping[str, Any], where: Where, *, block: int | None = None
) -> tuple[MissionItem, int | None]:
    """A SimpleItem object as a ``MissionItem`` (seq references still raw) and its doJumpId."""
    if obj.get("type") != "SimpleItem":
        raise where.error(f"expected type 'SimpleItem', got {obj.get('type')!r}", "type")
    for key in ("command", "frame", "params"):
        if key not in obj:
            raise where.error(f"SimpleItem is missing {key!r}", key)
    command = where.integer(obj["command"], "command")
    frame = where.integer(obj["frame"], "frame")
    # MAVLink's uint16 and uint8, as the WPL reader and the wire have them: a file that held
    # more would be written to a WPL file that no reader accepts, and could not be uploaded.
    for name, value, upper in (("command", command, 65535), ("frame", frame, 255)):
        if not 0 <= value <= upper:
            raise where.error(f"{name} {value} is out of range (0..{upper})", name)
    auto = where.boolean(obj.get("autoContinue", True), "autoContinue")
    if "coordinate" in obj:
        params = where.array(obj["params"], "params", 4)
        coordinate = where.array(obj["coordinate"], "coordinate", 3)
        raw = list(params) + list(coordinate)
        names = [f"params[{i}]" for i in range(4)] + [f"coordinate[{i}]" for i in range(3)]
    else:
        raw = list(where.array(obj["params"], "params", 7))
        names = [f"params[{i}]" for i in range(7)]
    values = [where.number(v, n, nullable=True) for v, n in zip(raw, names, strict=True)]
    jump_id = None if obj.get("doJumpId") is None else where.integer(obj["doJumpId"], "doJumpId")
    item = MissionItem(
        command=command,
        frame=frame,
        param1=values[0],
        param2=values[1],
        param3=values[2],
        param4=values[3],
        x=values[4],
        y=values[5],
        z=values[6],
        current=0,
        autocontinue=1 if auto else 0,
        mission_type=MissionType.MISSION,
        block=block,
    )
    derived = derived_keys(item)
    extras = {
        key: value
        for key, value in obj.items()
        if key not in _SIMPLE_KEYS and not (key in derived and _same_json(value, derived[key]))
    }
    if extras:
        item = item.with_changes(extras=Extras.from_dict(extras))
    return item, jump_id


def dump_simple_item(item: MissionItem, jump_id: int, params: list[float | None]) -> JsonObject:
    """A SimpleItem object for ``item``; ``params`` are the 7 values with doJumpIds in place."""
    known: dict[str, Any] = derived_keys(item)
    known.update(
        {
            "autoContinue": bool(item.autocontinue),
            "command": item.command,
            "doJumpId": jump_id,
            "frame": item.frame,
            "params": [json_number(v) for v in params],
            "type": "SimpleItem",
        }
    )
    return ordered_object(known, item.extras.to_dict())


def with_item_ids(obj: Mapping[str, Any], first_seq: int) -> Any:
    """``obj`` (a ComplexItem) with the doJumpId of each of its expanded items set to that item's
    seq, counting from ``first_seq``: QGroundControl writes every item's doJumpId as its sequence
    number (``MissionItem::save``), complex items' own included, so ids stay unique across the
    plan after items were inserted before the block. Anything not shaped like a transect item
    list is left as it is (the reader reports it)."""
    transect = obj.get("TransectStyleComplexItem")
    if not isinstance(transect, dict) or not isinstance(transect.get("Items"), list):
        return obj
    inner: list[Any] = transect["Items"]
    renumbered = [
        {**value, "doJumpId": first_seq + index} if isinstance(value, dict) else value
        for index, value in enumerate(inner)
    ]
    return {**obj, "TransectStyleComplexItem": {**transect, "Items": renumbered}}


def expand_block(obj: Mapping[str, Any], block: int, where: Where) -> list[MissionItem]:
    """The expanded items of a survey/CorridorScan object (versions already checked)."""
    transect = where.get_obj(obj, "TransectStyleComplexItem")
    kind = obj.get("complexItemType")
    if "Items" not in transect:
        raise where.error(
            f"{kind} ComplexItem has no TransectStyleComplexItem.Items (its generated items are "
            "missing); open and re-save the plan in QGroundControl so it writes them",
            "TransectStyleComplexItem.Items",
        )
    inner = where.array(transect["Items"], "TransectStyleComplexItem.Items")
    if not inner:
        raise where.error(
            f"{kind} ComplexItem has an empty Items array; re-save the plan in QGroundControl",
            "TransectStyleComplexItem.Items",
        )
    items = []
    for index, value in enumerate(inner):
        sub = Where(where.path, f"{where.item}.TransectStyleComplexItem.Items[{index}]")
        item, _ = parse_simple_item(sub.obj(value), sub, block=block)
        items.append(item)
    return items


def parse_complex_item(
    obj: Mapping[str, Any], block: int, where: Where, *, allow_unsupported: bool
) -> tuple[ComplexBlock, list[MissionItem]]:
    """A ComplexItem object as a ``ComplexBlock`` and the items that stand for it."""
    kind = obj.get("complexItemType")
    if not isinstance(kind, str):
        raise where.error(f"ComplexItem needs a string complexItemType, got {kind!r}", "complexItemType")
    verbatim = ComplexBlock(kind=kind, json_text=json.dumps(obj, allow_nan=False))
    if kind in EXPANDED_KINDS:
        where.version(obj, EXPANDED_KINDS[kind], f"{kind} ComplexItem")
        transect = where.get_obj(obj, "TransectStyleComplexItem")
        if transect.get("version", 0) not in _TRANSECT_VERSIONS:
            raise where.error(
                f"TransectStyleComplexItem version {transect.get('version')!r} is not supported; "
                "expected 1 or 2",
                "TransectStyleComplexItem.version",
            )
        return verbatim, expand_block(obj, block, where)
    if not allow_unsupported:
        raise UnsupportedItemError(
            f"ComplexItem {kind!r} carries no expanded items, so its flight path is unknown; remove it, "
            "or pass it through unchecked (allow_unsupported / --allow-unsupported): the legs around it "
            "are then not checked",
            path=where.path,
            item=where.item,
            field="complexItemType",
        )
    # Every param and coordinate is 0 (the model's defaults): no position, nothing to fly.
    placeholder = MissionItem(command=OPAQUE_BLOCK_COMMAND, frame=Frame.MISSION, block=block)
    return verbatim, [placeholder]


def describe(item: MissionItem) -> str:
    """``"DO_JUMP (177)"`` for messages."""
    return f"{command_name(item.command)} ({item.command})"
