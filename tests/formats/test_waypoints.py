"""QGC WPL 110: tolerant reading, the home-row rule, exact numbers, errors that name line and field."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import InvalidMissionError, UnsupportedItemError, WaypointsFormatError
from quicknav_mav.formats.numbers import format_number, parse_float, parse_int
from quicknav_mav.formats.waypoints import NO_HOME_MARKER, dump_waypoints, parse_waypoints
from quicknav_mav.mission.model import ComplexBlock, Mission, MissionItem, MissionType

HOME = "0\t1\t0\t16\t0\t0\t0\t0\t-35.3632621\t149.1652374\t584.09\t1"
WP = "1\t0\t3\t16\t0\t0\t0\t0\t-35.3629\t149.1651\t20\t1"


def text(*rows: str, newline: str = "\n") -> str:
    return newline.join(("QGC WPL 110", *rows)) + newline


def error(source: str, **kw: object) -> WaypointsFormatError:
    with pytest.raises(WaypointsFormatError) as caught:
        parse_waypoints(source, path="mission.txt", **kw)  # type: ignore[arg-type]
    return caught.value


def test_reads_home_and_items_exactly() -> None:
    mission = parse_waypoints(text(HOME, WP))
    assert mission.home is not None and mission.home.x == -35.3632621 and mission.home.current == 1
    assert mission.items[0].x == -35.3629 and mission.items[0].frame == 3


@pytest.mark.parametrize(
    "variant",
    [
        text(HOME, WP, newline="\r\n"),
        text(HOME.replace("\t", " "), WP.replace("\t", "    ")),
        "QGC WPL 110\n# a comment\n" + HOME + "\n\n# another\n" + WP,  # no final newline
        "\ufeffQGC WPL 110\r\n" + HOME + "\r\n" + WP + "\r\n",
        text(HOME.replace("\t0\t0\t0\t0\t", "\t0.000000\t0.000000\t0.000000\t0.000000\t"), WP),
    ],
    ids=["crlf", "spaces", "comments-no-final-newline", "bom", "decimals"],
)
def test_tolerant_reading(variant: str) -> None:
    assert parse_waypoints(variant) == parse_waypoints(text(HOME, WP))


def test_mission_planner_command_zero_home_row() -> None:
    mission = parse_waypoints(text("0\t1\t0\t0\t0\t0\t0\t0\t0\t0\t0\t1", WP))
    assert mission.home is not None and mission.home.command == 0
    assert mission.home_position is None  # 0, 0 is a placeholder
    assert len(mission.items) == 1


def test_file_without_home_row_shifts_jump_targets() -> None:
    takeoff = "0\t1\t3\t22\t0\t0\t0\t0\t0\t0\t10\t1"
    waypoint = "1\t0\t3\t16\t0\t0\t0\t0\t1\t2\t10\t1"
    jump_to_row_1 = "2\t0\t2\t177\t1\t3\t0\t0\t0\t0\t0\t1"
    mission = parse_waypoints(text(takeoff, waypoint, jump_to_row_1))
    assert mission.home is None
    assert [i.command for i in mission.items] == [22, 16, 177]
    assert mission.items[2].param1 == 2.0  # row 1 is seq 2 in the model
    assert mission.items[2].param2 == 3.0  # the repeat count is not a seq


def test_dump_without_home_makes_up_no_home_row() -> None:
    # A file without a home row (a PX4-style list starting with its takeoff) is written back so.
    mission = Mission(
        items=(MissionItem(command=22, z=10.0), MissionItem(command=177, frame=2, param1=1.0, param2=2.0))
    )
    out = dump_waypoints(mission)
    lines = out.splitlines()
    assert lines[1] == "0\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10\t1" and NO_HOME_MARKER not in out
    assert lines[2].split("\t")[4] == "0"  # the jump target in the file's own numbering: row 0
    assert parse_waypoints(out) == mission


def test_dump_without_home_starting_with_a_waypoint_marks_its_placeholder() -> None:
    # Row 0 holding a NAV_WAYPOINT reads as home in every reader: say there is none instead.
    mission = Mission(items=(MissionItem(command=16, x=1.0, y=2.0, z=10.0), MissionItem(command=177, param1=1.0)))
    lines = dump_waypoints(mission).splitlines()
    assert lines[:3] == ["QGC WPL 110", NO_HOME_MARKER, "0\t0\t0\t16\t0\t0\t0\t0\t0\t0\t0\t1"]
    assert lines[4].split("\t")[4] == "1"  # the jump target keeps its seq: the placeholder is seq 0
    assert parse_waypoints("\n".join(lines)) == mission


def test_placeholder_row_without_marker_is_a_real_home() -> None:
    mission = parse_waypoints(text("0\t0\t0\t16\t0\t0\t0\t0\t0\t0\t0\t1", WP))
    assert mission.home is not None


def test_empty_mission_is_the_header_alone() -> None:
    assert dump_waypoints(Mission()) == "QGC WPL 110\n"
    assert parse_waypoints("QGC WPL 110\n") == Mission()


def test_fence_list_is_written_from_row_zero() -> None:
    fence = Mission(
        items=tuple(
            MissionItem(command=5001, frame=0, param1=3.0, x=float(i), y=1.0, mission_type=MissionType.FENCE)
            for i in range(3)
        ),
        mission_type=MissionType.FENCE,
    )
    lines = dump_waypoints(fence).splitlines()
    assert lines[1].startswith("0\t0\t0\t5001\t3\t")
    assert parse_waypoints(dump_waypoints(fence), mission_type=MissionType.FENCE) == fence


def test_written_format() -> None:
    item = MissionItem(command=16, param1=None, param4=-0.0, x=-35.36326218, y=149.16523754, z=584.089966)
    out = dump_waypoints(Mission(items=(item,), home=MissionItem(command=16, frame=0, x=1.5, y=2.5, z=3.0)))
    assert out.endswith("\n") and "\r" not in out
    assert out.splitlines()[2] == "1\t0\t3\t16\tnan\t0\t0\t-0\t-35.36326218\t149.16523754\t584.089966\t1"


@pytest.mark.parametrize(
    "value", [-35.3632621, 149.16523754, 1e-7, 123456789.123, 0.1 + 0.2, 5e-324, 1e300, -0.0]
)
def test_numbers_round_trip_exactly(value: float) -> None:
    back = parse_float(format_number(value))
    assert back == value and str(back) == str(value)


def test_number_parsing_is_strict() -> None:
    assert parse_float("NaN") is None and parse_float("0") == 0.0 and parse_float("-.5") == -0.5
    for bad in ("1_000", "inf", "infinity", "0x10", "1,5", ""):
        with pytest.raises(ValueError):
            parse_float(bad)
    assert parse_int("3.000000") == 3
    with pytest.raises(ValueError):
        parse_int("3.5")


def test_missing_column_error_names_line_and_hint() -> None:
    err = error(text(HOME, "1\t0\t3\t16\t0\t0\t0\t0\t-35.3629\t149.1651\t20"))
    assert str(err) == (
        "mission.txt line 3, field columns: expected 12 tab-separated fields, got 11; check for a missing "
        "autocontinue column"
    )
    assert (err.path, err.line, err.field) == ("mission.txt", 3, "columns")


def test_seq_gap_names_line_and_field() -> None:
    err = error(text(HOME, WP.replace("1\t", "2\t", 1)))
    assert (err.line, err.field) == (3, "seq") and "1 is missing" in str(err)


def test_duplicate_seq_names_both_lines() -> None:
    err = error(text(HOME, WP, WP))
    assert (err.line, err.field) == (4, "seq") and "repeats line 3" in str(err)


@pytest.mark.parametrize(
    ("row", "field", "words"),
    [
        (WP.replace("-35.3629", "abc"), "x", "x (latitude) is 'abc'"),
        (WP.replace("-35.3629", "inf"), "x", "not a finite number"),
        (WP.replace("\t3\t16\t", "\t3.5\t16\t"), "frame", "not a whole number"),
        (WP.replace("\t3\t16\t", "\t3\t70000\t"), "command", "out of range"),
        (WP.replace("\t0\t3\t16", "\t-1\t3\t16"), "current", "out of range"),
    ],
)
def test_bad_values_name_the_field(row: str, field: str, words: str) -> None:
    err = error(text(HOME, row))
    assert (err.line, err.field) == (3, field) and words in str(err)


@pytest.mark.parametrize(
    ("source", "words"),
    [
        ("", "empty file"),
        ("QGC WPL 120\n", "'QGC WPL 120' is not supported"),
        ("-35.1,149.1,0,0\n", "comma-separated"),
        ("-35.1\t149.1\n", "legacy 'lat lon' fence"),
        ("RALLY 1 2 3 4 5 0\n", "MAVProxy rally"),
    ],
)
def test_header_errors(source: str, words: str) -> None:
    err = error(source)
    assert err.field == "header" and words in str(err)


def test_dump_refuses_an_unrecognisable_home() -> None:
    with pytest.raises(InvalidMissionError, match="home item has command 22"):
        dump_waypoints(Mission(home=MissionItem(command=22)))


def test_dump_refuses_opaque_blocks() -> None:
    placeholder = MissionItem(command=0, frame=2, block=0)
    mission = Mission(items=(placeholder,), blocks=(ComplexBlock(kind="StructureScan", json_text="{}"),))
    with pytest.raises(UnsupportedItemError, match="StructureScan"):
        dump_waypoints(mission)


def test_mission_type_is_given_by_the_caller() -> None:
    rally = parse_waypoints(text("0\t0\t3\t5100\t0\t0\t0\t0\t1\t2\t30\t0"), mission_type=MissionType.RALLY)
    assert rally.mission_type == MissionType.RALLY and rally.home is None
    assert rally.items[0].mission_type == MissionType.RALLY
