"""The rewriter's rules, one behaviour per test, on small missions near ArduPilot's SITL home."""

from __future__ import annotations

import math
import struct

import pytest

from quicknav_mav.errors import ConfigError, InvalidMissionError, ProjectionError, WaypointInObstacleError
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import ComplexBlock, FlightPlan, Mission, MissionItem, PlanSettings
from quicknav_mav.mission.obstacles import LocalBoxShape, ObstacleSet, ObstacleSpec, PointShape, PolygonShape
from quicknav_mav.rewrite import LegStatus, rewrite_mission
from tests.rewrite.checks import check_rewrite
from tests.rewrite.rows import do, home_item, wp

HOME = (-35.363261, 149.165230)
FRAME = LocalFrame(*HOME)


def at(x: float, y: float, alt: float = 20.0, **kw: object) -> MissionItem:
    """A NAV_WAYPOINT (or ``command=``) at local (x east, y north) metres from home."""
    lat, lon = FRAME.to_geodetic(x, y)
    return wp(lat, lon, alt, **kw)  # type: ignore[arg-type]


def mast(name: str, x: float, y: float, half: float = 5.0, height: float | None = None) -> ObstacleSpec:
    lat, lon = FRAME.to_geodetic(x, y)
    return ObstacleSpec(id=name, shape=PointShape(lat, lon), half_size_m=half, height_m=height)


def mission(*items: MissionItem) -> Mission:
    return Mission(home=home_item(*HOME, 584.0), items=items)


def obstacles(*specs: ObstacleSpec) -> ObstacleSet:
    return ObstacleSet(obstacles=specs)


def codes(result) -> list[str]:  # type: ignore[no-untyped-def]
    return [w.code for w in result.warnings]


TAKEOFF = MissionItem(command=22, frame=3, x=0.0, y=0.0, z=20.0)


def test_a_blocked_leg_gets_corner_waypoints_before_its_destination():
    m = mission(TAKEOFF, at(0, 200), do(178, 1, 8), at(100, 200), do(177, 2, 1))
    result = rewrite_mission(m, obstacles(mast("mast-1", 0, 100)))
    check_rewrite(result, obstacles(mast("mast-1", 0, 100)))
    leg = result.legs[0]
    assert (leg.from_seq, leg.to_seq, leg.status) == (1, 2, LegStatus.REWRITTEN)
    assert leg.detected == ("mast-1",)
    assert [p.seq for p in leg.inserted] == [2, 3]
    assert [p.obstacle_ids for p in leg.inserted] == [("mast-1",), ("mast-1",)]
    assert {round(abs(p.x_m), 2) for p in leg.inserted} == {5.05}  # corner + 5 cm rounding margin
    assert [(i.command, i.frame, i.z, i.param4) for i in result.mission.items[1:3]] == [
        (16, 3, 10.0, None)
    ] * 2
    assert leg.length_m > leg.straight_length_m == pytest.approx(200.0, abs=0.01)
    # Renumbered: the DO_JUMP still targets the old item 2, now at seq 4.
    assert result.mission.item_at(7).param1 == 4.0
    assert (leg.new_from_seq, leg.new_to_seq) == (1, 4)
    # The DO_CHANGE_SPEED runs when the next leg begins: 8 m/s there, the default before.
    assert result.legs[0].speed_m_s == 5.0 and result.legs[1].speed_m_s == 8.0


def test_untouched_items_keep_their_coordinates_bit_for_bit():
    odd = at(0, 200).with_changes(x=-35.361459123456789, y=149.16523000000001)
    m = mission(TAKEOFF, odd, at(30, 250))
    result = rewrite_mission(m, obstacles(mast("m", 0, 100)))
    kept = [item for item in result.mission.items if item.param4 is not None]
    bits = lambda v: struct.pack("<d", v)  # noqa: E731
    assert [(bits(i.x), bits(i.y), bits(i.z)) for i in kept] == [
        (bits(i.x), bits(i.y), bits(i.z)) for i in m.items
    ]


def test_rewriting_a_rewritten_mission_inserts_nothing():
    obs = obstacles(mast("a", 0, 60), mast("b", 10, 140, 8.0), mast("c", 60, 200, 3.0))
    m = mission(TAKEOFF, at(0, 200), at(120, 200), at(0, 0), do(20))
    first = rewrite_mission(m, obs)
    assert first.inserted_count >= 4
    second = rewrite_mission(first.mission, obs)
    assert second.inserted_count == 0 and second.mission == first.mission


def test_obstacle_lower_than_the_leg_does_not_block_it():
    obs = obstacles(mast("shed", 0, 100, height=15.0))
    high = rewrite_mission(mission(TAKEOFF, at(0, 200, 30.0)), obs)
    assert high.legs[0].status is LegStatus.CLEAR and high.legs[0].altitude_m == 20.0
    low = rewrite_mission(
        mission(MissionItem(command=22, frame=3, x=0.0, y=0.0, z=12.0), at(0, 200, 12.0)), obs
    )
    assert low.legs[0].status is LegStatus.REWRITTEN and low.legs[0].altitude_m == 12.0


def test_amsl_altitudes_compare_through_home_and_terrain_ones_cannot():
    obs = obstacles(mast("tower", 0, 100, height=30.0))
    amsl = mission(at(0, 0, 584.0 + 40.0, frame=0), at(0, 200, 584.0 + 40.0, frame=0))  # 40 m above home
    assert rewrite_mission(amsl, obs).legs[1].status is LegStatus.CLEAR
    terrain = mission(at(0, 0, 40.0, frame=10), at(0, 200, 40.0, frame=10))
    result = rewrite_mission(terrain, obs)
    assert result.legs[1].status is LegStatus.REWRITTEN and result.legs[1].altitude_m is None
    assert "altitude-unknown" in codes(result)


def test_a_detour_at_the_fixed_altitude_avoids_obstacles_the_leg_flies_over():
    # The leg at 60 m passes over "low" (25 m) but must detour around "tall"; the detour flies
    # at 10 m, where "low" (just beside the tall one's corner) is in the way.
    obs = obstacles(mast("tall", 0, 100, 6.0), mast("low", -8, 100, 1.5, height=25.0))
    m = mission(MissionItem(command=22, frame=3, x=0.0, y=0.0, z=60.0), at(0, 200, 60.0))
    result = rewrite_mission(m, obs, planner="shortest")
    check_rewrite(result, obs)
    leg = result.legs[0]
    assert leg.status is LegStatus.REWRITTEN and leg.detected == ("tall",)
    assert all(p.alt_m == 10.0 for p in leg.inserted)
    assert "altitude-differs" in codes(result)
    following = rewrite_mission(m, obs, planner="shortest", altitude="leg")
    assert all(p.alt_m == 60.0 for p in following.legs[0].inserted)  # the leg's height: "low" is below
    assert "altitude-differs" not in codes(following)


def test_altitude_leg_interpolates_along_the_detour():
    m = mission(MissionItem(command=22, frame=3, x=0.0, y=0.0, z=20.0), at(0, 200, 60.0))
    result = rewrite_mission(m, obstacles(mast("m", 0, 100)), altitude="leg")
    alts = [p.alt_m for p in result.legs[0].inserted]
    assert alts == sorted(alts) and 20.0 < alts[0] < alts[-1] < 60.0
    assert alts[0] == pytest.approx(20.0 + 40.0 * 95 / 200, abs=0.2)


def test_a_jump_that_repeats_forever_is_rewritten_before_the_jump():
    m = mission(TAKEOFF, at(0, 0), at(0, 200), at(100, 200), at(100, 0), do(177, 2, -1), at(50, -50))
    obs = obstacles(mast("gate", 50, 0))  # on the back-edge 5 -> 2
    result = rewrite_mission(m, obs, autopilot=3)  # ArduPilot: -1 jumps forever
    check_rewrite(result, obs)
    jump = next(leg for leg in result.legs if leg.kind.value == "jump")
    assert jump.status is LegStatus.REWRITTEN and (jump.from_seq, jump.to_seq, jump.via_seq) == (5, 2, 6)
    assert [p.seq for p in jump.inserted] == [6, 7]
    assert result.mission.item_at(8).command == 177 and result.mission.item_at(8).param1 == 2.0
    assert result.mission.item_at(8).param2 == -1.0
    assert "jump-detour" in codes(result)
    assert rewrite_mission(result.mission, obs, autopilot=3).inserted_count == 0
    # A .plan for ArduPilot says so itself (firmwareType 3).
    plan = FlightPlan(mission=m, settings=PlanSettings(firmware_type=3))
    assert rewrite_mission(plan, obs).mission == result.mission
    # On PX4 (or an unknown autopilot) a -1 repeat count may fall through (the count is a
    # uint16 there), so a detour before the jump could be flown on the way to item 7: the
    # leg is checked and reported, not rewritten.
    for other in (None, 12):
        unknown = rewrite_mission(m, obs, autopilot=other)
        leg = next(leg for leg in unknown.legs if leg.kind.value == "jump")
        assert leg.status is LegStatus.BLOCKED and unknown.inserted_count == 0
        warning = next(w for w in unknown.warnings if w.code == "jump-not-rewritten")
        assert "repeats forever only on ArduPilot" in warning.message
        assert any(leg.label == "5 -> 7" for leg in unknown.legs)  # the fall-through is checked


def test_a_finite_jump_that_crosses_is_left_alone_and_named():
    m = mission(TAKEOFF, at(0, 0), at(0, 200), at(100, 200), at(100, 0), do(177, 2, 3), at(50, -50))
    obs = obstacles(mast("gate", 50, 0))
    result = rewrite_mission(m, obs)
    jump = next(leg for leg in result.legs if leg.kind.value == "jump")
    assert jump.status is LegStatus.BLOCKED and jump.inserted == ()
    warning = next(w for w in result.warnings if w.code == "jump-not-rewritten")
    assert warning.seq == 6 and warning.obstacle_ids == ("gate",) and "repeats 3 time(s)" in warning.message
    assert result.mission == m


def test_an_rtl_leg_that_crosses_is_reported_not_rewritten():
    m = mission(TAKEOFF, at(0, 200), do(20))
    result = rewrite_mission(m, obstacles(mast("m", 0, 100)))
    rtl = result.legs[-1]
    assert rtl.kind.value == "rtl" and rtl.status is LegStatus.BLOCKED
    assert any(w.code == "rtl-crosses" and w.seq == 3 for w in result.warnings)
    assert result.legs[0].status is LegStatus.REWRITTEN


def test_survey_blocks_are_never_edited_and_their_crossings_are_named():
    block = ComplexBlock("survey", '{"type": "ComplexItem"}')
    survey = (
        at(0, 100).with_changes(block=0),
        at(0, 300).with_changes(block=0),
        at(20, 300).with_changes(block=0),
    )
    m = Mission(home=home_item(*HOME, 584.0), items=(TAKEOFF, *survey, at(20, 0)), blocks=(block,))
    obs = obstacles(mast("in-survey", 0, 200), mast("entry", 0, 50, 4.0), mast("exit", 20, 150))
    result = rewrite_mission(m, obs)
    check_rewrite(result, obs)
    statuses = [(leg.from_seq, leg.to_seq, leg.status.value) for leg in result.legs]
    assert statuses == [(1, 2, "rewritten"), (2, 3, "blocked"), (3, 4, "clear"), (4, 5, "rewritten")]
    assert [item.block for item in result.mission.items] == [None, None, None, 0, 0, 0, None, None, None]
    assert any(w.code == "block-crosses" and "survey" in w.message for w in result.warnings)


def test_meaning_changes_are_warned_and_name_the_item():
    m = mission(
        TAKEOFF,
        do(206, 25),  # 2 DO_SET_CAM_TRIGG_DIST 25 m
        do(114, 30),  # 3 CONDITION_DISTANCE 30 m
        do(201, 1, 0),  # 4 DO_SET_ROI WPNEXT
        at(0, 200, command=82),  # 5 SPLINE_WAYPOINT
    )
    result = rewrite_mission(m, obstacles(mast("m", 0, 100)))
    found = {w.code: w.seq for w in result.warnings}
    assert found["condition-distance"] == 3 and found["roi-next"] == 4
    assert found["camera-distance"] == 5 and found["spline-leg"] == 5


def test_acceptance_radius_larger_than_the_clearance_is_warned():
    m = mission(TAKEOFF, at(0, 200, param2=6.0))
    result = rewrite_mission(m, obstacles(mast("m", 0, 100)), clearance_m=2.0)
    warning = next(w for w in result.warnings if w.code == "acceptance-radius")
    assert warning.seq == 2 and "6 m" in warning.message
    assert "clearance-small" not in codes(result)
    assert "clearance-small" in codes(rewrite_mission(m, obstacles(mast("m", 0, 100))))


def test_clearance_grows_every_zone():
    m = mission(TAKEOFF, at(0, 200))
    obs = obstacles(mast("near", 6.5, 100))  # its zone ends 1.5 m east of the leg
    assert rewrite_mission(m, obs).legs[0].status is LegStatus.CLEAR
    grown = rewrite_mission(m, obs, clearance_m=2.0)
    assert grown.legs[0].status is LegStatus.REWRITTEN and grown.settings.clearance_m == 2.0
    assert min(abs(p.x_m - 6.5) for p in grown.legs[0].inserted) == pytest.approx(7.05, abs=1e-6)


def test_a_waypoint_inside_an_obstacle_is_one_clear_error():
    m = mission(TAKEOFF, at(0, 200), at(3, 300))
    with pytest.raises(WaypointInObstacleError) as info:
        rewrite_mission(m, obstacles(mast("tree", 0, 300), mast("post", 4, 300.5, 1.5)))
    assert info.value.item == 3 and info.value.obstacle_ids == ("tree", "post")
    assert "item 3 (NAV_WAYPOINT)" in str(info.value) and "tree, post" in str(info.value)
    # Above the obstacle's top it is not inside; the leg is then only warned about.
    result = rewrite_mission(
        mission(TAKEOFF, at(0, 200, 30.0), at(0, 300, 30.0)), obstacles(mast("low", 0, 300, height=20.0))
    )
    assert "climbs-over" not in codes(result) and result.legs[1].status is LegStatus.CLEAR


def test_home_inside_an_obstacle_is_named():
    with pytest.raises(WaypointInObstacleError, match="^item 0: home lies inside .* hangar"):
        rewrite_mission(mission(at(0, 200)), obstacles(mast("hangar", 1, 1)))
    with pytest.raises(
        WaypointInObstacleError, match=r"NAV_TAKEOFF at 0, 0, i.e. where the vehicle is\) lies inside"
    ):
        rewrite_mission(mission(TAKEOFF, at(0, 200)), obstacles(mast("hangar", 1, 1)))


def test_local_obstacles_and_fixed_metres():
    box = ObstacleSpec(id="depot", shape=LocalBoxShape(-10, 90, 10, 110), half_size_m=0.0)
    result = rewrite_mission(mission(TAKEOFF, at(0, 200)), ObstacleSet(obstacles=(box,)))
    assert result.zones[0].box.as_tuple() == (-10, 90, 10, 110)
    assert result.legs[0].status is LegStatus.REWRITTEN


def test_far_obstacles_and_far_waypoints_are_refused_by_name():
    # Reaching from the route to 125 km away: the frame cannot hold it, and it is not far enough
    # from the legs to be left out (tests/rewrite/test_far_obstacles.py), so it is refused.
    near = FRAME.to_geodetic(0, 150)
    far = ObstacleSpec(id="far", shape=PolygonShape((near, (-36.5, 149.165230), (-36.5, 149.17))))
    with pytest.raises(ProjectionError, match="obstacle 'far'"):
        rewrite_mission(mission(TAKEOFF, at(0, 200)), ObstacleSet(obstacles=(far,)))
    far_wp = wp(-36.5, 149.165230)
    with pytest.raises(ProjectionError, match=r"item 3 \(NAV_WAYPOINT\)"):
        rewrite_mission(mission(TAKEOFF, at(0, 200), far_wp), obstacles(mast("m", 0, 100)))


def test_bad_missions_and_options_are_one_clear_error():
    with pytest.raises(InvalidMissionError, match="does not exist"):
        rewrite_mission(mission(TAKEOFF, at(0, 200), do(177, 9, 1)), obstacles(mast("m", 0, 100)))
    with pytest.raises(InvalidMissionError, match="latitude 91"):
        rewrite_mission(mission(TAKEOFF, wp(91.0, 149.0)), ObstacleSet())
    with pytest.raises(ConfigError, match="planner"):
        rewrite_mission(mission(TAKEOFF), ObstacleSet(), planner="astar")
    with pytest.raises(ConfigError, match="clearance"):
        rewrite_mission(mission(TAKEOFF), ObstacleSet(), clearance_m=-1.0)
    with pytest.raises(ConfigError, match="altitude"):
        rewrite_mission(mission(TAKEOFF), ObstacleSet(), altitude=math.nan)


def test_loiter_circles_reaching_an_obstacle_are_warned():
    loiter = at(0, 150, command=18, param1=2.0, param3=40.0)
    result = rewrite_mission(mission(TAKEOFF, at(0, 50), loiter), obstacles(mast("m", 30, 150, 4.0)))
    assert any(w.code == "loiter-radius" and w.seq == 3 for w in result.warnings)


def test_a_flight_plan_keeps_its_fence_rally_and_settings_and_uses_its_speed():
    plan = FlightPlan(
        mission=mission(TAKEOFF, at(0, 200)), settings=PlanSettings(hover_speed_m_s=7.5, vehicle_type=2)
    )
    result = rewrite_mission(plan, obstacles(mast("m", 0, 100)))
    assert (
        result.plan is not None
        and result.plan.settings == plan.settings
        and result.plan.mission == result.mission
    )
    assert result.legs[0].speed_m_s == 7.5 and result.settings.speed_source == "the plan's hoverSpeed"


def test_without_obstacles_nothing_is_projected_and_lengths_are_geodesic():
    result = rewrite_mission(mission(TAKEOFF, at(0, 200), do(20)), ObstacleSet())
    assert result.mission == result.original and result.frame is None and result.warnings == ()
    assert result.legs[0].straight_length_m == pytest.approx(200.0, abs=0.01)
