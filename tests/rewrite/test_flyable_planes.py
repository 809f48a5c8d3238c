"""A plane's detours, planned for its turn: the example mission's hangar detour.

The hangar sits in the middle of the 200 m leg 3 -> 5, 95 degrees of turn after item 3. A
plane at 12 m/s turns on 25-51 m circles, so a QuickNav detour round the 24 m box (corners a
clearance off it) is flown straight through; grown by 14 m or 28 m it still is (the turn
moves with it). Grown by about 50 m it clears: the growth must keep doubling past two rounds
that did not help. Flown through the test-side L1 and NPFG models at several speeds, the
track keeps the clearance the report gives.
"""

from __future__ import annotations

import pytest

from quicknav_mav.flight import Vehicle, VehicleParams
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.mission.legs import LegKind
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable
from tests.rewrite.flying import flown_margins

TOL_M = 1e-3


def _rewrite(vehicle: Vehicle, values: dict[str, float]):  # type: ignore[no-untyped-def]
    plan = read_flight_plan("missions/example.plan")
    obstacles = read_obstacles("missions/example-obstacles.yaml")
    params = VehicleParams.from_mapping(vehicle, values, source="test")
    return params, rewrite_flyable(plan, obstacles, flight=FlightOptions(params=params), clearance_m=2.0)


def _leg(result, label: str):  # type: ignore[no-untyped-def]
    assert result.flight is not None
    for outcome, leg in zip(result.legs, result.flight.legs, strict=True):
        if outcome.label == label and outcome.kind is LegKind.TRANSIT:
            return leg
    raise AssertionError(label)


@pytest.mark.parametrize(
    ("vehicle", "values"),
    [(Vehicle.PLANE, {}), (Vehicle.PX4_FW, {})],
)
def test_the_hangar_detour_is_grown_until_a_plane_flies_it_clear(vehicle: Vehicle, values: dict) -> None:
    _, result = _rewrite(vehicle, values)
    leg = _leg(result, "3 -> 5")
    assert leg is not None and leg.ok, leg
    assert leg.lever == "grow" and leg.grown_m > 28.2, leg
    assert leg.min_clearance_m is not None and leg.min_clearance_m >= 2.0


@pytest.mark.parametrize(
    ("vehicle", "values"),
    [
        (Vehicle.PLANE, {}),
        (Vehicle.PLANE, {"AIRSPEED_CRUISE": 16}),
        (Vehicle.PLANE, {"AIRSPEED_CRUISE": 20, "ROLL_LIMIT_DEG": 55}),
        (Vehicle.PX4_FW, {}),
        (Vehicle.PX4_FW, {"FW_AIRSPD_TRIM": 20}),
    ],
)
def test_flying_the_plane_rewrite_keeps_the_reported_clearance(vehicle: Vehicle, values: dict) -> None:
    params, result = _rewrite(vehicle, values)
    for closest, bound in flown_margins(result, vehicle, params):
        assert closest >= bound - TOL_M, (closest, bound)
