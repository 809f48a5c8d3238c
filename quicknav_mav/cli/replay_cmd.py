"""``quicknav-mav replay LOG.tlog``: the mission transfers in a recorded log, rebuilt and rewritten.

Edge layer. Reads the log through ``mavlink.replay`` (corrupt records are skipped and counted),
lists every transfer (direction, mission type, item count, completed or not), rebuilds the list
each completed transfer carried, and, with ``--obstacles``, rewrites it and reports per mission.
A transfer that cannot be rebuilt says why (``not_rebuilt``: items never seen, no final ACK, a
refusing ACK, items that do not form a valid list). Writes nothing. Exit status 0, or 2 for an unreadable log or obstacle file.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

from ..errors import ConfigError, PlanningError, TlogError, UserInputError
from ..formats import read_obstacles
from ..formats.atomic import commit_files
from ..formats.waypoints import dump_waypoints
from ..mavlink.messages import MissionResult
from ..mavlink.replay import Transfer, find_transfers, read_records
from ..mavlink.tlog import TlogStats
from ..mission.model import MissionType
from ..mission.obstacles import ObstacleSet
from ..rewrite import rewrite_mission
from . import command_help
from .convert_cmd import clearance_value
from .shared_options import add_altitude_options, add_planner_option, altitude_choice

__all__ = ["register", "run"]

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add ``replay``."""
    p = subparsers.add_parser(
        "replay",
        help=command_help("replay"),
        description=(
            "List every mission transfer in a recorded telemetry log (direction, mission type, item "
            "count, completed or not), rebuild the missions, and with --obstacles rewrite each one."
        ),
    )
    p.add_argument(
        "log", metavar="LOG.tlog", help="telemetry log (MAVProxy, QGroundControl, Mission Planner)"
    )
    p.add_argument(
        "--obstacles", metavar="FILE", action="append", help="obstacle YAML to rewrite against (repeatable)"
    )
    add_planner_option(p, default="quicknav")
    add_altitude_options(p)
    p.add_argument(
        "--clearance", type=clearance_value, default=0.0, metavar="M", help="grow every safe zone by M metres (default 0)"
    )
    p.add_argument("--json", action="store_true", help="one JSON document on stdout")
    p.add_argument(
        "--out-dir", metavar="DIR",
        help="save every list rebuilt from the log (NN-DIRECTION-TYPE.waypoints) and each rewrite "
        "(...-rewritten.waypoints) here, all or nothing",
    )  # fmt: skip
    p.set_defaults(handler=run)


def _result_name(result: int | None) -> str | None:
    if result is None:
        return None
    return MissionResult(result).name if result in MissionResult._value2member_map_ else str(result)


def _incomplete(transfer: Transfer) -> str:
    """Why a transfer that did not complete cannot be rebuilt, in words."""
    if transfer.count is None:
        return "no MISSION_COUNT in the log, so the number of items is unknown"
    missing = [seq for seq in range(transfer.count) if seq not in transfer.items]
    if missing:
        shown = ", ".join(str(seq) for seq in missing[:5]) + (", ..." if len(missing) > 5 else "")
        return f"{len(missing)} of {transfer.count} items never seen (seq {shown})"
    if transfer.result is None:
        return "every item seen, but no final MISSION_ACK"
    return f"the final MISSION_ACK says {_result_name(transfer.result)}, not ACCEPTED"


def _rewrite(transfer: Transfer, obstacles: ObstacleSet, args: argparse.Namespace) -> dict[str, Any]:
    try:
        mission = transfer.mission()
        result = rewrite_mission(
            mission, obstacles, planner=args.planner, clearance_m=args.clearance,
            **altitude_choice(args.altitude, args.max_descent),
        )
    except (UserInputError, PlanningError) as exc:
        return {"error": str(exc), "item": exc.item}
    added = sum(leg.length_m - leg.straight_length_m for leg in result.legs)
    if getattr(args, "out_dir", None) and result.changed:
        args.saved.append((f"{args.current_name}-rewritten.waypoints", dump_waypoints(result.mission)))
    return {
        "items_before": len(mission.items),
        "items_after": len(result.mission.items),
        "avoidance_points": result.inserted_count,
        "added_m": round(added, 1),
        "changed": result.changed,
        "warnings": [w.message for w in result.warnings],
    }


def report(args: argparse.Namespace) -> dict[str, Any]:
    """The replay report as a JSON-ready mapping.

    Raises:
        TlogError, ObstacleFileError: the log or an obstacle file cannot be read.
    """
    stats = TlogStats()
    records = read_records(args.log, stats=stats)
    if not records and stats.bad_records:
        # Not one good record: another kind of file, not a damaged log (an empty one is fine).
        raise TlogError(
            f"not a telemetry log: none of its {stats.bad_records} record(s) holds a MAVLink frame; "
            "expected a .tlog (8-byte big-endian microsecond timestamp, then the packet)",
            path=args.log,
        )
    obstacles: ObstacleSet | None = None
    for path in args.obstacles or ():
        loaded = read_obstacles(path)
        obstacles = loaded if obstacles is None else obstacles.merged_with(loaded)
    empty = () if obstacles is None else tuple(dict.fromkeys(obstacles.empty_sources))
    transfers = find_transfers(records)
    start = records[0].timestamp_us / 1e6 if records else 0.0
    rows: list[dict[str, Any]] = []
    for index, transfer in enumerate(transfers, 1):
        row: dict[str, Any] = {
            "index": index,
            "direction": transfer.direction,
            "mission_type": transfer.type_name,
            "count": transfer.count,
            "items_seen": len(transfer.items),
            "completed": transfer.completed,
            "result": _result_name(transfer.result),
            "peer": f"{transfer.peer[0]}/{transfer.peer[1]}",
            "autopilot": f"{transfer.autopilot[0]}/{transfer.autopilot[1]}",
            "flavour": transfer.flavour.value,
            "at_s": round(transfer.start_s - start, 3),
            "opaque_id": transfer.opaque_id,
        }
        if not transfer.completed:
            row["not_rebuilt"] = _incomplete(transfer)
        elif transfer.direction != "clear":
            try:
                rebuilt = transfer.mission()
                row["mission_items"] = len(rebuilt.items)
                if getattr(args, "out_dir", None):
                    args.current_name = f"{index:02d}-{transfer.direction}-{transfer.type_name.lower()}"
                    args.saved.append((f"{args.current_name}.waypoints", dump_waypoints(rebuilt)))
            except UserInputError as exc:
                row["mission_error"] = str(exc)
                row["not_rebuilt"] = f"the items do not form a valid list: {exc}"
            if (
                obstacles is not None
                and transfer.mission_type == MissionType.MISSION
                and "mission_items" in row
            ):
                row["rewrite"] = _rewrite(transfer, obstacles, args)
        rows.append(row)
    return {
        "log": args.log,
        "records": stats.records,
        "bad_records": stats.bad_records,
        "duration_s": round((records[-1].timestamp_us - records[0].timestamp_us) / 1e6, 3)
        if records
        else 0.0,
        "transfers": rows,
        "empty_obstacle_files": list(empty),
    }


def _text(doc: dict[str, Any]) -> str:
    lines = [
        f"{doc['log']}: {doc['records']} records ({doc['bad_records']} corrupt, skipped), "
        f"{doc['duration_s']:.0f} s, {len(doc['transfers'])} mission transfer(s)"
    ]
    for row in doc["transfers"]:
        state = (
            f"completed ({row['result'] or 'no final ACK'})"
            if row["completed"]
            else f"not completed ({row['result'] or 'no final ACK'})"
        )
        count = "?" if row["count"] is None else row["count"]
        lines.append(
            f"#{row['index']} {row['direction']} {row['mission_type']}, {count} items, peer {row['peer']}, "
            f"at +{row['at_s']:.1f} s: {state}"
        )
        if "mission_items" in row:
            lines.append(f"   rebuilt: {row['mission_items']} items ({row['flavour']} numbering)")
        if "not_rebuilt" in row:
            lines.append(f"   not rebuilt: {row['not_rebuilt']}")
        rewrite = row.get("rewrite")
        if rewrite is not None:
            if "error" in rewrite:
                lines.append(f"   rewrite impossible: {rewrite['error']}")
            elif not rewrite["changed"]:
                lines.append("   rewrite: clear of the obstacles, unchanged")
            else:
                lines.append(
                    f"   rewrite: {rewrite['avoidance_points']} avoidance points, +{rewrite['added_m']:.0f} m "
                    f"({rewrite['items_before']} -> {rewrite['items_after']} items)"
                )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """The ``replay`` handler."""
    args.saved = []  # (file name, text) of every list rebuilt, for --out-dir
    doc = report(args)
    if args.out_dir:
        directory = Path(args.out_dir)
        if directory.exists() and not directory.is_dir():
            raise ConfigError("is not a directory", path=directory, field="--out-dir")
        directory.mkdir(parents=True, exist_ok=True)
        commit_files([(directory / name, text.encode()) for name, text in args.saved])
        doc["saved"] = [str(directory / name) for name, _ in args.saved]
    for source in doc["empty_obstacle_files"]:
        log.warning("%s holds no obstacles; nothing from it is avoided (an empty or wrong file?)", source)
    if args.json:
        json.dump(doc, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(_text(doc))
        for path in doc.get("saved", []):
            print(f"saved {path}")
    return 0
