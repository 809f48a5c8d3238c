"""Mission invariants and the seq-reference table."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

from quicknav_mav.errors import InvalidMissionError
from quicknav_mav.mission.model import ComplexBlock, Mission, MissionItem, MissionType
from quicknav_mav.mission.validate import (
    FENCE_COMMANDS,
    seq_references,
    shift_seq_references,
    validate_mission,
)
from tests.mission.strategies import missions


def wp(lat: float = -35.0, lon: float = 149.0, **kw: object) -> MissionItem:
    return MissionItem(command=16, x=lat, y=lon, z=10.0, **kw)  # type: ignore[arg-type]


def jump(target: float | None, repeat: float | None = 1.0) -> MissionItem:
    return MissionItem(command=177, frame=2, param1=target, param2=repeat)


def fails(mission: Mission, item: int, field: str, text: str) -> None:
    with pytest.raises(InvalidMissionError) as caught:
        validate_mission(mission)
    assert (caught.value.item, caught.value.field) == (item, field)
    assert text in str(caught.value)
    assert f"item {item}" in str(caught.value)


def test_seq_references_table() -> None:
    assert seq_references(jump(2)) == ("param1",)
    assert seq_references(MissionItem(command=201, param1=2.0, param2=3.0)) == ("param2",)
    assert seq_references(MissionItem(command=201, param1=3.0, param2=3.0)) == ()  # ROI LOCATION mode
    assert seq_references(MissionItem(command=224, param1=4.0)) == ("param1",)
    assert seq_references(MissionItem(command=224, param1=-1.0)) == ()  # "the current item"
    assert seq_references(MissionItem(command=601, param1=4.0)) == ()  # DO_JUMP_TAG holds a tag
    assert seq_references(wp()) == ()


def test_shift_moves_only_references() -> None:
    moved = shift_seq_references(jump(2.0, 3.0), 1)
    assert (moved.param1, moved.param2) == (3.0, 3.0)
    assert shift_seq_references(jump(None), 1).param1 is None
    item = wp()
    assert shift_seq_references(item, 5) is item


def test_valid_mission_passes() -> None:
    validate_mission(Mission(items=(wp(), wp(), jump(1, -1)), home=wp()))


# Generating a mission is slow under load; the health check would fail the run for the machine.
@settings(max_examples=100, suppress_health_check=[HealthCheck.too_slow])
@given(missions())
def test_generated_missions_pass(mission: Mission) -> None:
    validate_mission(mission)


def test_jump_to_missing_item() -> None:
    fails(
        Mission(items=(wp(), jump(7))),
        2,
        "param1",
        "jump target 7 does not exist; the mission has items 1..2",
    )


def test_jump_to_home_is_rejected_like_ardupilot() -> None:
    fails(Mission(items=(wp(), jump(0))), 2, "param1", "home slot")


def test_jump_without_target_or_with_fraction() -> None:
    fails(Mission(items=(wp(), jump(None))), 2, "param1", "unset")
    fails(Mission(items=(wp(), jump(1.5))), 2, "param1", "not a whole number")


def test_jump_repeat_count() -> None:
    fails(Mission(items=(wp(), jump(1, -2))), 2, "param2", "repeat count")
    fails(Mission(items=(wp(), jump(1, None))), 2, "param2", "repeat count")


def test_roi_waypoint_index() -> None:
    roi = MissionItem(command=201, frame=3, param1=2.0, param2=9.0, x=-35.0, y=149.0)
    fails(Mission(items=(wp(), roi)), 2, "param2", "ROI waypoint index 9")


def test_latitude_and_longitude_ranges() -> None:
    fails(Mission(items=(wp(lat=91.0),)), 1, "x", "latitude 91.0 is outside -90..90")
    fails(Mission(items=(wp(lon=-180.5),)), 1, "y", "longitude -180.5 is outside -180..180")


def test_nan_position_of_a_destination() -> None:
    fails(Mission(items=(wp(lat=None, lon=None),)), 1, "x", "cannot fly there")  # type: ignore[arg-type]
    fails(Mission(items=(wp(lat=None),)), 1, "x", "latitude is unset")  # type: ignore[arg-type]


def test_nan_position_of_a_non_destination_is_allowed() -> None:
    roi = MissionItem(command=195, frame=3, x=None, y=None)
    validate_mission(Mission(items=(wp(), roi)))


def test_unknown_frame_for_located_command() -> None:
    fails(Mission(items=(MissionItem(command=16, frame=42, x=1.0, y=1.0),)), 1, "frame", "frame 42")


def test_local_frames_are_not_range_checked() -> None:
    validate_mission(Mission(items=(MissionItem(command=16, frame=1, x=500.0, y=-900.0),)))


def test_fence_command_in_mission_list() -> None:
    fence_item = MissionItem(command=5001, frame=0, param1=3.0, x=1.0, y=1.0)
    fails(Mission(items=(wp(), fence_item)), 2, "command", "read the file as a fence file")


def test_non_fence_command_in_fence_list() -> None:
    item = MissionItem(command=16, x=1.0, y=1.0, mission_type=MissionType.FENCE)
    fails(Mission(items=(item,), mission_type=MissionType.FENCE), 1, "command", "fence commands")
    assert 5005 in FENCE_COMMANDS


def test_rally_list() -> None:
    item = MissionItem(command=16, x=1.0, y=1.0, mission_type=MissionType.RALLY)
    fails(Mission(items=(item,), mission_type=MissionType.RALLY), 1, "command", "NAV_RALLY_POINT")


def test_home_command() -> None:
    with pytest.raises(InvalidMissionError, match="home item has command 22"):
        validate_mission(Mission(items=(), home=MissionItem(command=22)))


def test_block_items_must_be_contiguous() -> None:
    block = ComplexBlock(kind="survey", json_text="{}")
    split = Mission(items=(wp(block=0), wp(), wp(block=0)), blocks=(block,))
    fails(split, 3, "block", "contiguous")


def test_block_without_items() -> None:
    with pytest.raises(InvalidMissionError, match="complex item 0 .survey. has no items"):
        validate_mission(Mission(items=(wp(),), blocks=(ComplexBlock(kind="survey", json_text="{}"),)))
