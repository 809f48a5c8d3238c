"""The codec's fast paths give exactly what the pymavlink path gives: same bytes, same messages.

The transfer messages (MISSION_ITEM_INT and the legacy MISSION_ITEM, both item requests,
COUNT, ACK, REQUEST_LIST, CLEAR_ALL) are framed and unpacked without pymavlink objects. Each
test compares the fast path with pymavlink on the same input, for MAVLink 1 and 2.
"""

from __future__ import annotations

import math
import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as pymav
from pymavlink.generator.mavcrc import x25crc_slow

from quicknav_mav.errors import LocalProtocolError
from quicknav_mav.mavlink import codec as codec_module
from quicknav_mav.mavlink.codec import MavCodec, crc16_mcrf4xx
from quicknav_mav.mavlink.codec_messages import FAST_DECODERS, fast_encode
from quicknav_mav.mavlink.frames import _crc16_hqx
from quicknav_mav.mavlink.messages import (
    Message,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
)

u8 = st.integers(0, 255)
u16 = st.integers(0, 65535)
i32 = st.integers(-(2**31), 2**31 - 1)
f32s = st.floats(width=32, allow_nan=True, allow_infinity=True)

ITEMS = st.builds(
    MissionItemInt,
    target_system=u8, target_component=u8, seq=u16, frame=u8, command=u16, current=u8,
    autocontinue=u8, param1=f32s, param2=f32s, param3=f32s, param4=f32s, x=i32, y=i32, z=f32s,
    mission_type=u8,
)  # fmt: skip
MESSAGES = st.one_of(
    ITEMS,
    st.builds(
        MissionRequest,
        target_system=u8,
        target_component=u8,
        seq=u16,
        mission_type=u8,
        legacy=st.booleans(),
    ),  # fmt: skip
    st.builds(
        MissionCount,
        target_system=u8,
        target_component=u8,
        count=u16,
        mission_type=u8,
        opaque_id=st.integers(0, 2**32 - 1),
    ),  # fmt: skip
    st.builds(
        MissionAck,
        target_system=u8,
        target_component=u8,
        result=u8,
        mission_type=u8,
        opaque_id=st.integers(0, 2**32 - 1),
    ),  # fmt: skip
    st.builds(MissionRequestList, target_system=u8, target_component=u8, mission_type=u8),
    st.builds(MissionClearAll, target_system=u8, target_component=u8, mission_type=u8),
)


def same(a: Message, b: Message) -> bool:
    """Equal, with NaN equal to NaN (dataclass equality says NaN != NaN)."""
    return repr(a) == repr(b)


@settings(max_examples=100, deadline=None)
@given(data=st.binary(max_size=300), extra=u8)
def test_crc_is_pymavlinks_x25(data: bytes, extra: int) -> None:
    assert crc16_mcrf4xx(data, extra) == x25crc_slow(data + bytes([extra])).crc
    # The binascii route, used where fastcrc is missing, and a bytearray (the scanner's buffer).
    assert _crc16_hqx(data, extra) == crc16_mcrf4xx(bytearray(data), extra) == crc16_mcrf4xx(data, extra)


@settings(max_examples=300, deadline=None)
@given(message=MESSAGES, mavlink1=st.booleans(), seq=u8)
def test_fast_frames_are_byte_for_byte_pymavlinks(message: Message, mavlink1: bool, seq: int) -> None:
    assert fast_encode(message) is not None
    fast, slow = MavCodec(7, 9, mavlink1=mavlink1), MavCodec(7, 9, mavlink1=mavlink1)
    fast.mavlink_instance.seq = slow.mavlink_instance.seq = seq
    frame = fast.encode(message)
    assert frame == slow._pack(message)  # the pymavlink path, as it was before the fast one
    assert fast.mavlink_instance.seq == (seq + 1) % 256


@settings(max_examples=300, deadline=None)
@given(message=MESSAGES, mavlink1=st.booleans())
def test_fast_decoding_gives_the_pymavlink_paths_message(message: Message, mavlink1: bool) -> None:
    frame = MavCodec(7, 9, mavlink1=mavlink1).encode(message)
    (fast,) = MavCodec(1, 1).feed(frame)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(codec_module, "FAST_DECODERS", {})
        (slow,) = MavCodec(1, 1).feed(frame)
    assert same(fast, slow)
    assert (fast.src_system, fast.src_component, fast.mavlink_version) == (7, 9, 1 if mavlink1 else 2)


def test_a_legacy_mission_item_from_pymavlink_decodes_the_same_both_ways() -> None:
    mav = pymav.MAVLink(None, srcSystem=1, srcComponent=1)
    legacy = pymav.MAVLink_mission_item_message(
        255, 190, 2, 3, 16, 0, 1, 1.5, math.nan, 0, 0, -35.2500001, 149.5, 20.0, 0
    ).pack(mav)
    (fast,) = MavCodec(255, 190).feed(legacy)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(codec_module, "FAST_DECODERS", {})
        (slow,) = MavCodec(255, 190).feed(legacy)
    assert same(fast, slow) and isinstance(fast, MissionItemInt) and fast.legacy


def test_every_fast_decoder_uses_pymavlinks_crc_extra() -> None:
    for msgid, (crc_extra, size, _) in FAST_DECODERS.items():
        assert crc_extra == pymav.mavlink_map[msgid].crc_extra
        assert size >= pymav.mavlink_map[msgid].unpacker.size


def test_a_payload_longer_than_known_is_read_like_pymavlink() -> None:
    # A newer sender may append extensions we do not know: pymavlink reads the known prefix.
    request = MissionRequest(target_system=1, target_component=1, seq=300, mission_type=2)
    msgid, crc_extra, payload, _ = fast_encode(request)  # type: ignore[misc]
    codec = MavCodec(5, 6)
    longer = codec._frame(msgid, crc_extra, payload + b"\x07\x08", 4)
    (fast,) = MavCodec(1, 1).feed(longer)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(codec_module, "FAST_DECODERS", {})
        (slow,) = MavCodec(1, 1).feed(longer)
    assert same(fast, slow) and isinstance(fast, MissionRequest) and fast.seq == 300


def test_a_corrupted_fast_frame_is_a_counted_bad_frame() -> None:
    item = MissionItemInt(target_system=1, target_component=1, seq=4, frame=6, command=16, x=5)
    good = MavCodec(255, 190).encode(item)
    for position in range(1, len(good)):
        bad = bytearray(good)
        bad[position] ^= 0x10
        codec = MavCodec(1, 1)
        got = codec.feed(bytes(bad) + good)
        assert [m.seq for m in got] == [4], position  # type: ignore[attr-defined]
        # A flipped message id may name an unknown message: skipped whole and counted as such.
        assert codec.stats.bad_frames + codec.stats.unknown >= 1, position
        # The same as separate datagrams (the whole-frame shortcut must check as much).
        alone = MavCodec(1, 1)
        assert alone.feed(bytes(bad)) == [], position
        assert [m.seq for m in alone.feed(good)] == [4], position  # type: ignore[attr-defined]
        assert alone.stats.bad_frames + alone.stats.unknown >= 1, position


def test_signing_sends_through_pymavlink() -> None:
    codec = MavCodec(1, 1)
    mav = codec.mavlink_instance
    mav.signing.secret_key = os.urandom(32)
    mav.signing.sign_outgoing = True
    frame = codec.encode(MissionRequest(target_system=1, target_component=1, seq=3))
    assert frame[2] & 0x01 and len(frame) == 10 + frame[1] + 2 + 13  # signed: 13-byte trailer


def test_fast_encoding_errors_are_local_protocol_errors() -> None:
    too_big = MissionItemInt(target_system=1, target_component=1, seq=0, frame=6, command=16, x=2**31)
    with pytest.raises(LocalProtocolError, match="MissionItemInt seq 0"):
        MavCodec(1, 1).encode(too_big)
    with pytest.raises(LocalProtocolError, match="cannot encode"):
        MavCodec(1, 1).encode(
            MissionItemInt(target_system=1, target_component=1, seq=0, frame=6, command=16, param1=1e39)
        )
