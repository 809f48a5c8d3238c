"""``quicknav-mav obstacles import|info|list|export``: see what obstacle files hold (edge).

::

    quicknav-mav obstacles import FILE [FILE ...] -o AREA.qno
    quicknav-mav obstacles info   FILE [FILE ...] [--near MISSION] [--json]
    quicknav-mav obstacles list   FILE [FILE ...] [--near MISSION] [--json]
    quicknav-mav obstacles export FILE [FILE ...] [--near MISSION] --geojson OUT

Every command takes any obstacle format (``docs/obstacles.md``) and ``.qno`` indexes, and the
same ``--at``, ``--block-class`` and ``--turn-allowance`` as ``convert``. ``--near MISSION``
loads only what ``convert`` would load for that mission (the area around its legs, widened
while the rewritten route leaves it) and says for each obstacle whether the route crosses it,
passes above it (``below the route``) or keeps clear; without it every obstacle is listed.

``import`` builds the index once, on the ground: every record of every file (class and time
are decided when the index is used, not when it is built), written atomically. ``info``
prints, per file, the format and how many records were read, kept and dropped, and why.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..formats import read_flight_plan, write_text_atomic
from ..formats.files import file_fingerprint
from ..formats.geojson import dump_geojson, obstacle_features
from ..formats.obstacle_index import IndexedSource, build_index, read_index_sources
from ..formats.obstacle_sources import ObstacleSources, SourceSummary, sniff_file
from ..geo.check import segment_enters_box
from ..mission.obstacles import (
    CircleShape,
    LineShape,
    ObstacleSet,
    ObstacleSpec,
    PointShape,
    PolygonShape,
    Restriction,
)
from ..rewrite import RewriteResult
from ..rewriting.near import NEAR_MARGIN_M, rewrite_near
from . import command_help
from .convert_cmd import add_obstacle_options, block_classes

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add the ``obstacles`` subcommand and its four actions."""
    parser = subparsers.add_parser(
        "obstacles",
        help=command_help("obstacles"),
        description="Read obstacle files of any format: build a .qno index, or show what they hold.",
    )
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    build = actions.add_parser("import", help="build a .qno index from obstacle files (once, on the ground)")
    build.add_argument("files", nargs="+", metavar="FILE", help="obstacle files of any format (see docs/obstacles.md)")
    build.add_argument("-o", "--output", required=True, metavar="AREA.qno", help="the index to write")
    build.set_defaults(handler=run_import)
    for name, helptext, handler in (
        ("info", "per file: format, records read, kept and dropped, and why", run_info),
        ("list", "every obstacle kept, one line each", run_list),
        ("export", "the obstacles kept as GeoJSON", run_export),
    ):
        action = actions.add_parser(name, help=helptext)
        action.add_argument(
            "files", nargs="+", metavar="FILE", help="obstacle files of any format, or .qno indexes"
        )
        action.add_argument(
            "--near", metavar="MISSION", help="only what matters for this mission (.plan, .waypoints)"
        )
        action.add_argument(
            "--clearance", type=float, default=0.0, metavar="M", help="as convert's --clearance"
        )
        action.add_argument("--json", action="store_true", help="JSON instead of text")
        if name == "export":
            action.add_argument("--geojson", required=True, metavar="OUT", help="the GeoJSON file to write")
        add_obstacle_options(action)
        action.set_defaults(handler=handler)


def _check_files(files: list[str]) -> None:
    for name in files:
        if sniff_file(name) == "fence":
            raise ConfigError(
                "a fence file holds no obstacle data to import or list; use convert --obstacles", path=name
            )


def run_import(args: argparse.Namespace) -> int:
    """Build the index: read everything, then write it atomically."""
    _check_files(args.files)
    if Path(args.output).suffix.lower() != ".qno":
        raise ConfigError("the index is a .qno file", path=args.output, field="-o")
    sources = ObstacleSources(args.files, block_classes=frozenset(Restriction), at=None)
    obstacles = sources.fetch(None)
    by_source: dict[str, list[ObstacleSpec]] = {}
    for spec in obstacles.obstacles:
        by_source.setdefault(spec.source or "", []).append(spec)
    entries = []
    for summary in sources.summaries:
        size, mtime = file_fingerprint(summary.path)
        indexed = IndexedSource(
            summary.path, summary.format, size, mtime, summary.read, summary.kept,
            dict(summary.dropped), summary.notes, summary.attribution,
        )  # fmt: skip
        entries.append((indexed, by_source.get(summary.path, [])))
    build_index(args.output, entries, safe_margin_m=obstacles.safe_margin_m)
    for summary in sources.summaries:
        sys.stdout.write(summary.line() + "\n")
    sys.stdout.write(f"{args.output}: {len(obstacles.obstacles)} obstacles indexed\n")
    return 0


@dataclass(frozen=True, slots=True)
class _Loaded:
    obstacles: ObstacleSet
    summaries: tuple[SourceSummary, ...]
    result: RewriteResult | None


def _load(args: argparse.Namespace) -> _Loaded:
    from datetime import UTC, datetime

    _check_files(args.files)
    sources = ObstacleSources(
        args.files, block_classes=block_classes(args.block_class), at=args.at or datetime.now(UTC)
    )
    if args.near is None:
        return _Loaded(sources.fetch(None), sources.summaries, None)
    plan = read_flight_plan(args.near)
    near = rewrite_near(
        plan,
        sources.fetch,
        margin_m=args.clearance + args.turn_allowance + NEAR_MARGIN_M,
        clearance_m=args.clearance,
        fence_policy="warn",
    )
    return _Loaded(near.obstacles, sources.summaries, near.result)


def _status(result: RewriteResult | None) -> dict[str, str]:
    """Per obstacle id: ``on the route``, ``below the route`` or ``clear``."""
    if result is None or result.frame is None:
        return {}
    detected = {oid for leg in result.legs for oid in leg.detected}
    frame = result.frame
    clearance = result.settings.clearance_m
    status: dict[str, str] = {}
    segments: list[tuple[tuple[float, float], tuple[float, float]]] = []
    for leg in result.legs:
        points = [frame.to_local(lat, lon) for lat, lon in leg.route]
        segments.extend(zip(points, points[1:], strict=False))
    for zone in result.zones:
        base = zone.id.split("#")[0]
        if zone.id in detected or base in detected:
            status[base] = "on the route"
            continue
        box = zone.box.grown(clearance).as_tuple()
        crosses = any(segment_enters_box(a[0], a[1], b[0], b[1], box) for a, b in segments)
        if crosses and status.get(base) != "on the route":
            status[base] = "below the route"
        else:
            status.setdefault(base, "clear")
    return status


def _shape_text(spec: ObstacleSpec) -> str:
    shape = spec.shape
    name = type(shape).__name__.replace("Shape", "").lower()
    if isinstance(shape, PointShape | CircleShape):
        return f"{name} {shape.lat_deg:.6f},{shape.lon_deg:.6f}"
    if isinstance(shape, PolygonShape | LineShape):
        return f"{name} of {len(shape.vertices)} vertices"
    return name


def _entry(spec: ObstacleSpec, status: dict[str, str]) -> dict[str, Any]:
    return {
        "id": spec.id,
        "kind": spec.kind,
        "shape": _shape_text(spec),
        "height_m": spec.height_m,
        "height_ref": spec.height_ref.value,
        "accuracy_m": spec.accuracy_m,
        "vertical_accuracy_m": spec.vertical_accuracy_m,
        "restriction": None if spec.restriction is None else spec.restriction.value,
        "permanent": spec.schedule.permanent,
        "flags": sorted(spec.flags),
        "source": spec.source,
        "route": status.get(spec.id),
    }


def run_info(args: argparse.Namespace) -> int:
    """Per file: format, read, kept, dropped and why; an index also lists its own sources."""
    loaded = _load(args)
    status = _status(loaded.result)
    counts: dict[str, int] = {}
    for value in status.values():
        counts[value] = counts.get(value, 0) + 1
    indexes: dict[str, dict[str, Any]] = {}
    for name in args.files:
        if sniff_file(name) == "qno":
            built_from, total = read_index_sources(name)
            indexes[name] = {"obstacles": total, "built_from": [s.path for s in built_from]}
    if args.json:
        document = {
            "sources": [s.as_dict() for s in loaded.summaries],
            "kept": len(loaded.obstacles.obstacles),
            "route": counts,
            "indexes": indexes,
            "attributions": list(loaded.obstacles.attributions),
        }
        sys.stdout.write(json.dumps(document, indent=2) + "\n")
        return 0
    for summary in loaded.summaries:
        sys.stdout.write(summary.line() + "\n")
        for note in summary.notes:
            sys.stdout.write(f"  note: {note}\n")
        if summary.path in indexes:
            built = indexes[summary.path]
            sys.stdout.write(
                f"  index of {built['obstacles']} obstacles from {', '.join(built['built_from'])}\n"
            )
    sys.stdout.write(f"{len(loaded.obstacles.obstacles)} obstacles kept")
    if counts:
        sys.stdout.write(" (" + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + ")")
    sys.stdout.write("\n")
    for credit in loaded.obstacles.attributions:
        sys.stdout.write(f"data: {credit}\n")
    return 0


def run_list(args: argparse.Namespace) -> int:
    """One line (or JSON object) per obstacle kept."""
    loaded = _load(args)
    status = _status(loaded.result)
    entries = [_entry(spec, status) for spec in loaded.obstacles.obstacles]
    if args.json:
        sys.stdout.write(json.dumps(entries, indent=1) + "\n")
        return 0
    for e in entries:
        height = (
            "height unknown" if e["height_m"] is None else f"{e['height_m']:.1f} m {e['height_ref'].upper()}"
        )
        extras = [
            f"±{e['accuracy_m']:.1f} m" if e["accuracy_m"] else "",
            e["restriction"] or "",
            ",".join(e["flags"]),
        ]
        if not e["permanent"]:
            extras.append("scheduled")
        if e["route"]:
            extras.append(e["route"])
        tail = "  ".join(x for x in extras if x)
        sys.stdout.write(f"{e['id']:<24} {e['kind'] or '-':<22} {e['shape']:<36} {height:<18} {tail}\n")
    return 0


def run_export(args: argparse.Namespace) -> int:
    """The obstacles kept as GeoJSON (written atomically)."""
    loaded = _load(args)
    status = _status(loaded.result)
    features = obstacle_features(loaded.obstacles)
    for feature in features:
        route = status.get(feature["properties"]["id"])
        if route is not None:
            feature["properties"]["route"] = route
    if loaded.obstacles.attributions:
        for feature in features:
            feature["properties"]["attribution"] = "; ".join(loaded.obstacles.attributions)
    write_text_atomic(args.geojson, dump_geojson(features=features))
    sys.stdout.write(f"{args.geojson}: {len(loaded.obstacles.obstacles)} obstacles\n")
    return 0
