"""Installing and starting: plotting is the optional extra quicknav-mav[plot], everything else
works without matplotlib, and ``make install`` puts a working command on the PATH."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from quicknav_mav.cli import main

ROOT = Path(__file__).resolve().parents[2]
PLAN = ROOT / "missions" / "example.plan"
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"
SCENARIO = ROOT / "missions" / "scenarios" / "figure4.json"


def test_matplotlib_is_the_plot_extra_not_a_dependency() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert not any(dep.startswith("matplotlib") for dep in project["dependencies"])
    assert [dep.split(">")[0] for dep in project["optional-dependencies"]["plot"]] == ["matplotlib"]


@pytest.mark.parametrize(
    "argv",
    [
        ["convert", str(PLAN), "--obstacles", str(OBSTACLES), "-o", "{out}/m.plan", "--plot", "{out}/m.png",
         "--report", "{out}/r.json"],
        ["plan", str(SCENARIO), "--plot", "{out}/p.svg"],
    ],
)  # fmt: skip
def test_plot_without_matplotlib_is_one_line_and_nothing_is_written(argv, tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if the plot extra were not installed
    assert main([arg.format(out=tmp_path) for arg in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "needs matplotlib" in err and "pip install 'quicknav-mav[plot]'" in err
    assert list(tmp_path.iterdir()) == []


_WITHOUT_MATPLOTLIB = """
import sys
sys.modules["matplotlib"] = None  # the lean install: importing it fails
from quicknav_mav.cli import main
status = main(sys.argv[1:])
assert "numpy" not in sys.modules, "numpy came in without matplotlib"
sys.exit(status)
"""


@pytest.mark.parametrize(
    "argv",
    [
        ["convert", str(PLAN), "--obstacles", str(OBSTACLES), "-o", "{out}/m.waypoints", "--geojson",
         "{out}/m.geojson", "--report", "{out}/r.json"],
        ["plan", str(SCENARIO), "--json"],
        ["replay", str(ROOT / "sitl_fixtures" / "mavsdk_px4.tlog"), "--obstacles", str(OBSTACLES)],
        ["obstacles", "info", str(OBSTACLES), "--near", str(PLAN)],
        ["daemon", "--help"],
        ["mock-autopilot", "--help"],
    ],
)  # fmt: skip
def test_every_command_but_plot_runs_without_matplotlib(argv, tmp_path) -> None:
    run = subprocess.run(
        [sys.executable, "-c", _WITHOUT_MATPLOTLIB, *(arg.format(out=tmp_path) for arg in argv)],
        capture_output=True, text=True, timeout=120, check=False, cwd=ROOT,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr


def test_the_daemon_runs_a_check_without_matplotlib(tmp_path) -> None:
    from quicknav_mav.formats import read_flight_plan
    from quicknav_mav.mavlink.link import RealClock
    from quicknav_mav.mavlink.link_udp import UdpLink
    from quicknav_mav.testing.autopilot import MockAutopilot
    from quicknav_mav.testing.autopilot_runner import AutopilotThread

    port = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([port], RealClock(), flavour="ardupilot", mission=read_flight_plan(PLAN).mission)
    before = len(mock.mission().items)
    with AutopilotThread(mock):
        run = subprocess.run(
            [sys.executable, "-c", _WITHOUT_MATPLOTLIB, "daemon", "--connect",
             f"udpout:127.0.0.1:{port.local_address[1]}", "--obstacles", str(OBSTACLES), "--once",
             "--poll-interval", "0.3", "--clearance", "2"],
            capture_output=True, text=True, timeout=120, check=False,
        )  # fmt: skip
        assert run.returncode == 0, run.stderr
        assert len(mock.mission().items) > before


def test_make_install_links_a_command_that_works(tmp_path) -> None:
    prefix = tmp_path / "prefix"
    # -o: never rebuild the virtual environment from a test; VENV: the one running this test.
    make = subprocess.run(
        ["make", "-s", "-o", f"{sys.prefix}/.installed-stamp", "install", f"VENV={sys.prefix}", f"PREFIX={prefix}"],
        capture_output=True, text=True, timeout=60, check=False, cwd=ROOT,
    )  # fmt: skip
    assert make.returncode == 0, make.stderr
    command = prefix / "bin" / "quicknav-mav"
    assert command.is_symlink()
    env = {**os.environ, "PATH": f"{prefix / 'bin'}:/usr/bin:/bin"}
    run = subprocess.run(["quicknav-mav", "--version"], capture_output=True, text=True, env=env, check=False)
    assert run.returncode == 0 and run.stdout.startswith("quicknav-mav ")
