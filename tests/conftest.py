"""Suite-wide fixtures."""

from __future__ import annotations

import logging
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

MOCK_VEHICLES = {
    "copter": ("copter", "px4-mc"),
    "plane": ("plane", "px4-fw"),
    "rover": ("rover", "px4-mc"),
}
"""``--mock-vehicle NAME``: the vehicles an in-process mock plays when a test names none
(ArduPilot's, PX4's): the suite run against each vehicle's storage and stream rules."""


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--mock-vehicle", choices=sorted(MOCK_VEHICLES), default="copter",
        help="the vehicle a mock autopilot plays when a test names none (default copter / PX4 multicopter)",
    )  # fmt: skip


def pytest_report_header(config: pytest.Config) -> str:
    ardupilot, px4 = MOCK_VEHICLES[config.getoption("--mock-vehicle")]
    return f"mock autopilot vehicles: ArduPilot {ardupilot}, PX4 {px4}"


@pytest.fixture(autouse=True, scope="session")
def _mock_vehicle(pytestconfig: pytest.Config) -> Iterator[None]:
    """Every mock a test builds without naming a vehicle plays ``--mock-vehicle``'s (the
    client's own reading of a HEARTBEAT is left alone)."""
    from quicknav_mav.firmware.vehicle import Vehicle
    from quicknav_mav.testing.autopilot import DEFAULT_VEHICLES

    saved = dict(DEFAULT_VEHICLES)
    ardupilot, px4 = MOCK_VEHICLES[pytestconfig.getoption("--mock-vehicle")]
    DEFAULT_VEHICLES.update(ardupilot=Vehicle(ardupilot), px4=Vehicle(px4))
    yield
    DEFAULT_VEHICLES.update(saved)


@pytest.fixture(autouse=True, scope="session")
def _state_directory(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The daemon's default state directory (its upload journal) is a temporary one in tests,
    for the daemon run in this process and for those started as subprocesses."""
    state = tmp_path_factory.mktemp("state")
    saved = {key: os.environ.get(key) for key in ("STATE_DIRECTORY", "XDG_STATE_HOME")}
    os.environ.pop("STATE_DIRECTORY", None)
    os.environ["XDG_STATE_HOME"] = str(state)
    yield state
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(autouse=True)
def _root_logging() -> Iterator[None]:
    """The command line's log handler taken off the root logger after each test.

    A command run in process (``main([...])``) puts a handler on the ``sys.stderr`` of that
    moment, which is the test's capture file; left in place it would outlive the test, and a
    daemon thread of a later test logging through it would write to a closed file.
    """
    from quicknav_mav.cli.logs import HANDLER_NAME

    root = logging.getLogger()
    level = root.level
    yield
    for handler in list(root.handlers):
        if handler.get_name() == HANDLER_NAME:
            root.removeHandler(handler)
    root.setLevel(level)


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[str]]]:
    """Processes a test starts: killed (if still running) and their pipes closed after it."""
    started: list[subprocess.Popen[str]] = []
    yield started
    for proc in started:
        if proc.poll() is None:
            proc.kill()
        proc.wait(5)
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()
