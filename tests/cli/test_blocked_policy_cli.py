"""``--blocked-policy`` on the command line and in the daemon: refused means nothing written or
uploaded, one line (or one STATUSTEXT) naming the leg, status 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.daemon.config import load_settings
from quicknav_mav.errors import ConfigError
from quicknav_mav.mission.model import Frame, Mission, MissionItem
from tests.daemon.helpers import fake_rig, waypoint

# Home at ArduPilot SITL's; out north past the tower's latitude, back by RTL straight through it.
WPL = (
    "QGC WPL 110\n"
    "0\t1\t0\t16\t0\t0\t0\t0\t-35.363261\t149.165230\t584\t1\n"
    "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1\n"
    "2\t0\t3\t16\t0\t0\t0\t0\t-35.363261\t149.164500\t20\t1\n"
    "3\t0\t3\t16\t0\t0\t0\t0\t-35.361460\t149.164500\t20\t1\n"
    "4\t0\t3\t16\t0\t0\t0\t0\t-35.361460\t149.165230\t20\t1\n"
    "5\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1\n"
)
OBSTACLES = "obstacles:\n  - id: tower\n    lat: -35.362360\n    lon: 149.165230\n    half_size_m: 5\n"


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    mission, obstacles = tmp_path / "rtl.waypoints", tmp_path / "obstacles.yaml"
    mission.write_text(WPL)
    obstacles.write_text(OBSTACLES)
    return mission, obstacles


def test_convert_warns_by_default_and_refuses_with_error_writing_nothing(
    files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mission, obstacles = files
    out = tmp_path / "out.waypoints"
    assert main(["convert", str(mission), "--obstacles", str(obstacles), "-o", str(out)]) == 0
    assert out.exists() and "RTL" in capsys.readouterr().out  # the leg is named as crossing
    out.unlink()
    for policy in ("error", "strict"):
        status = main(
            ["convert", str(mission), "--obstacles", str(obstacles), "-o", str(out), "--blocked-policy", policy]
        )
        err = capsys.readouterr().err
        assert status == 2 and not out.exists()
        assert len(err.strip().splitlines()) == 1, err
        assert "rtl.waypoints" in err and "crosses tower" in err and f"--blocked-policy {policy}" in err


def test_the_daemon_under_error_leaves_the_vehicle_its_mission_and_says_which_leg() -> None:
    # Out to 200 m north 60 m west, east to 200 m north, then RTL: home lies 200 m south through
    # the tower at 100 m north.
    rtl = Mission(
        items=(
            waypoint(200, -60),
            waypoint(200, 0),
            MissionItem(command=20, frame=Frame.GLOBAL_RELATIVE_ALT, x=0.0, y=0.0, z=0.0),
        )
    )
    with fake_rig("ardupilot", mission=rtl) as rig:
        daemon = rig.daemon(once=True, blocked_policy="error")
        assert daemon.run() == 2
        assert rig.mock.completed == []  # nothing uploaded
    warnings = [t.text for t in daemon.stats.texts if t.severity == 4]
    assert warnings == ["QuickNav: leg to item 3 crosses tower; unchanged"]
    with fake_rig("ardupilot", mission=rtl) as rig:
        daemon = rig.daemon(once=True)  # warn (default): checked, warned, nothing to upload
        assert daemon.run() == 0
        assert rig.mock.completed == []
    assert [t.text for t in daemon.stats.texts if t.severity == 4] == ["QuickNav: leg to item 3 crosses tower"]


def test_the_config_key_takes_the_three_words_and_nothing_else(tmp_path: Path) -> None:
    config = tmp_path / "daemon.yaml"
    config.write_text("connect: udpin:0.0.0.0:14550\nobstacles: [a.yaml]\nblocked_policy: strict\n")
    assert load_settings({}, config_path=config).blocked_policy == "strict"
    config.write_text("connect: udpin:0.0.0.0:14550\nobstacles: [a.yaml]\nblocked_policy: ignore\n")
    with pytest.raises(ConfigError, match="blocked_policy"):
        load_settings({}, config_path=config)
