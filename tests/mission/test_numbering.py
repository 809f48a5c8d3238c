"""The numbering context: what texts call an item, and which WPL files need an offset."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.formats.waypoints import dump_waypoints, parse_waypoints, row_offset
from quicknav_mav.mission.legs import Leg, LegKind
from quicknav_mav.mission.model import Mission, MissionItem, Position
from quicknav_mav.mission.numbering import WPL_WITHOUT_HOME, numbered_as, offset, shown

P = Position(lat_deg=1.0, lon_deg=2.0, alt_m=10.0, alt_frame=3)


def _item(command: int) -> MissionItem:
    return MissionItem(command=command, frame=3, x=1.0, y=2.0, z=10.0)


@given(st.integers(0, 10_000), st.integers(-1, 1))
def test_shown_adds_the_offset_only_inside_the_block(seq: int, by: int) -> None:
    assert shown(seq) == seq
    with numbered_as(by):
        assert shown(seq) == seq + by
        assert offset() == by
    assert shown(seq) == seq and offset() == 0


def test_the_offset_is_undone_when_the_block_raises() -> None:
    with pytest.raises(RuntimeError), numbered_as(WPL_WITHOUT_HOME):
        raise RuntimeError("a rewrite that fails")
    assert offset() == 0


def test_leg_labels_follow_the_numbering_and_name_home() -> None:
    jump = Leg(kind=LegKind.JUMP, from_seq=5, to_seq=2, start=P, end=P, via_seq=6, jumps=(6,))
    first = Leg(kind=LegKind.TRANSIT, from_seq=0, to_seq=1, start=P, end=P)
    back = Leg(kind=LegKind.RETURN, from_seq=4, to_seq=0, start=P, end=P, via_seq=5)
    assert (jump.label, first.label, back.label) == ("5 -> 2 (jump 6)", "0 -> 1", "4 -> home (RTL 5)")
    with numbered_as(WPL_WITHOUT_HOME):
        assert (jump.label, first.label, back.label) == ("4 -> 1 (jump 5)", "home -> 0", "3 -> home (RTL 4)")


@pytest.mark.parametrize(
    ("mission", "expected"),
    [
        (Mission(items=(_item(22), _item(16)), home=_item(16)), 0),  # a home row
        (Mission(items=(_item(22), _item(16))), WPL_WITHOUT_HOME),  # PX4-style: rows from 0
        (Mission(items=(_item(16), _item(16))), 0),  # written with the placeholder home row
        (Mission(), 0),
    ],
)
def test_row_offset_is_the_file_rows_minus_the_seq(mission: Mission, expected: int) -> None:
    assert row_offset(mission) == expected
    # What the file holds: the first item (seq 1) is on the row whose INDEX is 1 + offset.
    text = dump_waypoints(mission)
    rows = {int(r.split("\t")[0]): r.split("\t") for r in text.splitlines()[1:] if not r.startswith("#")}
    if mission.items:
        assert rows[1 + expected][3] == str(mission.items[0].command)
        assert row_offset(parse_waypoints(text)) == expected
