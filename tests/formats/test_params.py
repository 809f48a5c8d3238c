"""Vehicle parameter files: ArduPilot .param (Mission Planner, MAVProxy) and QGroundControl .params."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.errors import ParamFileError, UserInputError
from quicknav_mav.flight import Vehicle
from quicknav_mav.formats.params import guess_vehicle, parse_params, read_params

MISSIONS = Path(__file__).resolve().parents[2] / "missions"

MISSION_PLANNER = "#NOTE: 2024-05-01 Frame : QUAD\nWPNAV_RADIUS,350\nWPNAV_SPEED,750.5\nFRAME_CLASS,1\n"
MAVPROXY = (
    "WPNAV_RADIUS     350.000000\nWPNAV_SPEED\t750.5   # fast survey\n\n# a comment line\nRTL_ALT 1500\n"
)
QGC = (
    "# Onboard parameters for Vehicle 1\n#\n# Stack: PX4 Pro\n# Vehicle: Multi-Rotor\n#\n"
    "# Vehicle-Id Component-Id Name Value Type\n"
    "1\t1\tNAV_ACC_RAD\t2.000000000000000000\t9\n"
    "1\t1\tSYS_AUTOSTART\t4001\t6\n"
    "1\t100\tCAM_SOMETHING\t7\t6\n"
    "2\t1\tNAV_ACC_RAD\t9\t9\n"
)


def test_mission_planner_layout() -> None:
    params = parse_params(MISSION_PLANNER, source="mp.param")
    assert params.layout == "ardupilot"
    assert dict(params.values) == {"WPNAV_RADIUS": 350.0, "WPNAV_SPEED": 750.5, "FRAME_CLASS": 1.0}


def test_mavproxy_layout_with_comments_tabs_and_blank_lines() -> None:
    params = parse_params(MAVPROXY, source="mp.parm")
    assert dict(params.values) == {"WPNAV_RADIUS": 350.0, "WPNAV_SPEED": 750.5, "RTL_ALT": 1500.0}


def test_windows_line_endings_and_bom() -> None:
    params = parse_params("\ufeff" + MISSION_PLANNER.replace("\n", "\r\n"), source="win.param")
    assert params.values["WPNAV_SPEED"] == 750.5


def test_qgc_layout_keeps_the_first_vehicles_autopilot_only() -> None:
    params = parse_params(QGC, source="px4.params")
    assert params.layout == "qgc"
    assert params.stack == "PX4 Pro"
    assert params.vehicle_kind == "Multi-Rotor"
    # component 100 (a camera) and vehicle 2 are not this autopilot's parameters
    assert dict(params.values) == {"NAV_ACC_RAD": 2.0, "SYS_AUTOSTART": 4001.0}


def test_shipped_examples_read() -> None:
    copter = read_params(MISSIONS / "P.param")
    assert copter.values["WPNAV_RADIUS"] == 200.0
    assert guess_vehicle(copter) is Vehicle.COPTER
    px4 = read_params(MISSIONS / "px4-mc.params")
    assert px4.values["NAV_ACC_RAD"] == 2.0
    assert guess_vehicle(px4) is Vehicle.PX4_MC


@pytest.mark.parametrize(
    ("text", "line", "field", "words"),
    [
        ("WPNAV_RADIUS,abc\n", 1, "value", "not a number"),
        ("WPNAV_RADIUS,nan\n", 1, "value", "not a finite number"),
        ("WPNAV_RADIUS,inf\n", 1, "value", "not a finite number"),
        ("\nWPNAV-RADIUS,2\n", 2, "name", "not a parameter name"),
        ("A_VERY_LONG_PARAMETER_NAME,2\n", 1, "name", "at most 16"),
        ("WPNAV_RADIUS,200,300\n", 1, None, "got 3 field(s)"),
        ("WPNAV_RADIUS\n", 1, None, "got 1 field(s)"),
        ("WPNAV_RADIUS,200\nWPNAV_RADIUS,300\n", 2, "name", "set twice"),
        ("@include base.parm\n", 1, None, "MAVProxy directives"),
        ("1\t1\tNAV_ACC_RAD\t2\t12\n", 1, "type", "not a MAV_PARAM_TYPE"),
        ("1\t1\tSYS_AUTOSTART\t4001.5\t6\n", 1, "value", "not a whole number"),
        ("1\t1\tNAV_ACC_RAD\t2\t9\nNAV_DLL_ACT 0\n", 2, None, "expected 5 tab-separated fields"),
        ("WPNAV_RADIUS,200\n1\t1\tNAV_ACC_RAD\t2\t9\n", 2, None, "QGroundControl line"),
    ],
)
def test_malformed_lines_name_file_line_and_field(
    text: str, line: int, field: str | None, words: str
) -> None:
    with pytest.raises(ParamFileError) as caught:
        parse_params(text, source="bad.param")
    error = caught.value
    assert error.path == "bad.param"
    assert error.line == line
    assert error.field == field
    assert words in error.message
    assert str(error).startswith("bad.param line")


def test_the_same_value_twice_is_accepted() -> None:
    assert parse_params("RTL_ALT,1500\nRTL_ALT,1500\n").values["RTL_ALT"] == 1500.0


@pytest.mark.parametrize("text", ["", "\n\n", "# only comments\n#\n"])
def test_a_file_without_parameters_is_refused(text: str) -> None:
    with pytest.raises(ParamFileError, match="no parameters"):
        parse_params(text, source="empty.param")


def test_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match="no such file"):
        read_params(tmp_path / "missing.param")
    with pytest.raises(UserInputError, match="directory"):
        read_params(tmp_path)
    binary = tmp_path / "binary.param"
    binary.write_bytes(b"WPNAV\x80\x81,2\n")  # not UTF-8, and no byte order mark
    with pytest.raises(UserInputError, match="not UTF-8"):
        read_params(binary)


def test_guess_vehicle_from_parameters_and_header() -> None:
    assert guess_vehicle(parse_params("NAVL1_PERIOD,17\n")) is Vehicle.PLANE
    assert guess_vehicle(parse_params("TURN_RADIUS 0.9\n")) is Vehicle.ROVER
    assert guess_vehicle(parse_params("NPFG_PERIOD 10\n")) is Vehicle.PX4_FW
    assert guess_vehicle(parse_params("RTL_ALT,1500\n")) is None
    # a VTOL has both kinds: ambiguous, never guessed
    assert guess_vehicle(parse_params("MPC_XY_CRUISE 5\nNPFG_PERIOD 10\n")) is None
    fixed = QGC.replace("Multi-Rotor", "Fixed Wing")
    assert guess_vehicle(parse_params(fixed)) is Vehicle.PX4_FW
