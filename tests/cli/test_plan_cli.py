"""``quicknav-mav plan``: output formats, plots and one-line errors for bad scenarios."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from quicknav_mav.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "missions" / "scenarios"
FIG2 = str(SCENARIOS / "figure2.json")
FIG4 = str(SCENARIOS / "figure4.json")


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(["plan", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_table_lists_every_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, FIG2, FIG4)
    assert status == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split()[:2] == ["scenario", "planner"]
    assert FIG2 in lines[1] and FIG4 in lines[2]
    assert "10.00" in lines[1] and "10.09" in lines[1]  # un-avoided and planned metres


def test_json_lines_carry_the_issue_fields(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, FIG2, FIG4, "--json", "--speed", "2")
    assert status == 0
    records = [json.loads(line) for line in out.splitlines()]
    assert [r["scenario"] for r in records] == [FIG2, FIG4]
    fig4 = records[1]
    for key in (
        "planner",
        "path",
        "length",
        "unavoided_length",
        "inserted",
        "detected",
        "fallback_legs",
        "planner_ms",
    ):
        assert key in fig4
    assert fig4["planner"] == "quicknav"
    assert fig4["path"] == [[0, 0], [4, -0.6], [6, -0.6], [10, 0], [8.3, 2.6], [4.7, 6.2], [0, 12]]
    assert [(i["obstacles"], i["corner"], i["leg"]) for i in fig4["inserted"]] == [
        (["O1"], 3, 0),
        (["O1"], 4, 0),
        (["O2"], 2, 1),
        (["O3"], 3, 1),
    ]
    assert fig4["detected"] == ["O1", "O2", "O3"] and fig4["fallback_legs"] == []
    assert fig4["flight_time"] == pytest.approx(fig4["length"] / 2)
    assert fig4["planner_ms"] >= 0


@pytest.mark.parametrize("planner", ["shortest", "bruteforce"])
def test_other_planners(capsys: pytest.CaptureFixture[str], planner: str) -> None:
    status, out, _ = run(capsys, str(SCENARIOS / "example.json"), "--json", "--planner", planner)
    record = json.loads(out)
    assert status == 0 and record["planner"] == planner
    assert record["length"] >= record["unavoided_length"]


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_plot_is_written_by_suffix(capsys: pytest.CaptureFixture[str], tmp_path: Path, suffix: str) -> None:
    target = tmp_path / f"route{suffix}"
    status, _, _ = run(capsys, FIG2, str(SCENARIOS / "example.json"), "--plot", str(target))
    assert status == 0
    data = target.read_bytes()
    assert data.startswith(b"\x89PNG") if suffix == ".png" else b"<svg" in data
    assert [p.name for p in tmp_path.iterdir()] == [target.name]  # no temporary file left


def test_plot_shows_merged_boxes_and_numbered_points(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    target = tmp_path / "route.svg"
    run(capsys, str(SCENARIOS / "example.json"), "--plot", str(target))
    svg = target.read_text()
    assert "merged" in svg  # the merged boxes are labelled with their obstacles
    assert "avoidance points" in svg and "straight route" in svg


def _write(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


BAD = {
    "syntax.json": ('{"p": 1, "waypoints": [[0, 0], [1, 1]],\n "obstacles": [}', "line 2"),
    "missing.json": ('{"p": 1, "waypoints": [[0, 0], [1, 1]]}', "missing key 'obstacles'"),
    "nan.json": ('{"p": 1, "waypoints": [[0, NaN], [1, 1]], "obstacles": []}', "finite"),
    "inf.json": ('{"p": 1, "waypoints": [[0, 0], [1e999, 1]], "obstacles": []}', "waypoints[1][0]"),
    "one.json": ('{"p": 1, "waypoints": [[0, 0]], "obstacles": []}', "at least two waypoints"),
    "inside.json": (
        '{"p": 1, "waypoints": [[0, 0], [5, 0.2], [9, 0]], "obstacles": [[5, 0], [5.5, 0.5]]}',
        "item 1: waypoint 1",
    ),
    "nop.json": ('{"waypoints": [[0, 0], [9, 0]], "obstacles": [[5, 0]]}', '"p"'),
    "typo.json": (
        '{"p": 1, "waypionts": [], "waypoints": [[0, 0], [9, 0]], "obstacles": []}',
        "unknown key 'waypionts'",
    ),
    "badobs.json": (
        '{"p": 1, "waypoints": [[0, 0], [9, 0]], "obstacles": [{"center": [5, 0], "half_size": -1}]}',
        "obstacles[0].half_size",
    ),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_scenarios_fail_with_one_line_naming_the_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str
) -> None:
    text, expected = BAD[name]
    path = _write(tmp_path, name, text)
    plot = tmp_path / "never.png"
    status, out, err = run(capsys, FIG2, path, "--plot", str(plot))
    assert status == 2
    assert out == "" and not plot.exists()  # nothing printed, nothing drawn
    assert len(err.strip().splitlines()) == 1
    assert path in err and expected in err


def test_waypoint_inside_names_every_obstacle(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = _write(tmp_path, "inside.json", BAD["inside.json"][0])
    _, _, err = run(capsys, path)
    assert "O1, O2" in err


def test_missing_file_and_bad_flags(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    status, _, err = run(capsys, str(tmp_path / "absent.json"))
    assert status == 2 and "absent.json" in err
    status, _, err = run(capsys, FIG2, "--plot", str(tmp_path / "out.pdf"))
    assert status == 2 and ".png or .svg" in err
    status, out, err = run(capsys, FIG2, "--plot", str(tmp_path / "no" / "such" / "dir.png"))
    assert status == 2 and "does not exist" in err and out == ""
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", FIG2, "--speed", "0"])
    assert exit_info.value.code == 2


def test_console_script_exit_status() -> None:
    script = Path(sys.executable).with_name("quicknav-mav")
    ok = subprocess.run([str(script), "plan", FIG2, "--json"], capture_output=True, text=True, check=False)
    assert ok.returncode == 0 and json.loads(ok.stdout)["length"] > 10
    bad = subprocess.run(
        [str(script), "plan", str(ROOT / "pyproject.toml")], capture_output=True, text=True, check=False
    )
    assert bad.returncode == 2
    assert "pyproject.toml" in bad.stderr and "Traceback" not in bad.stderr
