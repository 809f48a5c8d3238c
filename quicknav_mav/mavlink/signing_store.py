"""MAVLink 2 signing keys and the timestamp file: what must survive on disk, and stay secret.

Layer: adapters (mavlink). Standard library and ``errors`` only. It reads the key file and
reads/writes the timestamp state file itself (besides ``tlog``, the only ``open()`` under
``mavlink/``): key material must not pass through general-purpose file helpers whose errors or
logs could quote it. ``signing`` re-exports both classes.

* ``SigningKey``: 32 bytes from a file (raw, or 64 hex characters), or SHA-256 of a passphrase
  as MAVProxy's ``signing`` module derives it. Its value is never shown: not in ``repr``, not in
  errors; only ``LinkSigning`` asks for it (``secret()``).
* ``TimestampStore``: the last signing timestamp (10 µs ticks since 2015) in a small text file,
  written atomically (temporary file, fsync, rename).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import tempfile
from pathlib import Path
from typing import Any

from ..errors import SigningError

__all__ = ["KEY_BYTES", "SigningKey", "TimestampStore"]

KEY_BYTES = 32
_TIMESTAMP_MAX = (1 << 48) - 1


class SigningKey:
    """A 32-byte MAVLink 2 signing key. Its value is never shown: not in ``repr``, not in errors.

    Build with ``from_bytes``, ``from_passphrase``, ``read_key_file`` or ``read_passphrase_file``.
    """

    __slots__ = ("_secret",)

    def __init__(self, secret: bytes) -> None:
        if len(secret) != KEY_BYTES:
            raise SigningError(f"a signing key is {KEY_BYTES} bytes, got {len(secret)}")
        self._secret = bytes(secret)

    @classmethod
    def from_bytes(cls, data: bytes, *, source: str | None = None) -> SigningKey:
        """A key file's content: exactly 32 raw bytes, or 64 hexadecimal characters.

        Surrounding whitespace (a trailing newline) is ignored for the hex form.

        Raises:
            SigningError: neither form; names ``source`` and the length, never the content.
        """
        if len(data) == KEY_BYTES:
            return cls(data)
        text = data.strip()
        if len(text) == 2 * KEY_BYTES:
            try:
                return cls(bytes.fromhex(text.decode("ascii")))
            except (UnicodeDecodeError, ValueError):
                pass
        raise SigningError(
            f"a key file holds {KEY_BYTES} raw bytes or {2 * KEY_BYTES} hex characters; this one has "
            f"{len(data)} bytes that are neither; make one with: head -c 32 /dev/urandom > FILE",
            path=source,
        )

    @classmethod
    def from_passphrase(cls, passphrase: str) -> SigningKey:
        """SHA-256 of the UTF-8 passphrase, as MAVProxy's ``signing setup`` derives its key.

        Raises:
            SigningError: the passphrase is empty.
        """
        if not passphrase:
            raise SigningError("the signing passphrase is empty")
        return cls(hashlib.sha256(passphrase.encode("utf-8")).digest())

    @classmethod
    def read_key_file(cls, path: str | os.PathLike[str]) -> SigningKey:
        """Read a key file (see ``from_bytes``).

        Raises:
            SigningError: the file cannot be read or holds no valid key.
        """
        return cls.from_bytes(_read_secret_file(path), source=os.fspath(path))

    @classmethod
    def read_passphrase_file(cls, path: str | os.PathLike[str]) -> SigningKey:
        """Read a passphrase file: its first line, without the line ending, is the passphrase.

        Raises:
            SigningError: the file cannot be read, is not UTF-8 or the passphrase is empty.
        """
        data = _read_secret_file(path)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise SigningError("the passphrase file is not UTF-8 text", path=path) from exc
        lines = text.splitlines()
        passphrase = lines[0] if lines else ""
        if not passphrase:
            raise SigningError("the passphrase file's first line is empty", path=path)
        return cls.from_passphrase(passphrase)

    def secret(self) -> bytes:
        """The key's 32 bytes, for ``LinkSigning`` (pymavlink's ``MAVLinkSigning`` must hold it)."""
        return self._secret

    def __repr__(self) -> str:
        return "SigningKey(<secret>)"

    __str__ = __repr__

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SigningKey):
            return NotImplemented
        return hmac.compare_digest(self._secret, other._secret)

    def __hash__(self) -> int:
        return hash(hashlib.sha256(b"quicknav-key-hash" + self._secret).digest())

    def __reduce__(self) -> Any:
        raise TypeError("a SigningKey cannot be pickled")


def _read_secret_file(path: str | os.PathLike[str]) -> bytes:
    try:
        with open(path, "rb") as handle:
            return handle.read(4096)
    except OSError as exc:
        raise SigningError(f"cannot read the key file: {exc.strerror or exc}", path=path) from exc


class TimestampStore:
    """The last signing timestamp, kept in a small text file so that it survives a restart.

    The file holds one decimal integer (10 µs ticks since 2015). It is written atomically
    (temporary file, fsync, rename), so a crash leaves the old value or the new one.

    Args:
        path: the state file (its directory must exist).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"TimestampStore({str(self.path)!r})"

    def load(self) -> int | None:
        """The saved timestamp, or None when there is no file yet.

        Raises:
            SigningError: the file exists but cannot be read or does not hold a timestamp.
        """
        try:
            text = self.path.read_text(encoding="ascii")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            raise SigningError(f"cannot read the signing timestamp: {exc}", path=self.path) from exc
        value = text.strip()
        if not value.isdigit() or int(value) > _TIMESTAMP_MAX:
            raise SigningError(
                "the signing timestamp file does not hold a timestamp (a whole number of 10 µs "
                "ticks); delete it to start from the clock",
                path=self.path,
            )
        return int(value)

    def save(self, ticks: int) -> None:
        """Replace the saved timestamp atomically.

        Raises:
            SigningError: the directory is missing or not writable, or the disk is full.
        """
        directory = self.path.parent
        temp_name: str | None = None
        try:
            fd, temp_name = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=directory)
            with os.fdopen(fd, "w", encoding="ascii") as handle:
                handle.write(f"{int(ticks)}\n")
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(temp_name, self.path)
            temp_name = None
        except OSError as exc:
            raise SigningError(
                f"cannot save the signing timestamp: {exc.strerror or exc}", path=self.path
            ) from exc
        finally:
            if temp_name is not None:
                try:
                    os.unlink(temp_name)
                except OSError:
                    pass
