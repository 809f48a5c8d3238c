"""Fence and rally files, and fence exclusion zones as obstacles."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import FenceFormatError
from quicknav_mav.formats.fence import (
    fence_obstacles,
    parse_fence_text,
    parse_legacy_fence,
    parse_rally_lines,
)
from quicknav_mav.formats.plan import parse_plan
from quicknav_mav.mission.model import Mission, MissionItem, MissionType
from quicknav_mav.mission.obstacles import CircleShape, PolygonShape
from tests.formats.corpus import CORPUS

LEGACY = "-35.363720\t149.163651\n-35.1\t149.1\n-35.1\t149.2\n-35.2\t149.2\n-35.1\t149.1\n"


def test_legacy_list_return_point_and_closing_vertex() -> None:
    fence = parse_legacy_fence(LEGACY)
    assert [i.command for i in fence.items] == [5000, 5001, 5001, 5001]
    assert fence.items[0].x == -35.36372 and fence.items[1].param1 == 3.0
    assert all(i.frame == 0 and i.autocontinue == 0 for i in fence.items)


def test_legacy_list_without_closing_vertex_keeps_all() -> None:
    fence = parse_legacy_fence("# comment\n1 1\n2 2\n2 3\n3 3\n")
    assert len(fence.items) == 4 and fence.items[1].param1 == 3.0


def test_legacy_list_errors() -> None:
    with pytest.raises(FenceFormatError) as caught:
        parse_legacy_fence("1 1\n2 2 2\n", path="f.txt")
    assert (caught.value.line, caught.value.field) == (2, "columns")
    with pytest.raises(FenceFormatError, match="latitude is '95'"):
        parse_legacy_fence("95 1\n2 2\n2 3\n3 3\n")
    with pytest.raises(FenceFormatError, match="at least 3 polygon vertices"):
        parse_legacy_fence("1 1\n2 2\n2 3\n")


def test_rally_lines() -> None:
    rally = parse_rally_lines("RALLY -35.363160\t149.164101\t60.000000\t40.000000\t0.000000\t0\n")
    item = rally.items[0]
    assert (item.command, item.frame, item.x, item.z) == (5100, 3, -35.36316, 60.0)
    assert item.extras.to_dict() == {"break_alt": 40.0, "land_dir": 0.0, "flags": 0}
    with pytest.raises(FenceFormatError) as caught:
        parse_rally_lines("RALLY 1 2 3\n", path="r.txt")
    assert (caught.value.line, caught.value.field) == (1, "columns")


def test_wpl_fence_with_5005_home_circle() -> None:
    fence = parse_fence_text(
        (
            CORPUS / "fence/ardupilot__ArduCopter_Tests-HomeCircleInclusionFence-single_home_circle.txt"
        ).read_text()
    )
    assert fence.mission_type == MissionType.FENCE and [i.command for i in fence.items] == [5005]
    assert fence_obstacles(fence).obstacles == ()  # an inclusion zone is not an obstacle


def test_wpl_file_mixing_mission_and_fence_items_is_refused() -> None:
    text = "QGC WPL 110\n0\t0\t0\t5001\t3\t0\t0\t0\t1\t1\t0\t1\n1\t0\t3\t16\t0\t0\t0\t0\t1\t1\t10\t1\n"
    with pytest.raises(FenceFormatError) as caught:
        parse_fence_text(text, path="f.waypoints")
    assert (caught.value.item, caught.value.field) == (2, "command")


def test_unknown_fence_text() -> None:
    with pytest.raises(FenceFormatError, match="not a fence or rally file"):
        parse_fence_text("hello world again\n")


def test_exclusion_zones_become_obstacles_with_ids() -> None:
    fence = parse_fence_text(
        (
            CORPUS / "fence/ardupilot__ArduRover_Tests-PolyFenceObjectAvoidance-rover-path-planning-fence.txt"
        ).read_text()
    )
    obstacles = fence_obstacles(fence, source="rover-fence.txt", safe_margin_m=2.0)
    assert [o.id for o in obstacles.obstacles] == ["fence-poly-1", "fence-circle-2"]
    poly, circle = obstacles.obstacles
    assert isinstance(poly.shape, PolygonShape) and len(poly.shape.vertices) == 4
    assert poly.shape.vertices[0] == (40.071922, -105.228676)
    assert isinstance(circle.shape, CircleShape) and circle.shape.radius_m == 20.0
    assert poly.source == "rover-fence.txt" and poly.height_m is None
    assert obstacles.safe_margin_m == 2.0


def test_plan_geofence_exclusions_go_through_the_same_function() -> None:
    plan = parse_plan(
        (CORPUS / "fence/px4__test-mavsdk_tests-multicopter_mission_geofence_avoid.plan").read_text()
    )
    obstacles = fence_obstacles(plan.fence)
    assert [o.id for o in obstacles.obstacles] == ["fence-poly-1", "fence-circle-2"]
    circle = obstacles.obstacles[1].shape
    assert isinstance(circle, CircleShape) and circle.radius_m == 111.05361447891983


def test_two_adjacent_exclusion_polygons_are_split_by_their_counts() -> None:
    def vertex(count: int, lat: float) -> MissionItem:
        return MissionItem(
            command=5002, frame=0, param1=float(count), x=lat, y=1.0, mission_type=MissionType.FENCE
        )

    items = tuple(vertex(3, v) for v in (1.0, 2.0, 3.0)) + tuple(vertex(4, v) for v in (4.0, 5.0, 6.0, 7.0))
    obstacles = fence_obstacles(Mission(items=items, mission_type=MissionType.FENCE))
    assert [len(o.shape.vertices) for o in obstacles.obstacles] == [3, 4]  # type: ignore[union-attr]


def test_bad_vertex_count_names_the_item() -> None:
    items = tuple(
        MissionItem(command=5002, frame=0, param1=5.0, x=v, y=1.0, mission_type=MissionType.FENCE)
        for v in (1.0, 2.0, 3.0)
    )
    with pytest.raises(FenceFormatError) as caught:
        fence_obstacles(Mission(items=items, mission_type=MissionType.FENCE), source="f.txt")
    assert (caught.value.item, caught.value.field) == (1, "param1")
