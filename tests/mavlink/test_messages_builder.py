"""The decoders' fast constructors and the codec's one CRC check per peeked datagram.

``messages.positional_builder`` builds a frozen message by setting its slots directly; the
object must be indistinguishable from one built by ``__init__``. ``MavCodec.peek`` checks a
datagram's CRC, and ``feed`` then skips that check for those very bytes only.
"""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.messages import MissionItemInt, MissionRequest, positional_builder

ITEM_FIELDS = tuple(f.name for f in dataclasses.fields(MissionItemInt))


@settings(max_examples=100, deadline=None)
@given(
    seq=st.integers(0, 65535),
    x=st.integers(-(2**31), 2**31 - 1),
    param1=st.floats(width=32, allow_nan=False),
    legacy=st.booleans(),
)
def test_a_built_item_is_the_same_as_one_from_init(seq: int, x: int, param1: float, legacy: bool) -> None:
    reference = MissionItemInt(
        target_system=1, target_component=2, seq=seq, frame=6, command=16, x=x, param1=param1,
        legacy=legacy, src_system=3, src_component=4, mavlink_version=1,
    )  # fmt: skip
    names = tuple(reversed(ITEM_FIELDS))  # any order of the fields
    built = positional_builder(MissionItemInt, names)(*(getattr(reference, n) for n in names))
    assert type(built) is MissionItemInt
    assert built == reference
    assert hash(built) == hash(reference)
    assert repr(built) == repr(reference)
    assert dataclasses.replace(built, seq=0) == dataclasses.replace(reference, seq=0)


def test_a_built_message_stays_frozen() -> None:
    build = positional_builder(
        MissionRequest,
        ("seq", "target_system", "target_component", "mission_type", "legacy", "src_system",
         "src_component", "mavlink_version"),
    )  # fmt: skip
    request = build(7, 1, 1, 0, False, 1, 1, 2)
    assert request == MissionRequest(
        target_system=1, target_component=1, seq=7, src_system=1, src_component=1
    )
    with pytest.raises(dataclasses.FrozenInstanceError):
        request.seq = 8  # type: ignore[misc]


@pytest.mark.parametrize(
    "names",
    [
        ITEM_FIELDS[:-1],  # one missing
        (*ITEM_FIELDS, "extra"),  # one unknown
        (*ITEM_FIELDS[:-1], ITEM_FIELDS[0]),  # one twice, one missing
    ],
)
def test_a_builder_must_name_every_field_once(names: tuple[str, ...]) -> None:
    with pytest.raises(ValueError, match="MissionItemInt"):
        positional_builder(MissionItemInt, names)


def _item_frame(seq: int) -> bytes:
    vehicle = MavCodec(1, 1)
    return vehicle.encode(
        MissionItemInt(target_system=255, target_component=190, seq=seq, frame=6, command=16, x=5, y=6)
    )


def test_a_peeked_datagram_decodes_as_an_unpeeked_one() -> None:
    frame = _item_frame(3)
    peeking, plain = MavCodec(255, 190), MavCodec(255, 190)
    assert peeking.peek(frame) is not None
    assert peeking.feed(frame) == plain.feed(frame)
    assert peeking.stats == plain.stats


def test_only_the_peeked_bytes_skip_the_crc_check() -> None:
    good = _item_frame(3)
    corrupt = good[:-1] + bytes([good[-1] ^ 0xFF])  # same frame, wrong CRC
    codec = MavCodec(255, 190)
    assert codec.peek(good) is not None
    assert codec.feed(corrupt) == []  # other bytes than the peeked ones: checked, refused
    assert codec.stats.bad_frames == 1
    assert codec.peek(corrupt) is None
    assert codec.feed(corrupt) == []  # a failed peek skips nothing
    assert codec.stats.bad_frames == 2
