"""The watcher on a recorded log: what the daemon would have noticed, without a vehicle.

Layer: edge (daemon). Reads a ``Link`` (normally a ``mavlink.replay.ReplayLink``) through a
``MavConnection`` and feeds the ``MissionWatcher`` exactly as the service loop does; a check
that falls due is recorded instead of run (there is no autopilot to download from).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import LinkClosed, LinkTimeout
from ..mavlink.connection import MavConnection
from ..mavlink.link import Clock, Link
from ..mavlink.messages import Heartbeat, MavAutopilot
from .watcher import Check, MissionWatcher

__all__ = ["WatchReplay", "watch_link"]


@dataclass(slots=True)
class WatchReplay:
    """What the watcher did over a whole log.

    Attributes:
        checks: every check it handed out (startup and polls included), in order.
        messages: messages read.
        bad_frames: frames the scanner skipped (corrupt bytes).
        duration_s: clock time the replay covered.
    """

    checks: list[Check] = field(default_factory=list)
    messages: int = 0
    bad_frames: int = 0
    duration_s: float = 0.0

    @property
    def alarms(self) -> list[Check]:
        """The checks something on the link caused (not just the timer)."""
        return [check for check in self.checks if check.alarm]


def watch_link(
    link: Link,
    clock: Clock,
    *,
    poll_interval_s: float = 5.0,
    idle_s: float = 0.5,
    own: tuple[int, int] = (1, 191),
    watch_fence: bool = False,
) -> WatchReplay:
    """Feed everything ``link`` delivers (until ``LinkClosed``) to a fresh ``MissionWatcher``."""
    start = clock.monotonic()
    connection = MavConnection(link, clock, source_system=own[0], source_component=own[1])
    watcher = MissionWatcher(
        start, poll_interval_s=poll_interval_s, idle_s=idle_s, own=own, watch_fence=watch_fence
    )
    found = False
    replay = WatchReplay()
    while True:
        now = clock.monotonic()
        check = watcher.due(now)
        if check is not None:
            replay.checks.append(check)
        try:
            batch = connection.recv(max(watcher.next_deadline(now) - now, 0.0) or 1.0)
        except LinkTimeout:
            continue
        except LinkClosed:
            # The end of the log: the link is idle from now on, so what is pending falls due.
            final = watcher.due(max(watcher.next_deadline(clock.monotonic()), clock.monotonic()))
            if final is not None and final.alarm:
                replay.checks.append(final)
            break
        for message in batch:
            replay.messages += 1
            if (
                not found
                and isinstance(message, Heartbeat)
                and message.src_component == 1
                and message.autopilot != MavAutopilot.INVALID
            ):
                found = True
                watcher.autopilot = (message.src_system, 1)
            watcher.observe(message, clock.monotonic())
    replay.bad_frames = connection.stats.bad_frames
    replay.duration_s = clock.monotonic() - start
    return replay
