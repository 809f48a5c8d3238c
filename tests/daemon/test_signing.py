"""MAVLink 2 signing: keys, acceptance and rejection between two codecs, timestamps, secrecy."""

from __future__ import annotations

import hashlib
import logging
import pickle
from pathlib import Path

import pytest

from quicknav_mav.errors import SigningError
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.messages import Heartbeat, MissionCount, OtherMessage, StatusText
from quicknav_mav.mavlink.signing import (
    REPLAY_WINDOW_TICKS,
    LinkSigning,
    SigningConfig,
    SigningKey,
    TimestampStore,
    is_signed_frame,
    ticks_from_unix,
)

KEY = SigningKey(bytes(range(32)))
OTHER_KEY = SigningKey(bytes(range(1, 33)))
NOW = 1_750_000_000.0


def signed_codec(
    key: SigningKey = KEY,
    *,
    link_id: int = 0,
    require: bool = False,
    sysid: int = 255,
    state: str | None = None,
    now: float = NOW,
) -> tuple[MavCodec, LinkSigning]:
    codec = MavCodec(sysid, 190)
    signing = LinkSigning(
        SigningConfig(key=key, link_id=link_id, require_signing=require, state_path=state), unix_time_s=now
    )
    signing.attach(codec)
    return codec, signing


def count(n: int = 3) -> MissionCount:
    return MissionCount(target_system=1, target_component=1, count=n)


# -- keys ------------------------------------------------------------------------------------


def test_key_from_raw_bytes_and_hex_are_the_same(tmp_path: Path) -> None:
    raw = tmp_path / "raw.key"
    raw.write_bytes(bytes(range(32)))
    hexed = tmp_path / "hex.key"
    hexed.write_text(bytes(range(32)).hex() + "\n")
    assert SigningKey.read_key_file(raw) == KEY
    assert SigningKey.read_key_file(hexed) == KEY
    assert SigningKey.read_key_file(raw) != OTHER_KEY


def test_passphrase_is_hashed_with_sha256_like_mavproxy(tmp_path: Path) -> None:
    path = tmp_path / "pass.txt"
    path.write_text("correct horse\n")
    expected = SigningKey(hashlib.sha256(b"correct horse").digest())
    assert SigningKey.read_passphrase_file(path) == expected
    assert SigningKey.from_passphrase("correct horse") == expected


@pytest.mark.parametrize("content", [b"", b"short", b"x" * 33, b"zz" * 32, bytes(range(31))])
def test_bad_key_files_fail_with_the_path_and_never_the_content(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.key"
    path.write_bytes(content)
    with pytest.raises(SigningError) as info:
        SigningKey.read_key_file(path)
    assert str(path) in str(info.value)
    if content:
        assert content.decode("latin-1") not in str(info.value)


def test_missing_key_file_and_empty_passphrase(tmp_path: Path) -> None:
    with pytest.raises(SigningError, match="cannot read"):
        SigningKey.read_key_file(tmp_path / "absent.key")
    empty = tmp_path / "empty.txt"
    empty.write_text("\n")
    with pytest.raises(SigningError, match="empty"):
        SigningKey.read_passphrase_file(empty)


def test_the_key_never_shows(caplog: pytest.LogCaptureFixture) -> None:
    secret = bytes(range(32))
    _, signing = signed_codec()
    shown = [repr(KEY), str(KEY), repr(signing), repr(signing.config), repr(signing.counters)]
    for text in shown:
        assert secret.hex() not in text
        assert repr(secret) not in text
        assert "SigningKey(<secret>)" in text or "SigningKey" not in text
    with caplog.at_level(logging.DEBUG):
        logging.getLogger("quicknav_mav").info("config %s %r", signing.config, KEY)
    assert secret.hex() not in caplog.text and repr(secret) not in caplog.text
    with pytest.raises(TypeError):
        pickle.dumps(KEY)


# -- acceptance and rejection between two pymavlink instances ------------------------------------


def test_signed_frame_is_accepted_by_a_peer_with_the_same_key() -> None:
    sender, sender_signing = signed_codec(sysid=255)
    receiver, receiver_signing = signed_codec(sysid=1, require=True)
    frame = sender.encode(count())
    assert is_signed_frame(frame)
    assert len(frame) == len(MavCodec(255, 190).encode(count())) + 13
    messages = receiver.feed(frame)
    assert [type(m) for m in messages] == [MissionCount]
    assert receiver_signing.counters.good == 1 and receiver_signing.counters.rejected == 0
    assert sender_signing.counters.signed == 0


def test_wrong_key_is_rejected_even_without_require_signing() -> None:
    sender, _ = signed_codec(OTHER_KEY)
    receiver, signing = signed_codec(require=False, sysid=1)
    assert receiver.feed(sender.encode(count())) == []
    assert signing.counters.bad == 1 and signing.counters.rejected == 1
    assert receiver.stats.bad_frames >= 1


def test_unsigned_frame_is_dropped_only_when_signing_is_required() -> None:
    plain = MavCodec(255, 190)
    strict, strict_signing = signed_codec(require=True, sysid=1)
    lenient, lenient_signing = signed_codec(require=False, sysid=1)
    frame = plain.encode(count())
    assert strict.feed(frame) == []
    assert strict_signing.counters.rejected == 1
    assert len(lenient.feed(frame)) == 1
    assert lenient_signing.counters.unsigned_accepted == 1


def test_mavlink1_frames_are_unsigned_and_dropped_when_required() -> None:
    v1 = MavCodec(255, 190, mavlink1=True)
    strict, _ = signed_codec(require=True, sysid=1)
    assert strict.feed(v1.encode(Heartbeat())) == []


def test_radio_status_is_accepted_unsigned_under_require_signing() -> None:
    radio = MavCodec(51, 68)
    strict, signing = signed_codec(require=True, sysid=1)
    fields = (
        ("rssi", 200),
        ("remrssi", 190),
        ("txbuf", 90),
        ("noise", 40),
        ("remnoise", 41),
        ("rxerrors", 0),
        ("fixed", 0),
    )
    frame = radio.encode(OtherMessage(name="RADIO_STATUS", fields=fields))
    messages = strict.feed(frame)
    assert len(messages) == 1 and isinstance(messages[0], OtherMessage)
    assert messages[0].name == "RADIO_STATUS"
    assert strict.feed(MavCodec(51, 68).encode(StatusText(severity=6, text="x"))) == []


def test_a_tampered_frame_is_rejected() -> None:
    sender, _ = signed_codec()
    receiver, signing = signed_codec(require=True, sysid=1)
    frame = bytearray(sender.encode(count(5)))
    frame[-1] ^= 0x01
    assert receiver.feed(bytes(frame)) == []
    assert signing.counters.bad == 1


def test_a_replayed_frame_is_rejected_and_a_forgery_cannot_lock_out_the_sender() -> None:
    sender, _ = signed_codec()
    receiver, signing = signed_codec(require=True, sysid=1)
    first = sender.encode(count(1))
    assert len(receiver.feed(first)) == 1
    assert receiver.feed(first) == []  # the same frame again: a replay
    # A forged frame (wrong key) far in the future must not move the stream's timestamp.
    forger, forger_signing = signed_codec(OTHER_KEY, now=NOW + 10_000)
    assert receiver.feed(forger.encode(count(2))) == []
    assert len(receiver.feed(sender.encode(count(3)))) == 1
    assert signing.counters.good == 2


def test_a_new_stream_more_than_a_minute_old_is_rejected() -> None:
    late, _ = signed_codec(now=NOW - 120)
    receiver, signing = signed_codec(require=True, sysid=1, now=NOW)
    assert receiver.feed(late.encode(count())) == []
    # A fresh codec on the same link state (the rejected frame's tail stays in the first one's
    # buffer; see test_signing_codec.py).
    second = MavCodec(1, 190)
    signing.attach(second)
    recent, _ = signed_codec(now=NOW - 30, link_id=1)
    assert len(second.feed(recent.encode(count()))) == 1


def test_link_id_is_stamped_on_each_frame() -> None:
    codec, _ = signed_codec(link_id=7)
    frame = codec.encode(count())
    assert frame[-13] == 7
    with pytest.raises(SigningError):
        SigningConfig(key=KEY, link_id=256)
    assert SigningConfig(key=KEY, link_id=1).for_link(2).link_id == 2


def test_codecs_sharing_a_link_share_one_increasing_timestamp() -> None:
    first = MavCodec(255, 190)
    second = MavCodec(255, 190)
    signing = LinkSigning(SigningConfig(key=KEY), unix_time_s=NOW)
    signing.attach(first)
    signing.attach(second)
    stamps = []
    for codec in (first, second, first, second):
        frame = codec.encode(count())
        low = int.from_bytes(frame[-12:-6], "little")
        stamps.append(low)
    assert stamps == sorted(stamps) and len(set(stamps)) == 4
    # All frames are one stream (same sysid, compid, link_id): a receiver accepts them in order.
    receiver, _ = signed_codec(require=True, sysid=1)
    frames = [codec.encode(count()) for codec in (first, second, first)]
    assert sum(len(receiver.feed(frame)) for frame in frames) == 3


# -- timestamps across restarts -----------------------------------------------------------------


def test_timestamp_starts_at_the_clock_without_a_state_file(tmp_path: Path) -> None:
    signing = LinkSigning(SigningConfig(key=KEY, state_path=str(tmp_path / "ts")), unix_time_s=NOW)
    assert signing.timestamp == ticks_from_unix(NOW)
    assert TimestampStore(tmp_path / "ts").load() == ticks_from_unix(NOW)


def test_restart_resumes_a_minute_after_the_saved_timestamp_even_if_the_clock_went_back(
    tmp_path: Path,
) -> None:
    state = str(tmp_path / "ts")
    codec, signing = signed_codec(state=state, now=NOW)
    for _ in range(10):
        codec.encode(count())
    signing.close(NOW + 1)
    saved = TimestampStore(state).load()
    assert saved == ticks_from_unix(NOW) + 10
    # The clock was set back an hour (no RTC on the companion): still ahead of every old frame.
    _, restarted = signed_codec(state=state, now=NOW - 3600)
    assert restarted.timestamp == saved + REPLAY_WINDOW_TICKS
    # A clock ahead of the saved value wins.
    _, later = signed_codec(state=state, now=NOW + 3600)
    assert later.timestamp == ticks_from_unix(NOW + 3600)


def test_a_peer_accepts_frames_after_our_restart(tmp_path: Path) -> None:
    state = str(tmp_path / "ts")
    receiver, _ = signed_codec(require=True, sysid=1)
    sender, signing = signed_codec(state=state)
    assert len(receiver.feed(sender.encode(count()))) == 1
    signing.close(NOW)
    restarted, _ = signed_codec(state=state, now=NOW - 600)
    assert len(receiver.feed(restarted.encode(count()))) == 1


def test_tick_saves_at_least_once_a_minute(tmp_path: Path) -> None:
    state = tmp_path / "ts"
    codec, signing = signed_codec(state=str(state))
    codec.encode(count())
    signing.tick(NOW + 30)
    assert TimestampStore(state).load() == ticks_from_unix(NOW)  # not yet
    signing.tick(NOW + 61)
    assert TimestampStore(state).load() == ticks_from_unix(NOW + 61)


def test_corrupt_state_file_is_a_clear_error(tmp_path: Path) -> None:
    state = tmp_path / "ts"
    state.write_text("not a number\n")
    with pytest.raises(SigningError, match="delete it"):
        LinkSigning(SigningConfig(key=KEY, state_path=str(state)), unix_time_s=NOW)


def test_state_file_in_a_missing_directory_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SigningError, match="cannot save"):
        LinkSigning(SigningConfig(key=KEY, state_path=str(tmp_path / "no" / "ts")), unix_time_s=NOW)
