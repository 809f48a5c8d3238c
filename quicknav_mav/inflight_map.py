"""A flight as inline SVG and a self-contained HTML page (``inflight-report --plot/--html``).

Layer: adapters, beside ``html_report``; pure Python on ``html_map``'s drawing (no plotting
library: the report is read on the companion too, where the plot extra is not installed).
Returns text; nothing here fetches or links anything.

The map, in a local frame centred on the track's first point (north up): each mission version
in its own colour and dash (version 0, the list before the first re-plan, grey and dashed; each
later one solid), each obstacle's safe zone as a square of its half size, labelled with its id
and when it appeared (and, dashed, until when it stood when it was moved or removed), and the
flown track on top. Every mark has a class (``track``, ``mission-version``, ``safe-zone``) and a
``<title>``, so that a reader, a browser's tooltip or a test can tell them apart.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape

from . import __version__
from .errors import ProjectionError
from .geo.frame import LocalFrame
from .html_map import COLOURS, Map, _bounds, _decorate
from .inflight_report import FlightStory, MissionVersion, Zone, refusal_line, replan_line

__all__ = ["flight_map_svg", "render_flight_html", "version_label"]

XY = tuple[float, float]
_VERSION_COLOURS = ("#8c8c8c", "#1b9e77", "#7570b3", "#d95f02", "#e6ab02", "#66a61e", "#a6761d")
_TRACK = "#e7298a"


def version_label(version: MissionVersion) -> str:
    """How a mission version is named on the map and in the key."""
    if version.version == 0:
        return "mission v0: before the first re-plan"
    return f"mission v{version.version}: after re-plan {version.version} at +{version.from_s or 0.0:.1f} s"


def _zone_label(zone: Zone) -> str:
    verb = "appeared" if zone.how == "add" else "moved"
    text = f"{zone.obstacle_id} {verb} +{zone.from_s:.1f} s"
    if zone.ended_by is not None and zone.until_s is not None:
        text += f", {zone.ended_by} +{zone.until_s:.1f} s"
    return text


def _frame(story: FlightStory) -> LocalFrame:
    for fix in story.track:
        return LocalFrame(fix.lat_deg, fix.lon_deg, origin_name="the track's start")
    for version in story.versions:
        for _, lat, lon in version.route:
            return LocalFrame(lat, lon, origin_name="the mission's first item")
    for zone in story.zones:
        return LocalFrame(zone.lat_deg, zone.lon_deg, origin_name=f"obstacle {zone.obstacle_id}")
    return LocalFrame(0.0, 0.0)


def _many(frame: LocalFrame, positions: list[tuple[float, float]]) -> list[XY]:
    try:
        return frame.to_local_many(positions)
    except ProjectionError:  # one position PROJ rejects (the file was validated): drop that one
        return [xy for xy in (_one(frame, lat, lon) for lat, lon in positions) if xy is not None]


def _one(frame: LocalFrame, lat: float, lon: float) -> XY | None:
    try:
        return frame.to_local(lat, lon)
    except ProjectionError:
        return None


def _corners(frame: LocalFrame, zone: Zone) -> list[XY]:
    centre = _one(frame, zone.lat_deg, zone.lon_deg)
    if centre is None:
        return []
    half = zone.half_size_m if zone.half_size_m is not None else 0.0
    x, y = centre
    return [(x - half, y - half), (x + half, y - half), (x + half, y + half), (x - half, y + half)]


def flight_map_svg(story: FlightStory, title: str, width_px: float = 760.0) -> str:
    """The flight as one SVG document (see the module docstring)."""
    frame = _frame(story)
    track = _many(frame, [(f.lat_deg, f.lon_deg) for f in story.track])
    routes = [(v, _many(frame, [(lat, lon) for _, lat, lon in v.route])) for v in story.versions]
    zones = [(z, _corners(frame, z)) for z in story.zones]
    points = track + [xy for _, route in routes for xy in route] + [xy for _, c in zones for xy in c]
    drawing = Map(view=_bounds(points), width_px=width_px)
    for zone, corners in zones:
        dash = ' stroke-dasharray="5 3" fill-opacity="0.15"' if zone.ended_by else ' fill-opacity="0.45"'
        style = f'fill="{COLOURS["safe"]}" stroke="#2f5f8f"{dash} class="safe-zone" data-obstacle="{escape(zone.obstacle_id)}"'
        _path(drawing, corners, style, _zone_label(zone), closed=True)
    for version, route in routes:
        colour = _VERSION_COLOURS[version.version % len(_VERSION_COLOURS)]
        dash = ' stroke-dasharray="7 4"' if version.version == 0 else ""
        width = 3.0 if version.version == 0 else 1.8
        style = f'fill="none" stroke="{colour}" stroke-width="{width}"{dash} class="mission-version" data-version="{version.version}"'
        _path(drawing, route, style, version_label(version))
        for xy in route:
            drawing.mark(xy, "dot", colour, 2.5)
    style = f'fill="none" stroke="{_TRACK}" stroke-width="1.4" class="track"'
    _path(drawing, track, style, f"flown track ({len(story.track)} points, {story.track_source})")
    _decorate(drawing, frame)
    for zone, corners in zones:
        if corners:
            drawing.label(corners[0], _zone_label(zone), "#1f3f5f", bold=True)
    for version, route in routes[-1:]:
        for (seq, _, _), xy in zip(version.route, route, strict=False):
            drawing.label(xy, str(seq), "#000")
    if track:
        drawing.label(track[0], "start", _TRACK)
    key, key_px = _key(story)
    body = drawing.svg(title).replace("<svg ", f'<svg y="{key_px}" ', 1)
    width, height = drawing.width_px, drawing.height_px + key_px
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" role="img" class="flight-map" width="{width:.0f}" '
        f'height="{height:.0f}" viewBox="0 0 {width:.0f} {height:.0f}" font-family="sans-serif" font-size="11">'
        f"<title>{escape(title)}</title>{key}{body}</svg>"
    )


def _path(drawing: Map, points: list[XY], style: str, title: str, *, closed: bool = False) -> None:
    """A polyline (or polygon) with a ``<title>``: a tooltip, and a name a reader can find."""
    if not points:
        return
    drawing.path(points, style, closed)
    element = drawing.elements[-1]
    tag = "polygon" if closed else "polyline"
    drawing.elements[-1] = f"{element[:-2]}><title>{escape(title)}</title></{tag}>"


def _key(story: FlightStory) -> tuple[str, float]:
    """The legend, above the map: one row per mission version, the track and the zones; and
    its height in pixels."""
    rows = [(_TRACK, "", "flown track")]
    rows += [(_VERSION_COLOURS[v.version % len(_VERSION_COLOURS)], "7 4" if v.version == 0 else "",
              version_label(v)) for v in story.versions]  # fmt: skip
    if story.zones:
        rows.append((COLOURS["safe"], "", "safe zone (dashed: moved or removed)"))
    parts = []
    for i, (colour, dash, text) in enumerate(rows):
        y = 16 + 14 * i
        dashes = f' stroke-dasharray="{dash}"' if dash else ""
        parts.append(f'<path d="M34,{y - 4} h22" stroke="{colour}" stroke-width="3"{dashes}/>'
                     f'<text x="60" y="{y}">{escape(text)}</text>')  # fmt: skip
    return f'<g class="legend">{"".join(parts)}</g>', 14.0 * len(rows) + 10


_STYLE = """
body { font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1100px; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.5em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.8em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre.summary { white-space: pre-wrap; }
figure { margin: 0.8em 0; } figcaption { font-size: 0.85em; color: #555; }
"""


def _table(kind: str, header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    if not rows:
        return f'<p class="{kind}">none</p>'
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f'<td class="num">{escape(c)}</td>' if i == 0 else f"<td>{escape(c)}</td>"
                         for i, c in enumerate(row)) + "</tr>"
        for row in rows
    )  # fmt: skip
    return f'<table class="{kind}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def render_flight_html(story: FlightStory, source: str, summary: str) -> str:
    """The whole page: the summary, the map, and tables of obstacles, re-plans and refusals."""
    title = f"quicknav-mav flight report: {source}"
    zones = [(f"+{z.from_s:.1f} s", z.obstacle_id, "appeared" if z.how == "add" else "moved",
              f"{z.lat_deg:.6f}, {z.lon_deg:.6f}", "-" if z.half_size_m is None else f"{z.half_size_m:g} m",
              "-" if z.until_s is None else f"+{z.until_s:.1f} s ({z.ended_by})") for z in story.zones]  # fmt: skip
    replans = [(f"+{r.t_s:.1f} s", replan_line(r)) for r in story.replans]
    refusals = [(f"+{r.t_s:.1f} s", refusal_line(r)) for r in story.refusals]
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)}</title><style>{_STYLE}</style></head><body>"
        f'<h1>{escape(title)}</h1>\n<pre class="summary">{escape(summary)}</pre>\n'
        f'<figure class="map">{flight_map_svg(story, source)}<figcaption>North is up; metres in a local '
        "azimuthal equidistant frame centred on the track's start; times are seconds from the record's "
        "first line.</figcaption></figure>\n"
        "<h2>Obstacles</h2>"
        + _table("obstacles", ("appeared", "obstacle", "how", "where", "half size", "until"), zones)
        + "<h2>Re-plans</h2>"
        + _table("replans", ("at", "re-plan"), replans)
        + "<h2>Refusals</h2>"
        + _table("refusals", ("at", "refusal"), refusals)
        + f"\n<footer><p>quicknav-mav {escape(__version__)}. This page is self-contained: it loads nothing "
        "from the network.</p></footer></body></html>\n"
    )
