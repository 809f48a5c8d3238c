"""``MavConnection``: messages over a byte ``Link`` (one codec, one optional packet tap).

Layer: adapters (mavlink). Imports ``errors``, ``link``, ``codec`` and ``messages``.

Both ends use it: the transfer client and the mock autopilot. ``recv`` returns a non-empty
batch of decoded messages or raises ``LinkTimeout`` when the deadline passes on the link's
clock; bad bytes never reach the caller (they are counted in ``stats``).
"""

from __future__ import annotations

from typing import Protocol

from ..errors import LinkTimeout
from .codec import MavCodec, ParseStats
from .link import Clock, Link
from .messages import Message

__all__ = ["MavConnection", "PacketTap"]


class PacketTap(Protocol):
    """Something that records every frame sent and received (``tlog.TlogWriter``)."""

    def record(self, frame: bytes, *, outgoing: bool) -> None: ...


class MavConnection:
    """Send and receive our message types over a link.

    Args:
        link: the byte transport.
        clock: the clock that ``link`` times its ``recv`` with.
        source_system: our system id on every frame sent.
        source_component: our component id.
        mavlink1: send MAVLink 1 frames.
        tap: records every frame in both directions (a ``TlogWriter``), if given.
    """

    def __init__(
        self,
        link: Link,
        clock: Clock,
        *,
        source_system: int = 255,
        source_component: int = 190,
        mavlink1: bool = False,
        tap: PacketTap | None = None,
    ) -> None:
        self.link = link
        self.clock = clock
        self.codec = MavCodec(source_system, source_component, mavlink1=mavlink1)
        self.tap = tap

    @property
    def stats(self) -> ParseStats:
        """Counts of decoded messages, bad frames and skipped bytes on this connection."""
        return self.codec.stats

    def send(self, message: Message) -> None:
        """Encode and send one message.

        Raises:
            LocalProtocolError: the message cannot be encoded.
            LinkClosed, LinkError: the transport failed.
        """
        frame = self.codec.encode(message)
        self.link.send(frame)
        if self.tap is not None:
            self.tap.record(frame, outgoing=True)

    def recv(self, timeout_s: float) -> list[Message]:
        """The next batch of messages, waiting at most ``timeout_s`` seconds.

        Raises:
            LinkTimeout: no complete message arrived in time.
            LinkClosed: the link is closed.
        """
        deadline = self.clock.monotonic() + max(timeout_s, 0.0)
        while True:
            remaining = deadline - self.clock.monotonic()
            chunk = self.link.recv(max(remaining, 0.0))
            frames = self.codec.feed_frames(chunk)
            if frames:
                if self.tap is not None:
                    for _, frame in frames:
                        self.tap.record(frame, outgoing=False)
                return [message for message, _ in frames]
            if self.clock.monotonic() >= deadline:
                raise LinkTimeout(f"no complete MAVLink message in {timeout_s:g} s")

    def close(self) -> None:
        self.link.close()
