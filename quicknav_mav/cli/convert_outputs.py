"""What ``quicknav-mav convert`` writes and prints: output paths, rendered files, the summary.

Layer: edge (CLI). ``output_paths`` names every output and checks, before anything is read,
that none of them is an input or another output and that each can be written
(``file_guard.check_files``). Everything is then rendered in memory; ``write_outputs`` commits
the files together (``formats.commit_files``: every temporary file written and fsynced before
the first rename, and what a failed rename replaced put back), only after every input was read,
rewritten and rendered, so a user mistake or a full disk never leaves a partial result.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..errors import ConfigError, UserInputError
from ..formats import check_output_target, commit_files, read_bytes
from ..formats.files import PLAN_SUFFIXES, WAYPOINTS_SUFFIXES
from ..formats.geojson import (
    dump_geojson,
    fence_features,
    mission_features,
    obstacle_features,
    point_feature,
    polygon_feature,
)
from ..formats.obstacle_sources import SourceSummary
from ..html_report import HtmlEntry, render_html_report
from ..mission.model import FlightPlan
from ..mission.numbering import numbered_as
from ..mission.obstacles import ObstacleSet
from ..plot import require_matplotlib
from ..plot_mission import PLOT_FORMATS, render_mission_plot
from ..report import dump_report_json, format_report, report_dict
from ..rewrite import LegStatus, RewriteResult
from .file_guard import Named, check_files

__all__ = ["Converted", "Progress", "output_paths", "print_results", "render_extras", "write_outputs"]


@dataclass(frozen=True, slots=True)
class Converted:
    """One input, read, rewritten and rendered (nothing written yet)."""

    source: Path
    output: Path | None
    plan: FlightPlan
    obstacles: ObstacleSet
    result: RewriteResult
    text: str | None
    losses: tuple[str, ...]
    sources: tuple[SourceSummary, ...] = ()
    seq_offset: int = 0
    """How the input numbers its items in every text: ``mission.numbering`` (-1: a
    ``.waypoints`` file without a home row, whose rows count from 0)."""


def _extras(args: argparse.Namespace) -> list[Named | None]:
    return [
        None if args.report is None else Named("--report", args.report),
        None if args.plot is None else Named("--plot", args.plot),
        None if args.geojson is None else Named("--geojson", args.geojson),
        None if getattr(args, "html", None) is None else Named("--html", args.html),
        *(Named(flag, name) for flag, name in (("--fence-out", getattr(args, "fence_out", None)),
                                                ("--rally-out", getattr(args, "rally_out", None))) if name),
    ]  # fmt: skip


def backup_name(path: Path) -> Path:
    """Where ``--in-place`` keeps ``path``'s old content: ``IN.bak``, else ``IN.bak1``, ..."""
    candidate = path.with_name(path.name + ".bak")
    number = 1
    while os.path.lexists(candidate):
        candidate = path.with_name(f"{path.name}.bak{number}")
        number += 1
    return candidate


def output_paths(args: argparse.Namespace, inputs: list[Path]) -> list[Path | None]:
    """Each input's output file (None: a dry run), checked before anything is read.

    Raises:
        ConfigError: -o with several inputs, an unknown suffix, an output that is an input
            (without --in-place) or another output.
        UserInputError: an output cannot be written (missing directory, read-only, too long).
    """
    flag = "--out-dir"
    if args.output is not None:
        if len(inputs) != 1:
            raise ConfigError(
                f"-o names one output but {len(inputs)} inputs were given; use --out-dir DIR", field="-o"
            )
        outputs: list[Path | None] = [Path(args.output)]
        flag = "-o"
    elif args.out_dir is not None:
        directory = Path(args.out_dir)
        if os.path.exists(directory) and not os.path.isdir(directory):
            raise ConfigError(f"--out-dir {directory} is not a directory", field="--out-dir")
        outputs = [directory / source.name for source in inputs]
    elif args.in_place:
        outputs = list(inputs)
        flag = "--in-place"
    else:
        outputs = [None] * len(inputs)
    for output in outputs:
        if output is None:
            continue
        suffix = output.suffix.lower()
        if os.path.isdir(output):
            raise ConfigError("is a directory; give a file name, or --out-dir DIR", path=output, field="-o")
        if suffix not in PLAN_SUFFIXES | WAYPOINTS_SUFFIXES:
            raise ConfigError(
                f"unknown output type {suffix or '(no suffix)'!r}; use .plan, .waypoints or .txt",
                path=output,
                field="-o",
            )
    if args.plot is not None and Path(args.plot).suffix.lower() not in PLOT_FORMATS:
        raise ConfigError("--plot writes .png or .svg files; choose one of those suffixes", path=args.plot)
    if args.plot is not None:
        require_matplotlib()  # the optional extra: say so now, before any work
    _check_names(args, inputs, outputs, flag)
    return outputs


def _check_names(args: argparse.Namespace, inputs: list[Path], outputs: list[Path | None], flag: str) -> None:
    note = "never overwritten unless --in-place is given"
    read: list[Named | None] = [] if args.in_place else [Named("IN", source, note) for source in inputs]
    read += [Named("--obstacles", name) for name in args.obstacles]
    read.append(None if args.fence is None else Named("--fence", args.fence))
    written: list[Named | None] = [None if out is None else Named(flag, out) for out in outputs]
    if args.in_place:
        written += [Named("--in-place backup", backup_name(source)) for source in inputs]
    written += _extras(args)
    out_dir = None if args.out_dir is None else Path(os.path.abspath(args.out_dir))
    if out_dir is not None and not os.path.isdir(out_dir):
        # --out-dir is created just before the write: until then, check that it can be created.
        _check_creatable(out_dir)
        written = [
            None if n is None else replace(n, probe=Path(os.path.abspath(n.path)).parent != out_dir)
            for n in written
        ]
    check_files(inputs=read, outputs=written)


_NAME_MAX = 255


def _check_creatable(directory: Path) -> None:
    """--out-dir can be created: its first existing ancestor takes a new entry (probed), and the
    name of every component still to be created fits."""
    parent = directory
    while not os.path.exists(parent) and parent.parent != parent:
        parent = parent.parent
    if not os.path.isdir(parent):
        raise ConfigError(f"--out-dir {directory}: {parent} is not a directory", field="--out-dir")
    first, *deeper = directory.relative_to(parent).parts
    check_output_target(parent / first)  # the ancestor takes a new entry, and the name fits
    for name in deeper:
        if len(os.fsencode(name)) > _NAME_MAX:
            raise ConfigError(
                f"--out-dir {directory}: the name {name[:20]}... is too long", field="--out-dir"
            )


def _avoidance_features(result: RewriteResult) -> list[dict[str, Any]]:
    return [
        point_feature(
            point.lat_deg,
            point.lon_deg,
            {
                "role": "avoidance-point",
                "seq": point.seq,
                "alt_m": point.alt_m,
                "obstacle_ids": list(point.obstacle_ids),
                "corner": point.corner,
            },
        )
        for leg in result.legs
        for point in leg.inserted
    ]


def render_geojson(done: list[Converted]) -> str:
    """Every input's missions, obstacles, safe zones, geofence and avoidance points, each
    feature tagged with its ``input``."""
    features: list[dict[str, Any]] = []
    for item in done:
        result = item.result
        own = [
            *mission_features(result.original),
            *mission_features(result.mission, prefix="rewritten"),
            *obstacle_features(item.obstacles),
            *(polygon_feature(zone.ring, {"role": "safe-zone", "id": zone.id}) for zone in result.zones),
            *fence_features(result.fence, result.original.home_position),
            *_avoidance_features(result),
        ]
        for feature in own:
            feature["properties"]["input"] = str(item.source)
        features.extend(own)
    return dump_geojson(features=features)


def render_extras(args: argparse.Namespace, done: list[Converted]) -> list[tuple[Path, bytes]]:
    """The report, GeoJSON, HTML and plot files asked for, rendered."""
    extra: list[tuple[Path, bytes]] = []
    if args.report is not None:
        reports = []
        for d in done:
            with numbered_as(d.seq_offset):
                entry = report_dict(
                    d.result,
                    source=str(d.source),
                    output=str(d.output) if d.output else None,
                    attributions=d.obstacles.attributions,
                )
            reports.append({**entry, "obstacle_sources": [s.as_dict() for s in d.sources]})
        extra.append((Path(args.report), dump_report_json(reports).encode()))
    if args.geojson is not None:
        extra.append((Path(args.geojson), render_geojson(done).encode()))
    if getattr(args, "html", None) is not None:
        entries = [
            HtmlEntry(
                str(d.source),
                d.result,
                output=str(d.output) if d.output else None,
                notes=tuple(f"{d.output} does not keep {loss}" for loss in d.losses)
                + tuple(note for note in (numbering_note(d),) if note)
                + tuple(f"obstacles: {s.line()}" for s in d.sources),
                seq_offset=d.seq_offset,
            )
            for d in done
        ]
        extra.append((Path(args.html), render_html_report(entries).encode("utf-8")))
    if args.plot is not None:
        fmt = PLOT_FORMATS[Path(args.plot).suffix.lower()]
        # One figure for every input: its labels follow the inputs' numbering when they agree.
        offsets = {d.seq_offset for d in done}
        with numbered_as(offsets.pop() if len(offsets) == 1 else 0):
            plot = render_mission_plot([(d.source.name, d.result) for d in done], fmt)
        extra.append((Path(args.plot), plot))
    return extra


def write_outputs(args: argparse.Namespace, done: list[Converted], extra: list[tuple[Path, bytes]]) -> None:
    """Write every rendered file together, all or nothing (``formats.commit_files``); with
    --in-place, each input's old content goes to ``IN.bak`` in the same commit.

    Raises:
        UserInputError: a write fails (disk full...); every target then holds what it held
            before, and an --out-dir this run created is removed again.
    """
    files: list[tuple[Path, bytes]] = []
    for item in done:
        if item.output is None or item.text is None:
            continue
        if args.in_place:
            files.append((backup_name(item.source), read_bytes(item.source)))
        files.append((item.output, item.text.encode("utf-8")))
    files += extra
    created: list[Path] = []
    if args.out_dir is not None:
        directory = Path(args.out_dir)
        while not os.path.exists(directory):
            created.append(directory)
            directory = directory.parent
    try:
        if args.out_dir is not None:
            try:
                Path(args.out_dir).mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise UserInputError(
                    f"cannot create the directory: {exc.strerror or exc}", path=args.out_dir
                ) from exc
        commit_files(files)
    except BaseException:
        for directory in created:  # innermost first; only if still empty
            with contextlib.suppress(OSError):
                directory.rmdir()
        raise


def _summary(done: list[Converted]) -> str:
    rows = [("input", "output", "legs", "rewritten", "inserted", "warnings", "added m")]
    for item in done:
        result = item.result
        added = sum(leg.length_m - leg.straight_length_m for leg in result.legs)
        rows.append(
            (
                str(item.source),
                str(item.output) if item.output else "-",
                str(len(result.legs)),
                str(sum(leg.status is LegStatus.REWRITTEN for leg in result.legs)),
                str(result.inserted_count),
                str(len(result.warnings) + len(item.losses)),
                f"{added:.1f}",
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in rows)
    return "\n".join(lines) + "\n"


def numbering_note(item: Converted) -> str | None:
    """For a .waypoints input without a home row (a PX4-style file), what the numbers mean: the
    report numbers items by the file's rows, while the JSON's seq fields count from 1 after home."""
    if item.seq_offset == 0:
        return None
    return (
        f"{item.source} has no home row: this report numbers items by its rows (the first is row 0); "
        "the seq fields of --report JSON count them from 1 after home, as QGroundControl and ArduPilot do"
    )


def print_results(done: list[Converted]) -> None:
    """The report of every input on stdout, then (several inputs) the summary table."""
    for item in done:
        output = str(item.output) if item.output else None
        with numbered_as(item.seq_offset):
            text = format_report(
                item.result, source=str(item.source), output=output, attributions=item.obstacles.attributions
            )
        sys.stdout.write(text)
        for loss in item.losses:
            sys.stdout.write(f"  warning [conversion]: {item.output} does not keep {loss}\n")
        note = numbering_note(item)
        if note is not None:
            sys.stdout.write(f"  note [numbering]: {note}\n")
        for summary in item.sources:
            sys.stdout.write(f"  obstacles: {summary.line()}\n")
    if len(done) > 1:
        sys.stdout.write("\n" + _summary(done))
    if all(item.output is None for item in done):
        sys.stdout.write("nothing written: give -o OUT, --out-dir DIR or --in-place to save the missions\n")


class Progress:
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
