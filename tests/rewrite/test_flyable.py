"""Planning for the path the vehicle flies: the envelope of every rewritten mission keeps the
clearance (or the leg is reported), where the polyline-only rewrite does not; and the recorded
track of the kinematic models keeps the reported clearance."""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quicknav_mav.errors import FlightClearanceError
from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.mission.model import Mission
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewrite import rewrite_mission
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable
from quicknav_mav.rewriting.result import LegStatus
from tests.rewrite.flying import (
    FRAME,
    HOME,
    box_distance,
    chains,
    envelope_clearance,
    fly,
    scene,
    scenes,
    warned_and_named,
)
from tests.rewrite.rows import home_item, wp

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
TOL_M = 1e-6

# (vehicle, the parameter the issue names and its range, the scene's scale in metres)
RANGES = {
    Vehicle.COPTER: ("WPNAV_RADIUS", 50.0, 1000.0, 60.0),  # 0.5 to 10 m, in cm
    Vehicle.PX4_MC: ("NAV_ACC_RAD", 1.0, 20.0, 150.0),
    Vehicle.PLANE: ("AIRSPEED_CRUISE", 12.0, 30.0, 2000.0),
}


def _params(vehicle: Vehicle, value: float) -> VehicleParams:
    return VehicleParams.from_mapping(vehicle, {RANGES[vehicle][0]: value}, source="test")


@pytest.mark.parametrize("vehicle", list(RANGES))
def test_envelope_of_every_rewritten_mission_clears_or_is_reported(vehicle: Vehicle) -> None:
    name, low, high, scale = RANGES[vehicle]

    @settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(data=scenes(scale), value=st.floats(low, high), clearance=st.sampled_from([0.0, 2.0]))
    def check(data, value: float, clearance: float) -> None:
        mission, obstacles = data
        params = _params(vehicle, value)
        result = rewrite_flyable(
            mission, obstacles, flight=FlightOptions(params=params), clearance_m=clearance
        )
        assert result.flight is not None
        warned = warned_and_named(result)
        if result.frame is None or not result.zones:
            return
        distances = envelope_clearance(result, params)
        if not warned:
            # measured independently of rewriting.flown: every flown leg keeps the clearance
            assert all(d >= clearance - TOL_M for d in distances), (distances, clearance)

    check()


@pytest.mark.parametrize("vehicle", list(RANGES))
def test_the_polyline_rewrite_fails_the_same_check_and_the_flyable_one_passes(vehicle: Vehicle) -> None:
    """The check can fail: on seeded scenes the polyline-only rewrite (the old behaviour) leaves
    flown legs closer than the clearance; the flyable rewrite is never worse, resolves them
    (Copter: all but one; PX4, whose acceptance radius up to 20 m cuts across the mission's own
    corners too: half) and reports every one it does not (a plane among small obstacles)."""
    name, low, high, scale = RANGES[vehicle]
    rng = random.Random(20231121)
    old_failures = resolved = reported = scenes_with_detours = 0
    for index in range(12):
        mission, obstacles = scene(rng, scale_m=scale)
        params = _params(vehicle, low + (high - low) * index / 11)
        old = rewrite_mission(mission, obstacles, clearance_m=2.0)
        if not any(o.status is LegStatus.REWRITTEN for o in old.legs):
            continue
        scenes_with_detours += 1
        if any(d < 2.0 - TOL_M for d in envelope_clearance(old, params)):
            old_failures += 1
        new = rewrite_flyable(mission, obstacles, flight=FlightOptions(params=params), clearance_m=2.0)
        assert min(envelope_clearance(new, params)) >= min(envelope_clearance(old, params)) - TOL_M
        too_close = [d for d in envelope_clearance(new, params) if d < 2.0 - TOL_M]
        if not too_close:
            resolved += 1
        else:
            assert any(w.code == "flown-clearance" for w in new.warnings)
            reported += 1
    assert scenes_with_detours >= 6
    assert old_failures >= scenes_with_detours // 2, (old_failures, scenes_with_detours)
    if vehicle is Vehicle.COPTER:
        assert reported <= 1 and resolved >= scenes_with_detours - 1, (resolved, reported)
    if vehicle is Vehicle.PX4_MC:
        assert resolved >= scenes_with_detours // 2, (resolved, reported)


@pytest.mark.parametrize(
    ("vehicle", "values", "resolved"),
    [
        (Vehicle.COPTER, {"WPNAV_RADIUS": 50}, True),
        (Vehicle.COPTER, {"WPNAV_RADIUS": 200, "WPNAV_SPEED": 500}, True),
        (Vehicle.COPTER, {"WPNAV_RADIUS": 1000}, True),
        (Vehicle.PX4_MC, {"NAV_ACC_RAD": 2}, True),
        # 10 m: it cuts the tree's detour and the mast's jump leg whatever the placement
        (Vehicle.PX4_MC, {"NAV_ACC_RAD": 10}, False),
    ],
)
def test_flying_the_example_keeps_the_reported_clearance(
    vehicle: Vehicle, values: dict, resolved: bool
) -> None:
    """The kinematic model flies every chain of the rewritten example mission: each recorded
    sample keeps the smallest flown clearance the report gives (and the requested one), and
    every leg that flies closer is warned about."""
    plan = read_flight_plan(MISSIONS / "example.plan")
    obstacles = read_obstacles(MISSIONS / "example-obstacles.yaml")
    params = VehicleParams.from_mapping(vehicle, values, source="test")
    result = rewrite_flyable(plan, obstacles, flight=FlightOptions(params=params), clearance_m=2.0)
    assert result.flight is not None
    assert (result.flight.violations == 0) is resolved
    assert [w.code for w in result.warnings].count("flown-clearance") == result.flight.violations
    reported = min(
        leg.min_clearance_m
        for leg in result.flight.legs
        if leg is not None and leg.min_clearance_m is not None
    )
    assert result.frame is not None
    # only the zones that block at the mission's 10 m (the shed is 6 m tall)
    zones = [z for z in result.zones if z.height_m is None or z.height_m >= 10]
    closest = math.inf
    for chain in chains(result.mission, result.frame):
        track = fly(vehicle, params, chain)
        closest = min(closest, min(box_distance(p, z.box) for p in track for z in zones))
    assert closest >= min(reported, 2.0) - 1e-3, (closest, reported)


def test_flying_the_old_rewrite_breaks_the_clearance() -> None:
    """The same flight over the polyline-only rewrite comes closer than the clearance."""
    plan = read_flight_plan(MISSIONS / "example.plan")
    obstacles = read_obstacles(MISSIONS / "example-obstacles.yaml")
    params = VehicleParams.from_mapping(Vehicle.COPTER, {"WPNAV_SPEED": 500}, source="test")
    result = rewrite_mission(plan, obstacles, clearance_m=2.0)
    assert result.frame is not None
    zones = [z for z in result.zones if z.height_m is None or z.height_m >= 10]
    closest = min(
        box_distance(p, z.box)
        for chain in chains(result.mission, result.frame)
        for p in fly(Vehicle.COPTER, params, chain)
        for z in zones
    )
    assert closest < 2.0 - 0.5


def test_levers_report_what_was_done() -> None:
    plan = read_flight_plan(MISSIONS / "example.plan")
    obstacles = read_obstacles(MISSIONS / "example-obstacles.yaml")
    params = VehicleParams.from_mapping(Vehicle.COPTER, {"WPNAV_SPEED": 500}, source="P.param")
    grown = rewrite_flyable(
        plan, obstacles, flight=FlightOptions(params=params, lever="grow"), clearance_m=2.0
    )
    held = rewrite_flyable(
        plan, obstacles, flight=FlightOptions(params=params, lever="fields"), clearance_m=2.0
    )
    measured = rewrite_flyable(
        plan, obstacles, flight=FlightOptions(params=params, lever="none"), clearance_m=2.0
    )
    for result, lever in ((grown, "grow"), (held, "hold")):
        assert result.flight is not None and result.flight.violations == 0
        for outcome, leg in zip(result.legs, result.flight.legs, strict=True):
            if outcome.status is LegStatus.REWRITTEN:
                assert leg is not None and leg.lever == lever
    # the hold lever writes a 1 s hold (param1) on the avoidance points, and only there
    for outcome in held.legs:
        for point in outcome.inserted:
            assert held.mission.item_at(point.seq).param1 == 1.0
    assert (
        sum(1 for item in held.mission.items if item.param1 == 1.0 and item.command == 16)
        == held.inserted_count
    )
    # growing costs distance, holding does not
    assert sum(o.length_m for o in grown.legs) > sum(o.length_m for o in held.legs)
    assert measured.flight is not None and measured.flight.violations > 0
    assert [w.code for w in measured.warnings].count("flown-clearance") == measured.flight.violations


def test_policy_error_refuses_naming_the_leg() -> None:
    plan = read_flight_plan(MISSIONS / "example.plan")
    obstacles = read_obstacles(MISSIONS / "example-obstacles.yaml")
    plane = VehicleParams.from_mapping(Vehicle.PLANE, {"AIRSPEED_CRUISE": 20}, source="test")
    with pytest.raises(FlightClearanceError, match=r"leg 1 -> 3: .*refused \(--flight-policy error\)"):
        rewrite_flyable(plan, obstacles, flight=FlightOptions(params=plane, policy="error"), clearance_m=2.0)
    warned = rewrite_flyable(plan, obstacles, flight=FlightOptions(params=plane), clearance_m=2.0)
    assert warned.flight is not None and warned.flight.violations > 0


def test_a_blocked_leg_through_a_zone_is_flown_as_deep_as_it_goes_never_as_touching_it() -> None:
    """The leg from home to a positioned takeoff is not rewritten (blocked) and runs through the
    middle of a 16 m box: its flown clearance is minus the depth it reaches, 8 m, so even a
    clearance of 0 warns about it (measured as merely touching the zone, -0, it once passed as
    clear)."""
    mission = Mission(
        home=home_item(*HOME),
        items=(
            wp(*FRAME.to_geodetic(-134.9, 141.3), 10.0, command=22),  # NAV_TAKEOFF, 195 m north-west
            wp(*FRAME.to_geodetic(-149.4, 140.9), 10.0),
        ),
    )
    zone = ObstacleSpec(id="in-the-way", shape=PointShape(*FRAME.to_geodetic(-67.436, 70.673)), half_size_m=8.0)
    params = VehicleParams(Vehicle.COPTER)
    result = rewrite_flyable(
        mission, ObstacleSet(obstacles=(zone,)), flight=FlightOptions(params=params), clearance_m=0.0
    )
    assert result.flight is not None
    (into,) = [
        (o, f) for o, f in zip(result.legs, result.flight.legs, strict=True) if (o.from_seq, o.to_seq) == (0, 1)
    ]
    outcome, flown = into
    assert outcome.status is LegStatus.BLOCKED
    assert flown is not None and not flown.ok and flown.zone_id == "in-the-way"
    assert flown.min_clearance_m == pytest.approx(-8.0, abs=0.05)  # through the middle
    assert any(w.code == "flown-clearance" and "leg 0 -> 1" in w.message for w in result.warnings)
