"""The mock autopilot's telemetry ports: bytes in and out, MAVLink version, signing, per link.

Layer: testing. Imports the mavlink adapter (``MavCodec``, ``LinkSigning``, ``Link``) and the
standard library; no clock, no sockets of its own.

One ``Ports`` object owns, for every link of a ``MockAutopilot``:

* one codec (it reads MAVLink 1 and 2). A port answers in the version its peer speaks, as
  ArduPilot's channels do (the codec's ``mavlink1`` is set for that one frame; the frame
  sequence number is the port's, across versions, like a channel's), unless the whole port is
  MAVLink 1 only (``mavlink1``: ArduPilot's ``SERIALn_PROTOCOL`` = 1, which never switches to
  MAVLink 2);
* its signing state (``LinkSigning``), with ``link_id`` = the configured id + the port index, as
  ArduPilot uses the channel number. With ``require_signing`` unsigned frames are dropped before anything else
  sees them (RADIO_STATUS and RADIO excepted), as in ArduPilot's parser;
* the raw frame of everything received, so that routing can forward it unchanged (signature
  included), as ``MAVLink_routing`` does with ``_mavlink_resend_uart``.

A send the link refuses (a UDP server port nobody has spoken to yet) is counted, not raised.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

from ..errors import LinkError
from ..mavlink.codec import MavCodec, ParseStats
from ..mavlink.link import Link
from ..mavlink.messages import Message, MissionItemInt, OtherMessage
from ..mavlink.signing import LinkSigning, SigningConfig
from .autopilot_items import Peer

__all__ = ["Ports", "legacy_item"]

log = logging.getLogger(__name__)

_GLOBAL_FRAMES = (0, 3, 5, 6, 10, 11)
_MISSION_FRAME = 2


def legacy_item(message: MissionItemInt) -> Message:
    """MISSION_ITEM (float x/y) for a peer that asked with the legacy MISSION_REQUEST."""
    if message.frame in _GLOBAL_FRAMES:
        scale = 1e-7
    else:
        scale = 1.0 if message.frame == _MISSION_FRAME else 1e-4
    fields = {
        "target_system": message.target_system,
        "target_component": message.target_component,
        "seq": message.seq,
        "frame": message.frame,
        "command": message.command,
        "current": message.current,
        "autocontinue": message.autocontinue,
        "param1": message.param1,
        "param2": message.param2,
        "param3": message.param3,
        "param4": message.param4,
        "x": message.x * scale,
        "y": message.y * scale,
        "z": message.z,
        "mission_type": message.mission_type,
    }
    return OtherMessage(name="MISSION_ITEM", fields=tuple(fields.items()))


class Ports:
    """Every link of one autopilot, with its codecs and signing state.

    Args:
        links: one ``Link`` per telemetry port.
        system_id: the autopilot's system id, on every frame it sends.
        component_id: its component id.
        signing: MAVLink 2 signing for every port (``link_id`` + port index); None: off.
        unix_time_s: wall-clock time now, for the initial signing timestamps.
        mavlink1: every port speaks MAVLink 1 only.
    """

    def __init__(
        self,
        links: Sequence[Link],
        system_id: int,
        component_id: int,
        *,
        signing: SigningConfig | None,
        unix_time_s: Callable[[], float],
        mavlink1: bool,
    ) -> None:
        self.links = list(links)
        self.mavlink1 = mavlink1
        self._unix_time_s = unix_time_s
        self._codecs = [MavCodec(system_id, component_id, mavlink1=mavlink1) for _ in self.links]
        self.signing: list[LinkSigning] = []
        """Each port's signing state (empty without signing): its counters say what was refused."""
        if signing is not None:
            if signing.link_id + len(self.links) - 1 > 255:
                raise ValueError(f"link_id {signing.link_id} + {len(self.links)} ports passes 255")
            now = unix_time_s()
            for index, codec in enumerate(self._codecs):
                state = LinkSigning(signing.for_link(signing.link_id + index), unix_time_s=now)
                state.attach(codec)
                self.signing.append(state)
        self._v1_peers: set[Peer] = set()
        self.send_errors = 0
        """Sends a link refused (for example a UDP server port that has no peer yet)."""

    def __len__(self) -> int:
        return len(self.links)

    @property
    def stats(self) -> list[ParseStats]:
        """What the frame scanner saw on each port (bad and refused frames are counted)."""
        return [codec.stats for codec in self._codecs]

    @property
    def mavlink1_peers(self) -> frozenset[Peer]:
        """Peers answered in MAVLink 1: those that speak it, and everyone on a MAVLink 1 port."""
        return frozenset(self._v1_peers)

    def receive(self, index: int, data: bytes) -> list[tuple[Message, bytes]]:
        """Decode bytes received on port ``index``: (message, raw frame) in arrival order."""
        return self._codecs[index].feed_frames(data)

    def heard(self, peer: Peer, mavlink_version: int) -> bool:
        """Remember which MAVLink version ``peer`` speaks (answers follow it); True if it changed."""
        v1 = self.mavlink1 or mavlink_version == 1
        if v1 == (peer in self._v1_peers):
            return False
        if v1:
            self._v1_peers.add(peer)
        else:
            self._v1_peers.discard(peer)
        return True

    def send(self, peer: Peer, message: Message) -> None:
        """Send ``message`` to ``peer`` on its port, in the MAVLink version it speaks."""
        if isinstance(message, MissionItemInt) and message.legacy:
            message = legacy_item(message)
        codec = self._codecs[peer.link]
        if peer not in self._v1_peers:
            self.write(peer.link, codec.encode(message))
            return
        codec.mavlink1 = True
        try:
            frame = codec.encode(message)
        finally:
            codec.mavlink1 = self.mavlink1
        self.write(peer.link, frame)

    def send_on(self, index: int, message: Message) -> None:
        """Send ``message`` on port ``index`` (the port's own version: a stream, a broadcast)."""
        self.write(index, self._codecs[index].encode(message))

    def write(self, index: int, frame: bytes) -> None:
        """Put bytes on port ``index`` (an encoded message, or a frame forwarded unchanged)."""
        try:
            self.links[index].send(frame)
        except LinkError as exc:
            self.send_errors += 1
            log.debug("link %d refused a send: %s", index, exc)

    def tick(self) -> None:
        """Keep every port's signing timestamp at least at wall time (once a second is enough)."""
        if self.signing:
            now = self._unix_time_s()
            for state in self.signing:
                state.tick(now)
