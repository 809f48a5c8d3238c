"""A rewritten mission as inline SVG: the map (with insets per detour) and the altitude profile.

Layer: adapters, beside ``plot_mission`` (the matplotlib plot); pure Python, no plotting
library, so the HTML report (``html_report``) needs no optional extra and works on a companion.
Returns SVG text; nothing here fetches or links anything.

The map is drawn in the rewrite's local frame (azimuthal equidistant, centred on home: north is
up and distances are true from the centre), with a scale bar, a north arrow and latitude and
longitude at the ticks of the left and bottom edges. Labels are placed greedily: each tries four
places round its mark and is left out when all four would cover another label or mark (the
number left out is said under the map), so labels never overlap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from html import escape

from .errors import ProjectionError
from .geo.frame import LocalFrame, geodesic_distance_m
from .mission.legs import LegKind
from .mission.model import AltFrame
from .mission.obstacles import PolygonShape
from .rewriting.altitude import relative_alt_m
from .rewriting.result import LegStatus, RewriteResult

__all__ = [
    "COLOURS",
    "Map",
    "altitude_profile_svg",
    "detour_views",
    "Taken",
    "first_free",
    "map_points",
    "nice_length",
    "mission_map",
    "plot_frame",
    "profile_samples",
]

XY = tuple[float, float]
View = tuple[float, float, float, float]  # xmin, ymin, xmax, ymax, metres
COLOURS = {
    "straight": "#8c8c8c",
    "rewritten": "#1b9e77",
    "blocked": "#d95f02",
    "avoidance": "#e7298a",
    "item": "#000000",
    "safe": "#8fb3d9",
    "obstacle": "#8b1a1a",
    "inclusion": "#33a02c",
    "exclusion": "#e31a1c",
    "rtl": "#386cb0",
    "jump": "#7570b3",
}
_FONT_PX = 11.0
_CHAR_PX = 6.4  # average advance of the sans-serif digits and letters at 11 px
_INSET_RATIO = 4.0  # an inset when the mission is this many times wider than the detour
_MAX_INSETS = 12


@dataclass
class Map:
    """An SVG map being drawn (private state of ``mission_map``): the view and the marks."""

    view: View
    width_px: float
    elements: list[str] = field(default_factory=list)
    decor: list[str] = field(default_factory=list)
    taken: Taken = field(default_factory=lambda: Taken())
    hidden: int = 0

    @property
    def scale(self) -> float:
        xmin, ymin, xmax, ymax = self.view
        return (self.width_px - 2 * _PAD) / max(xmax - xmin, ymax - ymin, 1e-9)

    @property
    def height_px(self) -> float:
        xmin, ymin, xmax, ymax = self.view
        return (ymax - ymin) * self.scale + 2 * _PAD

    def px(self, xy: XY) -> XY:
        xmin, _, _, ymax = self.view
        return (_PAD + (xy[0] - xmin) * self.scale, _PAD + (ymax - xy[1]) * self.scale)

    def path(self, points: Sequence[XY], style: str, closed: bool = False) -> None:
        if not points:
            return
        text = " ".join(f"{x:.1f},{y:.1f}" for x, y in (self.px(p) for p in points))
        tag = "polygon" if closed else "polyline"
        self.elements.append(f'<{tag} points="{text}" {style}/>')

    def mark(self, xy: XY, shape: str, colour: str, size: float = 3.5) -> None:
        x, y = self.px(xy)
        if shape == "square":
            self.elements.append(
                f'<rect x="{x - size:.1f}" y="{y - size:.1f}" width="{2 * size:.1f}" '
                f'height="{2 * size:.1f}" fill="{colour}"/>'
            )
        else:
            self.elements.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{size:.1f}" fill="{colour}"/>')
        self.taken.add((x - size, y - size, x + size, y + size))

    def label(self, xy: XY, text: str, colour: str, bold: bool = False) -> None:
        """``text`` beside ``xy`` where it covers no other label or mark, else left out."""
        x, y = self.px(xy)
        width, height = _CHAR_PX * len(text) + 2, _FONT_PX + 1
        candidates = [
            (x + dx, y + dy - height, x + dx + width, y + dy)
            for dx, dy in ((5, -5), (5, height + 3), (-5 - width, -5), (-5 - width, height + 3))
        ]
        bounds = (_PAD, _PAD, self.width_px - _PAD, self.height_px - _PAD)
        box = first_free(candidates, self.taken, bounds)
        if box is not None:
            weight = ' font-weight="bold"' if bold else ""
            self.elements.append(
                f'<text x="{box[0] + 1:.1f}" y="{box[3] - 2:.1f}" fill="{colour}"{weight} '
                f'class="label">{escape(text)}</text>'
            )
            return
        self.hidden += 1

    def svg(self, title: str) -> str:
        inner_w, inner_h = self.width_px - 2 * _PAD, self.height_px - 2 * _PAD
        return (
            f'<svg xmlns="http://www.w3.org/2000/svg" role="img" class="map" '
            f'width="{self.width_px:.0f}" height="{self.height_px:.0f}" '
            f'viewBox="0 0 {self.width_px:.0f} {self.height_px:.0f}" font-family="sans-serif" '
            f'font-size="{_FONT_PX:g}"><title>{escape(title)}</title>'
            f'<rect width="100%" height="100%" fill="#ffffff"/>'
            # The marks in a nested viewport, which clips them to the map's frame.
            f'<svg x="{_PAD:g}" y="{_PAD:g}" width="{inner_w:.1f}" height="{inner_h:.1f}" '
            f'viewBox="{_PAD:g} {_PAD:g} {inner_w:.1f} {inner_h:.1f}">{"".join(self.elements)}</svg>'
            f"{''.join(self.decor)}</svg>"
        )


_PAD = 34.0


def plot_frame(result: RewriteResult) -> LocalFrame:
    """The local frame a result is drawn in: the rewrite's own, else one at home or the first leg."""
    if result.frame is not None:
        return result.frame
    home = result.original.home_position
    if home is not None:
        return LocalFrame(home.lat_deg, home.lon_deg, origin_name="home")
    for leg in result.legs:
        return LocalFrame(leg.route[0][0], leg.route[0][1], origin_name=f"item {leg.from_seq}")
    return LocalFrame(0.0, 0.0)


Box4 = tuple[float, float, float, float]


def _overlap(a: Box4, b: Box4) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


class Taken:
    """The boxes labels and marks cover, in a grid of ``_CELL_PX`` cells so that a lookup
    looks only at its neighbours (thousands of labels place in linear time)."""

    def __init__(self) -> None:
        self.cells: dict[tuple[int, int], list[Box4]] = {}

    def _cells(self, box: Box4) -> list[tuple[int, int]]:
        return [
            (i, j)
            for i in range(math.floor(box[0] / _CELL_PX), math.floor(box[2] / _CELL_PX) + 1)
            for j in range(math.floor(box[1] / _CELL_PX), math.floor(box[3] / _CELL_PX) + 1)
        ]

    def add(self, box: Box4) -> None:
        for cell in self._cells(box):
            self.cells.setdefault(cell, []).append(box)

    def hits(self, box: Box4) -> bool:
        return any(_overlap(box, other) for cell in self._cells(box) for other in self.cells.get(cell, ()))


_CELL_PX = 48.0


def first_free(candidates: Sequence[Box4], taken: Taken, bounds: Box4) -> Box4 | None:
    """The first candidate box inside ``bounds`` that overlaps nothing in ``taken`` (which then
    holds it), or None: the greedy label placement of the HTML map and the matplotlib plot."""
    for box in candidates:
        inside = box[0] >= bounds[0] and box[1] >= bounds[1] and box[2] <= bounds[2] and box[3] <= bounds[3]
        if inside and not taken.hits(box):
            taken.add(box)
            return box
    return None


def _local(frame: LocalFrame, lat: float, lon: float) -> XY | None:
    try:
        return frame.to_local(lat, lon)
    except ProjectionError:
        return None


def _bounds(points: Sequence[XY], margin_fraction: float = 0.06, minimum_m: float = 20.0) -> View:
    xs, ys = zip(*points, strict=True) if points else ((0.0,), (0.0,))
    width = max(max(xs) - min(xs), max(ys) - min(ys), minimum_m)
    pad = width * margin_fraction
    cx, cy = (max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2
    half = width / 2 + pad
    return (cx - half, cy - half, cx + half, cy + half)


def nice_length(length_m: float) -> float:
    """The largest 1, 2 or 5 times a power of ten not above ``length_m``: a scale bar's length."""
    power = 10.0 ** math.floor(math.log10(max(length_m, 1e-3)))
    return float(max(step * power for step in (1, 2, 5) if step * power <= length_m))


def _distance(metres: float) -> str:
    return f"{metres / 1000:g} km" if metres >= 1000 else f"{metres:g} m"


def _decorate(drawing: Map, frame: LocalFrame) -> None:
    """Scale bar, north arrow and latitude/longitude ticks."""
    xmin, ymin, xmax, ymax = drawing.view
    bar = nice_length((xmax - xmin) / 5)
    x0, y0 = _PAD, drawing.height_px - 12
    x1 = x0 + bar * drawing.scale
    drawing.decor.append(
        f'<g class="scale-bar"><path d="M{x0:.1f},{y0 - 4:.1f} V{y0:.1f} H{x1:.1f} V{y0 - 4:.1f}" '
        f'stroke="#000" fill="none" stroke-width="1.5"/><text x="{(x0 + x1) / 2:.1f}" y="{y0 - 6:.1f}" '
        f'text-anchor="middle">{_distance(bar)}</text></g>'
    )
    nx, ny = drawing.width_px - 22, 14.0
    drawing.decor.append(
        f'<g class="north-arrow"><path d="M{nx:.1f},{ny:.1f} l-6,16 l6,-4 l6,4 z" fill="#000"/>'
        f'<text x="{nx:.1f}" y="{ny + 28:.1f}" text-anchor="middle" font-weight="bold">N</text></g>'
    )
    drawing.taken.add((x0, y0 - 18, x1 + 10, drawing.height_px))
    drawing.taken.add((nx - 10, 0, drawing.width_px, ny + 32))
    ticks = []
    for k in range(1, 4):
        x = xmin + (xmax - xmin) * k / 4
        y = ymin + (ymax - ymin) * k / 4
        try:
            _, lon = frame.to_geodetic(x, ymin)
            lat, _ = frame.to_geodetic(xmin, y)
        except ProjectionError:
            continue
        px, _ = drawing.px((x, ymin))
        _, py = drawing.px((xmin, y))
        bottom = drawing.height_px - _PAD
        ticks.append(
            f'<path d="M{px:.1f},{bottom:.1f} v5 M{_PAD:.1f},{py:.1f} h-5" stroke="#555"/>'
            f'<text x="{px:.1f}" y="{bottom + 15:.1f}" text-anchor="middle" class="lon">{lon:.5f}°</text>'
            f'<text x="{_PAD - 7:.1f}" y="{py:.1f}" text-anchor="end" dominant-baseline="middle" '
            f'transform="rotate(-90 {_PAD - 7:.1f} {py:.1f})" class="lat">{lat:.5f}°</text>'
        )
    frame_box = (
        f'<rect x="{_PAD:.1f}" y="{_PAD:.1f}" width="{drawing.width_px - 2 * _PAD:.1f}" '
        f'height="{drawing.height_px - 2 * _PAD:.1f}" fill="none" stroke="#999" stroke-width="0.6"/>'
    )
    drawing.decor.append(f'<g class="ticks">{frame_box}{"".join(ticks)}</g>')


def _seen(view: View, points: Sequence[XY]) -> bool:
    """Whether the bounding box of ``points`` meets ``view`` (an inset draws only what it shows)."""
    if not points:
        return False
    xs, ys = [x for x, _ in points], [y for _, y in points]
    return min(xs) <= view[2] and max(xs) >= view[0] and min(ys) <= view[3] and max(ys) >= view[1]


def _draw(result: RewriteResult, frame: LocalFrame, view: View, width_px: float, title: str) -> Map:
    drawing = Map(view=view, width_px=width_px)
    home = result.original.home_position
    for zone in result.fence:
        colour = COLOURS["inclusion" if zone.inclusion else "exclusion"]
        fill = "none" if zone.inclusion else colour
        style = f'stroke="{colour}" fill="{fill}" fill-opacity="0.25" stroke-width="1.4" class="fence"'
        shape = zone.shape
        if isinstance(shape, PolygonShape):
            drawing.path([p for p in (_local(frame, *v) for v in shape.vertices) if p], style, closed=True)
            continue
        centre = (home.lat_deg, home.lon_deg) if zone.around_home and home else (shape.lat_deg, shape.lon_deg)
        xy = _local(frame, *centre)
        if xy is not None and not (zone.around_home and home is None):
            (cx, cy), r = drawing.px(xy), shape.radius_m * drawing.scale
            drawing.elements.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="{r:.1f}" {style}/>')
    zones = [z for z in result.zones if _seen(view, [(z.box.xmin, z.box.ymin), (z.box.xmax, z.box.ymax)])]
    for safe in zones:
        b = safe.box
        corners = [(b.xmin, b.ymin), (b.xmax, b.ymin), (b.xmax, b.ymax), (b.xmin, b.ymax)]
        drawing.path(
            corners, f'fill="{COLOURS["safe"]}" fill-opacity="0.45" stroke="#2f5f8f" class="safe-zone"', True
        )
        if safe.footprint_m:
            drawing.path(
                list(safe.footprint_m), f'fill="none" stroke="{COLOURS["obstacle"]}" class="obstacle"', True
            )
        else:
            drawing.mark(((b.xmin + b.xmax) / 2, (b.ymin + b.ymax) / 2), "dot", COLOURS["obstacle"], 2.5)
    for leg in result.legs:
        ends = [p for p in (_local(frame, *leg.route[0]), _local(frame, *leg.route[-1])) if p]
        if not _seen(
            view, ends + [p for p in (_local(frame, q.lat_deg, q.lon_deg) for q in leg.inserted) if p]
        ):
            continue
        kind = {LegKind.JUMP: "jump", LegKind.RETURN: "rtl"}.get(leg.kind, "straight")
        dash = ' stroke-dasharray="6 4"' if kind == "straight" else ' stroke-dasharray="2 3"'
        drawing.path(
            ends, f'fill="none" stroke="{COLOURS[kind]}" stroke-width="1.2"{dash} class="leg-{kind}"'
        )
        if leg.status is not LegStatus.CLEAR:
            status = "rewritten" if leg.status is LegStatus.REWRITTEN else "blocked"
            flown = [p for p in (_local(frame, lat, lon) for lat, lon in leg.route) if p]
            drawing.path(
                flown, f'fill="none" stroke="{COLOURS[status]}" stroke-width="2.5" class="leg-{status}"'
            )
    points = [
        (point, _local(frame, point.lat_deg, point.lon_deg)) for leg in result.legs for point in leg.inserted
    ]
    for _, xy in points:
        if xy is not None:
            drawing.mark(xy, "square", COLOURS["avoidance"])
    items = [(seq, xy) for seq, xy in _item_marks(result, frame) if _seen(view, [xy])]
    for _, xy in items:
        drawing.mark(xy, "dot", COLOURS["item"], 3.0)
    if home is not None and (xy := _local(frame, home.lat_deg, home.lon_deg)) is not None:
        drawing.mark(xy, "dot", "#ffbf00", 5.0)
        drawing.label(xy, "home", "#000")
    _decorate(drawing, frame)
    for point, xy in points:  # detours first: they are what the report is about
        if xy is not None:
            drawing.label(xy, str(point.seq), COLOURS["avoidance"], bold=True)
    for seq, xy in items:
        drawing.label(xy, str(seq), COLOURS["item"])
    for safe in zones:
        b = safe.box
        drawing.label(((b.xmin + b.xmax) / 2, b.ymin), safe.id, "#1f3f5f")
    return drawing


def _item_marks(result: RewriteResult, frame: LocalFrame) -> list[tuple[int, XY]]:
    """Every position the input flies to, with its seq in the rewritten mission."""
    inserted = {point.seq for leg in result.legs for point in leg.inserted}
    new_seqs = [seq for seq in range(1, len(result.mission) + 1) if seq not in inserted]
    marks = []
    for index, item in enumerate(result.original.items):
        position = item.position
        if position is None or (position.lat_deg, position.lon_deg) == (0.0, 0.0) or not item.is_destination:
            continue
        if (xy := _local(frame, position.lat_deg, position.lon_deg)) is not None:
            marks.append((new_seqs[index], xy))
    return marks


def map_points(result: RewriteResult, frame: LocalFrame) -> list[XY]:
    """Every local point the map shows: the routes flown, the zones' corners, home."""
    points = [p for leg in result.legs for p in (_local(frame, lat, lon) for lat, lon in leg.route) if p]
    for zone in result.zones:
        points += [(zone.box.xmin, zone.box.ymin), (zone.box.xmax, zone.box.ymax)]
    home = result.original.home_position
    if home is not None and (xy := _local(frame, home.lat_deg, home.lon_deg)) is not None:
        points.append(xy)
    return points


def mission_map(result: RewriteResult, title: str, width_px: float = 760.0) -> tuple[str, int]:
    """The whole mission as SVG, and how many labels were left out so that none overlap."""
    frame = plot_frame(result)
    drawing = _draw(result, frame, _bounds(map_points(result, frame)), width_px, title)
    return drawing.svg(title), drawing.hidden


def detour_views(result: RewriteResult, width_px: float = 360.0) -> list[tuple[str, str]]:
    """(leg label, SVG) zoomed on each rewritten leg, when the mission is so much larger than
    the detour that the map alone would not show it (``_INSET_RATIO``); at most ``_MAX_INSETS``."""
    frame = plot_frame(result)
    whole = _bounds(map_points(result, frame))
    insets: list[tuple[str, str]] = []
    for leg in result.legs:
        if not leg.inserted or len(insets) == _MAX_INSETS:
            continue
        # The detour itself: its avoidance points and the zones it goes round.
        route = [p for p in (_local(frame, q.lat_deg, q.lon_deg) for q in leg.inserted) if p]
        detected = [z for z in result.zones if z.id in leg.detected or z.id.split("#")[0] in leg.detected]
        route += [xy for z in detected for xy in ((z.box.xmin, z.box.ymin), (z.box.xmax, z.box.ymax))]
        view = _bounds(route, 0.5, 40.0)
        if (whole[2] - whole[0]) < _INSET_RATIO * (view[2] - view[0]):
            continue
        title = f"detour on leg {leg.label or f'{leg.from_seq} -> {leg.to_seq}'}"
        insets.append((leg.label, _draw(result, frame, view, width_px, title).svg(title)))
    return insets


def profile_samples(result: RewriteResult) -> list[tuple[float, float | None, bool]]:
    """(distance flown m, altitude above home m or None, is an avoidance point) for each position
    the rewritten mission flies to, in sequence order (jumps not followed)."""
    mission = result.mission
    home = mission.home_position
    home_amsl = home.alt_m if home is not None and home.alt_frame is AltFrame.AMSL else None
    inserted = {point.seq for leg in result.legs for point in leg.inserted}
    samples: list[tuple[float, float | None, bool]] = []
    distance, last = 0.0, (home.lat_deg, home.lon_deg) if home is not None else None
    for index, item in enumerate(mission.items):
        position = item.position
        if position is None or (position.lat_deg, position.lon_deg) == (0.0, 0.0) or not item.is_destination:
            continue
        here = (position.lat_deg, position.lon_deg)
        if last is not None:
            distance += geodesic_distance_m(*last, *here)
        last = here
        samples.append((distance, relative_alt_m(position, home_amsl), index + 1 in inserted))
    return samples


def altitude_profile_svg(result: RewriteResult, width_px: float = 760.0, height_px: float = 200.0) -> str:
    """Altitude above home of each position the rewritten mission flies to, in sequence order
    (jumps not followed), against distance flown; avoidance points as squares. Positions whose
    altitude above home cannot be known (terrain frames, AMSL without a home altitude) are left
    out and the line breaks there."""
    samples = profile_samples(result)
    known = [(d, a, s) for d, a, s in samples if a is not None]
    left, right, top, bottom = 52.0, 14.0, 14.0, 30.0
    body = []
    if known:
        dmax = max(max(d for d, _, _ in known), 1.0)
        amin = min(0.0, *(a for _, a, _ in known))
        amax = max(max(a for _, a, _ in known), amin + 10.0)

        def px(d: float, a: float) -> XY:
            return (
                left + d / dmax * (width_px - left - right),
                top + (amax - a) / (amax - amin) * (height_px - top - bottom),
            )

        runs: list[list[XY]] = [[]]
        for d, a, _ in samples:
            if a is None:
                runs.append([])
            else:
                runs[-1].append(px(d, a))
        for run in runs:
            if run:
                text = " ".join(f"{x:.1f},{y:.1f}" for x, y in run)
                body.append(
                    f'<polyline points="{text}" fill="none" stroke="{COLOURS["rewritten"]}" stroke-width="2"/>'
                )
        for d, a, avoid in known:
            x, y = px(d, a)
            colour = COLOURS["avoidance"] if avoid else COLOURS["item"]
            body.append(f'<rect x="{x - 3:.1f}" y="{y - 3:.1f}" width="6" height="6" fill="{colour}"/>')
        zero_y = px(0.0, 0.0)[1]
        body.append(
            f'<path d="M{left:.0f},{zero_y:.1f} H{width_px - right:.0f}" stroke="#999" stroke-dasharray="3 3"/>'
        )
        for a in (amin, (amin + amax) / 2, amax):
            y = px(0.0, a)[1]
            body.append(f'<text x="{left - 6:.0f}" y="{y + 4:.1f}" text-anchor="end">{a:.0f} m</text>')
        body.append(
            f'<text x="{width_px - right:.0f}" y="{height_px - 8:.0f}" text-anchor="end">'
            f"{_distance(round(dmax))} flown (in sequence order)</text>"
            f'<text x="{left:.0f}" y="{height_px - 8:.0f}">altitude above home</text>'
        )
    else:
        body.append(f'<text x="{left:.0f}" y="{height_px / 2:.0f}">no altitude above home is known</text>')
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" role="img" class="profile" width="{width_px:.0f}" '
        f'height="{height_px:.0f}" viewBox="0 0 {width_px:.0f} {height_px:.0f}" font-family="sans-serif" '
        f'font-size="11"><title>altitude profile</title><rect width="100%" height="100%" fill="#fff"/>'
        f"{''.join(body)}</svg>"
    )
