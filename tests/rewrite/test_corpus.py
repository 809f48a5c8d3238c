"""Real missions from the corpus, rewritten around obstacles placed on their own legs."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.workloads import obstacles_on_legs
from quicknav_mav.errors import ProjectionError
from quicknav_mav.formats import (
    dump_plan,
    dump_waypoints,
    fence_obstacles,
    parse_plan,
    parse_waypoints,
    read_fence,
    read_flight_plan,
)
from quicknav_mav.mission.legs import LegKind
from quicknav_mav.mission.model import FlightPlan
from quicknav_mav.mission.obstacles import CircleShape, ObstacleSet, ObstacleSpec, PointShape, PolygonShape
from quicknav_mav.rewrite import LegStatus, rewrite_mission
from tests.rewrite.checks import check_rewrite

CORPUS = Path("/work/shared/corpus")
# Valid corpus missions within one local frame (PROVENANCE.md lists what each file exercises).
MISSIONS = [
    "waypoints/ardupilot__ArduCopter_Tests-AVCMission-copter_AVC2013_mission.txt",
    "waypoints/ardupilot__ArduCopter_Tests-AuxFunctionsInMission-aux_functions.txt",
    "waypoints/ardupilot__ArduCopter_Tests-CopterMission-copter_mission_CHIAI.txt",
    "waypoints/ardupilot__ArduCopter_Tests-DO_CHANGE_SPEED-mission.txt",
    "waypoints/ardupilot__ArduCopter_Tests-LoiterTurns-copter_loiterturns_mission.txt",
    "waypoints/ardupilot__ArduCopter_Tests-SplineTerrain-wp.txt",
    "waypoints/ardupilot__ArduCopter_Tests-WPArcs-ArcWPMissionTest.txt",
    "waypoints/ardupilot__ArduPlane-Missions-CMAC-VTOL-ccw.txt",
    "waypoints/ardupilot__ArduPlane_Tests-LargeMissions-Kingaroy-vlarge.txt",
    "waypoints/ardupilot__ArduPlane_Tests-Mission-Dalby-OBC2016.txt",
    "waypoints/ardupilot__ArduPlane_Tests-MissionItemTypes-items.txt",
    "waypoints/ardupilot__ArduPlane_Tests-MissionOpaqueID-jumpcount.txt",
    "waypoints/ardupilot__ArduPlane_Tests-TerrainAvoidApplet-TopOfTheWorld.txt",
    "waypoints/ardupilot__ArduPlane_Tests-VTOLMissionItemTypes-vtol-land-approach.txt",
    "waypoints/ardupilot__ArduRover_Tests-CameraMission-rover-camera-mission.txt",
    "waypoints/ardupilot__ArduRover_Tests-PolyFenceObjectAvoidanceBendyRulerEasier-rover-path-bendyruler-mission-easier.txt",
    "waypoints/dronekit-python__examples-mission_import_export-mpmission.txt",
    "waypoints/mavproxy__fieldcheck-cmac-foamy-mission-ccw.txt",
    "waypoints/mavsdk__test_plans-mission_planner_sample.txt",
    "waypoints/uavf__tools-offlineMissions-TestArcMission.waypoints",
    "plan/mavsdk-python__examples-example-mission.plan",
    "plan/mavsdk__test_plans-qgroundcontrol_sample.plan",
    "plan/mavsdk__test_plans-qgroundcontrol_sample_with_survey.plan",
    "plan/px4__test-mavsdk_tests-mission_plans-triangle_gripper_package_delivery.plan",
    "plan/px4__test-mavsdk_tests-vtol_mission.plan",
    "plan/px4__test-mavsdk_tests-vtol_mission_with_land_start.plan",
    "plan/qgc__src-MissionManager-UnitTest-SectionTest.plan",
    "plan/qgc__test-SITL-MAVLink-resources-simple_square.plan",
    "plan/qgc__test-plans-ArduPilotSITL-ArduPlane.plan",
    "plan/qgc__test-plans-TerrainTest-ArduCopter.plan",
    "fence/mavros__test-mavros_py-testdata-simple.plan",
    "fence/px4__test-mavsdk_tests-multicopter_mission_geofence_avoid.plan",
]


def reread(plan: FlightPlan, suffix: str) -> FlightPlan:
    if suffix == ".plan":
        return parse_plan(dump_plan(plan))
    return FlightPlan(mission=parse_waypoints(dump_waypoints(plan.mission)))


@pytest.mark.parametrize("name", MISSIONS, ids=lambda n: n.split("/")[-1][:48])
@pytest.mark.parametrize("planner", ["quicknav", "shortest"])
def test_corpus_mission_rewritten_around_obstacles_on_its_legs(name: str, planner: str) -> None:
    plan = read_flight_plan(CORPUS / name)
    obstacles = obstacles_on_legs(plan.mission)
    result = rewrite_mission(plan, obstacles, planner=planner, clearance_m=0.5)
    check_rewrite(result, obstacles)
    assert result.plan is not None and result.plan.fence == plan.fence and result.plan.rally == plan.rally
    # Rewriting again changes nothing, in memory and after a file round trip.
    again = rewrite_mission(result.plan, obstacles, planner=planner, clearance_m=0.5)
    assert again.mission == result.mission and again.inserted_count == 0
    suffix = Path(name).suffix if Path(name).suffix == ".plan" else ".waypoints"
    saved = reread(result.plan, suffix)
    assert saved.mission.items == result.mission.items
    assert rewrite_mission(saved, obstacles, planner=planner, clearance_m=0.5).inserted_count == 0


def test_the_corpus_sweep_exercises_detours_low_obstacles_and_blocked_legs() -> None:
    """Guards the parametrized test above against passing by testing nothing."""
    rewritten = blocked = passed_over = 0
    for name in MISSIONS:
        plan = read_flight_plan(CORPUS / name)
        obstacles = obstacles_on_legs(plan.mission)
        result = rewrite_mission(plan, obstacles, clearance_m=0.5)
        rewritten += sum(leg.status is LegStatus.REWRITTEN for leg in result.legs)
        blocked += sum(leg.status is LegStatus.BLOCKED for leg in result.legs)
        low = {spec.id for spec in obstacles.obstacles if spec.height_m is not None}
        detected = {oid for leg in result.legs for oid in leg.detected}
        passed_over += len(low - detected)
    assert rewritten > 150 and blocked >= 3 and passed_over > 10


def test_polyfence_rover_mission_against_its_own_fence() -> None:
    mission_file = (
        CORPUS
        / "waypoints/ardupilot__ArduRover_Tests-PolyFenceObjectAvoidance-rover-path-planning-mission.txt"
    )
    fence_file = (
        CORPUS / "fence/ardupilot__ArduRover_Tests-PolyFenceObjectAvoidance-rover-path-planning-fence.txt"
    )
    plan = read_flight_plan(mission_file)
    obstacles = fence_obstacles(read_fence(fence_file), source=fence_file.name)
    assert [spec.id for spec in obstacles.obstacles] == ["fence-poly-1", "fence-circle-2"]
    for clearance in (0.0, 2.0):
        result = rewrite_mission(plan, obstacles, clearance_m=clearance)
        check_rewrite(result, obstacles)
        assert (
            rewrite_mission(result.plan or result.mission, obstacles, clearance_m=clearance).inserted_count
            == 0
        )
    # The fence's exclusion zones sit east of the direct leg; moved onto it, they are avoided.
    shifted = ObstacleSet(
        obstacles=tuple(
            ObstacleSpec(
                id=spec.id,
                shape=_shift_west(spec.shape, 0.00095),
                source=spec.source,
            )
            for spec in obstacles.obstacles
        )
    )
    result = rewrite_mission(plan, shifted, clearance_m=1.0)
    check_rewrite(result, shifted)
    assert result.legs[0].status is LegStatus.REWRITTEN
    assert result.legs[1].kind is LegKind.RETURN and result.legs[1].status is LegStatus.BLOCKED
    assert any(w.code == "rtl-crosses" for w in result.warnings)
    assert rewrite_mission(result.plan or result.mission, shifted, clearance_m=1.0).inserted_count == 0


def _shift_west(shape: PolygonShape | CircleShape | object, degrees: float):  # type: ignore[no-untyped-def]
    if isinstance(shape, PolygonShape):
        return PolygonShape(tuple((lat, lon - degrees) for lat, lon in shape.vertices))
    assert isinstance(shape, CircleShape)
    return CircleShape(shape.lat_deg, shape.lon_deg - degrees, shape.radius_m)


@pytest.mark.parametrize(
    "name",
    [
        "waypoints/ardupilot__ArduCopter_Tests-copter_terrain_mission.txt",
        "waypoints/ardupilot__ArduSub_Tests-DiveMission-sub_mission.txt",
    ],
)
def test_a_mission_spanning_continents_converts_but_is_not_rewritten_silently(name: str) -> None:
    plan = read_flight_plan(CORPUS / name)
    # Without obstacles there is nothing to project: the mission comes back as it was.
    plain = rewrite_mission(plan, ObstacleSet())
    assert plain.mission == plan.mission and plain.frame is None
    # With an obstacle the 7,000+ km leg cannot be represented in one local frame.
    home = plan.mission.home_position
    assert home is not None
    near_home = ObstacleSet(
        obstacles=(ObstacleSpec(id="mast", shape=PointShape(home.lat_deg + 0.001, home.lon_deg)),)
    )
    with pytest.raises(
        ProjectionError, match=r"km from home; one local frame is faithful only within 100 km"
    ):
        rewrite_mission(plan, near_home)
