"""``MavConnection``: messages over a byte ``Link`` (one codec, one optional packet tap).

Layer: adapters (mavlink). Imports ``errors``, ``link``, ``codec`` and ``messages``.

Both ends use it: the transfer client and the daemon. ``recv`` returns a non-empty batch of
decoded messages or raises ``LinkTimeout`` when the deadline passes on the link's clock; bad
bytes (and, with signing, refused frames) never reach the caller: they are counted in ``stats``.

MAVLink 1 and 2 frames are always read. What is sent follows ``mavlink1`` (the codec's), which
may change at any time (the client switches to MAVLink 1 when the autopilot speaks it); the
sequence number runs on across a switch. With ``signing`` every MAVLink 2 frame sent is signed
and incoming frames are checked with the link's shared ``LinkSigning`` (MAVLink 1 frames cannot
be signed).

**Answering before decoding.** ``recv(timeout_s, react=...)`` hands a datagram that is one good
transfer frame (an item or an item request, see ``frames.peek_frame``) to ``react`` as a
``FramePeek`` before decoding it; a message ``react`` returns is sent at once, and the datagram
is decoded afterwards. The transfer client answers the vehicle this way (the next request, the
item asked for) while the vehicle has nothing to do but wait, and decodes and books the message
while the vehicle handles the answer. A tap still records the received frame before the answer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from ..errors import LinkTimeout
from .codec import MavCodec, ParseStats
from .frames import FramePeek
from .link import Clock, Link
from .messages import Message
from .signing import LinkSigning

__all__ = ["MavConnection", "PacketTap", "Reaction"]

_V2 = 0xFD  # MAVLink 2 start marker
_SIGNED = 0x01  # incompat_flags: signed


class PacketTap(Protocol):
    """Something that records every frame sent and received (``tlog.TlogWriter``)."""

    def record(self, frame: bytes, *, outgoing: bool) -> None: ...


Reaction = Callable[[FramePeek], Message | None]
"""Given a peeked transfer frame, the message to send at once (or None), before it is decoded."""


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
        self.codec = MavCodec(source_system, source_component, mavlink1=mavlink1)
        self.tap = tap
        self.signing = signing
        self.signed_received = 0
        """Signed frames received and accepted (without ``signing``: signed frames not checked)."""
        if signing is not None:
            signing.attach(self.codec)

    @property
    def mavlink1(self) -> bool:
        """True while we send MAVLink 1 frames."""
        return self.codec.mavlink1

    @mavlink1.setter
    def mavlink1(self, value: bool) -> None:
        self.codec.mavlink1 = value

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

    def prepare(self, message: Message | None) -> None:
        """Encode ``message`` now as the next frame to send (``MavCodec.prepare``); None: nothing."""
        if message is not None:
            self.codec.prepare(message)

    def recv(self, timeout_s: float, react: Reaction | None = None) -> list[Message]:
        """The next batch of messages, waiting at most ``timeout_s`` seconds.

        Args:
            timeout_s: how long to wait, seconds of the link's clock.
            react: called with a ``FramePeek`` for a datagram that is one good transfer frame,
                before it is decoded; the message it returns, if any, is sent at once.

        Raises:
            LinkTimeout: no complete message arrived in time.
            LinkClosed: the link is closed.
        """
        clock = self.clock
        wait = max(timeout_s, 0.0)
        deadline = clock.monotonic() + wait
        codec = self.codec
        while True:
            chunk = self.link.recv(wait)
            if react is not None:
                peek = codec.peek(chunk)
                if peek is not None:
                    # One good unsigned transfer frame: answered from the peek, then decoded
                    # from what the peek read (the bytes are not scanned a second time).
                    reply = react(peek)
                    if self.tap is not None:
                        self.tap.record(chunk, outgoing=False)  # the request before its answer
                    if reply is not None:
                        self.send(reply)
                    message = codec.decode_peeked(chunk)
                    if message is not None:  # always, for the bytes ``peek`` just accepted
                        return [message]
            frames = codec.feed_frames(chunk)
            if frames:
                tap = self.tap
                for _, frame in frames:
                    if frame[0] == _V2 and frame[2] & _SIGNED:  # ``signing.is_signed_frame``, inline
                        self.signed_received += 1
                    if tap is not None:
                        tap.record(frame, outgoing=False)
                return [message for message, _ in frames]
            now = clock.monotonic()
            if now >= deadline:
                raise LinkTimeout(f"no complete MAVLink message in {timeout_s:g} s")
            wait = deadline - now

    def close(self) -> None:
        self.link.close()
