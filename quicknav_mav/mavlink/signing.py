"""MAVLink 2 message signing: keys, per-link state, timestamps that survive a restart.

Layer: adapters (mavlink). Imports pymavlink's generated dialect (for ``MAVLinkSigning``), the
standard library, ``errors`` and ``signing_store`` (the key and timestamp files, re-exported
here: ``SigningKey``, ``TimestampStore``).

The mechanism is pymavlink's, per ``MAVLink`` instance (never ``mavutil``'s process-global
``setup_signing``): a ``LinkSigning`` owns one ``MAVLinkSigning`` object and ``attach``\\ es it to
every codec that talks on its link, so all of them share one outgoing timestamp (it must never
go backwards on a (sysid, compid, link_id) stream) and one table of incoming stream timestamps.

What we add to pymavlink:

* **Keys** (``SigningKey``): 32 bytes from a file (raw 32 bytes, or 64 hex characters), or a
  passphrase hashed with SHA-256 as MAVProxy's ``signing`` module does. The key never appears in
  a ``repr``, an error message, a log line or a report; only ``LinkSigning`` reads it.
* **Timestamps** (``TimestampStore``): MAVLink time is 10 µs ticks since 2015-01-01 UTC. On start
  the outgoing timestamp is ``max(now, saved + 1 min)``, as the MAVLink guide recommends, so
  frames after a restart are never taken for replays even if the clock went back. ``tick`` keeps
  it at least at wall time and saves it at least once a minute; ``close`` saves it at shutdown.
* **Acceptance** (``require_signing``): a wrongly signed frame is always dropped; an unsigned one
  is dropped only with ``require_signing``. RADIO_STATUS (109) and RADIO (166) are always
  accepted unsigned: radios inject them and cannot sign (ArduPilot and MAVProxy do the same).
* **A stricter signature check.** pymavlink records a stream's timestamp *before* checking the
  signature, so one forged frame with a huge timestamp would lock the real sender out. Ours
  checks the signature first and only then moves the stream's timestamp.

Rejected frames surface in the codec as bad frames (pymavlink raises, the scanner counts and
skips); ``LinkSigning.counters`` says how many and why.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as dialect

from ..errors import SigningError
from .signing_store import KEY_BYTES, SigningKey, TimestampStore

__all__ = [
    "ALWAYS_ACCEPTED_UNSIGNED",
    "KEY_BYTES",
    "MAVLINK_EPOCH_UNIX_S",
    "REPLAY_WINDOW_TICKS",
    "TICKS_PER_S",
    "LinkSigning",
    "SigningConfig",
    "SigningCounters",
    "SigningKey",
    "TimestampStore",
    "is_signed_frame",
    "load_signing_config",
    "ticks_from_unix",
]

MAVLINK_EPOCH_UNIX_S = 1_420_070_400
"""2015-01-01T00:00:00Z, the origin of MAVLink signing timestamps."""
TICKS_PER_S = 100_000
"""Signing timestamps count 10 µs ticks."""
REPLAY_WINDOW_TICKS = 60 * TICKS_PER_S
"""One minute: how far behind a new stream may start, and the restart margin."""
PERSIST_PERIOD_S = 60.0
MSG_RADIO_STATUS = 109
MSG_RADIO = 166
ALWAYS_ACCEPTED_UNSIGNED = frozenset({MSG_RADIO_STATUS, MSG_RADIO})
_TIMESTAMP_MAX = (1 << 48) - 1
_SIGNED_FLAG = 0x01
_SIGNATURE = struct.Struct("<IH")  # 48-bit timestamp as low 32 + high 16 bits


def ticks_from_unix(unix_s: float) -> int:
    """A MAVLink signing timestamp (10 µs ticks since 2015-01-01) for a Unix time in seconds."""
    return max(0, int((unix_s - MAVLINK_EPOCH_UNIX_S) * TICKS_PER_S))


@dataclass(frozen=True, slots=True, kw_only=True)
class SigningConfig:
    """How one link signs and what it accepts.

    Args:
        key: the shared secret.
        link_id: the MAVLink link id stamped on our signed frames (0-255); one per link.
        require_signing: drop unsigned incoming frames (RADIO_STATUS and RADIO excepted).
        sign_outgoing: sign what we send (MAVLink 1 frames can never be signed).
        state_path: where the last timestamp is kept across restarts; None keeps it in memory.
    """

    key: SigningKey
    link_id: int = 0
    require_signing: bool = False
    sign_outgoing: bool = True
    state_path: str | None = None

    def __post_init__(self) -> None:
        if not 0 <= self.link_id <= 255:
            raise SigningError(f"link_id {self.link_id} must be 0-255", field="link_id")

    def for_link(self, link_id: int) -> SigningConfig:
        """The same settings for another link (a mock autopilot's second port, for example)."""
        return SigningConfig(
            key=self.key,
            link_id=link_id,
            require_signing=self.require_signing,
            sign_outgoing=self.sign_outgoing,
            state_path=self.state_path,
        )


@dataclass(frozen=True, slots=True)
class SigningCounters:
    """What signing did on one link.

    Attributes:
        signed: signed frames received (valid or not).
        good: signed frames whose signature and timestamp were accepted.
        bad: signed frames refused: wrong key, altered, or a replayed / old timestamp.
        unsigned_accepted: frames accepted without a valid signature (allowed unsigned).
        rejected: frames dropped (bad signature, or unsigned under ``require_signing``).
        timestamp: the next outgoing timestamp, 10 µs ticks since 2015.
    """

    signed: int
    good: int
    bad: int
    unsigned_accepted: int
    rejected: int
    timestamp: int


class LinkSigning:
    """The signing state of one link, shared by every codec on it.

    Args:
        config: key, link id, acceptance rules, state file.
        unix_time_s: wall-clock time now (seconds since 1970), for the initial timestamp.

    Raises:
        SigningError: the state file exists but is unreadable.
    """

    def __init__(self, config: SigningConfig, *, unix_time_s: float) -> None:
        self.config = config
        self._store = None if config.state_path is None else TimestampStore(config.state_path)
        saved = None if self._store is None else self._store.load()
        now_ticks = ticks_from_unix(unix_time_s)
        initial = now_ticks if saved is None else max(now_ticks, saved + REPLAY_WINDOW_TICKS)
        state = dialect.MAVLinkSigning()
        state.secret_key = config.key.secret()
        state.link_id = config.link_id
        state.timestamp = min(initial, _TIMESTAMP_MAX)
        state.sign_outgoing = config.sign_outgoing
        state.allow_unsigned_callback = self._allow_unsigned
        self._state = state
        self._bad_signature = False
        self._last_saved_unix_s: float | None = None
        self._attached: list[Any] = []
        if self._store is not None:
            self._save(unix_time_s)

    def __repr__(self) -> str:
        return (
            f"LinkSigning(link_id={self.config.link_id}, require_signing={self.config.require_signing}, "
            f"timestamp={self._state.timestamp})"
        )

    # -- wiring ----------------------------------------------------------------------------

    def attach(self, codec: Any) -> None:
        """Make ``codec`` (a ``MavCodec``, or a pymavlink ``MAVLink``) sign and check with this state.

        Every codec of one link must be attached to the same ``LinkSigning``.
        """
        mav = getattr(codec, "mavlink_instance", codec)
        mav.signing = self._state
        mav.check_signature = self._checker(mav)
        self._attached.append(mav)

    def _checker(self, mav: Any) -> Callable[[bytearray, int, int], bool]:
        def check(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
            return self._check_signature(mav, msgbuf, src_system, src_component)

        return check

    def _check_signature(self, mav: Any, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        """Signature first, then the timestamp; only an authentic frame moves a stream's time."""
        state = self._state
        self._bad_signature = True
        digest = hashlib.sha256(state.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
            return False
        link_id = msgbuf[-13]
        low, high = _SIGNATURE.unpack(bytes(msgbuf[-12:-6]))
        timestamp = low | (high << 32)
        stream = (link_id, src_system, src_component)
        last = state.stream_timestamps.get(stream)
        if last is not None:
            if timestamp <= last:
                return False  # a replay, or a frame duplicated or reordered on the way
        elif timestamp + REPLAY_WINDOW_TICKS < state.timestamp:
            return False  # a new stream more than a minute in the past
        state.stream_timestamps[stream] = timestamp
        state.timestamp = max(state.timestamp, timestamp)
        self._bad_signature = False
        return True

    def _allow_unsigned(self, mav: Any, msg_id: int) -> bool:
        bad, self._bad_signature = self._bad_signature, False
        if msg_id in ALWAYS_ACCEPTED_UNSIGNED:
            return True
        if bad:
            return False
        return not self.config.require_signing

    # -- time --------------------------------------------------------------------------------

    @property
    def timestamp(self) -> int:
        """The next outgoing timestamp (10 µs ticks since 2015)."""
        return int(self._state.timestamp)

    def tick(self, unix_time_s: float) -> None:
        """Keep the timestamp at least at wall time; save it if the last save is a minute old.

        Call it from the owner's loop (the daemon does, once a second).

        Raises:
            SigningError: the state file cannot be written.
        """
        self._state.timestamp = max(self._state.timestamp, min(ticks_from_unix(unix_time_s), _TIMESTAMP_MAX))
        if self._store is None:
            return
        if self._last_saved_unix_s is None or abs(unix_time_s - self._last_saved_unix_s) >= PERSIST_PERIOD_S:
            self._save(unix_time_s)

    def close(self, unix_time_s: float) -> None:
        """Save the timestamp at shutdown (nothing to do without a state file).

        Raises:
            SigningError: the state file cannot be written.
        """
        if self._store is not None:
            self._save(unix_time_s)

    def _save(self, unix_time_s: float) -> None:
        assert self._store is not None
        self._store.save(self._state.timestamp)
        self._last_saved_unix_s = unix_time_s

    @property
    def counters(self) -> SigningCounters:
        """Frames signed, accepted, refused on this link so far."""
        s = self._state
        return SigningCounters(
            signed=int(s.sig_count),
            good=int(s.goodsig_count),
            bad=int(s.badsig_count),
            unsigned_accepted=int(s.unsigned_count),
            rejected=int(s.reject_count),
            timestamp=int(s.timestamp),
        )


def is_signed_frame(frame: bytes) -> bool:
    """True for a MAVLink 2 frame with the signed flag (used by replay to report signed logs)."""
    return len(frame) > 2 and frame[0] == 0xFD and bool(frame[2] & _SIGNED_FLAG)


def load_signing_config(
    *,
    key_file: str | None = None,
    passphrase_file: str | None = None,
    require_signing: bool = False,
    state_path: str | None = None,
    link_id: int = 0,
) -> SigningConfig | None:
    """The signing settings a command line or config file names, or None when signing is off.

    Raises:
        SigningError: both a key file and a passphrase file, ``require_signing`` without a key,
            or a key that cannot be read.
    """
    if key_file and passphrase_file:
        raise SigningError("give a signing key file or a passphrase file, not both", field="--signing-key")
    if not key_file and not passphrase_file:
        if require_signing:
            raise SigningError(
                "--require-signing needs --signing-key FILE or --signing-passphrase-file FILE",
                field="--require-signing",
            )
        return None
    key = (
        SigningKey.read_key_file(key_file)
        if key_file
        else SigningKey.read_passphrase_file(str(passphrase_file))
    )
    return SigningConfig(key=key, link_id=link_id, require_signing=require_signing, state_path=state_path)
