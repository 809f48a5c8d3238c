"""``peek_frame`` accepts exactly the datagrams the codec's fast path decodes as one transfer message.

The transfer client answers an item or a request from a peek at its bytes, before decoding it
(``connection.MavConnection.recv``). That is safe only if a peeked datagram always decodes, on
the codec's fast path, to exactly one message with the fields the peek read, and a datagram
that does not decode so is never peeked. The frames here are made by pymavlink itself (MAVLink 1
and 2, with MAVLink 2's trimmed trailing zeros), then corrupted, truncated, extended, signed or
concatenated.
"""

from __future__ import annotations

from typing import Any

from hypothesis import example, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as pymav

from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.frames import FramePeek, peek_frame
from quicknav_mav.mavlink.messages import Message, MissionItemInt, MissionRequest

u8 = st.integers(0, 255)
# Zeros are common, so that MAVLink 2 trims the payload's tail by various amounts.
small_u8 = st.one_of(st.just(0), u8)
u16 = st.one_of(st.just(0), st.integers(0, 65535))
i32 = st.one_of(st.just(0), st.integers(-(2**31), 2**31 - 1))
f32 = st.one_of(st.just(0.0), st.floats(width=32, allow_nan=False, allow_infinity=False))

ITEM_INT = st.builds(
    pymav.MAVLink_mission_item_int_message,
    target_system=small_u8, target_component=small_u8, seq=u16, frame=small_u8, command=u16,
    current=small_u8, autocontinue=small_u8, param1=f32, param2=f32, param3=f32, param4=f32,
    x=i32, y=i32, z=f32, mission_type=small_u8,
)  # fmt: skip
REQUEST_INT = st.builds(
    pymav.MAVLink_mission_request_int_message,
    target_system=small_u8, target_component=small_u8, seq=u16, mission_type=small_u8,
)  # fmt: skip
REQUEST = st.builds(
    pymav.MAVLink_mission_request_message,
    target_system=small_u8, target_component=small_u8, seq=u16, mission_type=small_u8,
)  # fmt: skip
TRANSFER = st.one_of(ITEM_INT, REQUEST_INT, REQUEST)
# Messages with a fast decoder that are not peeked (a COUNT, an ACK, the legacy float item) and
# one without (HEARTBEAT): the peek must say None for all of them.
OTHER = st.one_of(
    st.builds(pymav.MAVLink_mission_count_message, target_system=u8, target_component=u8, count=u16),
    st.builds(pymav.MAVLink_mission_ack_message, target_system=u8, target_component=u8, type=u8),
    st.builds(
        pymav.MAVLink_mission_item_message,
        target_system=u8,
        target_component=u8,
        seq=u16,
        frame=u8,
        command=u16,
        current=u8,
        autocontinue=u8,
        param1=f32,
        param2=f32,
        param3=f32,
        param4=f32,
        x=f32,
        y=f32,
        z=f32,
    ),  # fmt: skip
    st.builds(
        pymav.MAVLink_heartbeat_message,
        type=u8,
        autopilot=u8,
        base_mode=u8,
        custom_mode=st.just(0),
        system_status=u8,
        mavlink_version=st.just(3),
    ),  # fmt: skip
)


def pack(message: Any, *, src: tuple[int, int], mavlink1: bool, signed: bool = False) -> bytes:
    mav = pymav.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    if signed:
        mav.signing.secret_key = bytes(range(32))
        mav.signing.sign_outgoing = True
        mav.signing.link_id = 1
        mav.signing.timestamp = 1
    return bytes(message.pack(mav, force_mavlink1=mavlink1))


@st.composite
def datagrams(draw: st.DrawFn) -> bytes:
    """One frame, good or damaged, or two frames in one datagram."""
    src = (draw(u8), draw(u8))
    mavlink1 = draw(st.booleans())
    message = draw(st.one_of(TRANSFER, TRANSFER, OTHER))
    damage = draw(st.sampled_from(["none", "none", "flip", "truncate", "extend", "signed", "concat"]))
    signed = damage == "signed" and not mavlink1  # MAVLink 1 frames cannot be signed
    data = bytearray(pack(message, src=src, mavlink1=mavlink1, signed=signed))
    if damage == "flip":
        at = draw(st.integers(0, len(data) - 1))
        data[at] ^= draw(st.integers(1, 255))
    elif damage == "truncate":
        del data[draw(st.integers(0, len(data) - 1)) :]
    elif damage == "extend":
        data += draw(st.binary(min_size=1, max_size=4))
    elif damage == "concat":
        data += pack(draw(TRANSFER), src=src, mavlink1=draw(st.booleans()))
    return bytes(data)


def is_transfer(message: Message | None) -> bool:
    """An item (not the legacy float one) or an item request: what the client answers early."""
    if isinstance(message, MissionItemInt):
        return not message.legacy
    return isinstance(message, MissionRequest)


def peeked_fields(message: Message) -> FramePeek:
    m: Any = message
    return FramePeek(
        type(message), m.src_system, m.src_component, m.target_system, m.target_component, m.seq,
        m.mission_type,
    )  # fmt: skip


# A trimmed MAVLink 2 request (mission_type and target_component 0 cut off), a MAVLink 1 item,
# a request whose CRC byte is off by one, and two requests in one datagram.
TRIMMED = pack(pymav.MAVLink_mission_request_int_message(1, 0, 7, 0), src=(1, 1), mavlink1=False)
V1_ITEM = pack(
    pymav.MAVLink_mission_item_int_message(255, 190, 3, 3, 16, 0, 1, 0, 0, 0, 0, 1, 2, 3.0, 0),
    src=(1, 1),
    mavlink1=True,
)


@settings(max_examples=300, deadline=None)
@given(data=datagrams())
@example(data=TRIMMED)
@example(data=V1_ITEM)
@example(data=TRIMMED[:-1] + bytes([TRIMMED[-1] ^ 1]))
@example(data=TRIMMED + TRIMMED)
def test_peek_accepts_exactly_what_the_fast_path_decodes_as_one_transfer_message(data: bytes) -> None:
    fast = MavCodec(9, 9)._whole_frame(data)  # the fast path the client's recv takes
    peek = peek_frame(data)
    assert (peek is not None) == is_transfer(fast), (data.hex(), fast)
    if peek is None:
        return
    assert fast is not None
    assert peek == peeked_fields(fast)
    # The public scanner agrees: exactly one message, the whole datagram, the same fields.
    codec = MavCodec(9, 9)
    frames = codec.feed_frames(data)
    assert [frame for _, frame in frames] == [data]
    assert peeked_fields(frames[0][0]) == peek
    assert codec.stats.bad_frames == 0 and codec.stats.skipped_bytes == 0
    # Decoded from what the peek read (the client's receive path): the very same message.
    reader = MavCodec(9, 9)
    assert reader.peek(data) == peek
    assert reader.decode_peeked(data) == frames[0][0]
    assert reader.stats.messages == 1
    assert reader.decode_peeked(data) is None  # once: the next datagram must be peeked itself


def test_only_the_datagram_just_peeked_is_decoded_from_its_peek() -> None:
    codec = MavCodec(9, 9)
    assert codec.decode_peeked(V1_ITEM) is None  # nothing peeked yet
    assert codec.peek(V1_ITEM) is not None
    copy = bytes(bytearray(V1_ITEM))
    assert copy == V1_ITEM and copy is not V1_ITEM
    assert codec.decode_peeked(copy) is None  # the same bytes in another object: decoded as usual
    assert codec.peek(TRIMMED + TRIMMED) is None  # a datagram that is not one frame
    assert codec.decode_peeked(V1_ITEM) is None  # the earlier peek no longer counts


def test_the_examples_are_what_they_claim() -> None:
    """The pinned examples cover a trimmed frame, MAVLink 1, a bad CRC and a double datagram."""
    assert len(TRIMMED) < 12 + 5  # MISSION_REQUEST_INT's payload is 5 bytes untrimmed
    assert peek_frame(TRIMMED) == FramePeek(MissionRequest, 1, 1, 1, 0, 7, 0)
    assert peek_frame(V1_ITEM) == FramePeek(MissionItemInt, 1, 1, 255, 190, 3, 0)
    assert peek_frame(TRIMMED[:-1] + bytes([TRIMMED[-1] ^ 1])) is None
    assert peek_frame(TRIMMED + TRIMMED) is None
    assert len(MavCodec(9, 9).feed(TRIMMED + TRIMMED)) == 2  # decoded, but not as one message


def test_a_signed_frame_is_never_peeked() -> None:
    message = pymav.MAVLink_mission_request_int_message(1, 1, 4, 0)
    frame = pack(message, src=(1, 1), mavlink1=False, signed=True)
    assert frame[2] & 0x01
    assert peek_frame(frame) is None
    assert MavCodec(9, 9)._whole_frame(frame) is None  # it goes through pymavlink's check


def test_the_codec_does_not_peek_with_a_partial_frame_buffered_or_signing_on() -> None:
    item = pack(
        pymav.MAVLink_mission_item_int_message(255, 190, 3, 3, 16, 0, 1, 0, 0, 0, 0, 1, 2, 3.0, 0),
        src=(1, 1),
        mavlink1=False,
    )
    codec = MavCodec(255, 190)
    assert codec.peek(item) is not None
    assert codec.feed(item[:5]) == []  # half a frame now waits in the scanner
    assert codec.peek(item) is None  # the datagram would not decode as a frame on its own
    signing = MavCodec(255, 190)
    signing.mavlink_instance.signing.secret_key = bytes(32)
    assert signing.peek(item) is None  # pymavlink must check (and may refuse) it first
