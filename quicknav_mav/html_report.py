"""The conversion report as one self-contained HTML page (``convert --html FILE``).

Layer: adapters, beside ``report`` (text and JSON) and ``plot_mission``. Pure: returns text.

The page opens offline and from any directory: the maps are inline SVG (``html_map``), the
style an inline ``<style>``; there is no script, no external link, image, font or stylesheet,
so a browser fetches nothing (the only URL in it is the SVG namespace, which is a name, never
fetched). Per mission: the totals, the map (with an inset per detour on a long mission), the
altitude profile, every leg in the input's numbering and the rewritten one, and the warnings,
as the text report prints them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

from . import __version__
from .html_map import COLOURS, altitude_profile_svg, detour_views, mission_map
from .mission.numbering import numbered_as, shown
from .rewriting.result import LegOutcome, RewriteResult

__all__ = ["HtmlEntry", "render_html_report"]

_STYLE = (
    """
body {{ font-family: sans-serif; margin: 1.5em; color: #222; max-width: 1100px; }}
h1 {{ font-size: 1.4em; }} h2 {{ font-size: 1.15em; margin-top: 2em; border-bottom: 1px solid #ccc; }}
table.legs {{ border-collapse: collapse; font-size: 0.9em; margin: 0.8em 0; }}
table.legs th, table.legs td {{ border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; }}
table.legs td.num {{ text-align: right; font-variant-numeric: tabular-nums; }}
tr.rewritten td.status {{ color: {rewritten}; font-weight: bold; }}
tr.blocked td.status {{ color: {blocked}; font-weight: bold; }}
ul.warnings li {{ margin: 0.2em 0; }} ul.warnings code {{ color: #a33; }}
figure {{ margin: 0.8em 0; }} figcaption {{ font-size: 0.85em; color: #555; }}
.insets {{ display: flex; flex-wrap: wrap; gap: 0.8em; }}
.key span {{ display: inline-block; margin-right: 1.2em; font-size: 0.85em; }}
.key i {{ display: inline-block; width: 1.6em; height: 0.35em; vertical-align: middle; margin-right: 0.3em; }}
""".format(**COLOURS)
)


@dataclass(frozen=True, slots=True)
class HtmlEntry:
    """One converted input: its name, the rewrite, and the lines the text report adds to it
    (conversion losses, obstacle sources)."""

    source: str
    result: RewriteResult
    output: str | None = None
    notes: tuple[str, ...] = ()
    seq_offset: int = 0
    """How the input numbers its items (``mission.numbering``)."""


def _leg_row(leg: LegOutcome) -> str:
    new = f"{shown(leg.new_from_seq)} -> {shown(leg.new_to_seq)}"
    if leg.inserted:
        new += f" (inserted {shown(leg.inserted[0].seq)}-{shown(leg.inserted[-1].seq)})"
    cells = [
        escape(leg.label or f"{leg.from_seq} -> {leg.to_seq}"),
        escape(leg.kind.value),
        f'<td class="status">{escape(leg.status.value)}</td>',
        escape(", ".join(leg.detected) or "-"),
        escape(new),
        f'<td class="num">{len(leg.inserted)}</td>',
        f'<td class="num">{leg.straight_length_m:.1f}</td>',
        f'<td class="num">{leg.length_m:.1f}</td>',
        f'<td class="num">{"-" if leg.altitude_m is None else f"{leg.altitude_m:.1f}"}</td>',
    ]
    row = "".join(cell if cell.startswith("<td") else f"<td>{cell}</td>" for cell in cells)
    return f'<tr class="{escape(leg.status.value)}">{row}</tr>'


def _key() -> str:
    names = (
        ("straight", "input leg (straight)"),
        ("rewritten", "rewritten leg, as flown"),
        ("blocked", "crosses an obstacle, not rewritten"),
        ("avoidance", "avoidance point (output seq)"),
        ("safe", "safe zone"),
        ("obstacle", "obstacle"),
    )
    return (
        '<p class="key">'
        + "".join(
            f'<span><i style="background:{COLOURS[kind]}"></i>{escape(text)}</span>' for kind, text in names
        )
        + "</p>"
    )


def _section(index: int, entry: HtmlEntry) -> str:
    result = entry.result
    legs = result.legs
    rewritten = sum(leg.status.value == "rewritten" for leg in legs)
    blocked = sum(leg.status.value == "blocked" for leg in legs)
    straight = sum(leg.straight_length_m for leg in legs)
    flown = sum(leg.length_m for leg in legs)
    settings = result.settings
    svg, hidden = mission_map(result, entry.source)
    caption = (
        "North is up; azimuthal equidistant projection centred on "
        f"{escape(result.frame.origin_name if result.frame else 'the mission')}; "
        "latitude and longitude at the ticks. Labels are seqs of the rewritten mission."
    )
    if hidden:
        caption += f" {hidden} label(s) left out so that none overlap."
    parts = [
        f'<section class="mission" id="mission-{index}"><h2>{escape(entry.source)}</h2>',
        f'<p class="totals">{rewritten} of {len(legs)} legs rewritten, {blocked} blocked, '
        f"{result.inserted_count} avoidance points; {straight:,.1f} m -> {flown:,.1f} m "
        f"({flown - straight:+,.1f} m); planner {escape(settings.planner)}, clearance "
        f"{settings.clearance_m:g} m"
        + (f"; written to {escape(entry.output)}" if entry.output else "; nothing written")
        + "</p>",
        _key(),
        f'<figure class="map">{svg}<figcaption>{caption}</figcaption></figure>',
    ]
    insets = detour_views(result)
    if insets:
        parts.append('<div class="insets">')
        parts += [
            f'<figure class="inset">{s}<figcaption>detour on leg {escape(label)}</figcaption></figure>'
            for label, s in insets
        ]
        parts.append("</div>")
    parts.append(
        f'<figure class="profile">{altitude_profile_svg(result)}<figcaption>altitude above home'
        "</figcaption></figure>"
    )
    header = "".join(
        f"<th>{escape(h)}</th>"
        for h in (
            "leg (input seqs)",
            "kind",
            "status",
            "obstacles",
            "rewritten seqs",
            "inserted",
            "before m",
            "after m",
            "lowest alt m",
        )
    )
    parts.append(f'<table class="legs"><thead><tr>{header}</tr></thead><tbody>')
    parts += [_leg_row(leg) for leg in legs]
    parts.append("</tbody></table>")
    warnings = [f"<li><code>{escape(w.code)}</code> {escape(w.message)}</li>" for w in result.warnings]
    warnings += [f"<li><code>note</code> {escape(note)}</li>" for note in entry.notes]
    parts.append(f'<h3>Warnings ({len(result.warnings)}) and notes</h3><ul class="warnings">{"".join(warnings)}</ul>')
    parts.append("</section>")
    return "\n".join(parts)


def _numbered_section(number: int, entry: HtmlEntry) -> str:
    with numbered_as(entry.seq_offset):
        return _section(number, entry)


def render_html_report(entries: Sequence[HtmlEntry], title: str = "quicknav-mav conversion report") -> str:
    """The whole page for every converted input."""
    sections = "\n".join(_numbered_section(i + 1, entry) for i, entry in enumerate(entries))
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)}</title><style>{_STYLE}</style></head><body>"
        f"<h1>{escape(title)}</h1>\n{sections}\n"
        f"<footer><p>quicknav-mav {escape(__version__)}. This page is self-contained: it loads nothing "
        "from the network.</p></footer></body></html>\n"
    )
