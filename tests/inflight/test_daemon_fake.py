"""The four in-flight cases for ArduPilot Copter and Plane and PX4, on the fake clock.

Memory links and a fake clock (no sleeps, deterministic): the mock flies its mission, the daemon
re-plans when the obstacle feed reports an obstacle, and ``checks.check_case`` asserts what the
issue asks; again with 10 % of the companion link's frames lost both ways, the re-upload
included. The cases that upload run over loopback UDP too, sped up, in ``test_daemon_udp``.
"""

from __future__ import annotations

import pytest

from .checks import check_case
from .rigs import LOSSY_FIRST_LEG_M_S, fly_fake

VEHICLES = ["copter", "plane", "px4-mc"]
CASE_NAMES = ["ahead", "current", "flown", "around"]


@pytest.mark.parametrize("case", CASE_NAMES)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_an_obstacle_appearing_in_flight(vehicle: str, case: str) -> None:
    check_case(fly_fake(vehicle, case), case)


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("case", CASE_NAMES)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_an_obstacle_appearing_in_flight_with_10_percent_loss(vehicle: str, case: str, seed: int) -> None:
    run = fly_fake(vehicle, case, loss=0.1, seed=seed, speed_m_s=LOSSY_FIRST_LEG_M_S)
    check_case(run, case)
    if case in ("ahead", "current"):
        assert run.lost_frames > 0  # the loss was there while the daemon re-planned and uploaded
