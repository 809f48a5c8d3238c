"""Laws of the mission model value objects."""

from __future__ import annotations

import dataclasses

import pytest

from quicknav_mav.errors import InvalidMissionError
from quicknav_mav.mission import (
    AltFrame,
    Command,
    ComplexBlock,
    Extras,
    FlightPlan,
    Frame,
    Mission,
    MissionItem,
    MissionType,
)


def wp(lat: float, lon: float, alt: float = 10.0) -> MissionItem:
    return MissionItem(command=Command.NAV_WAYPOINT, x=lat, y=lon, z=alt)


def test_items_are_frozen() -> None:
    item = wp(1.0, 2.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        item.x = 3.0  # type: ignore[misc]


def test_nan_is_refused_none_is_unset() -> None:
    with pytest.raises(InvalidMissionError, match="param4"):
        MissionItem(command=16, param4=float("nan"))
    assert MissionItem(command=16, param4=None).param4 is None


def test_unknown_command_and_frame_survive() -> None:
    item = MissionItem(command=31337, frame=42, param1=1.5)
    assert item.command == 31337 and item.frame == 42
    assert item.name == "CMD_31337"
    assert item.position is None


def test_position_only_for_located_commands_in_global_frames() -> None:
    assert wp(-35.0, 149.0).position is not None
    assert wp(-35.0, 149.0).position.alt_frame is AltFrame.RELATIVE  # type: ignore[union-attr]
    assert MissionItem(command=Command.DO_JUMP, x=1.0, y=2.0).position is None
    assert MissionItem(command=16, frame=Frame.LOCAL_NED, x=1.0, y=2.0).position is None


def test_seq_numbering_reserves_home() -> None:
    home = MissionItem(command=16, frame=Frame.GLOBAL, x=-35.0, y=149.0, z=584.0)
    mission = Mission(items=(wp(1, 2), wp(3, 4)), home=home)
    assert mission.item_at(0) is home
    assert mission.item_at(1).x == 1
    assert Mission.seq_of(0) == 1 and Mission.index_of(2) == 1
    assert mission.home_position is not None and mission.home_position.alt_frame is AltFrame.AMSL


def test_placeholder_home_is_no_home_position() -> None:
    mission = Mission(items=(), home=MissionItem(command=0, frame=0, x=0.0, y=0.0, z=0.0))
    assert mission.home_position is None


def test_mission_type_must_match() -> None:
    fence_item = MissionItem(command=5001, mission_type=MissionType.FENCE)
    with pytest.raises(InvalidMissionError, match="item 1"):
        Mission(items=(fence_item,))
    with pytest.raises(InvalidMissionError, match="fence"):
        FlightPlan(fence=Mission())


def test_block_index_checked() -> None:
    with pytest.raises(InvalidMissionError, match="complex item 0"):
        Mission(items=(MissionItem(command=16, block=0),))
    block = ComplexBlock("survey", "{}")
    assert Mission(items=(MissionItem(command=16, block=0),), blocks=(block,)).blocks == (block,)


def test_extras_keep_order_and_compare_exactly() -> None:
    extras = Extras.from_dict({"b": 1, "a": [1, None], "c": {"x": "y"}})
    assert list(extras) == ["b", "a", "c"]
    assert extras.to_dict() == {"b": 1, "a": [1, None], "c": {"x": "y"}}
    assert extras == Extras.from_dict({"b": 1, "a": [1, None], "c": {"x": "y"}})
    assert hash(MissionItem(command=16, extras=extras)) == hash(MissionItem(command=16, extras=extras))
    assert MissionItem(command=16, extras=extras).wire_fields() == MissionItem(command=16).wire_fields()
