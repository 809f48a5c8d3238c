"""The vehicle's home (HOME_POSITION) checks the first leg and the RTL leg of a mission without one.

Regression (``tests/data/hostile/px4m.waypoints`` with ``px4m_obs.yaml``): on PX4 the daemon
logged "leg not checked", then "route clear of obstacles", and the ground station heard nothing,
although one obstacle stands on the first leg (home to the first waypoint) and one on the RTL
leg. Now the daemon asks the vehicle for HOME_POSITION (REQUEST_MESSAGE 242, then
GET_HOME_POSITION), passes it to the rewriter, and, when the vehicle has no home, tells the
ground station which legs were not checked.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.home import request_home
from quicknav_mav.mavlink.link import FakeClock, RealClock
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mission.model import AltFrame, Frame, Mission
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread, drive_on_fake_clock

from .helpers import fake_rig

HOSTILE = Path(__file__).resolve().parents[1] / "data" / "hostile"
PX4M_FILE = read_flight_plan(HOSTILE / "px4m.waypoints").mission
# PX4 takes RETURN_TO_LAUNCH only in MAV_FRAME_MISSION (docs/firmware.md, ``px4-rtl-global``), as
# QGroundControl writes it for PX4; the file's frame 0 is ArduPilot's habit.
PX4M = Mission(
    items=tuple(i.with_changes(frame=Frame.MISSION) if i.command == 20 else i for i in PX4M_FILE.items),
    home=PX4M_FILE.home,
)
PX4M_OBSTACLES = read_obstacles(HOSTILE / "px4m_obs.yaml")
WARNING = 4


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.parametrize("home_set", [True, False])
def test_request_home_follows_each_firmware(flavour: str, home_set: bool) -> None:
    clock = FakeClock()
    ground, vehicle = memory_link_pair(clock)
    mock = MockAutopilot([vehicle], clock, flavour=flavour, home_set=home_set)
    driver = drive_on_fake_clock(mock, clock)
    try:
        client = MissionClient(ground, clock)
        client.wait_heartbeat()
        start = clock.monotonic()
        home = request_home(client)
        if home_set:
            assert home is not None and home.alt_frame is AltFrame.AMSL
            assert (round(home.lat_deg, 7), round(home.lon_deg, 7), home.alt_m) == (-35.363262, 149.165237, 584.0)
        else:
            assert home is None
            # ArduPilot ACKs REQUEST_MESSAGE and sends nothing: the wait runs out, then
            # GET_HOME_POSITION's FAILED ends it; PX4 answers DENIED at once, both times.
            took = clock.monotonic() - start
            assert (took >= 1.0) if flavour == "ardupilot" else (took < 0.5)
    finally:
        driver.stop()


def px4_daemon(rig) -> Daemon:  # type: ignore[no-untyped-def]
    return rig.daemon(PX4M_OBSTACLES, once=True)


def test_px4_first_leg_and_rtl_leg_are_checked_against_the_vehicles_home() -> None:
    with fake_rig("px4", PX4M) as rig:
        daemon = px4_daemon(rig)
        assert daemon.run() == 0
        uploaded = rig.mock.mission()
        texts = [t.text for t in daemon.stats.texts]
    # The first leg (home -> takeoff point above home -> item 2) went round on-first-leg.
    assert len(uploaded.items) > len(PX4M.items)
    # The RTL leg cannot be rewritten: it crosses on-rtl-leg, and the ground station is told.
    assert any("crosses on-rtl-leg" in t for t in texts), texts
    assert not any("no home" in t for t in texts)


def test_px4_without_a_home_warns_the_ground_station_naming_what_was_not_checked(caplog) -> None:
    caplog.set_level(logging.INFO, logger="quicknav_mav")
    with fake_rig("px4", PX4M, home_set=False) as rig:
        daemon = px4_daemon(rig)
        assert daemon.run() == 0
        texts = daemon.stats.texts
    warnings = [t for t in texts if "no home" in t.text]
    assert [(t.severity, t.text) for t in warnings] == [(WARNING, "QuickNav: no home; item 2, RTL 5 unchecked")]
    records = [r for r in caplog.records if getattr(r, "event", "") == "home_unknown"]
    assert records and records[0].levelno == logging.WARNING
    clear = [r.getMessage() for r in caplog.records if getattr(r, "event", "") == "clear"]
    assert clear == [] or all("where checked" in m for m in clear)


def test_ardupilot_missions_use_their_own_home_even_without_home_position() -> None:
    # ArduPilot's seq 0 is its home: the mission knows it, so no HOME_POSITION is needed.
    with fake_rig("ardupilot", PX4M, home_set=False) as rig:
        daemon = px4_daemon(rig)
        assert daemon.run() == 0
        assert len(rig.mock.mission().items) > len(PX4M.items)
        assert not any("no home" in t.text for t in daemon.stats.texts)


def test_rewrite_connect_on_px4_uses_home_position(tmp_path: Path, capsys) -> None:
    link = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([link], RealClock(), flavour="px4", mission=PX4M)
    report = tmp_path / "report.json"
    with AutopilotThread(mock):
        status = main(
            ["rewrite", "--connect", f"udpout:127.0.0.1:{link.local_address[1]}", "--timeout", "0.3",
             "--obstacles", str(HOSTILE / "px4m_obs.yaml"), "--report", str(report)]
        )  # fmt: skip
        on_vehicle = mock.mission()
    link.close()
    assert status == 0, capsys.readouterr().err
    import json

    data = json.loads(report.read_text(encoding="utf-8"))
    assert data["vehicle_home"]["alt_amsl_m"] == 584.0
    assert any(leg["status"] == "rewritten" and "on-first-leg" in leg["detected"] for leg in data["legs"])
    assert len(on_vehicle.items) > len(PX4M.items)
