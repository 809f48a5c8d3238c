"""The daemon's flight record: lines written (``dump_record_line`` through ``LineLog``, as the
daemon appends them) and read back (``parse_flight_record``), a crash's partial line, and the
checked reading a report does (one error naming the file, the line and the field)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.errors import UserInputError
from quicknav_mav.formats.files import LineLog
from quicknav_mav.formats.flight_record import dump_record_line, parse_flight_record

POSITION = {"kind": "position", "t": 1_750_000_000.5, "lat": -35.36, "lon": 149.16, "alt": 20.0, "seq": 3,
            "mode": "auto"}  # fmt: skip
OBSTACLE = {"kind": "obstacle", "t": 1_750_000_001.0, "op": "add", "id": "crane-1", "half_size_m": 12.0,
            "lat": -35.361, "lon": 149.166}  # fmt: skip
REPLAN = {"kind": "replan", "t": 1_750_000_001.2, "latency_s": 0.21, "items_before": 7, "items_after": 9,
          "before": [[2, -35.36, 149.16]], "after": [[2, -35.36, 149.16], [3, -35.361, 149.165]]}  # fmt: skip
BLOCKED = {
    "kind": "blocked",
    "t": 1_750_000_002.0,
    "code": "vehicle-inside",
    "item": 3,
    "obstacles": ["crane-1"],
}


def test_lines_appended_through_the_line_log_read_back_by_kind_in_order(tmp_path: Path) -> None:
    path = tmp_path / "flight.jsonl"
    log = LineLog(path)
    for event in (POSITION, OBSTACLE, {**POSITION, "t": POSITION["t"] + 1}, REPLAN, BLOCKED):
        log.write_line(dump_record_line(event))
    log.close()
    again = LineLog(path)  # a restarted daemon appends; nothing is lost
    again.write_line(dump_record_line({**POSITION, "t": 5.0}))
    again.close()
    record = parse_flight_record(path.read_text(), path=str(path))
    assert [p["t"] for p in record.positions] == [POSITION["t"], POSITION["t"] + 1, 5.0]
    assert record.obstacles == [OBSTACLE]
    assert record.replans == [REPLAN]
    assert record.blocked == [BLOCKED]
    assert record.skipped == 0
    assert len(path.read_text().splitlines()) == 6


def test_a_line_is_compact_json_with_non_finite_numbers_as_null() -> None:
    line = dump_record_line({"kind": "replan", "latency_s": math.nan, "nested": {"a": [math.inf, 1.5]}})
    assert "\n" not in line and ", " not in line
    assert json.loads(line) == {"kind": "replan", "latency_s": None, "nested": {"a": [None, 1.5]}}


def test_a_partial_last_line_after_a_crash_is_skipped_and_counted() -> None:
    text = dump_record_line(POSITION) + "\n" + dump_record_line(OBSTACLE)[:25]
    record = parse_flight_record(text, path="flight.jsonl")
    assert record.positions == [POSITION]
    assert record.obstacles == []
    assert record.skipped == 1


def test_lines_of_unknown_kinds_and_json_that_is_not_an_object_are_left_out() -> None:
    text = "\n".join([json.dumps({"kind": "future", "t": 1}), "[1, 2]", "", json.dumps(POSITION)])
    record = parse_flight_record(text)
    assert record.positions == [POSITION]
    assert record.skipped == 1  # the list; the unknown kind is a newer writer's, not damage


@pytest.mark.parametrize(
    ("event", "field", "says"),
    [
        ({**POSITION, "lat": "x"}, "lat", '"x" is not a number'),
        ({k: v for k, v in POSITION.items() if k != "lon"}, "lon", "missing"),
        ({**POSITION, "t": None}, "t", "null is not a number"),
        ({**OBSTACLE, "op": 3}, "op", "3 is not a string"),
        ({**OBSTACLE, "half_size_m": True}, "half_size_m", "true is not a number"),
        ({**REPLAN, "after": [[1, 2]]}, "after", "is not a list of [seq, lat, lon]"),
        ({**REPLAN, "latency_s": None}, "latency_s", "null is not a number"),
        ({**BLOCKED, "obstacles": "crane-1"}, "obstacles", "is not a list"),
    ],
)
def test_a_report_reading_a_malformed_line_names_the_file_line_and_field(
    event: dict[str, Any], field: str, says: str
) -> None:
    text = dump_record_line(POSITION) + "\n" + json.dumps(event) + "\n"
    with pytest.raises(UserInputError) as caught:
        parse_flight_record(text, path="out/flight.jsonl")
    error = caught.value
    assert (error.path, error.line, error.field) == ("out/flight.jsonl", 2, field)
    assert says in str(error)
    assert str(error).startswith(f"out/flight.jsonl line 2, field {field}: ")
    parse_flight_record(text)  # without a path (no report asked): read as it is, no error


def test_optional_fields_may_be_null() -> None:
    removed = {"kind": "obstacle", "t": 3.0, "op": "remove", "id": "crane-1", "half_size_m": None, "lat": None,
               "lon": None}  # fmt: skip
    cleared = {**removed, "op": "clear", "id": None}
    unplaced = {**BLOCKED, "item": None}
    record = parse_flight_record("\n".join(json.dumps(e) for e in (removed, cleared, unplaced)), path="f")
    assert len(record.obstacles) == 2 and len(record.blocked) == 1


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**53), 2**53) | finite | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)


@given(
    fields=st.dictionaries(st.text(max_size=10).filter(lambda k: k not in ("kind", "t")), values, max_size=6),
    t=finite,
)
def test_any_event_written_reads_back_equal(fields: dict[str, Any], t: float) -> None:
    event = {**fields, "kind": "position", "t": t, "lat": 1.0, "lon": 2.0}
    line = dump_record_line(event)
    assert "\n" not in line  # one event, one line, whatever its strings hold
    assert parse_flight_record(line + "\n").positions == [event]
