"""The mission plot: every mark drawn is explained in the legend; the title has the totals;
latitude/longitude, a scale bar and a north arrow; labels that never overlap; an inset per
detour on a long mission; the altitude profile; the file mode of every other output."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.colors import to_rgba

from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.mission.obstacles import LocalPointShape, ObstacleSet, ObstacleSpec, PointShape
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


def _map(figure: Any, gid: str = "map") -> Any:
    return next(ax for ax in figure.axes if ax.get_gid() == gid)


def _style(artist: Any) -> tuple[Any, ...]:
    if hasattr(artist, "get_linestyle") and hasattr(artist, "get_marker"):
        return ("line", to_rgba(artist.get_color()), artist.get_marker() or "None")
    return ("patch", to_rgba(artist.get_edgecolor()))


def test_every_line_and_shape_drawn_is_in_the_legend():
    result = busy_result()
    codes = {w.code for w in result.warnings}
    assert {"jump-not-rewritten", "leg-leaves-fence"} <= codes  # the scene has what we look for
    ax = _map(mission_figure([("busy", result)]))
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
    ax = _map(mission_figure([("busy", result)]))
    title = ax.get_title()
    assert "busy" in title and f"{result.inserted_count} avoidance points" in title
    assert "2 of 5 legs rewritten" in title and "m ->" in title
    assert render_mission_plot([("busy", result)], "png")[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in render_mission_plot([("busy", result), ("again", result)], "svg")[:400]


def _long_result() -> RewriteResult:
    """A 10 km square-ish route with one mast on its second leg: the detour is tiny on the map."""
    frame = LocalFrame(*HOME)
    items = tuple(wp_at(x, y) for x, y in ((0, 2000), (0, 4000), (2000, 4000), (2000, 0)))
    lat, lon = frame.to_geodetic(0, 3000)
    mast = ObstacleSpec(id="mast", shape=PointShape(lat, lon), half_size_m=8.0)
    return rewrite_mission(Mission(home=home_item(*HOME, 584.0), items=items), ObstacleSet(obstacles=(mast,)))


def test_the_map_has_latitude_longitude_a_scale_bar_and_a_north_arrow():
    ax = _map(mission_figure([("busy", busy_result())]))
    gids = {artist.get_gid() for artist in ax.artists}
    assert {"scale-bar", "north-arrow"} <= gids
    latlon = [child for child in ax.child_axes if child.get_gid() == "latlon"]
    assert len(latlon) == 2
    top = next(c for c in latlon if "longitude" in c.get_xlabel())
    # The top axis reads the frame's longitude: x = 0 is home's.
    x_to_lon = top._functions[0]  # what matplotlib draws the top ticks with
    assert abs(float(x_to_lon(0.0)) - HOME[1]) < 1e-9 and float(x_to_lon(100.0)) > HOME[1]


def test_labels_never_overlap_and_each_avoidance_point_is_labelled():
    figure = mission_figure([("busy", busy_result()), ("long", _long_result())])
    renderer = figure.canvas.get_renderer()
    for ax in figure.axes:
        labels = [t for t in ax.texts if t.get_gid() == "label"]
        boxes = [t.get_window_extent(renderer) for t in labels]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                width = min(a.x1, b.x1) - max(a.x0, b.x0)
                height = min(a.y1, b.y1) - max(a.y0, b.y0)
                assert width <= 0.5 or height <= 0.5, (labels[boxes.index(a)].get_text(), a, b)
    texts = {t.get_text() for t in _map(figure).texts if t.get_gid() == "label"}
    result = busy_result()
    assert {str(p.seq) for leg in result.legs for p in leg.inserted} <= texts


def test_a_long_mission_gets_an_inset_per_detour_and_a_short_one_none():
    long = mission_figure([("long", _long_result())])
    insets = [ax for ax in long.axes if ax.get_gid() == "inset"]
    assert len(insets) == 1 and "detour on leg" in insets[0].get_title()
    (xmin, xmax), (ymin, ymax) = insets[0].get_xlim(), insets[0].get_ylim()
    assert xmax - xmin < 200 and ymin < 3000 < ymax  # zoomed on the mast at y = 3000 m
    assert not [ax for ax in mission_figure([("busy", busy_result())]).axes if ax.get_gid() == "inset"]


def test_the_altitude_profile_shows_each_position_flown_to():
    result = _long_result()
    profile = _map(mission_figure([("long", result)]), "altitude-profile")
    route = [line for line in profile.lines if to_rgba(line.get_color()) == to_rgba("#1b9e77")]
    xs = [x for line in route for x in line.get_xdata()]
    ys = [y for line in route for y in line.get_ydata()]
    assert max(xs) > 9000 and set(ys) == {10.0}  # 10 km flown at 10 m above home
    squares = [line for line in profile.lines if line.get_marker() == "s"]
    pink = [line for line in squares if to_rgba(line.get_color()) == to_rgba("#e7298a")]
    assert len(pink) == 1 and len(pink[0].get_xdata()) == result.inserted_count


def test_plots_get_the_file_mode_of_every_other_output(tmp_path):
    from quicknav_mav.cli import main
    from quicknav_mav.geo.planner import plan_route
    from quicknav_mav.geo.shapes import Point2
    from quicknav_mav.plot import RoutePanel, write_route_plot

    root = Path(__file__).resolve().parents[2]
    outputs = {name: tmp_path / name for name in ("o.plan", "r.json", "p.png", "m.html", "g.geojson")}
    args = [
        "convert",
        str(root / "missions" / "figure4.plan"),
        "--obstacles",
        str(root / "missions" / "figure4-obstacles.yaml"),
    ]
    args += [
        "-o",
        str(outputs["o.plan"]),
        "--report",
        str(outputs["r.json"]),
        "--plot",
        str(outputs["p.png"]),
    ]
    args += ["--html", str(outputs["m.html"]), "--geojson", str(outputs["g.geojson"])]
    assert main(args) == 0
    modes = {name: path.stat().st_mode & 0o777 for name, path in outputs.items()}
    assert set(modes.values()) == {0o644}, modes
    route = tmp_path / "route.png"
    write_route_plot(
        route, [RoutePanel(title="t", route=plan_route([Point2(0, 0), Point2(9, 9)], []), obstacles=())]
    )
    assert route.stat().st_mode & 0o777 == 0o644
