"""``quicknav-mav inflight-report RECORD``: what the daemon did in flight, as text, SVG and HTML.

Edge layer. Reads the daemon's flight record (``daemon --flight-record``, JSON lines:
``formats.flight_record``, checked line by line) and, with ``--track``, the vehicle's track as a
CSV (``formats.track``: ``mock-autopilot --track``) or a ``.tlog`` (its GLOBAL_POSITION_INT);
prints the summary (``inflight_report``) and, with ``--plot OUT.svg`` / ``--html OUT.html``,
writes the map and the page (``inflight_map``), all or nothing (``formats.commit_files``).
A missing or malformed file: one line naming it (and the line and field), status 2, nothing
written. No plotting library is needed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import ConfigError, TlogError, UserInputError
from ..formats import commit_files
from ..formats.flight_record import parse_flight_record
from ..formats.limits import MiB
from ..formats.reading import read_text
from ..formats.track import parse_track_csv
from ..inflight_map import flight_map_svg, render_flight_html
from ..inflight_report import TrackFix, build_story, summary_text
from ..mavlink.messages import OtherMessage
from ..mavlink.tlog import TlogStats, iter_tlog
from . import command_help

__all__ = ["register", "run"]

MAX_RECORD_BYTES = 512 * MiB
"""A day of flight at one position a second is about 10 MB; re-plans of 700 items add ~25 kB each."""


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add ``inflight-report``."""
    p = subparsers.add_parser(
        "inflight-report",
        help=command_help("inflight-report"),
        description=(
            "Read the daemon's flight record (daemon --flight-record FILE) and print what happened in "
            "flight: when each obstacle appeared, moved or went, each re-plan with its latency, each "
            "refusal with its reason. --plot and --html draw the flown track, the mission before and after "
            "each re-plan and every obstacle's safe zone with its time."
        ),
    )
    p.add_argument("record", metavar="RECORD.jsonl", help="the daemon's flight record")
    p.add_argument(
        "--track", metavar="FILE.csv|FILE.tlog",
        help="draw this track (mock-autopilot --track, or any .tlog's GLOBAL_POSITION_INT) instead of "
        "the record's positions (one a second)",
    )  # fmt: skip
    p.add_argument("--plot", metavar="OUT.svg", help="write the map as an SVG file")
    p.add_argument(
        "--html", metavar="OUT.html", help="write a self-contained HTML page (summary, map, tables)"
    )
    p.set_defaults(handler=run)


def read_track(path: str) -> tuple[TrackFix, ...]:
    """The track in ``path``: a ``.tlog``'s GLOBAL_POSITION_INT, or a ``formats.track`` CSV.

    Raises:
        UserInputError: the file cannot be read, a CSV row is malformed, or it holds no position.
    """
    if path.endswith(".tlog"):
        stats = TlogStats()
        fixes = tuple(
            TrackFix(stamp / 1e6, _degrees(message.get("lat")), _degrees(message.get("lon")))
            for stamp, message in iter_tlog(path, stats=stats)
            if isinstance(message, OtherMessage) and message.name == "GLOBAL_POSITION_INT"
        )
        if not fixes:
            raise TlogError("holds no GLOBAL_POSITION_INT: no track to draw", path=path)
        return fixes
    points = parse_track_csv(read_text(path, max_bytes=MAX_RECORD_BYTES), path=path)
    if not points:
        raise UserInputError("holds no track point", path=path)
    return tuple(TrackFix(p.t_s, p.lat_deg, p.lon_deg) for p in points)


def _degrees(value: object) -> float:
    return float(value) / 1e7 if isinstance(value, int | float) else 0.0


def _svg_target(path: str) -> Path:
    if Path(path).suffix.lower() != ".svg":
        raise ConfigError(
            f"{path}: inflight-report --plot writes an .svg file; give it that suffix", field="--plot"
        )
    return Path(path)


def run(args: argparse.Namespace) -> int:
    """The ``inflight-report`` handler: prints the summary, writes the files asked for."""
    plot = None if args.plot is None else _svg_target(args.plot)
    record = parse_flight_record(read_text(args.record, max_bytes=MAX_RECORD_BYTES), path=args.record)
    if not (record.positions or record.obstacles or record.replans or record.blocked):
        raise UserInputError(
            "holds no flight record line (JSON objects of kind position, obstacle, replan or blocked); "
            "expected the file of daemon --flight-record",
            path=args.record,
        )
    track = None if args.track is None else read_track(args.track)
    story = build_story(record, track=track, track_source=args.track or "the flight record")
    summary = summary_text(story, args.record)
    files: list[tuple[str | Path, bytes]] = []
    if plot is not None:
        files.append((plot, flight_map_svg(story, args.record).encode("utf-8")))
    if args.html is not None:
        files.append((args.html, render_flight_html(story, args.record, summary).encode("utf-8")))
    if files:
        commit_files(files)
    sys.stdout.write(summary)
    for path, _ in files:
        sys.stdout.write(f"wrote {path}\n")
    return 0
