"""``quicknav-mav convert``: mission files in, rewritten (or just converted) files out (edge).

::

    quicknav-mav convert IN [IN ...] [-o OUT | --out-dir DIR | --in-place]
        [--obstacles FILE ...] [--obstacles-from-fence] [--planner quicknav|shortest]
        [--at TIME] [--block-class CLASS ...] [--turn-allowance M]
        [--altitude 10|leg] [--clearance M] [--allow-unsupported]
        [--fence FILE] [--fence-policy error|warn|strict] [--fence-rule auto|all|any]
        [--blocked-policy warn|error|strict]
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
* ``--obstacles`` takes obstacle files of any format, told by content (``docs/obstacles.md``:
  YAML, FAA DOF, KML/KMZ, GeoJSON, OpenStreetMap, ED-269/ED-318, OpenAir, AIXM, a ``.qno``
  index) and fence files (a ``.plan``'s geoFence, ArduPilot fence files): every exclusion zone
  is an obstacle. Only obstacles near each mission's legs are loaded (``rewriting.near``);
  geozones block by class (``--block-class``) and when active during the flight (``--at``).
  ``--obstacles-from-fence`` adds the geofence's exclusion zones. Without obstacles it
  converts only.
* Every leg, as the output flies it, is checked against the geofence: the input's own (a
  ``.plan``'s geoFence) or ``--fence FILE`` (which replaces it for the check and is not written
  into the output). ``--fence-policy`` says what a breach does (``rewriting.fence_guard``).
* With several inputs a progress bar is drawn on stderr (when it is a terminal) and a summary
  table ends the output; ``--report``, ``--plot`` and ``--geojson`` then cover every input.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable
from dataclasses import replace
from datetime import UTC, datetime
from functools import partial
from pathlib import Path
from typing import Any

from ..errors import ConfigError, FenceFormatError, QuicknavError
from ..firmware import Target, Vehicle
from ..formats import (
    conversion_losses,
    dump_flight_plan,
    fence_obstacles,
    read_fence,
    read_flight_plan,
)
from ..formats.files import WAYPOINTS_SUFFIXES
from ..formats.obstacle_sources import ObstacleSources, sniff_file
from ..formats.plan import dump_plan
from ..formats.waypoints import dump_waypoints, row_offset
from ..mission.fence import fence_zones
from ..mission.model import FlightPlan, Mission
from ..mission.nearby import Area
from ..mission.numbering import numbered_as
from ..mission.obstacles import ObstacleSet, Restriction
from ..mission.obstacles import block_classes as parse_block_classes
from ..rewrite import FENCE_POLICIES, FENCE_RULES, RewriteResult, rewrite_mission
from ..rewriting.blocked_guard import refuse_blocked
from ..rewriting.flyable import FlightOptions, rewrite_flyable
from ..rewriting.near import NEAR_MARGIN_M, rewrite_near
from . import command_help
from .convert_outputs import Converted, Progress, output_paths, print_results, render_extras, write_outputs
from .flight_options import add_flight_options, describe_params, flight_options
from .shared_options import (
    add_altitude_options,
    add_block_class_option,
    add_blocked_policy_option,
    add_planner_option,
    altitude_choice,
    finite_value,
)

log = logging.getLogger(__name__)


def parse_at(text: str) -> datetime:
    """``--at``: an ISO 8601 date-time; without an offset it is UTC."""
    try:
        value = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an ISO 8601 time such as 2024-06-15T17:30Z, got {text!r}"
        ) from None
    return value if value.tzinfo is not None else value.replace(tzinfo=UTC)


def block_classes(names: list[str] | None) -> frozenset[Restriction]:
    """``--block-class`` values (REQ_AUTHORIZATION, the ED-318 spelling, is accepted too)."""
    return parse_block_classes(names or ())


def add_obstacle_options(group: argparse._ArgumentGroup) -> None:
    """``--at``, ``--block-class`` and ``--turn-allowance`` (convert and the daemon share them)."""
    group.add_argument(
        "--at",
        type=parse_at,
        metavar="TIME",
        help="when the flight starts (ISO 8601, UTC without an offset; default now): geozones inactive "
        "throughout the flight do not block",
    )
    add_block_class_option(group)
    group.add_argument(
        "--turn-allowance",
        type=clearance_value,
        default=0.0,
        metavar="M",
        help="how far the vehicle may swing wide of a leg, metres (added to how far from the route "
        "obstacles are loaded)",
    )


def _target(args: argparse.Namespace) -> Target | None:
    """``--vehicle`` as the firmware the inserted waypoints are written for."""
    if getattr(args, "vehicle", None) is None:
        return None
    try:
        return Target(Vehicle.parse(args.vehicle))
    except ValueError as exc:
        raise ConfigError(str(exc), field="--vehicle") from None


def clearance_value(text: str) -> float:
    """A ``--clearance`` argument: finite metres >= 0."""
    return finite_value(text, "a clearance in metres >= 0", minimum=0.0)


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add the ``convert`` subcommand."""
    parser = subparsers.add_parser(
        "convert",
        usage="quicknav-mav convert IN [IN ...] [-o OUT | --out-dir DIR | --in-place] [options]",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        help=command_help("convert"),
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
    outputs.add_argument(
        "--fence-out", metavar="FILE",
        help="also write the input's geofence here (.waypoints/.txt: QGC WPL 110 fence list; .plan): "
        "a .waypoints output holds only the mission",
    )  # fmt: skip
    outputs.add_argument(
        "--rally-out", metavar="FILE", help="also write the input's rally points here (.waypoints/.txt or .plan)"
    )
    outputs.add_argument(
        "--keep-going", action="store_true",
        help="with several inputs: convert the others when one fails, list the failures at the end, "
        "exit with status 2 if any failed",
    )  # fmt: skip
    around = parser.add_argument_group("obstacles and planning")
    # One file per --obstacles (repeat it): "+" would swallow the inputs that follow it.
    around.add_argument(
        "--obstacles",
        metavar="FILE",
        action="append",
        default=[],
        help="an obstacle file of any format (YAML, DOF, KML/KMZ, GeoJSON, OSM, ED-269/318, OpenAir, "
        "AIXM, a .qno index), or a fence file whose exclusion zones are obstacles (repeatable)",
    )
    around.add_argument(
        "--obstacles-from-fence",
        action="store_true",
        help="the geofence's exclusion zones are obstacles too (each input's own, or --fence)",
    )
    add_planner_option(around, default="quicknav")
    add_altitude_options(around)
    around.add_argument(
        "--clearance",
        type=clearance_value,
        default=0.0,
        metavar="M",
        help="grow every safe zone by M metres (default 0; the autopilot's turn radius, e.g. 2, "
        "keeps early turns out of the zones)",
    )
    add_obstacle_options(around)
    add_blocked_policy_option(around, default="warn")
    around.add_argument(
        "--home-alt",
        type=lambda text: finite_value(text, "home's altitude in metres AMSL"),
        metavar="M",
        help="home's altitude above mean sea level, for AMSL legs (a home row at 0 m is taken as unknown)",
    )
    around.add_argument(
        "--autopilot",
        choices=["ardupilot", "px4"],
        help="the autopilot the mission is for (default: a .plan's firmwareType, else unknown: both "
        "readings of -1 jumps and takeoff positions are checked)",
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
    parser.add_argument(
        "--vehicle", metavar="NAME", default=None,
        help="the vehicle's firmware: copter, plane, rover, px4-mc, px4-fw. Avoidance waypoints are written in "
        "the form it keeps exactly (ArduPilot: yaw 0, cm altitudes; default: firmware-neutral, yaw NaN), and "
        "every leg is planned for the path it flies (its defaults unless --params; docs/flight.md)",
    )
    add_flight_options(parser)
    extras = parser.add_argument_group("more outputs")
    extras.add_argument("--report", metavar="FILE", help="also write the report as JSON")
    extras.add_argument("--plot", metavar="FILE", help="draw the missions into a .png or .svg file")
    extras.add_argument(
        "--html",
        metavar="FILE",
        help="write a self-contained HTML report (map, every leg, warnings; opens offline)",
    )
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


class Obstacles:
    """Everything ``--obstacles`` named: fence files read now, the rest read near each mission.
    What deserves a warning is added to ``notes`` (shown once the run has succeeded)."""

    def __init__(
        self, paths: list[str], fence_given: bool, args: argparse.Namespace, notes: list[str]
    ) -> None:
        fence_sets: list[ObstacleSet] = []
        others: list[str] = []
        for name in paths:
            if sniff_file(name) != "fence":
                others.append(name)
                continue
            fence = _read_fence_file(name, "--obstacles")
            found = fence_obstacles(fence, source=Path(name).name)
            if not fence_given and any(zone.inclusion for zone in fence_zones(fence)):
                notes.append(
                    f"{name}: --obstacles uses only its {len(found.obstacles)} exclusion zone(s); give it "
                    "as --fence too to check every leg against its inclusion zones"
                )
            fence_sets.append(found)
        self.fence_sets = fence_sets
        at = getattr(args, "at", None) or datetime.now(UTC)
        self.sources = ObstacleSources(
            others, block_classes=block_classes(getattr(args, "block_class", None)), at=at
        )

    def fetch(self, area: Area | None, duration_s: float, extra: ObstacleSet | None = None) -> ObstacleSet:
        combined = self.sources.fetch(area, duration_s) if self.sources.paths else ObstacleSet()
        for found in [*self.fence_sets, *([extra] if extra is not None and extra.obstacles else [])]:
            empty = not combined.obstacles and not combined.attributions and not combined.empty_sources
            combined = found if empty else combined.merged_with(found)
        return combined


def empty_source_notes(obstacles: ObstacleSet) -> list[str]:
    """One warning per obstacle source that held no obstacle (an empty or wrong file?)."""
    return [
        f"{source}: holds no obstacles, so nothing from it is avoided; check that it is the right "
        "file and complete"
        for source in dict.fromkeys(obstacles.empty_sources)
    ]


def _one(
    args: argparse.Namespace,
    source: Path,
    output: Path | None,
    shared: Obstacles,
    fence: Mission | None,
    flight: FlightOptions | None = None,
) -> Converted:
    plan = read_flight_plan(source, allow_unsupported=args.allow_unsupported)
    # Texts number items as the input does: a .waypoints file without a home row by its rows.
    seq_offset = row_offset(plan.mission) if source.suffix.lower() in WAYPOINTS_SUFFIXES else 0
    with numbered_as(seq_offset):
        converted = _rewritten(args, source, output, plan, shared, fence, flight)
    return replace(converted, seq_offset=seq_offset)


def _rewritten(
    args: argparse.Namespace,
    source: Path,
    output: Path | None,
    plan: FlightPlan,
    shared: Obstacles,
    fence: Mission | None,
    flight: FlightOptions | None,
) -> Converted:
    checked = fence if fence is not None else plan.fence
    own: ObstacleSet | None = None
    if args.obstacles_from_fence and checked.items:
        name = f"{Path(args.fence).name}" if fence is not None else f"{source.name} geofence"
        own = fence_obstacles(checked, source=name)
    options: dict[str, Any] = {
        "planner": args.planner,
        **altitude_choice(args.altitude, args.max_descent),
        "clearance_m": args.clearance,
        "fence": checked,
        "fence_policy": args.fence_policy,
        "fence_rule": args.fence_rule,
        "target": _target(args),
        "home_alt_m": args.home_alt,
        "autopilot": {"ardupilot": 3, "px4": 12}.get(args.autopilot or ""),
    }
    try:
        rewrite: Callable[..., RewriteResult] = (
            rewrite_mission if flight is None else partial(rewrite_flyable, flight=flight)
        )
        if shared.sources.paths:
            near = rewrite_near(
                plan,
                lambda area, duration: shared.fetch(area, duration, own),
                margin_m=args.clearance + args.turn_allowance + NEAR_MARGIN_M,
                rewrite=rewrite,
                **options,
            )
            result, obstacles = near.result, near.obstacles
        else:
            obstacles = shared.fetch(None, 0.0, own)
            result = rewrite(plan, obstacles, **options)
        refuse_blocked(result, args.blocked_policy)
        rewritten = _known_types(result.plan or FlightPlan(mission=result.mission), args)
        text = None if output is None else dump_flight_plan(rewritten, output)
    except QuicknavError as exc:
        if exc.path is None:
            exc.path = str(source)
        raise
    losses = () if output is None else conversion_losses(rewritten, output)
    return Converted(source, output, rewritten, obstacles, result, text, losses, shared.sources.summaries)


def _lists_out(args: argparse.Namespace, done: list[Converted]) -> list[tuple[Path, bytes]]:
    """``--fence-out``/``--rally-out``: the plan's fence and rally points in files of their own
    (a ``.waypoints`` output holds only the mission): QGC WPL 110 (MAVProxy's ``fence load``,
    ``rally load`` layout), or a ``.plan`` holding just that list."""
    wanted: list[tuple[str, str]] = [
        (name, kind)
        for name, kind in ((getattr(args, "fence_out", None), "fence"), (getattr(args, "rally_out", None), "rally"))
        if name is not None
    ]
    if not wanted:
        return []
    if len(done) != 1:
        raise ConfigError("--fence-out and --rally-out take one input", field="--fence-out")
    plan = done[0].plan
    files: list[tuple[Path, bytes]] = []
    for name, kind in wanted:
        listed = plan.fence if kind == "fence" else plan.rally
        if not listed.items:
            raise ConfigError(f"{done[0].source} has no {kind} items to write", path=name, field=f"--{kind}-out")
        target = Path(name)
        if target.suffix.lower() == ".plan":
            text = dump_plan(FlightPlan(fence=listed) if kind == "fence" else FlightPlan(rally=listed))
        else:
            text = dump_waypoints(listed)
        files.append((target, text.encode()))
    return files


# --vehicle -> MAV_TYPE a .plan's vehicleType holds (QGroundControl's plan files use these).
_MAV_TYPES = {"copter": 2, "plane": 1, "rover": 10, "px4-mc": 2, "px4-fw": 1}


def _known_types(plan: FlightPlan, args: argparse.Namespace) -> FlightPlan:
    """A plan whose source did not say its firmware or vehicle (a ``.waypoints`` file) gets what
    ``--autopilot`` or ``--vehicle`` say: a ``.plan`` for QGroundControl then names them."""
    settings = plan.settings
    target = _target(args)
    firmware = settings.firmware_type
    if firmware is None:
        firmware = {"ardupilot": 3, "px4": 12}.get(getattr(args, "autopilot", None) or "")
    if firmware is None and target is not None:
        firmware = {"ardupilot": 3, "px4": 12}.get(target.vehicle.firmware.value)
    vehicle = settings.vehicle_type
    if vehicle is None and target is not None:
        vehicle = _MAV_TYPES.get(target.vehicle.value)
    if (firmware, vehicle) == (settings.firmware_type, settings.vehicle_type):
        return plan
    return replace(plan, settings=replace(settings, firmware_type=firmware, vehicle_type=vehicle))


def run(args: argparse.Namespace) -> int:
    """Run ``convert``; returns the exit status (user errors raise and exit 2 via the CLI)."""
    inputs = [Path(name) for name in args.inputs]
    outputs = output_paths(args, inputs)
    fence = None if args.fence is None else _read_fence_file(args.fence, "--fence")
    notes: list[str] = []  # warnings, shown once the run has succeeded (an error is one line)
    shared = Obstacles(args.obstacles, fence is not None, args, notes)
    flight = flight_options(args)  # a bad --vehicle or --params fails here, before any planning
    if flight is not None:
        print(describe_params(flight))
    progress = Progress(len(inputs))
    done: list[Converted] = []
    failed: list[tuple[Path, QuicknavError]] = []
    try:
        for index, (source, output) in enumerate(zip(inputs, outputs, strict=True)):
            progress.show(index, source.name)
            try:
                done.append(_one(args, source, output, shared, fence, flight))
            except QuicknavError as exc:
                if not args.keep_going or exc.exit_status != 2:
                    raise
                failed.append((source, exc))  # --keep-going: the others are still converted
        progress.show(len(inputs), "done")
    finally:
        progress.close()
    # Everything is planned; render the rest, then write (nothing has been written yet).
    write_outputs(args, done, [*render_extras(args, done), *_lists_out(args, done)])
    for item in done:
        notes += empty_source_notes(item.obstacles)
    for note in dict.fromkeys(notes):
        log.warning("%s", note)
    print_results(done)
    if failed:
        sys.stdout.write(f"{len(failed)} of {len(inputs)} inputs failed, nothing written for them:\n")
        for source, error in failed:
            text = str(error) if str(error).startswith(str(source)) else f"{source}: {error}"
            sys.stdout.write(f"  {' '.join(text.split())}\n")
        return 2
    return 0
