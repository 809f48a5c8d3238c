"""Signing through the codec's frame scanner: a rejected frame must not cost the next one.

Regression test. When a frame is abandoned and its tail holds a marker byte, the scanner waits,
then finds the next frame with its look-ahead by decoding it. Decoding a signed frame is not
idempotent (the stream timestamp moves on the first decode), so decoding it a second time at its
own position refused it as a replay, and a good frame was lost after every rejected one. The
codec now keeps the message its look-ahead found (fixed in the codec after this test showed it).
"""

from __future__ import annotations

from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.messages import MissionCount
from quicknav_mav.mavlink.signing import LinkSigning, SigningConfig, SigningKey

NOW = 1_750_000_000.0


def _codec(key: bytes, *, require: bool, sysid: int) -> MavCodec:
    codec = MavCodec(sysid, 190)
    LinkSigning(SigningConfig(key=SigningKey(key), require_signing=require), unix_time_s=NOW).attach(codec)
    return codec


def test_a_good_signed_frame_after_a_rejected_one_is_delivered() -> None:
    forger = _codec(bytes(range(1, 33)), require=False, sysid=255)
    sender = _codec(bytes(range(32)), require=False, sysid=255)
    receiver = _codec(bytes(range(32)), require=True, sysid=1)
    message = MissionCount(target_system=1, target_component=1, count=3)
    # A forged frame whose tail holds a marker byte that announces a longer frame (random
    # signature bytes often do): the scanner keeps that tail and waits for more bytes.
    fed = 0
    for _ in range(5000):
        forged = forger.encode(message)
        fed += len(forged)
        assert receiver.feed(forged) == []
        # Nothing was decoded, so what the scanner did not skip it holds, waiting for more.
        if fed - receiver.stats.skipped_bytes >= 3:  # a complete header announcing more bytes
            break
    assert fed - receiver.stats.skipped_bytes >= 3, "no forged frame left a tail; the scenario did not arise"
    delivered = receiver.feed(sender.encode(message))
    assert len(delivered) == 1, "the good frame was decoded twice and refused as a replay"
