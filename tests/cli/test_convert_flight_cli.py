"""``convert --vehicle/--params``: planning for the path the vehicle flies, from the command line."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from quicknav_mav.cli import main

ROOT = Path(__file__).resolve().parents[2]
MISSIONS = ROOT / "missions"


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    for name in ("example.plan", "example-obstacles.yaml", "P.param", "px4-mc.params"):
        shutil.copy(MISSIONS / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _rows(out: str) -> dict[str, str]:
    """The report's leg rows by their first column (``1 -> 3``)."""
    return {m.group(1): line for line in out.splitlines() if (m := re.match(r"\s+(\d+ -> \d+)\s", line))}


def test_the_documented_command_prints_the_flown_clearance_of_every_rewritten_leg(
    work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(
        [
            "convert", "example.plan", "--obstacles", "example-obstacles.yaml",
            "--vehicle", "copter", "--params", "P.param", "-o", "out.plan",
        ]
    )  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0
    assert out.startswith("flight model: ArduCopter: WPNAV_RADIUS 200 cm (P.param)")
    assert "flown as copter (P.param): 0 leg(s) closer than the clearance" in out
    header = next(line for line in out.splitlines() if "leg (input seqs)" in line)
    assert header.rstrip().endswith("flown m")
    rows = _rows(out)
    rewritten = {leg: row for leg, row in rows.items() if " rewritten " in row}
    assert set(rewritten) == {"1 -> 3", "3 -> 5", "7 -> 8", "8 -> 11"}
    for row in rewritten.values():
        flown = row.split()[-2:]  # "0.07 grow"
        assert float(flown[0]) >= 0 and flown[1] in ("grow", "hold"), row
    assert "clearance-small" not in out  # the turns are planned for
    assert (work / "out.plan").exists()


def test_without_the_flight_options_the_report_is_as_before(
    work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["convert", "example.plan", "--obstacles", "example-obstacles.yaml", "-o", "out.plan"]) == 0
    out = capsys.readouterr().out
    assert "flight model" not in out and "flown" not in out


def test_a_generic_autopilot_has_no_flight_model_and_its_legs_stay_straight_lines(
    work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["convert", "example.plan", "--obstacles", "example-obstacles.yaml", "-o", "out.plan"]
    assert main([*args, "--vehicle", "generic"]) == 0
    out = capsys.readouterr().out
    assert "flight model" not in out and "flown" not in out
    assert main([*args, "--vehicle", "generic", "--params", "P.param"]) == 2
    err = capsys.readouterr().err
    assert "no flight model for vehicle 'generic'" in err and "Traceback" not in err, err


def test_the_vehicle_is_told_from_the_parameter_file(work: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["convert", "example.plan", "--obstacles", "example-obstacles.yaml", "--clearance", "2"]
    assert main([*args, "--params", "px4-mc.params", "-o", "px4.plan"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("flight model: PX4 multicopter:") and "flown as px4-mc (px4-mc.params)" in out


def test_firmware_defaults_are_said_so_and_a_leg_flown_too_close_is_warned(
    work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(["convert", "example.plan", "--obstacles", "example-obstacles.yaml", "--vehicle", "plane"]) == 0
    )
    out = capsys.readouterr().out
    assert out.startswith("flight model: ArduPlane with the firmware defaults (no parameters given)")
    # The tree's detour turns off at its box's corner, tighter than a plane can fly.
    assert "warning [flown-clearance]: leg 7 -> 8: the detour as the firmware flies it comes" in out
    assert re.search(r"^\s+7 -> 8\s.*\s-?\d+\.\d\d!", out, re.MULTILINE)  # "!" marks a leg flown too close
    # The mast's detour on the first leg is made flyable by growing it.
    assert re.search(r"^\s+1 -> 3\s.*\s\d+\.\d\d grow$", out, re.MULTILINE)


def test_policy_error_refuses_in_one_line_and_writes_nothing(
    work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = sorted(p.name for p in work.iterdir())
    status = main(
        [
            "convert", "example.plan", "--obstacles", "example-obstacles.yaml", "--vehicle", "plane",
            "--flight-policy", "error", "-o", "out.plan", "--report", "r.json",
        ]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "leg 5 -> 7:" in lines[0] and "refused (--flight-policy error)" in lines[0], (
        err
    )
    assert sorted(p.name for p in work.iterdir()) == before


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        (["--vehicle", "helicopter"], "--vehicle"),
        (["--params", "missing.param"], "missing.param"),
        (["--params", "bad.param"], "bad.param line 2, field value"),
        (["--params", "blank.param"], "add --vehicle"),
    ],
)
def test_bad_flight_options_are_one_line(
    work: Path, flags: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    (work / "bad.param").write_text("WPNAV_RADIUS,200\nWPNAV_SPEED,fast\n")
    (work / "blank.param").write_text("# nothing that names a vehicle\nRTL_ALT,1500\n")
    before = sorted(p.name for p in work.iterdir())
    assert (
        main(["convert", "example.plan", "--obstacles", "example-obstacles.yaml", *flags, "-o", "o.plan"])
        == 2
    )
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and expected in err and "Traceback" not in err, err
    assert sorted(p.name for p in work.iterdir()) == before


def test_the_json_report_has_the_flown_clearance_per_leg(
    work: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["convert", "example.plan", "--obstacles", "example-obstacles.yaml", "--vehicle", "copter"]
    assert main([*args, "--params", "P.param", "--clearance", "2", "-o", "o.plan", "--report", "r.json"]) == 0
    entry = json.loads((work / "r.json").read_text())["missions"][0]
    assert entry["flight"] == {
        "vehicle": "copter",
        "parameters": entry["flight"]["parameters"],
        "source": "P.param",
        "lever": "auto",
        "policy": "warn",
        "violations": 0,
        "search_m": 30.0,
    }
    assert "WPNAV_RADIUS 200 cm" in entry["flight"]["parameters"]
    for leg in entry["legs"]:
        flight = leg["flight"]
        assert set(flight) == {
            "min_clearance_m", "zone_id", "ok", "corners_cut", "lever", "grown_m",
            "moved_m", "why", "why_seq", "reach_m", "turn_radius_m",
        }  # fmt: skip
        assert flight["ok"] or flight["why"] in ("waypoint", "mission-leg", "blocked", "no-placement")
        if leg["status"] == "rewritten":
            assert flight["ok"] and flight["min_clearance_m"] >= 2.0 and flight["lever"] in ("grow", "hold")
