"""The daemon plans for the path the vehicle flies: it reads the parameters from the vehicle
once per connection (PARAM_REQUEST_READ), keeps the flown path clear, and tells the ground
station (STATUSTEXT) about a leg it could not; ``flight_model: off`` checks straight legs."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.daemon.config import load_settings
from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.errors import ConfigError
from quicknav_mav.flight import PathPoint, Vehicle, VehicleParams, flight_envelope, profile_of
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.geo.shapes import Box, Point2

from .helpers import CROSSING, HOME_LAT, HOME_LON, OBSTACLES, OTHER_CROSSING, fake_rig


def _flown_clearance(mission, params: VehicleParams) -> float:
    """How close the held mission's envelope comes to the tower (with its safe margin),
    measured here directly."""
    frame = LocalFrame(HOME_LAT, HOME_LON)
    points = [PathPoint(Point2(*frame.to_local(i.x, i.y))) for i in mission.items if i.command == 16]
    envelope = flight_envelope(points, profile_of(params))
    tower = OBSTACLES.obstacles[0]
    x, y = frame.to_local(tower.shape.lat_deg, tower.shape.lon_deg)  # type: ignore[attr-defined]
    half = tower.half_size_m + OBSTACLES.safe_margin_m
    return envelope.distance_to_box(Box(x - half, y - half, x + half, y + half))


def test_the_vehicles_parameters_are_read_once_per_connection_and_the_flown_path_kept_clear() -> None:
    with fake_rig("ardupilot", mission=CROSSING, parameters={"WPNAV_RADIUS": 800}) as rig:
        daemon = rig.daemon(clearance=1.0)
        rig.at_time(6.0, lambda: rig.mock.load(OTHER_CROSSING))
        rig.at_time(14.0, rig.stop.request)
        assert daemon.run() == 0
        assert daemon.stats.count(Outcome.UPLOADED) == 2
        asked = rig.mock.params.requests
        assert 0 < asked <= 8  # one burst for the modelled names, not one per check
        params = VehicleParams.from_mapping(Vehicle.COPTER, {"WPNAV_RADIUS": 800}, source="test")
        assert _flown_clearance(rig.mock.mission(), params) >= 1.0 - 1e-6


def test_flight_model_off_asks_nothing_and_plans_straight_legs() -> None:
    with fake_rig("ardupilot", mission=CROSSING, parameters={"WPNAV_RADIUS": 800}) as rig:
        daemon = rig.daemon(once=True, flight_model="off", clearance=1.0)
        assert daemon.run() == 0
        assert daemon.stats.count(Outcome.UPLOADED) == 1 and rig.mock.params.requests == 0
        # the old, polyline-only detour: the 8 m radius cuts its corners into the zone
        params = VehicleParams.from_mapping(Vehicle.COPTER, {"WPNAV_RADIUS": 800}, source="test")
        assert _flown_clearance(rig.mock.mission(), params) < 1.0


def test_a_leg_flown_too_close_is_told_to_the_ground_station_or_refused() -> None:
    """A PX4 vehicle whose 50 m acceptance radius cuts the detour whatever its growth (moving
    its points 80 m out clears it: ``test_the_move_lever_clears_what_growth_cannot``)."""
    with fake_rig("px4", mission=CROSSING, parameters={"NAV_ACC_RAD": 50}) as rig:
        daemon = rig.daemon(once=True, flight_lever="grow")
        assert daemon.run() == 0
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        texts = [t.text for t in daemon.stats.texts]
        assert any(t.startswith("QuickNav: leg to ") and " flies " in t for t in texts), texts
    with fake_rig("px4", mission=CROSSING, parameters={"NAV_ACC_RAD": 50}) as rig:
        daemon = rig.daemon(once=True, flight_policy="error", flight_lever="grow")
        daemon.run()
        assert daemon.stats.count(Outcome.UPLOADED) == 0
        held = [(i.command, i.x, i.y, i.z) for i in rig.mock.mission().items]
        assert held == [(i.command, i.x, i.y, i.z) for i in CROSSING.items]  # the vehicle keeps its mission
        assert [t.text for t in daemon.stats.texts] == ["QuickNav: cannot rewrite item 2; unchanged"]


def test_the_move_lever_clears_what_growth_cannot() -> None:
    """The same vehicle with the default lever: its avoidance points move out until the
    flown path keeps the clearance, and the ground station hears of no leg flown too close."""
    with fake_rig("px4", mission=CROSSING, parameters={"NAV_ACC_RAD": 50}) as rig:
        daemon = rig.daemon(once=True)
        assert daemon.run() == 0
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        texts = [t.text for t in daemon.stats.texts]
        assert not any(" flies " in t for t in texts), texts
        params = VehicleParams.from_mapping(Vehicle.PX4_MC, {"NAV_ACC_RAD": 50}, source="test")
        # the tower's own square (half_size_m 10; ``_flown_clearance`` adds the set's 2 m
        # safe margin, which a point with its own half-size does not get), clearance 0
        assert _flown_clearance(rig.mock.mission(), params) >= -OBSTACLES.safe_margin_m - 1e-6


def test_flight_settings_in_the_config_file(tmp_path: Path) -> None:
    config = tmp_path / "quicknav.yaml"
    config.write_text(
        "connect: udpin:0.0.0.0:14550\nobstacles: a.yaml\nflight_model: off\nparams: vehicle.param\n"
        "flight_lever: grow\nflight_policy: error\n"
    )
    s = load_settings({}, config_path=config)
    assert (s.flight_model, s.flight_lever, s.flight_policy) == ("off", "grow", "error")
    assert s.params == str(tmp_path / "vehicle.param")
    for text, key in (
        ("flight_model: maybe", "flight_model"),
        ("flight_lever: pull", "flight_lever"),
        ("flight_policy: yes", "flight_policy"),
    ):
        config.write_text(f"connect: udpin:0.0.0.0:14550\nobstacles: a.yaml\n{text}\n")
        with pytest.raises(ConfigError) as info:
            load_settings({}, config_path=config)
        assert info.value.field == key
