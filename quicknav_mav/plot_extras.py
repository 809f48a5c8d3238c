"""What the mission plot draws besides the mission: labels placed so that none overlap, a scale
bar, a north arrow, latitude and longitude on the top and right axes, insets zoomed on each
detour of a long mission, and the altitude profile.

Layer: adapters, beside ``plot_mission``; matplotlib only through the axes it is given (the
caller imports it lazily). Label placement is ``html_map.first_free``, the same greedy rule as
the HTML report's map: each label tries four places round its anchor, in display pixels after
the figure's layout, and is left out when all four cover another label or a mark; the number
left out is said in the panel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .errors import ProjectionError
from .geo.frame import LocalFrame
from .html_map import Taken, first_free, nice_length, profile_samples
from .rewriting.result import RewriteResult

__all__ = ["INSET_RATIO", "MAX_INSETS", "Label", "Labels", "add_map_furniture", "draw_profile", "inset_views"]

INSET_RATIO = 4.0  # an inset when the mission is this many times wider than the detour
MAX_INSETS = 4
XY = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Label:
    """A label to place: data position, text and the ``annotate`` style (font size, colour)."""

    xy: XY
    text: str
    style: dict[str, Any]


@dataclass
class Labels:
    """The labels and marks of one axes, placed together once the layout is final."""

    labels: list[Label] = field(default_factory=list)
    marks: list[XY] = field(default_factory=list)
    hidden: int = 0

    def place(self, ax: Any) -> None:
        """Annotate every label that fits, in order (the first have priority)."""
        figure = ax.figure
        to_px = ax.transData.transform
        window = ax.get_window_extent()
        bounds = (window.x0, window.y0, window.x1, window.y1)
        taken = Taken()
        for x, y in (to_px(xy) for xy in self.marks):
            taken.add((x - 3, y - 3, x + 3, y + 3))
        per_point = figure.dpi / 72.0
        for label in self.labels:
            x, y = to_px(label.xy)
            if not (bounds[0] <= x <= bounds[2] and bounds[1] <= y <= bounds[3]):
                continue  # outside this view (an inset): nothing to label
            size = label.style.get("fontsize", 7.5) * per_point
            width, height = 0.62 * size * len(label.text) + 2, 1.25 * size
            gap = 3 * per_point
            offsets = ((gap, gap), (gap, -gap - height), (-gap - width, gap), (-gap - width, -gap - height))
            candidates = [(x + dx, y + dy, x + dx + width, y + dy + height) for dx, dy in offsets]
            box = first_free(candidates, taken, bounds)
            if box is None:
                self.hidden += 1
                continue
            text = ax.annotate(
                label.text,
                label.xy,
                xytext=((box[0] - x) / per_point, (box[1] - y) / per_point),
                textcoords="offset points",
                ha="left",
                va="bottom",
                zorder=6,
                gid="label",
                **label.style,
            )
            text.set_in_layout(False)
        if self.hidden:
            ax.text(
                0.01,
                0.01,
                f"{self.hidden} label(s) left out so that none overlap",
                transform=ax.transAxes,
                fontsize=6.5,
                color="0.35",
            )


def add_map_furniture(ax: Any, frame: LocalFrame) -> None:
    """Scale bar (bottom left), north arrow (top right), longitude on top and latitude on the
    right (along the frame's axes through its origin; the frame is azimuthal equidistant, so
    north is up there)."""
    from matplotlib.offsetbox import AnchoredText
    from matplotlib.ticker import FormatStrFormatter
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar  # type: ignore[import-untyped]

    xmin, xmax = ax.get_xlim()
    bar = nice_length((xmax - xmin) / 5)
    label = f"{bar / 1000:g} km" if bar >= 1000 else f"{bar:g} m"
    scale = AnchoredSizeBar(ax.transData, bar, label, "lower left", pad=0.4, frameon=False, size_vertical=0)
    scale.set_gid("scale-bar")
    ax.add_artist(scale)
    north = AnchoredText("▲\nN", loc="upper right", frameon=False, prop={"fontsize": 9, "ha": "center"})
    north.set_gid("north-arrow")
    ax.add_artist(north)

    import numpy as np

    def along(function: Any) -> Any:
        # matplotlib passes scalars and arrays of any shape; NaN where the frame cannot go.
        return lambda values: np.vectorize(lambda v: _safe(function, float(v)), otypes=[float])(values)

    lon_of = along(lambda x: frame.to_geodetic(x, 0.0)[1])
    x_of = along(lambda lon: frame.to_local(frame.origin_lat_deg, lon)[0])
    lat_of = along(lambda y: frame.to_geodetic(0.0, y)[0])
    y_of = along(lambda lat: frame.to_local(lat, frame.origin_lon_deg)[1])

    top = ax.secondary_xaxis("top", functions=(lon_of, x_of))
    top.set_xlabel("longitude (°)", fontsize=7)
    right = ax.secondary_yaxis("right", functions=(lat_of, y_of))
    right.set_ylabel("latitude (°)", fontsize=7)
    top.xaxis.set_major_formatter(FormatStrFormatter("%.5f"))
    right.yaxis.set_major_formatter(FormatStrFormatter("%.5f"))
    for axis in (top, right):
        axis.tick_params(labelsize=6.5)
        axis.set_gid("latlon")


def _safe(function: Any, value: float) -> float:
    try:
        return float(function(value))
    except (ProjectionError, ValueError, OverflowError):
        return math.nan


def inset_views(
    result: RewriteResult, frame: LocalFrame, whole_width_m: float
) -> list[tuple[str, tuple[float, float, float, float]]]:
    """(leg label, view xmin, ymin, xmax, ymax m) for each detour much smaller than the map."""
    views: list[tuple[str, tuple[float, float, float, float]]] = []
    for leg in result.legs:
        if not leg.inserted or len(views) == MAX_INSETS:
            continue
        points = [frame.to_local(p.lat_deg, p.lon_deg) for p in leg.inserted]
        detected = [z for z in result.zones if z.id.split("#")[0] in leg.detected]
        points += [xy for z in detected for xy in ((z.box.xmin, z.box.ymin), (z.box.xmax, z.box.ymax))]
        xs, ys = [x for x, _ in points], [y for _, y in points]
        half = max(max(xs) - min(xs), max(ys) - min(ys), 40.0) * 0.75
        if whole_width_m < INSET_RATIO * 2 * half:
            continue
        cx, cy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
        views.append(
            (leg.label or f"{leg.from_seq} -> {leg.to_seq}", (cx - half, cy - half, cx + half, cy + half))
        )
    return views


def draw_profile(ax: Any, result: RewriteResult) -> None:
    """Altitude above home against distance flown, avoidance points as pink squares."""
    samples = profile_samples(result)
    known = [(d, a, avoid) for d, a, avoid in samples if a is not None]
    ax.set_gid("altitude-profile")
    ax.set_xlabel("distance flown, in sequence order (m)", fontsize=7)
    ax.set_ylabel("alt above home (m)", fontsize=7)
    ax.tick_params(labelsize=6.5)
    if not known:
        ax.text(0.5, 0.5, "no altitude above home is known", transform=ax.transAxes, ha="center")
        return
    run_d: list[float] = []
    run_a: list[float] = []
    for d, a, _ in samples:
        if a is None:
            ax.plot(run_d, run_a, color="#1b9e77", lw=1.5)
            run_d, run_a = [], []
        else:
            run_d.append(d)
            run_a.append(a)
    ax.plot(run_d, run_a, color="#1b9e77", lw=1.5)
    for avoid in (False, True):
        chosen = [(d, a) for d, a, flag in known if flag is avoid]
        if chosen:
            ax.plot(
                [d for d, _ in chosen],
                [a for _, a in chosen],
                ls="none",
                marker="s",
                ms=4,
                color="#e7298a" if avoid else "black",
            )
    ax.axhline(0.0, color="0.6", lw=0.6, ls="--")
    ax.grid(True, lw=0.3)
