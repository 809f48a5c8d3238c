"""An obstacle far from one mission (a region's obstacle file) is dropped with a note, not an
abort; whatever could touch a leg stays, and what the frame cannot hold is still refused."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

from quicknav_mav.cli import main
from quicknav_mav.errors import ProjectionError, WaypointInObstacleError
from quicknav_mav.geo.frame import geodesic_distance_m
from quicknav_mav.mission.obstacles import CircleShape, ObstacleSet, ObstacleSpec, PointShape, PolygonShape
from quicknav_mav.rewrite import LegStatus, rewrite_mission
from quicknav_mav.rewriting.far_obstacles import FAR_PAD_M
from tests.rewrite.test_rewrite import FRAME, HOME, TAKEOFF, at, mast, mission

GEOD = Geod(ellps="WGS84")
ROOT = Path(__file__).resolve().parents[2]


def away(distance_m: float, bearing_deg: float, origin: tuple[float, float] = HOME) -> tuple[float, float]:
    lon, lat, _ = GEOD.fwd(origin[1], origin[0], bearing_deg, distance_m)
    return float(lat), float(lon)


def test_a_far_obstacle_is_dropped_with_a_note_and_the_near_one_still_avoided() -> None:
    far = ObstacleSpec(id="sydney", shape=PointShape(*away(250_000, 40)))
    m = mission(TAKEOFF, at(0, 200), at(100, 200))
    result = rewrite_mission(m, ObstacleSet(obstacles=(mast("mast-1", 0, 100), far)))
    assert result.legs[0].status is LegStatus.REWRITTEN and result.legs[0].detected == ("mast-1",)
    notes = [w for w in result.warnings if w.code == "obstacle-far"]
    assert [n.obstacle_ids for n in notes] == [("sydney",)]
    assert "'sydney'" in notes[0].message and "100 km" in notes[0].message
    assert [z.id for z in result.zones] == ["mast-1"]


def test_only_far_obstacles_leave_the_mission_unchanged_with_the_note() -> None:
    far = ObstacleSpec(id="far", shape=CircleShape(*away(400_000, 200), radius_m=5000.0))
    m = mission(TAKEOFF, at(0, 200), at(100, 200))
    result = rewrite_mission(m, ObstacleSet(obstacles=(far,)))
    assert result.mission == m
    assert [w.code for w in result.warnings] == ["obstacle-far"]


def test_an_airspace_around_the_whole_mission_is_never_dropped() -> None:
    # A polygon whose vertices all lie 150 km out: it holds the mission, so it is refused as
    # before (the frame cannot represent it), never left out as "far".
    ring = tuple(away(150_000, bearing) for bearing in (0, 90, 180, 270))
    big = ObstacleSpec(id="tma", shape=PolygonShape(ring))
    with pytest.raises(ProjectionError, match="'tma'"):
        rewrite_mission(mission(TAKEOFF, at(0, 200), at(100, 200)), ObstacleSet(obstacles=(big,)))


def test_a_long_obstacle_reaching_the_mission_is_still_refused() -> None:
    # One vertex by the route, one 300 km away: part of it is near, so it is not dropped.
    line = ObstacleSpec(id="ridge", shape=PolygonShape((away(50, 0), away(300_000, 0), away(300_000, 5))))
    with pytest.raises(ProjectionError, match="'ridge'"):
        rewrite_mission(mission(TAKEOFF, at(0, 200), at(100, 200)), ObstacleSet(obstacles=(line,)))


def test_an_obstacle_just_beyond_the_reach_and_pad_is_dropped_and_one_just_inside_is_not() -> None:
    # A waypoint 60 km north; a 100 km circle (10 m margin) centred north, beyond the frame.
    m = mission(TAKEOFF, at(0, 60_000))
    for gap_m, dropped in ((FAR_PAD_M * 1.2 + 11_000, True), (FAR_PAD_M * 0.5, False)):
        # The 5 % pad of a 200 km box is 10 km: the first gap clears it, the second does not.
        centre = away(60_000 + 100_000 + 10.0 + gap_m, 0)
        spec = ObstacleSpec(id="c", shape=CircleShape(*centre, radius_m=100_000.0), half_size_m=10.0)
        if dropped:
            result = rewrite_mission(m, ObstacleSet(obstacles=(spec,)))
            assert [w.code for w in result.warnings] == ["obstacle-far"]
        else:
            with pytest.raises(ProjectionError, match="'c'"):
                rewrite_mission(m, ObstacleSet(obstacles=(spec,)))


@settings(max_examples=80, deadline=None)
@given(
    st.one_of(st.floats(90_000, 300_000), st.floats(300_000, 3_000_000)),
    st.floats(0, 360),
    st.floats(1, 150_000),
    st.lists(st.tuples(st.floats(-60_000, 60_000), st.floats(-60_000, 60_000)), min_size=1, max_size=4),
)
def test_a_dropped_obstacle_is_farther_from_every_leg_than_its_margin(
    distance_m: float, bearing: float, radius_m: float, ends: list[tuple[float, float]]
) -> None:
    centre = away(distance_m, bearing)
    spec = ObstacleSpec(id="o", shape=CircleShape(*centre, radius_m=radius_m), half_size_m=10.0)
    m = mission(TAKEOFF, *(at(x, y) for x, y in ends))
    try:
        result = rewrite_mission(m, ObstacleSet(obstacles=(spec,)))
    except (ProjectionError, WaypointInObstacleError):
        return  # refused (never dropped): nothing to prove
    if not any(w.code == "obstacle-far" for w in result.warnings):
        return
    # Dropped: every point of every leg (home, then each waypoint; sampled along it) is beyond
    # the zone by more than the pad.
    route = [(0.0, 0.0), *ends]
    for (ax, ay), (bx, by) in zip(route, route[1:], strict=False):
        for k in range(11):
            lat, lon = FRAME.to_geodetic(ax + (bx - ax) * k / 10, ay + (by - ay) * k / 10)
            gap = geodesic_distance_m(lat, lon, *centre) - radius_m - 10.0
            assert gap > FAR_PAD_M


def test_convert_goes_on_past_a_far_obstacle_and_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lat, lon = away(250_000, 40, origin=(-35.3630447, 149.1661103))
    obstacles = tmp_path / "region.yaml"
    original = (ROOT / "missions" / "figure4-obstacles.yaml").read_text()
    obstacles.write_text(original + f"  - id: far-mast\n    lat: {lat}\n    lon: {lon}\n")
    out = tmp_path / "out.plan"
    args = ["convert", str(ROOT / "missions" / "figure4.plan"), "--obstacles", str(obstacles), "-o", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "warning [obstacle-far]" in text and "'far-mast'" in text
    assert out.exists() and math.isfinite(out.stat().st_size)
