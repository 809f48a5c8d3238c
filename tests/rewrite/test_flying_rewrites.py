"""Checked by flying: rewritten corpus missions and random scenes, flown through each
firmware's test-side kinematic model (tests/flight) with several parameter sets. Every
recorded track keeps the flown clearance the report gives for the legs it flies; the same
flight over the polyline-only rewrite (the old behaviour) comes closer than the clearance."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks.workloads import obstacles_on_legs
from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.formats import read_flight_plan
from quicknav_mav.rewrite import rewrite_mission
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable
from quicknav_mav.rewriting.result import FlightSummary, LegFlight
from tests.rewrite.flying import flown_margins, scenes

CORPUS = Path("/work/shared/corpus")
TOL_M = 1e-3

# (mission, vehicle, two parameter sets)
FLIGHTS = [
    (
        "waypoints/ardupilot__ArduCopter_Tests-CopterMission-copter_mission_CHIAI.txt",
        Vehicle.COPTER,
        ({"WPNAV_RADIUS": 50}, {"WPNAV_RADIUS": 1000, "WPNAV_SPEED": 1500}),
    ),
    (
        "waypoints/dronekit-python__examples-mission_import_export-mpmission.txt",
        Vehicle.COPTER,
        ({"WPNAV_RADIUS": 200}, {"WPNAV_RADIUS": 500, "WPNAV_ACCEL": 100}),
    ),
    (
        "waypoints/ardupilot__ArduRover_Tests-CameraMission-rover-camera-mission.txt",
        Vehicle.ROVER,
        ({}, {"WP_RADIUS": 5, "WP_SPEED": 5}),
    ),
    (
        "plan/qgc__test-SITL-MAVLink-resources-simple_square.plan",
        Vehicle.PX4_MC,
        ({"NAV_ACC_RAD": 1}, {"NAV_ACC_RAD": 20, "MPC_XY_CRUISE": 12}),
    ),
    (
        "plan/mavsdk__test_plans-qgroundcontrol_sample.plan",
        Vehicle.PX4_MC,
        ({"NAV_ACC_RAD": 2}, {"NAV_ACC_RAD": 10}),
    ),
    (
        "waypoints/mavproxy__fieldcheck-cmac-foamy-mission-ccw.txt",
        Vehicle.PLANE,
        ({"AIRSPEED_CRUISE": 12}, {"AIRSPEED_CRUISE": 30, "WP_RADIUS": 30}),
    ),
    (
        "waypoints/ardupilot__ArduPlane-Missions-CMAC-VTOL-ccw.txt",
        Vehicle.PX4_FW,
        ({}, {"FW_AIRSPD_TRIM": 25, "NAV_ACC_RAD": 25}),
    ),
]


def _check(result, vehicle: Vehicle, params: VehicleParams) -> int:
    """Assert every chain's track keeps its bound; return how many chains came near a zone."""
    near = 0
    for closest, bound in flown_margins(result, vehicle, params):
        assert closest >= bound - TOL_M, (closest, bound)
        near += closest < 50
    return near


@pytest.mark.parametrize(("name", "vehicle", "sets"), FLIGHTS, ids=lambda v: str(v).split("/")[-1][:40])
def test_flown_corpus_missions_keep_the_reported_clearance(name: str, vehicle: Vehicle, sets: tuple) -> None:
    plan = read_flight_plan(CORPUS / name)
    obstacles = obstacles_on_legs(plan.mission)
    assert obstacles.obstacles
    for values in sets:
        params = VehicleParams.from_mapping(vehicle, values, source="test")
        result = rewrite_flyable(plan, obstacles, flight=FlightOptions(params=params), clearance_m=2.0)
        assert result.inserted_count > 0
        assert _check(result, vehicle, params) > 0  # the flights pass the obstacles, not miles off


def test_flying_the_old_rewrite_of_corpus_missions_breaks_the_clearance() -> None:
    """The check can fail: the polyline-only rewrite of the same missions, flown the same way,
    comes closer than the clearance on every vehicle type."""
    for name, vehicle, sets in FLIGHTS:
        plan = read_flight_plan(CORPUS / name)
        obstacles = obstacles_on_legs(plan.mission)
        params = VehicleParams.from_mapping(vehicle, sets[-1], source="test")
        old = rewrite_mission(plan, obstacles, clearance_m=2.0)
        # The old rewrite reported nothing about the flown path: it claimed every leg clear.
        claimed = LegFlight(min_clearance_m=None, zone_id=None, ok=True, corners_cut=0)
        summary = FlightSummary(
            vehicle=vehicle.value,
            parameters="",
            source="",
            lever="none",
            policy="warn",
            legs=tuple(claimed for _ in old.legs),
        )
        margins = flown_margins(replace(old, flight=summary), vehicle, params)
        assert any(closest < bound - 0.1 for closest, bound in margins), (name, margins)


PARAMETER_SETS = {
    Vehicle.COPTER: st.fixed_dictionaries(
        {"WPNAV_RADIUS": st.floats(50, 1000), "WPNAV_SPEED": st.floats(300, 1500)}
    ),
    Vehicle.PX4_MC: st.fixed_dictionaries(
        {"NAV_ACC_RAD": st.floats(1, 20), "MPC_XY_CRUISE": st.floats(3, 12)}
    ),
    Vehicle.PLANE: st.fixed_dictionaries({"AIRSPEED_CRUISE": st.floats(12, 30)}),
}
SCALES = {Vehicle.COPTER: 60.0, Vehicle.PX4_MC: 150.0, Vehicle.PLANE: 2000.0}


@pytest.mark.parametrize("vehicle", list(PARAMETER_SETS))
def test_flown_random_scenes_keep_the_reported_clearance(vehicle: Vehicle) -> None:
    @settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(
        data=scenes(SCALES[vehicle]), values=PARAMETER_SETS[vehicle], clearance=st.sampled_from([0.0, 2.0])
    )
    def check(data, values: dict, clearance: float) -> None:
        mission, obstacles = data
        params = VehicleParams.from_mapping(vehicle, values, source="test")
        result = rewrite_flyable(
            mission, obstacles, flight=FlightOptions(params=params), clearance_m=clearance
        )
        if result.frame is None or not result.zones:
            return
        _check(result, vehicle, params)

    check()


@pytest.mark.parametrize(
    ("name", "vehicle"),
    [
        ("waypoints/mavproxy__fieldcheck-cmac-foamy-mission-ccw.txt", Vehicle.PLANE),
        ("waypoints/ardupilot__ArduPlane-Missions-CMAC-VTOL-ccw.txt", Vehicle.PX4_FW),
    ],
    ids=["foamy-plane", "cmac-vtol-px4-fw"],
)
def test_the_moved_plane_detours_of_corpus_missions_are_flown_clear(name: str, vehicle: Vehicle) -> None:
    """At their firmware defaults both planes get a leg of these missions cleared by moving its
    avoidance points (the move lever, docs/flight.md section 5); the test-side L1 and NPFG
    models fly the moved detours, and every track keeps the reported clearance."""
    plan = read_flight_plan(CORPUS / name)
    params = VehicleParams(vehicle)
    result = rewrite_flyable(
        plan, obstacles_on_legs(plan.mission), flight=FlightOptions(params=params), clearance_m=2.0
    )
    assert result.flight is not None
    assert any(leg is not None and leg.lever == "move" and leg.ok for leg in result.flight.legs)
    assert _check(result, vehicle, params) > 0
