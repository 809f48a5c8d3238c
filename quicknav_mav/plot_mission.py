"""Plots of rewritten missions in the local frame, as PNG or SVG bytes (an adapter).

Layer: adapters. Imports ``rewriting`` results, ``geo.frame`` and, lazily inside
:func:`render_mission_plot`, matplotlib (``Figure`` with the Agg canvas, never ``pyplot``, so
no process-global state is touched). It returns bytes; the caller writes them atomically.

``plot.py`` draws a planner ``RoutePlan`` (one polyline through waypoints); a mission is not
one polyline (jump legs, RTL legs, legs that are only checked), so missions get their own
drawing here, in the same style: safe zones shaded (their clearance outline dashed), the
straight legs grey and dashed, rewritten legs green with their avoidance points (pink), legs
that cross a zone but cannot be rewritten (RTL, finite jumps, surveys) red, jump edges as
arrows, and every position flown to as a dot. Every label is a seq of the *rewritten*
mission, as written to the output file.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

from .errors import ConfigError, ProjectionError
from .geo.frame import LocalFrame
from .mission.legs import LegKind
from .rewriting.result import LegStatus, RewriteResult

__all__ = ["PLOT_FORMATS", "render_mission_plot"]

PLOT_FORMATS = {".png": "png", ".svg": "svg"}
_MAX_LABELS = 80


def _frame_of(result: RewriteResult) -> LocalFrame:
    if result.frame is not None:
        return result.frame
    mission = result.original
    home = mission.home_position
    if home is not None:
        return LocalFrame(home.lat_deg, home.lon_deg, origin_name="home")
    for leg in result.legs:
        return LocalFrame(leg.route[0][0], leg.route[0][1], origin_name=f"item {leg.from_seq}")
    return LocalFrame(0.0, 0.0)


def render_mission_plot(panels: Sequence[tuple[str, RewriteResult]], fmt: str) -> bytes:
    """One panel per (title, result), in a grid, as ``fmt`` ("png" or "svg") bytes.

    Raises:
        ConfigError: an unknown format, or a mission too large for one local frame.
    """
    if fmt not in PLOT_FORMATS.values():
        raise ConfigError(f"plots are .png or .svg, not {fmt!r}", field="plot")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    columns = min(len(panels), 2) or 1
    rows = -(-len(panels) // columns) or 1
    figure = Figure(figsize=(7.5 * columns, 6.5 * rows), layout="constrained")
    FigureCanvasAgg(figure)
    for index, (title, result) in enumerate(panels):
        _draw(figure.add_subplot(rows, columns, index + 1), title, result)
    buffer = io.BytesIO()
    figure.savefig(buffer, format=fmt, dpi=120)
    return buffer.getvalue()


def _draw(ax: Any, title: str, result: RewriteResult) -> None:
    from matplotlib.patches import Rectangle

    frame = _frame_of(result)

    def local(lat: float, lon: float) -> tuple[float, float]:
        try:
            return frame.to_local(lat, lon)
        except ProjectionError as exc:  # pragma: no cover - the rewrite checked the radius
            raise ConfigError(f"cannot plot {title}: {exc}", field="plot") from exc

    clearance = result.settings.clearance_m
    for zone in result.zones:
        box = zone.box
        ax.add_patch(
            Rectangle(
                (box.xmin, box.ymin),
                box.width_m,
                box.height_m,
                facecolor="#8fb3d9",
                edgecolor="#2f5f8f",
                alpha=0.5,
                lw=0.8,
            )
        )
        if clearance:
            grown = box.grown(clearance)
            ax.add_patch(
                Rectangle(
                    (grown.xmin, grown.ymin),
                    grown.width_m,
                    grown.height_m,
                    fill=False,
                    ls="--",
                    edgecolor="#2f5f8f",
                    lw=0.6,
                )
            )
        if len(result.zones) <= _MAX_LABELS:
            label = zone.id if zone.height_m is None else f"{zone.id} ({zone.height_m:g} m)"
            ax.annotate(label, (box.xmax, box.ymax), fontsize=6, color="#1f3f5f")
    labelled = False
    for leg in result.legs:
        start, end = local(*leg.route[0]), local(*leg.route[-1])
        ax.plot(
            [start[0], end[0]],
            [start[1], end[1]],
            ls="--",
            color="grey",
            lw=0.9,
            label=None if labelled else "straight legs",
        )
        labelled = True
    shown: set[str] = set()
    for leg in result.legs:
        points = [local(lat, lon) for lat, lon in leg.route]
        if leg.status is LegStatus.REWRITTEN:
            color, name = "#1b9e77", "rewritten legs"
        elif leg.status is LegStatus.BLOCKED:
            color, name = "#d95f02", "crossing, not rewritable (RTL, finite jump, survey)"
        else:
            continue
        ax.plot(
            [p[0] for p in points],
            [p[1] for p in points],
            color=color,
            lw=2.0,
            label=None if name in shown else name,
        )
        shown.add(name)
        for point in leg.inserted:
            x, y = local(point.lat_deg, point.lon_deg)
            ax.plot([x], [y], "s", color="#e7298a", ms=4)
            ax.annotate(
                str(point.seq), (x, y), fontsize=7, color="#e7298a", xytext=(3, 3), textcoords="offset points"
            )
    _draw_items(ax, result, local)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"x east of {frame.origin_name} (m)")
    ax.set_ylabel(f"y north of {frame.origin_name} (m)")
    totals = sum(leg.length_m for leg in result.legs), sum(leg.straight_length_m for leg in result.legs)
    ax.set_title(
        f"{title}: {totals[1]:.0f} m -> {totals[0]:.0f} m, {result.inserted_count} points inserted",
        fontsize=9,
    )
    ax.grid(True, lw=0.3)
    if shown or result.legs:
        ax.legend(fontsize=7, loc="best")


def _draw_items(ax: Any, result: RewriteResult, local: Any) -> None:
    # Labels are the rewritten mission's seqs, so that they match the file written.
    mission = result.original
    inserted = {point.seq for leg in result.legs for point in leg.inserted}
    new_seqs = [seq for seq in range(1, len(result.mission) + 1) if seq not in inserted]
    points: list[tuple[int, tuple[float, float]]] = []
    home = mission.home_position
    if home is not None:
        points.append((0, local(home.lat_deg, home.lon_deg)))
    for index, item in enumerate(mission.items):
        position = item.position
        if position is None or (position.lat_deg, position.lon_deg) == (0.0, 0.0) or not item.is_destination:
            continue
        points.append((new_seqs[index], local(position.lat_deg, position.lon_deg)))
    ax.plot([p[1][0] for p in points], [p[1][1] for p in points], "o", color="black", ms=3.5, lw=0)
    if len(points) <= _MAX_LABELS:
        for seq, (x, y) in points:
            ax.annotate(
                "home" if seq == 0 else str(seq),
                (x, y),
                fontsize=7,
                xytext=(3, -9),
                textcoords="offset points",
            )
    jumps = [leg for leg in result.legs if leg.kind is LegKind.JUMP]
    for leg in jumps:
        start, end = local(*leg.route[0]), local(*leg.route[-1])
        ax.annotate("", xy=end, xytext=start, arrowprops={"arrowstyle": "->", "color": "#7570b3", "lw": 0.8})
