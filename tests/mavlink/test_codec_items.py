"""Mission items <-> MISSION_ITEM_INT: exact scaling, None <-> NaN, and the flavour numbering."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.errors import InvalidMissionError
from quicknav_mav.mavlink.codec import (
    Flavour,
    MavCodec,
    f32,
    item_from_wire,
    item_to_wire,
    mission_from_wire,
    mission_to_wire,
    shortest_f32,
)
from quicknav_mav.mavlink.messages import INT32_UNSET, MissionItemInt
from quicknav_mav.mission.model import Command, Frame, Mission, MissionItem, MissionType

T = {"target_system": 1, "target_component": 1}


def wp(lat: float, lon: float, alt: float = 10.0, **changes) -> MissionItem:
    return MissionItem(
        command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL_RELATIVE_ALT_INT, x=lat, y=lon, z=alt, **changes
    )


def jump(target: int, repeat: int = 1) -> MissionItem:
    return MissionItem(
        command=Command.DO_JUMP, frame=Frame.MISSION, param1=float(target), param2=float(repeat)
    )


def through_bytes(item: MissionItemInt) -> MissionItemInt:
    (decoded,) = MavCodec(1, 1).feed(MavCodec(255, 190).encode(item))
    assert isinstance(decoded, MissionItemInt)
    return decoded


@settings(max_examples=200, deadline=None)
@given(
    lat_e7=st.integers(-900_000_000, 900_000_000),
    lon_e7=st.integers(-1_800_000_000, 1_800_000_000),
)
def test_seven_decimal_positions_survive_exactly(lat_e7: int, lon_e7: int) -> None:
    lat, lon = lat_e7 / 1e7, lon_e7 / 1e7
    wire = item_to_wire(wp(lat, lon), 1, **T)
    assert (wire.x, wire.y) == (lat_e7, lon_e7)  # x_e7 = round(lat * 1e7), exactly
    back = item_from_wire(through_bytes(wire))
    assert (back.x, back.y) == (lat, lon)


@settings(max_examples=200, deadline=None)
@given(value=st.floats(allow_nan=False, allow_infinity=False, width=32))
def test_float32_values_decode_to_their_shortest_decimal(value: float) -> None:
    shortest = shortest_f32(value)
    assert f32(shortest) == f32(value)
    assert len(repr(shortest)) <= len(repr(f32(value)))
    assert shortest_f32(shortest) == shortest


@settings(max_examples=200, deadline=None)
@given(value=st.floats(-3.4e38, 3.4e38))
def test_the_shortest_decimal_is_the_same_from_the_cache(value: float) -> None:
    # A float64 first, then its float32 (remembered now), then the float64 again: one answer.
    first = shortest_f32(value)
    assert f32(first) == f32(value)
    assert shortest_f32(f32(value)) == first == shortest_f32(value)
    assert shortest_f32(float(int(value))) == f32(float(int(value))) or abs(value) > 2**24


def test_typed_decimals_come_back_as_typed() -> None:
    item = wp(47.3977419, 8.5455938, 12.3, param1=0.1, param4=-33.3)
    back = item_from_wire(through_bytes(item_to_wire(item, 1, **T)))
    assert (back.param1, back.param4, back.z) == (0.1, -33.3, 12.3)


def test_none_is_nan_in_floats_and_int32_max_in_x_y() -> None:
    item = wp(1.0, 2.0, param1=None, param4=None).with_changes(x=None, y=None, z=None)
    wire = item_to_wire(item, 1, **T)
    assert math.isnan(wire.param1) and math.isnan(wire.param4) and math.isnan(wire.z)
    assert wire.x == INT32_UNSET and wire.y == INT32_UNSET
    back = item_from_wire(through_bytes(wire))
    assert (back.param1, back.param4, back.x, back.y, back.z) == (None, None, None, None, None)


def test_local_frames_scale_metres_by_1e4_and_mission_frame_is_raw() -> None:
    local = MissionItem(command=16, frame=Frame.LOCAL_ENU, x=12.3456, y=-0.0001, z=5.0)
    wire = item_to_wire(local, 1, **T)
    assert (wire.x, wire.y) == (123456, -1)
    assert item_from_wire(wire).x == 12.3456
    raw = MissionItem(command=183, frame=Frame.MISSION, x=7.0, y=-3.0, z=0.0)
    assert (item_to_wire(raw, 1, **T).x, item_to_wire(raw, 1, **T).y) == (7, -3)


def test_values_the_wire_cannot_carry_are_refused_with_the_item_and_field() -> None:
    with pytest.raises(InvalidMissionError, match="item 4, field x: 0.5 is not a whole number"):
        item_to_wire(MissionItem(command=183, frame=Frame.MISSION, x=0.5), 4, **T)
    with pytest.raises(InvalidMissionError, match="field y.*out of range"):
        item_to_wire(MissionItem(command=16, frame=Frame.LOCAL_NED, x=0.0, y=1e6), 2, **T)
    with pytest.raises(InvalidMissionError, match="field param2.*float32"):
        item_to_wire(MissionItem(command=16, param2=1e300), 2, **T)


def test_legacy_items_are_sent_as_float_mission_item_and_read_back() -> None:
    wire = item_to_wire(wp(-35.25, 149.5), 3, **T)
    frame = MavCodec(1, 1).encode(MissionItemInt(**{**_fields(wire), "legacy": True}))
    assert frame[7] == 39  # MISSION_ITEM
    (decoded,) = MavCodec(255, 190).feed(frame)
    assert decoded.legacy and (decoded.x, decoded.y) == (wire.x, wire.y)  # type: ignore[attr-defined]


def _fields(message: MissionItemInt) -> dict:
    return {name: getattr(message, name) for name in message.__dataclass_fields__}


MISSION = Mission(
    home=wp(-35.36, 149.16, 584.0).with_changes(frame=Frame.GLOBAL),
    items=(
        wp(-35.361, 149.161),  # seq 1
        wp(-35.362, 149.162),  # seq 2
        MissionItem(
            command=Command.DO_SET_ROI, frame=Frame.MISSION, param1=2.0, param2=2.0
        ),  # seq 3 looks at 2
        jump(1, 3),  # seq 4 jumps to 1
    ),
)


def test_ardupilot_sends_home_at_seq_0_and_jumps_as_they_are() -> None:
    wire = mission_to_wire(MISSION, Flavour.ARDUPILOT, **T)
    assert [w.seq for w in wire] == [0, 1, 2, 3, 4]
    assert wire[0].x == -353600000 and wire[0].z == 584.0
    assert wire[4].param1 == 1.0 and wire[3].param2 == 2.0
    assert [w.current for w in wire] == [1, 0, 0, 0, 0]
    back = mission_from_wire(wire, Flavour.ARDUPILOT, MissionType.MISSION)
    assert back.home is not None and back.home.x == -35.36
    assert [i.wire_fields() for i in back.items] == [i.wire_fields() for i in MISSION.items]


def test_px4_has_no_home_and_shifts_seq_references_by_one() -> None:
    wire = mission_to_wire(MISSION, Flavour.PX4, **T)
    assert [w.seq for w in wire] == [0, 1, 2, 3]
    assert wire[0].x == -353610000  # the first item, not home
    assert wire[3].param1 == 0.0  # DO_JUMP to model seq 1 is wire seq 0
    assert wire[2].param2 == 1.0  # ROI waypoint index shifted too
    assert wire[2].param1 == 2.0  # ...but not its mode
    assert [w.current for w in wire] == [1, 0, 0, 0]
    back = mission_from_wire(wire, Flavour.PX4, MissionType.MISSION)
    assert back.home is None
    assert [i.wire_fields() for i in back.items] == [i.wire_fields() for i in MISSION.items]


def test_px4_refuses_a_jump_to_home() -> None:
    with pytest.raises(InvalidMissionError, match="DO_JUMP to the home slot"):
        mission_to_wire(Mission(items=(wp(1, 2), jump(0))), Flavour.PX4, **T)


def test_ardupilot_without_home_uses_the_given_home_then_a_placeholder() -> None:
    bare = Mission(items=(wp(1, 2),))
    vehicle_home = wp(5, 6, 100)
    assert mission_to_wire(bare, Flavour.ARDUPILOT, home=vehicle_home, **T)[0].x == 50_000_000
    placeholder = mission_to_wire(bare, Flavour.ARDUPILOT, **T)[0]
    assert (placeholder.command, placeholder.x, placeholder.y) == (16, 0, 0)


@pytest.mark.parametrize("flavour", list(Flavour))
@pytest.mark.parametrize("mission_type", [MissionType.FENCE, MissionType.RALLY])
def test_fence_and_rally_never_carry_home(flavour: Flavour, mission_type: MissionType) -> None:
    command = 5100 if mission_type == MissionType.RALLY else 5003
    items = tuple(
        MissionItem(
            command=command,
            frame=Frame.GLOBAL,
            param1=50.0,
            x=1.0 + i,
            y=2.0,
            z=0.0,
            mission_type=mission_type,
        )
        for i in range(3)
    )
    fence = Mission(items=items, mission_type=mission_type)
    wire = mission_to_wire(fence, flavour, **T)
    assert [w.seq for w in wire] == [0, 1, 2] and {w.current for w in wire} == {0}
    assert all(w.mission_type == mission_type for w in wire)
    back = mission_from_wire(wire, flavour, mission_type)
    assert back.home is None and [i.wire_fields() for i in back.items] == [i.wire_fields() for i in items]


def test_flavour_from_heartbeat_autopilot() -> None:
    assert Flavour.from_autopilot(3) is Flavour.ARDUPILOT
    assert Flavour.from_autopilot(12) is Flavour.PX4
    assert Flavour.from_autopilot(0) is Flavour.PX4  # the spec's numbering
