"""``mavlink.link_loss``: frames lost per sender, from MAVLink sequence gaps, and the codec
counting them on every frame it decodes (real frames through pymavlink)."""

from __future__ import annotations

import random

import pytest
from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link_loss import MAX_GAP, SequenceLoss
from quicknav_mav.mavlink.messages import Heartbeat


def test_gaps_are_counted_per_sender_across_the_wrap() -> None:
    loss = SequenceLoss()
    for seq in (250, 251, 254, 255, 1, 2):  # lost: 252, 253, 0
        loss.note(1, 1, seq)
    loss.note(1, 191, 7)
    loss.note(1, 191, 8)
    assert loss.sources[(1, 1)].lost == 3 and loss.sources[(1, 1)].received == 5
    assert loss.rate(1, 1) == pytest.approx(3 / 8)
    assert loss.rate(1, 191) == 0.0
    assert loss.rate(9, 9) == 0.0  # never heard


def test_a_restart_or_a_duplicate_is_no_loss() -> None:
    loss = SequenceLoss()
    loss.note(1, 1, 10)
    loss.note(1, 1, 10 + MAX_GAP + 2)  # a jump: the sender restarted
    loss.note(1, 1, 10 + MAX_GAP + 2)  # the same frame again (gap 255)
    assert loss.sources[(1, 1)].lost == 0


def test_the_rate_is_over_the_window() -> None:
    loss = SequenceLoss(window=10)
    seq = 0
    loss.note(1, 1, seq)
    for _ in range(10):  # every other frame lost
        seq = (seq + 2) % 256
        loss.note(1, 1, seq)
    assert loss.rate(1, 1) == pytest.approx(0.5)
    for _ in range(10):  # then none
        seq = (seq + 1) % 256
        loss.note(1, 1, seq)
    assert loss.rate(1, 1) == 0.0
    with pytest.raises(ValueError, match="window"):
        SequenceLoss(window=0)


@given(drop=st.floats(min_value=0.0, max_value=0.5), seed=st.integers(min_value=0, max_value=1000))
def test_the_codec_measures_the_share_of_real_frames_dropped(drop: float, seed: int) -> None:
    sender, receiver = MavCodec(1, 1), MavCodec(255, 190)
    rng = random.Random(seed)
    kept = dropped = 0
    for _ in range(600):
        frame = sender.encode(Heartbeat())
        if rng.random() < drop:
            dropped += 1
            continue
        kept += 1
        receiver.feed(frame)
    source = receiver.loss.sources[(1, 1)]
    # Every drop between the first and the last frame received is seen, none invented.
    assert source.lost <= dropped
    assert source.received == kept - 1
    assert dropped - source.lost <= 64  # only drops before the first or after the last frame kept
