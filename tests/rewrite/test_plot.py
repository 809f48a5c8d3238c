"""The mission plot: every mark drawn is explained in the legend; the title has the totals."""

from __future__ import annotations

from typing import Any

from matplotlib.colors import to_rgba

from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.mission.obstacles import LocalPointShape, ObstacleSet, ObstacleSpec
from quicknav_mav.plot_mission import mission_figure, render_mission_plot
from quicknav_mav.rewrite import RewriteResult, rewrite_mission
from tests.rewrite.rows import home_item
from tests.rewrite.test_fence import HOME, circle, fence, polygon, rect, wp_at


def busy_result() -> RewriteResult:
    """Two merged obstacles on a leg, a finite DO_JUMP that crosses one, an RTL, a fence whose
    exclusion circle the RTL leg crosses."""
    items = (
        MissionItem(command=22, frame=3, x=0.0, y=0.0, z=10.0),
        wp_at(100, 0),
        wp_at(100, 100),
        wp_at(0, 100),
        MissionItem(command=177, frame=2, param1=2.0, param2=2.0),
        MissionItem(command=20, frame=2),
    )
    mission = Mission(home=home_item(*HOME, 584.0), items=items)
    specs = [
        ObstacleSpec(id=name, shape=LocalPointShape(x, y), half_size_m=half)
        for name, x, y, half in (("a", 50, 2, 6), ("b", 58, -4, 6), ("c", 50, 50, 5), ("d", 50, 100, 5))
    ]
    geofence = fence(polygon(rect(-30, -20, 130, 130)), circle(0, 50, 8, 5004))
    return rewrite_mission(mission, ObstacleSet(obstacles=tuple(specs)), fence=geofence, clearance_m=2.0)


def _style(artist: Any) -> tuple[Any, ...]:
    if hasattr(artist, "get_linestyle") and hasattr(artist, "get_marker"):
        return ("line", to_rgba(artist.get_color()), artist.get_marker() or "None")
    return ("patch", to_rgba(artist.get_edgecolor()))


def test_every_line_and_shape_drawn_is_in_the_legend():
    result = busy_result()
    codes = {w.code for w in result.warnings}
    assert {"jump-not-rewritten", "leg-leaves-fence"} <= codes  # the scene has what we look for
    (ax,) = mission_figure([("busy", result)]).axes
    legend = ax.get_legend()
    labels = [text.get_text() for text in legend.get_texts()]
    for expected in (
        "rewritten leg, as flown",
        "avoidance point (output seq)",
        "crosses an obstacle, not rewritable (warning)",
        "DO_JUMP back-edge",
        "RTL leg (straight home)",
        "boxes QuickNav merged",
        "geofence inclusion zone",
        "geofence exclusion zone",
        "leaves the geofence (warning)",
        "safe box + clearance",
        "home",
    ):
        assert expected in labels, expected
    explained = {_style(handle) for handle in legend.legend_handles}
    drawn = [line for line in ax.lines] + [patch for patch in ax.patches]
    arrows = [text.arrow_patch for text in ax.texts if getattr(text, "arrow_patch", None) is not None]
    assert drawn and arrows
    for artist in drawn:
        assert _style(artist) in explained, _style(artist)
    line_colours = {style[1] for style in explained if style[0] == "line"}
    for arrow in arrows:
        assert to_rgba(arrow.get_edgecolor()) in line_colours


def test_the_title_has_the_totals_and_the_files_are_images():
    result = busy_result()
    (ax,) = mission_figure([("busy", result)]).axes
    title = ax.get_title()
    assert "busy" in title and f"{result.inserted_count} avoidance points" in title
    assert "2 of 5 legs rewritten" in title and "m ->" in title
    assert render_mission_plot([("busy", result)], "png")[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in render_mission_plot([("busy", result), ("again", result)], "svg")[:400]
