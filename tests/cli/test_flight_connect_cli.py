"""The flight model against a vehicle: ``rewrite --connect`` reads the parameters from it
(PARAM_REQUEST_READ over real loopback UDP), and ``mock-autopilot --param`` serves them."""

from __future__ import annotations

import json
import signal
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.flight import Vehicle
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.params import read_vehicle_params
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread
from tests.cli.test_transfer_cli import FAST, OBSTACLES, leg_mission
from tests.mavlink.test_autopilot_cli import free_udp_port, mock_cli


@contextmanager
def _vehicle(flavour: str) -> Iterator[tuple[str, MockAutopilot]]:
    link = UdpLink.listen("127.0.0.1", 0)
    radius = {"ardupilot": {"WPNAV_RADIUS": 400.0}, "px4": {"NAV_ACC_RAD": 3.0}}[flavour]
    autopilot = MockAutopilot([link], RealClock(), flavour=flavour, mission=leg_mission(), parameters=radius)
    with AutopilotThread(autopilot):
        yield f"udpout:127.0.0.1:{link.local_address[1]}", autopilot


@pytest.fixture(params=["ardupilot", "px4"])
def vehicle(request) -> Iterator[tuple[str, MockAutopilot]]:
    with _vehicle(request.param) as found:
        yield found


def _rewrite(url: str, tmp_path: Path, *extra: str) -> dict:
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    report = tmp_path / "report.json"
    argv = [
        "rewrite",
        "--connect",
        url,
        "--obstacles",
        str(obstacles),
        "--report",
        str(report),
        *FAST,
        *extra,
    ]
    assert main(argv) == 0
    return json.loads(report.read_text())


def test_rewrite_reads_the_vehicles_parameters_and_reports_the_flown_clearance(
    vehicle, tmp_path: Path
) -> None:
    url, autopilot = vehicle
    data = _rewrite(url, tmp_path, "--clearance", "2")
    flight = data["flight"]
    assert autopilot.params.requests > 0
    assert flight["source"] == "the vehicle"
    expected = {
        "ardupilot": ("copter", "WPNAV_RADIUS 400 cm (the vehicle)"),
        "px4": ("px4-mc", "NAV_ACC_RAD 3 m (the vehicle)"),
    }
    name, described = expected[autopilot.flavour.value]
    assert flight["vehicle"] == name and described in flight["parameters"]
    rewritten = [
        leg for leg, row in zip(flight["legs"], data["legs"], strict=True) if row["status"] == "rewritten"
    ]
    assert rewritten and all(leg["ok"] and leg["min_clearance_m"] >= 2.0 for leg in rewritten)
    assert data["upload"]["verified"]


def test_a_parameter_file_wins_over_the_vehicle(tmp_path: Path) -> None:
    params = tmp_path / "P.param"
    params.write_text("WPNAV_RADIUS,150\n")
    with _vehicle("ardupilot") as (url, autopilot):
        data = _rewrite(url, tmp_path, "--params", str(params))
    assert autopilot.params.requests == 0  # not asked: the file says it
    assert "WPNAV_RADIUS 150 cm" in data["flight"]["parameters"] and data["flight"]["source"] == str(params)


def test_flight_model_off_checks_straight_legs_only(vehicle, tmp_path: Path) -> None:
    url, autopilot = vehicle
    data = _rewrite(url, tmp_path, "--flight-model", "off")
    assert data["flight"] is None and autopilot.params.requests == 0


def test_the_mock_serves_its_param_overrides(tmp_path: Path) -> None:
    port = free_udp_port()
    proc = subprocess.Popen(
        mock_cli("--listen", f"udpin:127.0.0.1:{port}", "--flavour", "px4", "--param", "NAV_ACC_RAD=3.5",
                 "--param", "mpc_xy_cruise=8"),  # fmt: skip
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        link = UdpLink.connect("127.0.0.1", port)
        try:
            client = MissionClient(link, RealClock(), heartbeat_timeout_s=10.0)
            params = read_vehicle_params(client, timeout_s=1.0)
        finally:
            link.close()
        assert params is not None and params.vehicle is Vehicle.PX4_MC
        assert params.value("NAV_ACC_RAD") == 3.5 and params.value("MPC_XY_CRUISE") == 8.0
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=10)
    assert proc.returncode == 0


def test_a_bad_mock_param_is_one_line_and_status_2() -> None:
    done = subprocess.run(
        [*mock_cli("--listen", "udpin:127.0.0.1:0", "--param", "NAV_ACC_RAD=wide")],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--param" in lines[0] and "NAV_ACC_RAD=wide" in lines[0], done.stderr
