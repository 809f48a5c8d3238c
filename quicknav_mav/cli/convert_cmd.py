"""``quicknav-mav convert``: mission files in, rewritten (or just converted) files out (edge).

::

    quicknav-mav convert IN [IN ...] [-o OUT | --out-dir DIR | --in-place]
        [--obstacles FILE ...] [--obstacles-from-fence] [--planner quicknav|shortest]
        [--altitude 10|leg] [--clearance M] [--report FILE] [--plot FILE] [--geojson FILE]
        [--allow-unsupported]

Order of work, so that a user mistake never leaves a partial result: read every input and
obstacle file, rewrite every mission, render every output (mission files, report, plot,
GeoJSON) in memory, and only then write, each file atomically (temp file, fsync, rename). A
user error stops before the first write with one line on stderr and status 2.

* The output format follows the output's suffix (``.plan``; ``.waypoints``/``.txt``/``.mission``
  are QGC WPL 110). ``--out-dir`` keeps each input's name. Without an output option nothing is
  written but the report (a dry run).
* An input is never overwritten unless ``--in-place``, which first copies it to ``IN.bak``
  (``IN.bak1``... when that exists).
* ``--obstacles`` takes obstacle YAML files (``.yaml``/``.yml``) and fence files (a ``.plan``'s
  geoFence, ArduPilot fence files): every exclusion zone is an obstacle. ``--obstacles-from-fence``
  adds each input's own geofence exclusion zones. Without obstacles it converts only.
* With several inputs a progress bar is drawn on stderr (when it is a terminal) and a summary
  table ends the output; ``--report``, ``--plot`` and ``--geojson`` then cover every input.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ConfigError, QuicknavError
from ..formats import (
    conversion_losses,
    dump_plan,
    dump_waypoints,
    fence_obstacles,
    read_fence,
    read_flight_plan,
    read_obstacles,
    write_text_atomic,
)
from ..formats.files import PLAN_SUFFIXES, WAYPOINTS_SUFFIXES
from ..formats.geojson import dump_geojson
from ..mission.model import FlightPlan
from ..mission.obstacles import ObstacleSet
from ..plot_mission import PLOT_FORMATS, render_mission_plot
from ..report import dump_report_json, format_report, report_dict
from ..rewrite import DEFAULT_ALTITUDE_M, RewriteResult, rewrite_mission

_OBSTACLE_SUFFIXES = frozenset({".yaml", ".yml"})


def _altitude(text: str) -> float | str:
    if text == "leg":
        return "leg"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected metres above home or 'leg', got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"the altitude must be a finite number of metres, got {text!r}")
    return value


def _metres(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected metres, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"the clearance must be a number of metres >= 0, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add the ``convert`` subcommand."""
    parser = subparsers.add_parser(
        "convert",
        help="rewrite mission files around obstacles, or convert between .plan and .waypoints",
        description=(
            "Read missions (.plan, .waypoints), route every leg around the obstacles, and write "
            "them in the format the output suffix names. Without --obstacles it converts only."
        ),
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="mission files (.plan, .waypoints, .txt)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "-o", "--output", metavar="OUT", help="the output file (one input only); format by suffix"
    )
    where.add_argument("--out-dir", metavar="DIR", help="write each output here, under its input's name")
    where.add_argument("--in-place", action="store_true", help="replace each input, keeping IN.bak")
    # One file per --obstacles (repeat it): "+" would swallow the inputs that follow it.
    parser.add_argument(
        "--obstacles",
        metavar="FILE",
        action="append",
        default=[],
        help="an obstacle YAML file, or a fence file whose exclusion zones are obstacles (repeatable)",
    )
    parser.add_argument(
        "--obstacles-from-fence",
        action="store_true",
        help="each input's own geofence exclusion zones are obstacles",
    )
    parser.add_argument(
        "--planner", choices=["quicknav", "shortest"], default="quicknav", help="default: quicknav"
    )
    parser.add_argument(
        "--altitude",
        type=_altitude,
        default=DEFAULT_ALTITUDE_M,
        metavar="M|leg",
        help="avoidance waypoints' altitude above home in metres (default 10), or 'leg' to follow each leg",
    )
    parser.add_argument(
        "--clearance",
        type=_metres,
        default=0.0,
        metavar="M",
        help="grow every safe zone by M metres (default 0)",
    )
    parser.add_argument("--report", metavar="FILE", help="also write the report as JSON")
    parser.add_argument("--plot", metavar="FILE", help="draw the missions into a .png or .svg file")
    parser.add_argument("--geojson", metavar="FILE", help="write missions, obstacles and routes as GeoJSON")
    parser.add_argument(
        "--allow-unsupported",
        action="store_true",
        help="pass StructureScan and unknown complex items through unchecked instead of refusing them",
    )
    parser.set_defaults(handler=run)


@dataclass(frozen=True, slots=True)
class _Done:
    source: Path
    output: Path | None
    plan: FlightPlan
    obstacles: ObstacleSet
    result: RewriteResult
    text: str | None
    losses: tuple[str, ...]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and a.samefile(b))
    except OSError:
        return False


def _outputs(args: argparse.Namespace, inputs: list[Path]) -> list[Path | None]:
    if args.output is not None:
        if len(inputs) != 1:
            raise ConfigError(
                f"-o names one output but {len(inputs)} inputs were given; use --out-dir DIR", field="-o"
            )
        outputs: list[Path | None] = [Path(args.output)]
    elif args.out_dir is not None:
        directory = Path(args.out_dir)
        if directory.exists() and not directory.is_dir():
            raise ConfigError(f"--out-dir {directory} is not a directory", field="--out-dir")
        outputs = [directory / source.name for source in inputs]
    elif args.in_place:
        outputs = list(inputs)
    else:
        outputs = [None] * len(inputs)
    seen: list[Path] = []
    extras = [Path(p) for p in (args.report, args.plot, args.geojson) if p is not None]
    for source, output in zip(inputs, outputs, strict=True):
        if output is None:
            continue
        suffix = output.suffix.lower()
        if suffix not in PLAN_SUFFIXES | WAYPOINTS_SUFFIXES:
            raise ConfigError(
                f"{output}: unknown output type {suffix or '(no suffix)'!r}; use .plan, .waypoints or .txt",
                field="-o",
            )
        if not args.in_place and any(_same(output, other) for other in inputs):
            raise ConfigError(
                f"{output} is an input; it is never overwritten unless --in-place is given", field="-o"
            )
        if args.in_place and not _same(output, source):  # pragma: no cover - by construction
            raise ConfigError(f"{output}: --in-place writes each input over itself")
        if any(_same(output, other) for other in seen + extras):
            raise ConfigError(f"{output} would be written twice; give each output its own name", field="-o")
        seen.append(output)
    for extra in extras:
        if any(_same(extra, source) for source in inputs):
            raise ConfigError(f"{extra} is an input; choose another name for the report, plot or GeoJSON")
    return outputs


def _read_obstacle_files(paths: list[str]) -> ObstacleSet:
    combined = ObstacleSet()
    for name in paths:
        if Path(name).suffix.lower() in _OBSTACLE_SUFFIXES:
            found = read_obstacles(name)
        else:
            found = fence_obstacles(read_fence(name), source=Path(name).name)
        combined = found if not combined.obstacles else combined.merged_with(found)
    return combined


def _dump(plan: FlightPlan, output: Path) -> str:
    """The output's text, rendered before anything is written (so a refusal writes nothing).

    Mirrors ``formats.write_flight_plan``'s choice of list for WPL: the mission, or a plan's
    only fence or rally list when it has no mission.
    """
    if output.suffix.lower() in PLAN_SUFFIXES:
        return dump_plan(plan)
    mission = plan.mission
    if not mission.items and mission.home is None:
        if plan.fence.items and not plan.rally.items:
            return dump_waypoints(plan.fence)
        if plan.rally.items and not plan.fence.items:
            return dump_waypoints(plan.rally)
    return dump_waypoints(mission)


def _one(args: argparse.Namespace, source: Path, output: Path | None, shared: ObstacleSet) -> _Done:
    plan = read_flight_plan(source, allow_unsupported=args.allow_unsupported)
    obstacles = shared
    if args.obstacles_from_fence and plan.fence.items:
        own = fence_obstacles(
            plan.fence, source=f"{source.name} geofence", safe_margin_m=shared.safe_margin_m
        )
        obstacles = own if not shared.obstacles else shared.merged_with(own)
    try:
        result = rewrite_mission(
            plan, obstacles, planner=args.planner, altitude=args.altitude, clearance_m=args.clearance
        )
        rewritten = result.plan or FlightPlan(mission=result.mission)
        text = None if output is None else _dump(rewritten, output)
    except QuicknavError as exc:
        if exc.path is None:
            exc.path = str(source)
        raise
    losses = () if output is None else conversion_losses(rewritten, output)
    return _Done(source, output, rewritten, obstacles, result, text, losses)


class _Progress:
    """A one-line progress bar on stderr, only when it is a terminal and there is more than one."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.active = total > 1 and sys.stderr.isatty()

    def show(self, done: int, name: str) -> None:
        if not self.active:
            return
        width = 24
        filled = width * done // self.total
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{self.total} {name[:40]:<40}")
        sys.stderr.flush()

    def close(self) -> None:
        if self.active:
            sys.stderr.write("\r" + " " * 80 + "\r")
            sys.stderr.flush()


def _write_bytes_atomic(path: Path, data: bytes) -> None:
    """Like ``formats.write_text_atomic`` for bytes (backups and PNG plots)."""
    if not path.parent.is_dir():
        raise ConfigError(f"{path}: the directory {path.parent} does not exist; create it first")
    try:
        mode = path.stat().st_mode & 0o7777
    except FileNotFoundError:
        mode = 0o644
    descriptor, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(descriptor, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(temp, mode)
        os.replace(temp, path)
    except OSError as exc:
        Path(temp).unlink(missing_ok=True)
        raise ConfigError(f"{path}: cannot write: {exc.strerror or exc}") from exc


def _backup_name(path: Path) -> Path:
    candidate = path.with_name(path.name + ".bak")
    number = 1
    while candidate.exists():
        candidate = path.with_name(f"{path.name}.bak{number}")
        number += 1
    return candidate


def _geojson(done: list[_Done]) -> str:
    features: list[dict[str, Any]] = []
    for item in done:
        for leg in item.result.legs:
            for point in leg.inserted:
                features.append(
                    {
                        "type": "Feature",
                        "geometry": {"type": "Point", "coordinates": [point.lon_deg, point.lat_deg]},
                        "properties": {
                            "role": "avoidance-point",
                            "input": str(item.source),
                            "seq": point.seq,
                            "alt_m": point.alt_m,
                            "obstacle_ids": list(point.obstacle_ids),
                            "corner": point.corner,
                        },
                    }
                )
    if len(done) == 1:
        one = done[0]
        return dump_geojson(
            mission=one.result.original,
            rewritten=one.result.mission,
            obstacles=one.obstacles,
            safe_zones=[(zone.id, zone.ring) for zone in one.result.zones],
            features=features,
        )
    for item in done:  # several inputs: tag every feature with its input
        text = dump_geojson(
            mission=item.result.original,
            rewritten=item.result.mission,
            obstacles=item.obstacles,
            safe_zones=[(zone.id, zone.ring) for zone in item.result.zones],
        )
        for feature in json.loads(text)["features"]:
            feature["properties"]["input"] = str(item.source)
            features.append(feature)
    return dump_geojson(features=features)


def _summary(done: list[_Done]) -> str:
    rows = [("input", "output", "legs", "rewritten", "inserted", "warnings", "added m")]
    for item in done:
        result = item.result
        added = sum(leg.length_m - leg.straight_length_m for leg in result.legs)
        rows.append(
            (
                str(item.source),
                str(item.output) if item.output else "-",
                str(len(result.legs)),
                str(sum(leg.status.value == "rewritten" for leg in result.legs)),
                str(result.inserted_count),
                str(len(result.warnings)),
                f"{added:.1f}",
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return (
        "\n".join(
            "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in rows
        )
        + "\n"
    )


def run(args: argparse.Namespace) -> int:
    """Run ``convert``; returns the exit status (user errors raise and exit 2 via the CLI)."""
    inputs = [Path(name) for name in args.inputs]
    outputs = _outputs(args, inputs)
    for name in (args.plot,):
        if name is not None and Path(name).suffix.lower() not in PLOT_FORMATS:
            raise ConfigError(
                f"{name}: --plot writes .png or .svg files; choose one of those suffixes", field="--plot"
            )
    shared = _read_obstacle_files(args.obstacles)
    progress = _Progress(len(inputs))
    done: list[_Done] = []
    try:
        for index, (source, output) in enumerate(zip(inputs, outputs, strict=True)):
            progress.show(index, source.name)
            done.append(_one(args, source, output, shared))
        progress.show(len(inputs), "done")
    finally:
        progress.close()
    # Everything is planned and rendered; nothing has been written yet.
    extra: list[tuple[Path, bytes]] = []
    if args.report is not None:
        reports = [
            report_dict(d.result, source=str(d.source), output=str(d.output) if d.output else None)
            for d in done
        ]
        extra.append((Path(args.report), dump_report_json(reports).encode()))
    if args.geojson is not None:
        extra.append((Path(args.geojson), _geojson(done).encode()))
    if args.plot is not None:
        fmt = PLOT_FORMATS[Path(args.plot).suffix.lower()]
        extra.append((Path(args.plot), render_mission_plot([(d.source.name, d.result) for d in done], fmt)))
    for path in [d.output for d in done if d.output is not None] + [p for p, _ in extra]:
        if not path.parent.is_dir() and not (args.out_dir and _same(path.parent, Path(args.out_dir))):
            raise ConfigError(f"{path}: the directory {path.parent} does not exist; create it first")
    if args.out_dir is not None:
        Path(args.out_dir).mkdir(parents=True, exist_ok=True)
    for item in done:
        if item.output is None or item.text is None:
            continue
        if args.in_place:
            _write_bytes_atomic(_backup_name(item.source), item.source.read_bytes())
        write_text_atomic(item.output, item.text)
    for path, data in extra:
        _write_bytes_atomic(path, data)
    for item in done:
        sys.stdout.write(
            format_report(
                item.result, source=str(item.source), output=str(item.output) if item.output else None
            )
        )
        for loss in item.losses:
            sys.stdout.write(f"  warning [conversion]: {item.output} does not keep {loss}\n")
    if len(done) > 1:
        sys.stdout.write("\n" + _summary(done))
    if all(item.output is None for item in done):
        sys.stdout.write("nothing written: give -o OUT, --out-dir DIR or --in-place to save the missions\n")
    return 0
