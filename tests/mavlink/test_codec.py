"""Codec: real pymavlink bytes both ways, MAVLink 1 and 2, extensions, and the frame scanner."""

from __future__ import annotations

import math
import random

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as pymav

from quicknav_mav.errors import LocalProtocolError
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.messages import (
    AutopilotVersion,
    CommandAck,
    CommandLong,
    Heartbeat,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionCurrent,
    MissionItemInt,
    MissionItemReached,
    MissionRequest,
    MissionRequestList,
    OtherMessage,
    StatusText,
    is_for,
)

ITEM = MissionItemInt(
    target_system=1, target_component=1, seq=7, frame=6, command=16, current=0, autocontinue=1,
    param1=2.5, param2=math.nan, param3=0.0, param4=-90.0, x=-353632621, y=1491652374, z=42.25, mission_type=0,
)  # fmt: skip

MESSAGES = [
    ITEM,
    MissionRequest(target_system=1, target_component=1, seq=3, mission_type=1),
    MissionRequest(target_system=1, target_component=1, seq=3, mission_type=0, legacy=True),
    MissionCount(target_system=1, target_component=1, count=513, mission_type=2, opaque_id=0xDEADBEEF),
    MissionAck(target_system=255, target_component=190, result=14, mission_type=1, opaque_id=77),
    MissionRequestList(target_system=1, target_component=1, mission_type=2),
    MissionClearAll(target_system=1, target_component=1, mission_type=255),
    MissionCurrent(
        seq=4, total=9, mission_state=3, mission_mode=1, mission_id=1, fence_id=2, rally_points_id=3
    ),
    MissionItemReached(seq=5),
    Heartbeat(type=2, autopilot=12, base_mode=81, custom_mode=4, system_status=4),
    CommandLong(target_system=1, target_component=1, command=512, params=(148.0, 0, 0, 0, 0, 0, 0)),
    CommandAck(command=512, result=0, target_system=255, target_component=190),
    AutopilotVersion(capabilities=4 | 8192, flight_sw_version=0x040F0000, uid=99),
    StatusText(severity=6, text="Flight plan received"),
    OtherMessage(
        name="PING", fields=(("time_usec", 5), ("seq", 1), ("target_system", 0), ("target_component", 0))
    ),
]


def _slots(cls: type) -> tuple[str, ...]:
    names: list[str] = []
    for klass in reversed(cls.__mro__):
        names.extend(getattr(klass, "__slots__", ()))
    return tuple(names)


@pytest.mark.parametrize("message", MESSAGES, ids=lambda m: type(m).__name__)
def test_every_message_round_trips_through_mavlink2(message) -> None:
    sender = MavCodec(255, 190)
    receiver = MavCodec(1, 1)
    (decoded,) = receiver.feed(sender.encode(message))
    assert decoded.src_system == 255 and decoded.src_component == 190 and decoded.mavlink_version == 2
    for name in _slots(type(message)):
        if name in ("src_system", "src_component", "mavlink_version"):
            continue
        sent, got = getattr(message, name), getattr(decoded, name)
        if isinstance(sent, float) and math.isnan(sent):
            assert math.isnan(got), name
        elif name == "params":
            assert tuple(map(float, sent)) == got
        else:
            assert got == sent, name


def test_mavlink1_frames_are_understood_and_extensions_dropped() -> None:
    sender = MavCodec(255, 190, mavlink1=True)
    frame = sender.encode(
        MissionCount(target_system=1, target_component=1, count=5, mission_type=1, opaque_id=9)
    )
    assert frame[0] == 0xFE and frame[1] == 4  # MAVLink 1 carries only the base payload
    (decoded,) = MavCodec(1, 1).feed(frame)
    assert isinstance(decoded, MissionCount) and decoded.count == 5 and decoded.mavlink_version == 1
    assert decoded.mission_type == 0 and decoded.opaque_id == 0  # absent extensions read as 0
    item_frame = sender.encode(ITEM)
    assert item_frame[0] == 0xFE and item_frame[1] == 37


def test_frames_are_what_pymavlink_itself_decodes() -> None:
    frame = MavCodec(255, 190).encode(
        MissionAck(target_system=1, target_component=1, result=4, mission_type=1, opaque_id=123)
    )
    decoded = pymav.MAVLink(None).parse_buffer(frame)
    assert decoded is not None and decoded[0].get_type() == "MISSION_ACK"
    assert decoded[0].type == 4 and decoded[0].mission_type == 1


def test_legacy_mission_item_decodes_to_wire_integers() -> None:
    mav = pymav.MAVLink(None, srcSystem=1, srcComponent=1)
    legacy = pymav.MAVLink_mission_item_message(255, 190, 2, 3, 16, 0, 1, 0, 0, 0, 0, -35.25, 149.5, 20.0, 0)
    (decoded,) = MavCodec(255, 190).feed(legacy.pack(mav))
    assert isinstance(decoded, MissionItemInt) and decoded.legacy
    assert (decoded.x, decoded.y, decoded.z) == (-352500000, 1495000000, 20.0)


def test_sequence_numbers_advance_per_codec_not_globally() -> None:
    first, second = MavCodec(1, 1), MavCodec(1, 1)
    frames = [first.encode(MissionItemReached(seq=i)) for i in range(3)]
    assert [frame[4] for frame in frames] == [0, 1, 2]
    assert second.encode(MissionItemReached(seq=0))[4] == 0


def test_unencodable_message_is_a_local_protocol_error() -> None:
    with pytest.raises(LocalProtocolError, match="MissionRequest seq 70000"):
        MavCodec(1, 1).encode(MissionRequest(target_system=1, target_component=1, seq=70000))
    with pytest.raises(LocalProtocolError, match="no message named"):
        MavCodec(1, 1).encode(OtherMessage(name="NOT_A_MESSAGE"))


def test_is_for_follows_the_broadcast_rule() -> None:
    assert is_for(MissionAck(target_system=0, target_component=0), 255, 190)
    assert is_for(MissionAck(target_system=255, target_component=0), 255, 190)
    assert not is_for(MissionAck(target_system=254, target_component=190), 255, 190)
    assert is_for(Heartbeat(), 255, 190)  # no target fields


# -- the frame scanner ------------------------------------------------------------------


def _frames(count: int) -> list[bytes]:
    codec = MavCodec(1, 1)
    return [codec.encode(MissionItemInt(target_system=255, target_component=190, seq=i, frame=6, command=16, x=i)) for i in range(count)]  # fmt: skip


def test_garbage_between_frames_is_skipped_and_counted() -> None:
    frames = _frames(3)
    codec = MavCodec(255, 190)
    messages = codec.feed(b"\x00\x01noise" + frames[0] + b"\xaa" * 5 + frames[1] + frames[2])
    assert [m.seq for m in messages] == [0, 1, 2]  # type: ignore[attr-defined]
    assert codec.stats.skipped_bytes == 12 and codec.stats.messages == 3


def test_wrong_crc_is_skipped_and_counted() -> None:
    frames = _frames(2)
    bad = bytearray(frames[0])
    bad[-1] ^= 0xFF
    codec = MavCodec(255, 190)
    messages = codec.feed(bytes(bad) + frames[1])
    assert [m.seq for m in messages] == [1]  # type: ignore[attr-defined]
    assert codec.stats.bad_frames >= 1


def test_truncated_frame_does_not_hold_back_the_next_one() -> None:
    frames = _frames(2)
    codec = MavCodec(255, 190)
    # The cut-off frame claims more bytes than follow it; the good frame inside must come out now.
    messages = codec.feed(frames[0][:20] + frames[1])
    assert [m.seq for m in messages] == [1]  # type: ignore[attr-defined]
    assert codec.stats.bad_frames == 1


def test_a_frame_split_across_reads_is_reassembled() -> None:
    (frame,) = _frames(1)
    codec = MavCodec(255, 190)
    assert codec.feed(frame[:5]) == []
    assert len(codec.feed(frame[5:])) == 1
    assert codec.stats.bad_frames == 0


def test_impossible_incompat_flags_are_not_a_frame() -> None:
    (frame,) = _frames(1)
    codec = MavCodec(255, 190)
    assert len(codec.feed(b"\xfd\x05\x80" + frame)) == 1
    assert codec.stats.bad_frames == 1


def test_unknown_message_id_is_skipped_whole() -> None:
    frames = _frames(1)
    unknown = bytearray(frames[0])
    unknown[7:10] = (60000).to_bytes(3, "little")  # an id no dialect defines
    codec = MavCodec(255, 190)
    assert len(codec.feed(bytes(unknown) + frames[0])) == 1
    assert codec.stats.unknown == 1


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    chunk=st.integers(1, 64),
)
@example(seed=30734688, chunk=1)  # truncated seq 22 completed by the noise that follows
def test_scanner_survives_random_corruption(seed: int, chunk: int) -> None:
    rng = random.Random(seed)
    frames = _frames(40)
    stream = bytearray()
    starts: list[int] = []
    for frame in frames:
        fate = rng.random()
        if fate < 0.15:
            stream += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
        starts.append(len(stream))
        if fate > 0.9:
            stream += frame[: rng.randrange(1, len(frame))]  # truncated
            continue
        stream += frame
    # A frame is intact when its bytes are all there. Now and then the noise after a truncated
    # frame begins with exactly the bytes it lost: that frame is whole again, and must count.
    intact = [
        seq
        for seq, (frame, at) in enumerate(zip(frames, starts, strict=True))
        if stream[at : at + len(frame)] == frame
    ]
    codec = MavCodec(255, 190)
    got: list[int] = []
    for start in range(0, len(stream), chunk):
        got.extend(m.seq for m in codec.feed(bytes(stream[start : start + chunk])))  # type: ignore[attr-defined]
    # Every intact frame comes out once, in order; nothing made up (CRC-checked).
    assert got == intact


@pytest.mark.parametrize("path", ["fast", "pymavlink"])
def test_a_frame_found_inside_an_abandoned_one_is_decoded_once(path: str) -> None:
    # Decoding is not idempotent once signing is on (stream timestamps move), so the scanner
    # must keep what its look-ahead decoded instead of decoding the frame again. With a key
    # set (unsigned frames allowed) frames go through pymavlink's decode; without, the fast path.
    frames = _frames(2)
    codec = MavCodec(255, 190)
    calls: list[bytes] = []
    if path == "pymavlink":
        mav = codec.mavlink_instance
        mav.signing.secret_key = bytes(32)
        mav.signing.allow_unsigned_callback = lambda _mav, _msgid: True
        real_decode = mav.decode

        def counting(frame):  # type: ignore[no-untyped-def]
            calls.append(bytes(frame))
            return real_decode(frame)

        mav.decode = counting
    else:
        real_fast = codec._decode_fast

        def counting_fast(buf, start, length, fast):  # type: ignore[no-untyped-def]
            calls.append(bytes(buf[start : start + length]))
            return real_fast(buf, start, length, fast)

        codec._decode_fast = counting_fast  # type: ignore[method-assign]
    cut_off = b"\xfd\xff\x00" + b"\x00" * 7  # announces 267 bytes, far more than follow
    messages = codec.feed(cut_off + frames[1])
    assert [m.seq for m in messages] == [1]  # type: ignore[attr-defined]
    assert calls.count(frames[1]) == 1 and codec.stats.bad_frames == 1
