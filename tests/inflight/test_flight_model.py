"""In flight the daemon re-plans for the path the vehicle flies, as before take-off: with its
flight model on (``flight_model: vehicle``, the default) the legs still to fly go through the
flyable rewrite (``rewriting.flyable``) with the vehicle's own parameters; off, straight legs."""

from __future__ import annotations

import math
from typing import Any

import pytest

from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.rewriting.flyable import FlightOptions
from quicknav_mav.rewriting.inflight import InFlightStatus, VehicleFix, replan_in_flight

from ..daemon.helpers import at
from .checks import check_case
from .flying import CLEARANCE_M, add_obstacle, home_frame, local, mission
from .rigs import fly_fake


def _replans(vehicle: str, case: str, flight_model: str) -> tuple[list[dict[str, Any]], Any]:
    events: list[dict[str, Any]] = []
    run = fly_fake(vehicle, case, flight_model=flight_model, record=events.append)
    check_case(run, case)
    return [e for e in events if e.get("kind") == "replan"], run


def _farthest_inside(after: list[list[float]], first_changed: int, inserted: int, centre: tuple[float, float]) -> float:
    """How far out the new avoidance points sit from the obstacle's centre (the nearest one)."""
    points = [row for row in after if first_changed <= row[0] < first_changed + inserted]
    assert len(points) == inserted
    frame = home_frame()
    return min(math.dist(local(frame, lat, lon), centre) for _, lat, lon in points)


def test_a_copter_re_planned_in_flight_goes_round_the_zone_for_the_corners_it_cuts() -> None:
    straight, run = _replans("copter", "current", "off")
    flown, _ = _replans("copter", "current", "vehicle")
    assert [e["flight_model"] for e in straight] == ["off"]
    assert [e["flight_model"] for e in flown] == ["copter"]
    centre = run.centre
    assert centre is not None
    plain = _farthest_inside(straight[0]["after"], straight[0]["first_changed_seq"], straight[0]["inserted"], centre)
    grown = _farthest_inside(flown[0]["after"], flown[0]["first_changed_seq"], flown[0]["inserted"], centre)
    # ArduCopter cuts each corner (WPNAV_RADIUS): planned for that, the detour stands further out.
    assert grown > plain + 0.5, (plain, grown)


@pytest.mark.parametrize("vehicle", ["plane", "px4-mc"])
def test_every_vehicle_re_plans_with_its_flight_model_and_still_keeps_out_of_the_zone(vehicle: str) -> None:
    flown, _ = _replans(vehicle, "ahead", "vehicle")
    assert [e["flight_model"] for e in flown] == [vehicle]


def _fix_on_first_leg() -> VehicleFix:
    lat, lon = at(20.0, 0.0)
    return VehicleFix(lat_deg=lat, lon_deg=lon, alt_m=20.0, target_seq=3)


def test_the_pure_re_plan_uses_the_flyable_rewrite_when_given_a_flight_model() -> None:
    obstacles = ObstacleSet(obstacles=(add_obstacle(170.0, 0.0).obstacle,))  # type: ignore[arg-type]
    options: dict[str, Any] = {"clearance_m": CLEARANCE_M, "planner": "quicknav", "altitude": 10.0}
    straight = replan_in_flight(mission(), obstacles, fix=_fix_on_first_leg(), **options)
    params = VehicleParams(Vehicle.COPTER)
    flown = replan_in_flight(
        mission(), obstacles, fix=_fix_on_first_leg(), flight=FlightOptions(params=params), **options
    )
    assert straight.status is flown.status is InFlightStatus.REPLANNED
    assert straight.result is not None and straight.result.flight is None
    assert flown.result is not None and flown.result.flight is not None
    assert flown.result.flight.vehicle == "copter"
    assert flown.mission != straight.mission
    # Nothing before the target moves, flight model or not.
    assert flown.mission.items[:2] == straight.mission.items[:2] == mission().items[:2]
    assert flown.first_changed_seq == straight.first_changed_seq == 3
