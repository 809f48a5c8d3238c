"""``quicknav-mav convert``: mission files in, rewritten (or just converted) files out (edge).

::

    quicknav-mav convert IN [IN ...] [-o OUT | --out-dir DIR | --in-place]
        [--obstacles FILE ...] [--obstacles-from-fence] [--planner quicknav|shortest]
        [--altitude 10|leg] [--clearance M] [--allow-unsupported]
        [--fence FILE] [--fence-policy error|warn|strict] [--fence-rule auto|all|any]
        [--report FILE] [--plot FILE] [--geojson FILE]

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
  adds the geofence's exclusion zones. Without obstacles it converts only.
* Every leg, as the output flies it, is checked against the geofence: the input's own (a
  ``.plan``'s geoFence) or ``--fence FILE`` (which replaces it for the check and is not written
  into the output). ``--fence-policy`` says what a breach does (``rewriting.fence_guard``).
* With several inputs a progress bar is drawn on stderr (when it is a terminal) and a summary
  table ends the output; ``--report``, ``--plot`` and ``--geojson`` then cover every input.
"""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path
from typing import Any

from ..errors import ConfigError, FenceFormatError, QuicknavError
from ..formats import (
    conversion_losses,
    dump_flight_plan,
    fence_obstacles,
    read_fence,
    read_flight_plan,
    read_obstacles,
)
from ..mission.fence import fence_zones
from ..mission.model import FlightPlan, Mission
from ..mission.obstacles import ObstacleSet
from ..rewrite import DEFAULT_ALTITUDE_M, FENCE_POLICIES, FENCE_RULES, rewrite_mission
from .convert_outputs import Converted, Progress, output_paths, print_results, render_extras, write_outputs

_OBSTACLE_SUFFIXES = frozenset({".yaml", ".yml"})
log = logging.getLogger(__name__)


def _finite(text: str, expected: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def _altitude(text: str) -> float | str:
    return "leg" if text == "leg" else _finite(text, "metres above home or 'leg'")


def _metres(text: str) -> float:
    value = _finite(text, "a clearance in metres >= 0")
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a clearance in metres >= 0, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add the ``convert`` subcommand."""
    parser = subparsers.add_parser(
        "convert",
        usage="quicknav-mav convert IN [IN ...] [-o OUT | --out-dir DIR | --in-place] [options]",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help="rewrite mission files around obstacles, or convert between .plan and .waypoints",
        description=(
            "Read missions (.plan, .waypoints), route every leg around the obstacles, check every\n"
            "leg against the geofence, and write them in the format the output suffix names.\n"
            "Without --obstacles it converts (and checks) only; without -o, --out-dir or\n"
            "--in-place it is a dry run that prints the report. Nothing is written unless\n"
            "every input, obstacle and fence file is valid."
        ),
        epilog=(
            "examples:\n"
            "  quicknav-mav convert mission.plan --obstacles obstacles.yaml --clearance 2 -o out.plan\n"
            "  quicknav-mav convert mission.waypoints --fence fence.txt --obstacles-from-fence \\\n"
            "      --clearance 2 -o out.waypoints --report report.json --plot route.png\n"
            "  quicknav-mav convert *.plan --obstacles obstacles.yaml --out-dir rewritten\n"
            "  quicknav-mav convert survey.plan -o survey.waypoints      (format conversion only)\n"
            "\n"
            "docs/rewrite.md has every rule, warning code and report field."
        ),
    )
    parser.add_argument("inputs", nargs="+", metavar="IN", help="mission files (.plan, .waypoints, .txt)")
    outputs = parser.add_argument_group("where the missions go (default: nowhere, a dry run)")
    where = outputs.add_mutually_exclusive_group()
    where.add_argument(
        "-o", "--output", metavar="OUT", help="the output file (one input only); format by suffix"
    )
    where.add_argument("--out-dir", metavar="DIR", help="write each output here, under its input's name")
    where.add_argument("--in-place", action="store_true", help="replace each input, keeping IN.bak")
    around = parser.add_argument_group("obstacles and planning")
    # One file per --obstacles (repeat it): "+" would swallow the inputs that follow it.
    around.add_argument(
        "--obstacles",
        metavar="FILE",
        action="append",
        default=[],
        help="an obstacle YAML file, or a fence file whose exclusion zones are obstacles (repeatable)",
    )
    around.add_argument(
        "--obstacles-from-fence",
        action="store_true",
        help="the geofence's exclusion zones are obstacles too (each input's own, or --fence)",
    )
    around.add_argument(
        "--planner",
        choices=["quicknav", "shortest"],
        default="quicknav",
        help="quicknav: the paper's corner rule (default); shortest: the exact shortest way round",
    )
    around.add_argument(
        "--altitude",
        type=_altitude,
        default=DEFAULT_ALTITUDE_M,
        metavar="M|leg",
        help="avoidance waypoints' altitude above home in metres (default 10), or 'leg' to follow each leg",
    )
    around.add_argument(
        "--clearance",
        type=_metres,
        default=0.0,
        metavar="M",
        help="grow every safe zone by M metres (default 0; the autopilot's turn radius, e.g. 2, "
        "keeps early turns out of the zones)",
    )
    around.add_argument(
        "--allow-unsupported",
        action="store_true",
        help="pass StructureScan and unknown complex items through unchecked instead of refusing them",
    )
    fence = parser.add_argument_group("geofence (a .plan's own geoFence is used unless --fence is given)")
    fence.add_argument(
        "--fence",
        metavar="FILE",
        help="the fence the vehicle flies with (a WPL or legacy fence file, or a .plan's geoFence)",
    )
    fence.add_argument(
        "--fence-policy",
        choices=FENCE_POLICIES,
        default="error",
        help="error (default): refuse a detour that leaves the fence, warn about input legs that do; "
        "warn: only warn; strict: refuse both",
    )
    fence.add_argument(
        "--fence-rule",
        choices=FENCE_RULES,
        default="auto",
        help="all: inside every inclusion zone (ArduPilot); any: inside one (PX4, ArduPilot FENCE_OPTIONS "
        "union); auto (default): any for a PX4 .plan, else all",
    )
    extras = parser.add_argument_group("more outputs")
    extras.add_argument("--report", metavar="FILE", help="also write the report as JSON")
    extras.add_argument("--plot", metavar="FILE", help="draw the missions into a .png or .svg file")
    extras.add_argument(
        "--geojson", metavar="FILE", help="write missions, obstacles, fences and routes as GeoJSON"
    )
    parser.set_defaults(handler=run)


def _read_fence_file(name: str, flag: str) -> Mission:
    """A fence file given to ``flag``; a file without fence items is a mistake, said so."""
    try:
        fence = read_fence(name)
    except FenceFormatError as exc:
        exc.message += f" ({flag} takes a fence file: WPL fence items, a legacy 'lat lon' list or a .plan)"
        raise
    if not fence.items:
        raise ConfigError(
            f"the file holds no fence items; {flag} takes fence files"
            + (" or obstacle YAML (.yaml)" if flag == "--obstacles" else ""),
            path=name,
            field=flag,
        )
    return fence


def _read_obstacle_files(paths: list[str], fence_given: bool) -> ObstacleSet:
    combined = ObstacleSet()
    for name in paths:
        if Path(name).suffix.lower() in _OBSTACLE_SUFFIXES:
            found = read_obstacles(name)
        else:
            fence = _read_fence_file(name, "--obstacles")
            found = fence_obstacles(fence, source=Path(name).name)
            if not fence_given and any(zone.inclusion for zone in fence_zones(fence)):
                log.warning(
                    "%s: --obstacles uses only its %d exclusion zone(s); give it as --fence too to "
                    "check every leg against its inclusion zones",
                    name,
                    len(found.obstacles),
                )
        combined = found if not combined.obstacles else combined.merged_with(found)
    return combined


def _one(
    args: argparse.Namespace, source: Path, output: Path | None, shared: ObstacleSet, fence: Mission | None
) -> Converted:
    plan = read_flight_plan(source, allow_unsupported=args.allow_unsupported)
    checked = fence if fence is not None else plan.fence
    obstacles = shared
    if args.obstacles_from_fence and checked.items:
        name = f"{Path(args.fence).name}" if fence is not None else f"{source.name} geofence"
        own = fence_obstacles(checked, source=name, safe_margin_m=shared.safe_margin_m)
        obstacles = own if not shared.obstacles else shared.merged_with(own)
    try:
        result = rewrite_mission(
            plan,
            obstacles,
            planner=args.planner,
            altitude=args.altitude,
            clearance_m=args.clearance,
            fence=checked,
            fence_policy=args.fence_policy,
            fence_rule=args.fence_rule,
        )
        rewritten = result.plan or FlightPlan(mission=result.mission)
        text = None if output is None else dump_flight_plan(rewritten, output)
    except QuicknavError as exc:
        if exc.path is None:
            exc.path = str(source)
        raise
    losses = () if output is None else conversion_losses(rewritten, output)
    return Converted(source, output, rewritten, obstacles, result, text, losses)


def run(args: argparse.Namespace) -> int:
    """Run ``convert``; returns the exit status (user errors raise and exit 2 via the CLI)."""
    inputs = [Path(name) for name in args.inputs]
    outputs = output_paths(args, inputs)
    fence = None if args.fence is None else _read_fence_file(args.fence, "--fence")
    shared = _read_obstacle_files(args.obstacles, fence is not None)
    progress = Progress(len(inputs))
    done: list[Converted] = []
    try:
        for index, (source, output) in enumerate(zip(inputs, outputs, strict=True)):
            progress.show(index, source.name)
            done.append(_one(args, source, output, shared, fence))
        progress.show(len(inputs), "done")
    finally:
        progress.close()
    # Everything is planned; render the rest, then write (nothing has been written yet).
    write_outputs(args, done, render_extras(args, done))
    print_results(done)
    return 0
