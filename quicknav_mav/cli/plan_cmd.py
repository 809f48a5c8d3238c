"""``quicknav-mav plan``: run a planner on local-metre scenario files (edge layer).

Every scenario is read, parsed and planned before anything is printed or drawn, so a bad file
produces one error line (naming the file) and no output at all. Planner time is measured here,
at the edge, with ``time.perf_counter`` injected into the core: it covers the preparation
(growing, merging, indexing) and the planning of the whole route.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from typing import Any

from ..errors import NoPathError, PlannerLimitError, WaypointInObstacleError
from ..formats.files import read_text, write_bytes_atomic
from ..formats.limits import MAX_SCENARIO_BYTES
from ..formats.scenario import Scenario, parse_scenario
from ..geo import RoutePlan, make_planner
from . import command_help
from .file_guard import Named, check_files
from .shared_options import add_planner_option


@dataclass(frozen=True, slots=True)
class _Planned:
    file: str
    scenario: Scenario
    route: RoutePlan
    planner_ms: float


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a speed in m/s, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"the speed must be a positive number of m/s, got {text!r}")
    return value


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add the ``plan`` subcommand."""
    parser = subparsers.add_parser(
        "plan",
        help=command_help("plan"),
        description=(
            "Plan each scenario's route around its obstacles and print a table (or JSON lines). "
            'Scenario: {"p": 1.0, "waypoints": [[x, y], ...], "obstacles": [[a, b], '
            '{"center": [a, b], "half_size": h}, {"box": [xmin, ymin, xmax, ymax]}]}, metres, x east, y north.'
        ),
    )
    parser.add_argument(
        "scenarios", nargs="+", metavar="SCENARIO.json", help="scenario files, planned in order"
    )
    add_planner_option(parser, default="quicknav")
    parser.add_argument(
        "--speed", type=_speed, default=1.0, help="cruise speed for the flight time, m/s (default 1.0)"
    )
    parser.add_argument("--json", action="store_true", help="one JSON object per scenario per line on stdout")
    parser.add_argument(
        "--plot", metavar="OUT.png|OUT.svg", help="draw the scenarios (one panel each) into this file"
    )
    parser.set_defaults(handler=run)


def _plan_one(file: str, planner_name: str) -> _Planned:
    scenario = parse_scenario(read_text(file, max_bytes=MAX_SCENARIO_BYTES), path=file)
    t0 = time.perf_counter()
    try:
        planner = make_planner(scenario.obstacles, planner=planner_name)
        route = planner.plan_route(scenario.waypoints)
    except WaypointInObstacleError as exc:
        raise WaypointInObstacleError(
            exc.message, obstacle_ids=exc.obstacle_ids, path=file, item=exc.item
        ) from exc
    except (NoPathError, PlannerLimitError) as exc:
        raise type(exc)(exc.message, path=file) from exc
    elapsed_ms = (time.perf_counter() - t0) * 1000.0
    return _Planned(file=file, scenario=scenario, route=route, planner_ms=elapsed_ms)


def run(args: argparse.Namespace) -> int:
    """Plan every scenario, then print and plot; returns the exit status."""
    if args.plot:
        from ..plot import plot_format, require_matplotlib

        plot_format(args.plot)  # refuse a bad suffix, a scenario or a bad directory before any work
        require_matplotlib()  # the optional extra [plot]: say so before any work
        check_files(
            inputs=[Named("SCENARIO", f) for f in args.scenarios], outputs=[Named("--plot", args.plot)]
        )
    planned: list[_Planned] = []
    for file in args.scenarios:
        planned.append(_plan_one(file, args.planner))
    if args.plot:
        from ..plot import RoutePanel, render_route_plot

        panels = [RoutePanel(title=_title(p), route=p.route, obstacles=p.scenario.obstacles) for p in planned]
        write_bytes_atomic(args.plot, render_route_plot(panels, plot_format(args.plot)))
    out = sys.stdout
    if args.json:
        for p in planned:
            out.write(json.dumps(_record(p, args.speed), separators=(",", ":")) + "\n")
    else:
        out.write(_table(planned, args.speed))
    out.flush()
    return 0


def _title(p: _Planned) -> str:
    r = p.route
    name = p.scenario.name or p.file
    return (
        f"{name}\n{r.planner}: {len(r.waypoints)} waypoints, {len(p.scenario.obstacles)} obstacles, "
        f"{len(r.detected)} detected, {r.unavoided_length_m:.1f} m -> {r.length_m:.1f} m"
    )


def _record(p: _Planned, speed: float) -> dict[str, Any]:
    r = p.route
    leg_of: list[int] = [i for i, leg in enumerate(r.legs) for _ in leg.inserted]
    return {
        "scenario": p.file,
        "planner": r.planner,
        "path": [[q.x, q.y] for q in r.path],
        "length": r.length_m,
        "unavoided_length": r.unavoided_length_m,
        "inserted": [
            {
                "point": [a.point.x, a.point.y],
                "obstacles": list(a.obstacle_ids),
                "corner": a.corner,
                "leg": leg,
            }
            for a, leg in zip(r.inserted, leg_of, strict=True)
        ],
        "detected": list(r.detected),
        "fallback_legs": list(r.fallback_legs),
        "planner_ms": round(p.planner_ms, 4),
        "speed": speed,
        "flight_time": r.flight_time_s(speed),
        "merged": [{"box": list(m.box.as_tuple()), "obstacles": list(m.obstacle_ids)} for m in r.merged],
    }


def _table(planned: list[_Planned], speed: float) -> str:
    head = (
        "scenario",
        "planner",
        "waypoints",
        "obstacles",
        "merged",
        "detected",
        "inserted",
        "fallback legs",
        "un-avoided m",
        "length m",
        "overhead %",
        f"flight s @{speed:g} m/s",
        "planner ms",
    )
    rows = []
    for p in planned:
        r = p.route
        overhead = 100.0 * r.overhead_m / r.unavoided_length_m if r.unavoided_length_m > 0 else 0.0
        rows.append(
            (
                p.file,
                r.planner,
                str(len(r.waypoints)),
                str(len(p.scenario.obstacles)),
                str(len(r.merged)),
                str(len(r.detected)),
                str(len(r.inserted)),
                ",".join(map(str, r.fallback_legs)) or "-",
                f"{r.unavoided_length_m:.2f}",
                f"{r.length_m:.2f}",
                f"{overhead:.1f}",
                f"{r.flight_time_s(speed):.1f}",
                f"{p.planner_ms:.3f}",
            )
        )
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head)]
    lines = [
        "  ".join(
            h.ljust(w) if i < 2 else h.rjust(w) for i, (h, w) in enumerate(zip(head, widths, strict=True))
        )
    ]
    for row in rows:
        lines.append(
            "  ".join(
                c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True))
            )
        )
    return "\n".join(lines) + "\n"
