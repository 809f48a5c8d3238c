"""Plots of rewritten missions in the local frame, as PNG or SVG bytes (an adapter).

Layer: adapters. Imports ``rewriting`` results, ``geo`` and, lazily inside
:func:`render_mission_plot`, matplotlib (``Figure`` with the Agg canvas, never ``pyplot``, so
no process-global state is touched). It returns bytes; the caller writes them atomically.

Drawn in the style of the paper's figures, every kind of mark explained in the legend below
the panel: obstacles (their own outline, hatched, or an x for a point obstacle), safe boxes
(shaded) with the clearance outline (dashed), boxes QuickNav merged (dotted, naming their
obstacles), the input's straight legs (grey, dashed), rewritten legs as flown (green) through
numbered avoidance points (pink squares, labelled with their seq in the output), legs that
cross an obstacle but cannot be rewritten (orange: RTL, finite jumps, surveys), DO_JUMP
back-edges (purple arrows), RTL legs (blue arrows to home), the geofence (inclusion zones
green, exclusion zones red) and where a leg leaves it (red x), home and every position flown
to. Labels are seqs of the *rewritten* mission, as written to the output file. The title has
the totals.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence
from typing import Any

from .errors import ConfigError, ProjectionError
from .geo.boxes import merge_rects
from .html_map import map_points, plot_frame
from .mission.legs import LegKind
from .mission.numbering import shown
from .mission.obstacles import PolygonShape
from .plot_extras import MAX_INSETS, Label, Labels, add_map_furniture, draw_profile, inset_views
from .rewriting.result import LegOutcome, LegStatus, RewriteResult

__all__ = ["PLOT_FORMATS", "mission_figure", "plot_frame", "render_mission_plot"]

PLOT_FORMATS = {".png": "png", ".svg": "svg"}
_MAX_LABELS = 80
_FENCE_CODES = ("leg-leaves-fence", "detour-leaves-fence")
XY = tuple[float, float]
Local = Callable[[float, float], XY]

# One style per kind of mark; the legend is built from the kinds actually drawn.
_STYLE: dict[str, dict[str, Any]] = {
    "straight": {"ls": "--", "color": "0.55", "lw": 0.9, "label": "input mission, straight legs"},
    "rewritten": {"ls": "-", "color": "#1b9e77", "lw": 2.0, "label": "rewritten leg, as flown"},
    "blocked": {
        "ls": "-",
        "color": "#d95f02",
        "lw": 2.0,
        "label": "crosses an obstacle, not rewritable (warning)",
    },
    "jump": {"ls": ":", "color": "#7570b3", "lw": 1.3, "label": "DO_JUMP back-edge"},
    "rtl": {"ls": "-.", "color": "#386cb0", "lw": 1.1, "label": "RTL leg (straight home)"},
    "avoidance": {
        "marker": "s",
        "color": "#e7298a",
        "ms": 5,
        "ls": "none",
        "label": "avoidance point (output seq)",
    },
    "item": {"marker": "o", "color": "black", "ms": 3.5, "ls": "none", "label": "mission item (output seq)"},
    "home": {"marker": "*", "color": "black", "ms": 10, "ls": "none", "label": "home"},
    "obstacle": {
        "facecolor": "none",
        "edgecolor": "#8b1a1a",
        "hatch": "////",
        "lw": 1.0,
        "label": "obstacle",
    },
    "point": {"marker": "x", "color": "#8b1a1a", "ms": 6, "ls": "none", "label": "point obstacle"},
    "safe": {"facecolor": "#8fb3d9", "edgecolor": "#2f5f8f", "alpha": 0.45, "lw": 0.8, "label": "safe box"},
    "accuracy": {
        "facecolor": "#fdbf6f",
        "edgecolor": "#ff7f00",
        "alpha": 0.35,
        "ls": "-",
        "lw": 0.8,
        "label": "where the obstacle may be (horizontal accuracy)",
    },
    "clearance": {
        "facecolor": "none",
        "edgecolor": "#2f5f8f",
        "ls": "--",
        "lw": 0.6,
        "label": "safe box + clearance",
    },
    "merged": {
        "facecolor": "none",
        "edgecolor": "#6a3d9a",
        "ls": ":",
        "lw": 1.2,
        "label": "boxes QuickNav merged",
    },
    "inclusion": {
        "facecolor": "none",
        "edgecolor": "#33a02c",
        "ls": "-",
        "lw": 1.4,
        "label": "geofence inclusion zone",
    },
    "exclusion": {
        "facecolor": "#fb9a99",
        "edgecolor": "#e31a1c",
        "alpha": 0.35,
        "lw": 1.0,
        "label": "geofence exclusion zone",
    },
    "exit": {
        "marker": "X",
        "color": "#e31a1c",
        "ms": 9,
        "ls": "none",
        "label": "leaves the geofence (warning)",
    },
}


def render_mission_plot(panels: Sequence[tuple[str, RewriteResult]], fmt: str) -> bytes:
    """One panel per (title, result), in a grid, as ``fmt`` ("png" or "svg") bytes.

    Raises:
        ConfigError: an unknown format, or a mission too large for one local frame.
    """
    if fmt not in PLOT_FORMATS.values():
        raise ConfigError(f"plots are .png or .svg, not {fmt!r}", field="plot")
    buffer = io.BytesIO()
    mission_figure(panels).savefig(buffer, format=fmt, dpi=120)
    return buffer.getvalue()


def mission_figure(panels: Sequence[tuple[str, RewriteResult]]) -> Any:
    """The matplotlib ``Figure`` (Agg canvas) with one panel per (title, result): the map (gid
    ``map``), an inset per detour when the mission is much larger (``plot_extras``), and the
    altitude profile below."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    columns = min(len(panels), 2) or 1
    rows = -(-len(panels) // columns) or 1
    figure = Figure(figsize=(8.5 * columns, 11.0 * rows), layout="constrained")
    FigureCanvasAgg(figure)
    outer = figure.add_gridspec(rows, columns)
    drawn: list[_Panel] = []
    for index, (title, result) in enumerate(panels):
        frame = plot_frame(result)
        xs = [x for x, _ in map_points(result, frame)] or [0.0]
        views = inset_views(result, frame, max(xs) - min(xs))
        heights = [5.0, 1.7, 1.2] if views else [5.0, 1.2]
        inner = outer[index // columns, index % columns].subgridspec(len(heights), 1, height_ratios=heights)
        panel = _Panel(figure.add_subplot(inner[0]), title, result)
        panel.draw()
        drawn.append(panel)
        if views:
            row = inner[1].subgridspec(1, MAX_INSETS)
            for k, (label, view) in enumerate(views):
                inset = _Panel(figure.add_subplot(row[0, k]), title, result)
                inset.draw_inset(label, view)
                drawn.append(inset)
        draw_profile(figure.add_subplot(inner[-1]), result)
    figure.draw_without_rendering()  # the layout, so that labels are placed in final pixels
    for panel in drawn:
        panel.labels.place(panel.ax)
    return figure


class _Panel:
    """One mission's panel (private): draws, and remembers which kinds it drew."""

    def __init__(self, ax: Any, title: str, result: RewriteResult) -> None:
        self.ax = ax
        self.title = title
        self.result = result
        self.frame = plot_frame(result)
        self.drawn: list[str] = []
        self.labels = Labels()

    def local(self, lat: float, lon: float) -> XY:
        try:
            return self.frame.to_local(lat, lon)
        except ProjectionError as exc:  # pragma: no cover - the rewrite checked the radius
            raise ConfigError(f"cannot plot {self.title}: {exc}", field="plot") from exc

    def _used(self, kind: str) -> dict[str, Any]:
        if kind not in self.drawn:
            self.drawn.append(kind)
        return {k: v for k, v in _STYLE[kind].items() if k != "label"}

    def _patch(self, kind: str, outline: Sequence[XY], zorder: float) -> None:
        from matplotlib.patches import Polygon

        self.ax.add_patch(Polygon(list(outline), closed=True, zorder=zorder, **self._used(kind)))

    def _line(self, kind: str, points: Sequence[XY], zorder: float) -> None:
        self.ax.plot([p[0] for p in points], [p[1] for p in points], zorder=zorder, **self._used(kind))

    def draw(self) -> None:
        self.ax.set_gid("map")
        self._fence()
        self._zones()
        self._legs()
        self._items()
        self._finish()

    def draw_inset(self, label: str, view: tuple[float, float, float, float]) -> None:
        """The same marks, zoomed on one detour; no legend or furniture."""
        self.ax.set_gid("inset")
        self._fence()
        self._zones()
        self._legs()
        self._items()
        self.ax.set_xlim(view[0], view[2])
        self.ax.set_ylim(view[1], view[3])
        self.ax.set_aspect("equal", adjustable="box")
        self.ax.set_title(f"detour on leg {label}", fontsize=7)
        self.ax.tick_params(labelsize=6)

    def _fence(self) -> None:
        home = self.result.original.home_position
        for zone in self.result.fence:
            kind = "inclusion" if zone.inclusion else "exclusion"
            shape = zone.shape
            if isinstance(shape, PolygonShape):
                self._patch(kind, [self.local(lat, lon) for lat, lon in shape.vertices], 0.5)
                continue
            if zone.around_home and home is None:
                continue
            from matplotlib.patches import Circle

            centre = (
                self.local(home.lat_deg, home.lon_deg)
                if zone.around_home and home
                else self.local(shape.lat_deg, shape.lon_deg)
            )
            self.ax.add_patch(Circle(centre, shape.radius_m, zorder=0.5, **self._used(kind)))

    def _zones(self) -> None:
        zones = self.result.zones
        clearance = self.result.settings.clearance_m
        labels = len(zones) <= _MAX_LABELS
        for zone in zones:
            box = zone.box
            self._patch("safe", _corners(box.xmin, box.ymin, box.xmax, box.ymax), 1)
            if clearance:
                grown = box.grown(clearance)
                self._patch("clearance", _corners(grown.xmin, grown.ymin, grown.xmax, grown.ymax), 1.1)
            if zone.accuracy_m > 0:
                self._accuracy(zone.footprint_m, box, zone.accuracy_m)
            if zone.footprint_m:
                self._patch("obstacle", zone.footprint_m, 1.2)
            else:
                centre = ((box.xmin + box.xmax) / 2, (box.ymin + box.ymax) / 2)
                self._line("point", [centre], 1.2)
            if labels:
                label = zone.id if zone.height_m is None else f"{zone.id} ({zone.height_m:g} m)"
                # Below the box's middle, on a white ground: its corners are where avoidance
                # points go, and a detour may run along its top or bottom edge.
                self.labels.labels.append(
                    Label(((box.xmin + box.xmax) / 2, box.ymin), label, {"fontsize": 6.5, "color": "#1f3f5f"})
                )
        if self.result.settings.planner == "quicknav" and len(zones) > 1:
            grown_boxes = [zone.box.grown(clearance).as_tuple() for zone in zones]
            for rect, members in zip(*merge_rects(grown_boxes), strict=True):
                if len(members) > 1:
                    self._patch("merged", _corners(*rect), 1.3)
                    if labels:
                        names = "+".join(zones[i].id for i in members)
                        self.labels.labels.append(
                            Label((rect[0], rect[1]), f"merged {names}", {"fontsize": 6, "color": "#6a3d9a"})
                        )

    def _accuracy(self, footprint: Sequence[XY], box: Any, accuracy_m: float) -> None:
        """The accuracy buffer: a circle of that radius round a point obstacle, or the
        footprint's bounding box grown by it."""
        from matplotlib.patches import Circle

        if not footprint:
            centre = ((box.xmin + box.xmax) / 2, (box.ymin + box.ymax) / 2)
            self.ax.add_patch(Circle(centre, accuracy_m, zorder=1.15, **self._used("accuracy")))
            return
        xs = [x for x, _ in footprint]
        ys = [y for _, y in footprint]
        outline = _corners(
            min(xs) - accuracy_m, min(ys) - accuracy_m, max(xs) + accuracy_m, max(ys) + accuracy_m
        )
        self._patch("accuracy", outline, 1.15)

    def _legs(self) -> None:
        for leg in self.result.legs:
            start, end = self.local(*leg.route[0]), self.local(*leg.route[-1])
            if leg.kind is LegKind.JUMP:
                self._arrow("jump", start, end)
            elif leg.kind is LegKind.RETURN:
                self._arrow("rtl", start, end)
            else:
                self._line("straight", [start, end], 2)
            if leg.status is not LegStatus.CLEAR:
                self._flown(leg)
        exits = [self.local(*w.point) for w in self.result.warnings if w.code in _FENCE_CODES and w.point]
        if exits:
            self._line("exit", exits, 5)

    def _flown(self, leg: LegOutcome) -> None:
        points = [self.local(lat, lon) for lat, lon in leg.route]
        self._line("rewritten" if leg.status is LegStatus.REWRITTEN else "blocked", points, 3)
        for point in leg.inserted:
            xy = self.local(point.lat_deg, point.lon_deg)
            self._line("avoidance", [xy], 4)
            self.labels.marks.append(xy)
            # Detours first: they are what the plot is about.
            self.labels.labels.insert(
                sum(1 for label in self.labels.labels if label.style.get("fontweight") == "bold"),
                Label(xy, str(shown(point.seq)), {"fontsize": 7.5, "fontweight": "bold", "color": "#c51b7d"}),
            )

    def _arrow(self, kind: str, start: XY, end: XY) -> None:
        style = self._used(kind)
        self.ax.annotate(
            "",
            xy=end,
            xytext=start,
            zorder=3.5,  # above a blocked leg drawn over the same line
            arrowprops={
                "arrowstyle": "-|>",
                "color": style["color"],
                "lw": style["lw"],
                "ls": style["ls"],
                "mutation_scale": 12,
            },
        )

    def _items(self) -> None:
        result = self.result
        inserted = {point.seq for leg in result.legs for point in leg.inserted}
        new_seqs = [seq for seq in range(1, len(result.mission) + 1) if seq not in inserted]
        home = result.original.home_position
        if home is not None:
            self._line("home", [self.local(home.lat_deg, home.lon_deg)], 4.5)
        points: list[tuple[int, XY]] = []
        for index, item in enumerate(result.original.items):
            position = item.position
            if (
                position is None
                or (position.lat_deg, position.lon_deg) == (0.0, 0.0)
                or not item.is_destination
            ):
                continue
            points.append((new_seqs[index], self.local(position.lat_deg, position.lon_deg)))
        if points:
            self._line("item", [xy for _, xy in points], 4.5)
        self.labels.marks += [xy for _, xy in points]
        if len(points) <= _MAX_LABELS:
            self.labels.labels += [Label(xy, str(shown(seq)), {"fontsize": 7.5}) for seq, xy in points]

    def _finish(self) -> None:
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        ax, result = self.ax, self.result
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
        ax.set_xlabel(f"x east of {self.frame.origin_name} (m)")
        ax.set_ylabel(f"y north of {self.frame.origin_name} (m)")
        legs = result.legs
        straight = sum(leg.straight_length_m for leg in legs)
        flown = sum(leg.length_m for leg in legs)
        rewritten = sum(leg.status is LegStatus.REWRITTEN for leg in legs)
        detected = len({oid for leg in legs for oid in leg.detected})
        settings = result.settings
        ax.set_title(
            f"{self.title}\n{rewritten} of {len(legs)} legs rewritten, {result.inserted_count} avoidance points, "
            f"{detected} of {len(result.zones)} obstacles on the route, {len(result.warnings)} warning(s)\n"
            f"{straight:,.1f} m -> {flown:,.1f} m ({flown - straight:+,.1f} m); planner {settings.planner}, "
            f"clearance {settings.clearance_m:g} m",
            fontsize=9,
        )
        ax.grid(True, lw=0.3)
        add_map_furniture(ax, self.frame)
        handles: list[Any] = []
        for kind in (k for k in _STYLE if k in self.drawn):  # mission marks first, as in _STYLE
            style = dict(_STYLE[kind])
            label = style.pop("label")
            if "facecolor" in style:
                handles.append(Patch(label=label, **style))
            elif kind in ("jump", "rtl"):
                handles.append(Line2D([], [], marker=">", ms=5, label=label, **style))
            else:
                handles.append(Line2D([], [], label=label, **style))
        if handles:
            ax.legend(
                handles=handles,
                fontsize=7,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.09),
                ncol=3,
                frameon=False,
            )


def _corners(xmin: float, ymin: float, xmax: float, ymax: float) -> list[XY]:
    return [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)]
