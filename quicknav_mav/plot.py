"""Route plots like the paper's figures, as PNG or SVG (an adapter).

Layer: adapters. Imports ``geo`` and, lazily inside :func:`write_route_plot`, matplotlib: it
uses ``matplotlib.figure.Figure`` with the Agg canvas directly, never ``pyplot``, so no
process-global backend or figure registry is touched.

What is drawn, per scenario panel: each obstacle's centre (x) and safe box (shaded), merged
boxes as a dashed outline naming their obstacles, the straight route (grey, dashed), the
rewritten route (solid) with its waypoints (wp0, wp1, ...) and numbered avoidance points, and
legs planned by the fallback in another colour.

The file is written atomically: a temporary file in the target's directory, fsync, then
``os.replace``; on any failure the target is left as it was.
"""

from __future__ import annotations

import io
import math
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .geo import Obstacle, PlannedBox, RoutePlan

__all__ = [
    "PLOT_EXTRA",
    "PLOT_SUFFIXES",
    "RoutePanel",
    "check_plot_target",
    "plot_format",
    "render_route_plot",
    "require_matplotlib",
    "write_route_plot",
]

PLOT_SUFFIXES = {".png": "png", ".svg": "svg"}


@dataclass(frozen=True, slots=True)
class RoutePanel:
    """One panel: a title, the planned route, and the obstacles it was planned around."""

    title: str
    route: RoutePlan
    obstacles: Sequence[Obstacle]


def plot_format(path: str | os.PathLike[str]) -> str:
    """ "png" or "svg" from the suffix; ConfigError for anything else."""
    fmt = PLOT_SUFFIXES.get(Path(path).suffix.lower())
    if fmt is None:
        raise ConfigError(f"{path}: --plot writes .png or .svg files; choose one of those suffixes")
    return fmt


PLOT_EXTRA = "pip install 'quicknav-mav[plot]'"
"""How to get matplotlib: plotting is an optional extra, so that a companion computer's install
(the daemon's) stays without it."""


def require_matplotlib(flag: str = "--plot") -> None:
    """Check that matplotlib can be imported, before any work that ends in a plot.

    Raises:
        ConfigError: it is not installed (one line saying how to install the plot extra).
    """
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise ConfigError(
            "drawing a plot needs matplotlib, which is not installed here; install the plot extra: "
            f"{PLOT_EXTRA} (in a clone: pip install '.[plot]'; pipx: pipx inject quicknav-mav matplotlib)",
            field=flag,
        ) from exc


def check_plot_target(path: str | os.PathLike[str]) -> str:
    """The format for ``path`` ("png" or "svg"), after checking its directory exists and
    matplotlib is installed.

    Raises:
        ConfigError: an unsupported suffix, a missing directory or no matplotlib.
    """
    fmt = plot_format(path)
    require_matplotlib()
    target = Path(path)
    if not target.parent.is_dir():
        raise ConfigError(f"{target}: the directory {target.parent} does not exist")
    return fmt


def render_route_plot(panels: Sequence[RoutePanel], fmt: str) -> bytes:
    """Draw ``panels`` (one per scenario, in a grid) as ``fmt`` ("png" or "svg") bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cols = min(len(panels), 2) or 1
    rows = math.ceil(len(panels) / cols) or 1
    fig = Figure(figsize=(7.5 * cols, 6.0 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    for i, panel in enumerate(panels):
        _draw(fig.add_subplot(rows, cols, i + 1), panel)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=120)
    return buffer.getvalue()


def write_route_plot(path: str | os.PathLike[str], panels: Sequence[RoutePanel]) -> None:
    """Draw ``panels`` (one per scenario, in a grid) into ``path`` (.png or .svg), atomically.

    Raises:
        ConfigError: an unsupported suffix or a directory that does not exist.
    """
    fmt = check_plot_target(path)
    target = Path(path)
    data = render_route_plot(panels, fmt)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name[:40]}.", suffix=".tmp", dir=target.parent)
    try:
        # mkstemp makes 0600; every other output is 0644 when new and keeps a replaced file's mode.
        os.fchmod(fd, target.stat().st_mode & 0o7777 if target.is_file() else 0o644)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _draw(ax: Any, panel: RoutePanel) -> None:
    from matplotlib.patches import Rectangle

    route = panel.route
    for obstacle in panel.obstacles:
        b = obstacle.box
        ax.add_patch(
            Rectangle(
                (b.xmin, b.ymin),
                b.width_m,
                b.height_m,
                facecolor="#8fb3d9",
                edgecolor="#2f5f8f",
                alpha=0.45,
                lw=0.8,
            )
        )
        c = b.center
        ax.plot([c.x], [c.y], marker="x", color="#1f3f5f", ms=4, lw=0)
        if len(panel.obstacles) <= 60:
            ax.annotate(
                obstacle.id,
                (c.x, c.y),
                fontsize=6,
                color="#1f3f5f",
                xytext=(2, 2),
                textcoords="offset points",
            )
    for merged in route.merged:
        _merged_outline(ax, merged, Rectangle)
    wx = [w.x for w in route.waypoints]
    wy = [w.y for w in route.waypoints]
    ax.plot(wx, wy, ls="--", color="grey", lw=1.0, label=f"straight route {route.unavoided_length_m:.1f} m")
    for i, leg in enumerate(route.legs):
        color = "#d95f02" if leg.fallback else "#1b9e77"
        label = None
        if i == 0:
            label = f"{route.planner} route {route.length_m:.1f} m"
        elif leg.fallback and i == route.fallback_legs[0]:
            label = "fallback (shortest) legs"
        ax.plot([p.x for p in leg.path], [p.y for p in leg.path], color=color, lw=2.0, label=label)
    ax.plot(wx, wy, "o", color="black", ms=4)
    if len(route.waypoints) <= 60:
        for i, w in enumerate(route.waypoints):
            ax.annotate(f"wp{i}", (w.x, w.y), fontsize=7, xytext=(3, -9), textcoords="offset points")
    if route.inserted:
        ax.plot(
            [a.point.x for a in route.inserted],
            [a.point.y for a in route.inserted],
            "s",
            color="#e7298a",
            ms=4,
            label="avoidance points",
        )
        if len(route.inserted) <= 80:
            for n, a in enumerate(route.inserted, start=1):
                ax.annotate(
                    str(n),
                    (a.point.x, a.point.y),
                    fontsize=7,
                    color="#e7298a",
                    xytext=(3, 3),
                    textcoords="offset points",
                )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_title(panel.title, fontsize=9)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, loc="best")


def _merged_outline(ax: Any, merged: PlannedBox, rectangle: Any) -> None:
    b = merged.box
    ax.add_patch(
        rectangle((b.xmin, b.ymin), b.width_m, b.height_m, fill=False, edgecolor="#7570b3", ls="--", lw=1.4)
    )
    ax.annotate(
        "merged " + "+".join(merged.obstacle_ids),
        (b.xmin, b.ymax),
        fontsize=6,
        color="#7570b3",
        xytext=(0, 2),
        textcoords="offset points",
    )
