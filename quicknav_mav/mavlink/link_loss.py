"""``SequenceLoss``: the share of frames lost on a link, per sender, from MAVLink sequence gaps.

Layer: adapters (mavlink), but pure: fed frame headers, no I/O. Standard library only.

Every MAVLink sender stamps its frames with a sequence number that counts up by one per frame
and wraps at 256 (the header's ``seq``: MAVLink 1 byte 2, MAVLink 2 byte 4). A receiver that
sees seq 17 after 14 from the same sender (system id, component id) has lost two frames. The
codec notes every frame it decodes (``MavCodec.loss``); the in-flight re-planner reads the
autopilot's rate to bound how long an upload can take (``daemon.inflight_bound``).

What it can and cannot see:

* Only the direction toward us. ArduPilot keeps one sequence per link for everything it sends
  there, so frames it addresses to this link only count; what it sends on other links is not
  numbered here.
* A jump of more than ``MAX_GAP`` is taken for a restart of the sender (a reboot, a new
  process), not for loss, and counts nothing; a duplicate or a reordered frame (gap 255) the
  same.
* The rate is over the last ``window`` frames received from that sender, so a link that gets
  worse is seen within a few seconds of its streams (the daemon asks for position at 4 Hz,
  MISSION_CURRENT at 2 Hz, and a transfer adds a frame per item).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

__all__ = ["MAX_GAP", "SequenceLoss", "SourceLoss"]

MAX_GAP = 64
"""A larger jump in the sequence is a restart of the sender (or reordering), not loss."""


@dataclass(slots=True)
class SourceLoss:
    """One sender's counts: frames received and lost, in the window and in all."""

    last_seq: int | None = None
    received: int = 0
    lost: int = 0
    window_received: int = 0
    window_lost: int = 0
    gaps: deque[int] = field(default_factory=deque)

    @property
    def rate(self) -> float:
        """Lost / (lost + received) over the window (0.0 before two frames were seen)."""
        total = self.window_lost + self.window_received
        return self.window_lost / total if total else 0.0


class SequenceLoss:
    """Frames lost per sender, from gaps in their sequence numbers (see the module docstring).

    Args:
        window: how many received frames per sender the rate is taken over.
    """

    def __init__(self, window: int = 2000) -> None:
        if window < 1:
            raise ValueError("the loss window must hold at least one frame")
        self.window = window
        self.sources: dict[tuple[int, int], SourceLoss] = {}

    def note_frame(self, frame: bytes | bytearray, start: int = 0) -> None:
        """Count one decoded frame whose first byte is at ``start`` (MAVLink 1 or 2)."""
        marker = frame[start]
        if marker == 0xFD:
            self.note(frame[start + 5], frame[start + 6], frame[start + 4])
        elif marker == 0xFE:
            self.note(frame[start + 3], frame[start + 4], frame[start + 2])

    def note(self, system: int, component: int, seq: int) -> None:
        """Count one frame from (``system``, ``component``) numbered ``seq``."""
        source = self.sources.get((system, component))
        if source is None:
            source = self.sources[(system, component)] = SourceLoss()
        last = source.last_seq
        source.last_seq = seq
        if last is None:
            return  # the first frame: nothing to compare with
        gap = (seq - last - 1) % 256
        if gap > MAX_GAP:
            gap = 0  # a restart, a duplicate or a reordered frame: no loss known
        source.received += 1
        source.lost += gap
        source.window_received += 1
        source.window_lost += gap
        source.gaps.append(gap)
        if len(source.gaps) > self.window:
            source.window_lost -= source.gaps.popleft()
            source.window_received -= 1

    def rate(self, system: int, component: int) -> float:
        """The share of that sender's frames lost over the window (0.0 if none seen)."""
        source = self.sources.get((system, component))
        return 0.0 if source is None else source.rate

    def frames(self, system: int, component: int) -> int:
        """How many of that sender's frames the window holds (received and lost)."""
        source = self.sources.get((system, component))
        return 0 if source is None else source.window_received + source.window_lost
