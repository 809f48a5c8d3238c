"""The transfer fast paths against pymavlink itself: its own ``pack()`` and its own decoder.

``test_codec_fast`` compares the fast paths with the codec's pymavlink route (``to_pymavlink``
and ``from_pymavlink``). Here the reference is pymavlink's message classes, built field by
field, with none of our conversions between: every MAVLink 2 frame the fast path packs is the
bytes of pymavlink's ``pack()`` (zero-trimmed payload included), and every frame, packed by
pymavlink, that the client's receive path decodes (``peek`` + ``decode_peeked``, or ``feed``)
gives pymavlink's field values. MAVLink 1 has no extension fields; pymavlink's ``pack()`` keeps
the extension bytes in a MAVLink 1 frame, so there the reference is pymavlink's frame of the
base payload (the bytes a MAVLink 1 autopilot sends).
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as pymav

from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.codec_messages import V1_BASE_LEN
from quicknav_mav.mavlink.messages import (
    Message,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
)
from tests.mavlink.test_codec_fast import i32, u8, u16

# Zeros often, so that MAVLink 2's trimming of trailing zero bytes is exercised at every length.
f32s = st.one_of(st.just(0.0), st.floats(width=32, allow_nan=True, allow_infinity=True))
small = st.one_of(st.just(0), u8)

MESSAGES = st.one_of(
    st.builds(
        MissionItemInt,
        target_system=small,
        target_component=small,
        seq=u16,
        frame=small,
        command=u16,
        current=small,
        autocontinue=small,
        param1=f32s,
        param2=f32s,
        param3=f32s,
        param4=f32s,
        x=i32,
        y=i32,
        z=f32s,
        mission_type=small,
    ),  # fmt: skip
    st.builds(
        MissionRequest,
        target_system=small,
        target_component=small,
        seq=u16,
        mission_type=small,
        legacy=st.booleans(),
    ),  # fmt: skip
    st.builds(MissionCount, target_system=small, target_component=small, count=u16, mission_type=small),
    st.builds(MissionAck, target_system=small, target_component=small, result=small, mission_type=small),
    st.builds(MissionRequestList, target_system=small, target_component=small, mission_type=small),
    st.builds(MissionClearAll, target_system=small, target_component=small, mission_type=small),
)


def pymavlink_message(m: Message) -> pymav.MAVLink_message:
    """The same message as pymavlink's own class, field by field (no product code between)."""
    to = (m.target_system, m.target_component)  # type: ignore[attr-defined]
    if isinstance(m, MissionItemInt):
        return pymav.MAVLink_mission_item_int_message(
            *to, m.seq, m.frame, m.command, m.current, m.autocontinue,
            m.param1, m.param2, m.param3, m.param4, m.x, m.y, m.z, m.mission_type,
        )  # fmt: skip
    if isinstance(m, MissionRequest):
        kind = (
            pymav.MAVLink_mission_request_message if m.legacy else pymav.MAVLink_mission_request_int_message
        )
        return kind(*to, m.seq, m.mission_type)
    if isinstance(m, MissionCount):
        return pymav.MAVLink_mission_count_message(*to, m.count, m.mission_type)
    if isinstance(m, MissionAck):
        return pymav.MAVLink_mission_ack_message(*to, m.result, m.mission_type)
    if isinstance(m, MissionRequestList):
        return pymav.MAVLink_mission_request_list_message(*to, m.mission_type)
    assert isinstance(m, MissionClearAll)
    return pymav.MAVLink_mission_clear_all_message(*to, m.mission_type)


def pymavlink_frame(m: Message, seq: int, mavlink1: bool) -> bytes:
    mav = pymav.MAVLink(None, 7, 9)
    mav.seq = seq
    built = pymavlink_message(m)
    frame = bytes(built.pack(mav, force_mavlink1=mavlink1))
    if mavlink1:  # the base payload only (see the module docstring)
        mav.seq = seq
        base = V1_BASE_LEN[built.get_type()]
        frame = bytes(built._pack(mav, built.crc_extra, bytes(built._payload)[:base], force_mavlink1=True))
    return frame


def same_value(ours: object, theirs: object) -> bool:
    if isinstance(ours, float) and isinstance(theirs, float) and math.isnan(ours) and math.isnan(theirs):
        return True
    return ours == theirs


def agree(ours: Message, theirs: pymav.MAVLink_message) -> None:
    names = {"type": "result"}  # MISSION_ACK's ``type`` is our ``result``
    for field in theirs.get_fieldnames():
        value = getattr(theirs, field)
        assert same_value(getattr(ours, names.get(field, field)), value), (field, ours, theirs)
    assert (ours.src_system, ours.src_component) == (7, 9)


@settings(max_examples=400, deadline=None)
@given(message=MESSAGES, seq=u8, mavlink1=st.booleans())
def test_every_fast_frame_is_pymavlinks_own(message: Message, seq: int, mavlink1: bool) -> None:
    codec = MavCodec(7, 9, mavlink1=mavlink1)
    codec.mavlink_instance.seq = seq
    assert codec.encode(message) == pymavlink_frame(message, seq, mavlink1)


@settings(max_examples=400, deadline=None)
@given(message=MESSAGES, seq=u8, mavlink1=st.booleans())
def test_every_fast_decode_is_pymavlinks_decode(message: Message, seq: int, mavlink1: bool) -> None:
    frame = pymavlink_frame(message, seq, mavlink1)
    theirs = pymav.MAVLink(None, 1, 1).decode(bytearray(frame))
    (fed,) = MavCodec(1, 1).feed(frame)  # the scanner's fast path
    agree(fed, theirs)
    reader = MavCodec(1, 1)
    peek = reader.peek(frame)  # the client's receive path: items and requests only
    if isinstance(message, MissionItemInt | MissionRequest):
        assert peek is not None and (peek.seq, peek.target_system, peek.target_component) == (
            theirs.seq, theirs.target_system, theirs.target_component,
        )  # fmt: skip
        peeked = reader.decode_peeked(frame)
        assert peeked is not None
        agree(peeked, theirs)
    else:
        assert peek is None
