"""``MavConnection``: messages over a byte ``Link`` (one codec, one optional packet tap).

Layer: adapters (mavlink). Imports ``errors``, ``link``, ``codec`` and ``messages``.

Both ends use it: the transfer client and the daemon. ``recv`` returns a non-empty batch of
decoded messages or raises ``LinkTimeout`` when the deadline passes on the link's clock; bad
bytes (and, with signing, refused frames) never reach the caller: they are counted in ``stats``.

MAVLink 1 and 2 frames are always read. What is sent follows ``mavlink1``, which may change at
any time (the client switches to MAVLink 1 when the autopilot speaks it); the sequence number
runs on across a switch. With ``signing`` every MAVLink 2 frame sent is signed and incoming
frames are checked with the link's shared ``LinkSigning`` (MAVLink 1 frames cannot be signed).
"""

from __future__ import annotations

from typing import Protocol

from ..errors import LinkTimeout
from .codec import MavCodec, ParseStats
from .link import Clock, Link
from .messages import Message
from .signing import LinkSigning, is_signed_frame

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
        mavlink1: send MAVLink 1 frames (changeable later through ``mavlink1``).
        tap: records every frame in both directions (a ``TlogWriter``), if given.
        signing: the link's MAVLink 2 signing state, shared with every other connection on the
            same link (their outgoing timestamps must form one stream); None: no signing.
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
        signing: LinkSigning | None = None,
    ) -> None:
        self.link = link
        self.clock = clock
        self.codec = MavCodec(source_system, source_component)
        # A second encoder for MAVLink 1, so the version can change without touching the codec.
        self._codec_v1 = MavCodec(source_system, source_component, mavlink1=True)
        self.mavlink1 = mavlink1
        self.tap = tap
        self.signing = signing
        self.signed_received = 0
        """Signed frames received and accepted (without ``signing``: signed frames not checked)."""
        if signing is not None:
            signing.attach(self.codec)
            signing.attach(self._codec_v1)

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
        if self.mavlink1:
            encoder, other = self._codec_v1, self.codec
        else:
            encoder, other = self.codec, self._codec_v1
        encoder.mavlink_instance.seq = other.mavlink_instance.seq  # one sequence across versions
        frame = encoder.encode(message)
        other.mavlink_instance.seq = encoder.mavlink_instance.seq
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
                for _, frame in frames:
                    if is_signed_frame(frame):
                        self.signed_received += 1
                    if self.tap is not None:
                        self.tap.record(frame, outgoing=False)
                return [message for message, _ in frames]
            if self.clock.monotonic() >= deadline:
                raise LinkTimeout(f"no complete MAVLink message in {timeout_s:g} s")

    def close(self) -> None:
        self.link.close()
