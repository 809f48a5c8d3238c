"""``MissionWatcher``: decides when a new mission may have been uploaded. Pure logic, no I/O.

Layer: edge (daemon), but pure: it is fed messages and the time, and never reads a clock,
sends anything or logs. The service loop asks it ``due(now)`` and reports back what a download
found (``is_new``, ``handled``, ``uploaded``).

How a companion computer can notice an upload it did not take part in (protocol.md 1.7), in the
order the watcher trusts them:

1. ``MISSION_CURRENT.mission_id`` (or ``fence_id``) non-zero and changed: PX4's CRC32 plan id.
2. Upload traffic seen on the link, when we sit behind a router that forwards the ground
   station's traffic: MISSION_COUNT (or MISSION_CLEAR_ALL) from another sender to the autopilot,
   then items, then MISSION_ACK(ACCEPTED) from the autopilot to that sender.
3. ``MISSION_CURRENT.total`` changed, or ``mission_state`` moved in a way only a new list
   explains: to or from NO_MISSION, or back to NOT_STARTED from ACTIVE/PAUSED/COMPLETE. Flight
   progress (NOT_STARTED -> ACTIVE -> COMPLETE) is not an alarm.
4. A periodic check: the fallback that always works (ArduPilot keeps mission_id at 0 and sends
   the upload's ACK only on the uploading link). Every ``poll_interval_s``; it is *full* (the
   list downloaded and compared by content hash) every ``full_poll_interval_s``, and in between
   *light*: the service asks only for MISSION_COUNT and downloads when its count or plan id
   differs from the last read (``Check.full``; ``daemon.cycle``).

Any of 1-3 makes a check *pending* (and full); 4 makes one *due* every ``poll_interval_s``. A check is
handed out only when the transfer is idle: no mission-protocol traffic between others and the
autopilot for ``idle_s``, and no other sender's upload open (one silent for ``stale_s`` counts
as abandoned, as ArduPilot gives up after 8 s). ArduPilot answers DENIED to a download while it
receives an upload, and its uploads are written in place, so reading mid-upload is useless.

Each download's plan id (``MISSION_COUNT.opaque_id``, PX4's CRC32; 0 on ArduPilot) becomes the
``mission_id`` (``fence_id``) baseline (``downloaded``): without it the baseline would be the
first MISSION_CURRENT after the start-up read, and a ground station upload landing between the
two would be taken for the baseline and missed until the next poll.

Our own uploads never cause a loop: the id in our upload's ACK and the hash of our read-back are
remembered as ours, and the MISSION_CURRENT baseline is re-learnt after our upload.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from ..mavlink.messages import (
    Message,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionCurrent,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    MissionResult,
)
from ..mission.model import MissionType

__all__ = ["Check", "MissionWatcher", "Reason"]

MISSION_STATE_UNKNOWN = 0
MISSION_STATE_NO_MISSION = 1
MISSION_STATE_NOT_STARTED = 2
_STARTED_STATES = frozenset({3, 4, 5})  # ACTIVE, PAUSED, COMPLETE
_TRANSFER_MESSAGES = (
    MissionCount,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    MissionAck,
    MissionClearAll,
)


class Reason(Enum):
    """Why a check is due."""

    STARTUP = "startup"
    """The mission on the vehicle when the daemon (re)connects."""
    MISSION_ID = "mission_id"
    """MISSION_CURRENT carried a new non-zero plan id."""
    UPLOAD_SEEN = "upload_seen"
    """Another sender's upload was accepted on this link."""
    TOTAL_CHANGED = "total_changed"
    """MISSION_CURRENT.total changed."""
    STATE_CHANGED = "state_changed"
    """MISSION_CURRENT.mission_state changed in a way only a new list explains."""
    RETRY = "retry"
    """An earlier check failed (DENIED, timeout) and is tried again."""
    POLL = "poll"
    """The periodic download."""
    OBSTACLES = "obstacles"
    """The obstacle files changed (or SIGHUP): the vehicle's list, even our own, is checked again."""


_NOT_ALARMS = frozenset({Reason.POLL, Reason.STARTUP, Reason.RETRY, Reason.OBSTACLES})


@dataclass(frozen=True, slots=True)
class Check:
    """A download-and-compare the service should run now.

    Attributes:
        reasons: why (several triggers merge into one check).
        at: when it was handed out, clock seconds.
    """

    reasons: frozenset[Reason]
    at: float
    full: bool = True
    """The list must be downloaded and compared. False only for a timed poll between two full
    ones: the service may then ask for MISSION_COUNT first (a count or plan id that did not
    change since the last read means the list did not, where the autopilot gives a plan id)."""

    @property
    def alarm(self) -> bool:
        """True when something on the link suggested a new mission (not just the timer)."""
        return bool(self.reasons - _NOT_ALARMS)


class MissionWatcher:
    """Watch an autopilot's traffic and decide when to download and compare its mission.

    Args:
        now: the clock reading at start, seconds.
        poll_interval_s: period of the fallback check.
        full_poll_interval_s: period of the full fallback check (download and compare); the
            polls between are light (``Check.full`` False). None: every poll is full.
        idle_s: quiet time on the mission protocol before a check is handed out.
        stale_s: an open upload by someone else silent this long counts as abandoned.
        autopilot: (sysid, compid) of the autopilot.
        own: our (sysid, compid); our traffic is never an alarm.
        watch_fence: fence changes count too (the daemon checks every rewrite against the fence).
    """

    def __init__(
        self,
        now: float,
        *,
        poll_interval_s: float = 5.0,
        full_poll_interval_s: float | None = None,
        idle_s: float = 0.5,
        stale_s: float = 10.0,
        autopilot: tuple[int, int] = (1, 1),
        own: tuple[int, int] = (1, 191),
        watch_fence: bool = False,
    ) -> None:
        if poll_interval_s <= 0 or idle_s < 0 or stale_s <= 0:
            raise ValueError("poll_interval_s and stale_s must be > 0 and idle_s >= 0")
        if full_poll_interval_s is not None and full_poll_interval_s <= 0:
            raise ValueError("full_poll_interval_s must be > 0")
        self.poll_interval_s = poll_interval_s
        self.full_poll_interval_s = poll_interval_s if full_poll_interval_s is None else full_poll_interval_s
        self.idle_s = idle_s
        self.stale_s = stale_s
        self.autopilot = autopilot
        self.own = own
        self.watch_fence = watch_fence
        self._types = {int(MissionType.MISSION)} | ({int(MissionType.FENCE)} if watch_fence else set())
        self._pending: set[Reason] = {Reason.STARTUP}
        self._next_poll = now + poll_interval_s
        self._next_full = now + self.full_poll_interval_s
        self._last_traffic: float | None = None
        self._uploads: dict[tuple[int, int, int], float] = {}
        self._total: int | None = None
        self._state: int | None = None
        self._ids: dict[str, int] = {}
        self._own_ids: set[int] = set()
        self._own_hashes: set[str] = set()
        self._known_hash: str | None = None
        self.alarms = 0
        """How many alarms (triggers other than the timer) were raised so far."""
        self.handed_out = 0
        """How many checks ``due`` handed out."""

    # -- observing ---------------------------------------------------------------------------

    def observe(self, message: Message, now: float) -> None:
        """Take one received message into account."""
        sender = (message.src_system, message.src_component)
        if sender == self.own:
            return  # our own traffic echoed by a router
        if sender == self.autopilot:
            if isinstance(message, MissionCurrent):
                self._mission_current(message)
            elif isinstance(message, _TRANSFER_MESSAGES):
                self._from_autopilot(message, now)
            return
        if isinstance(message, _TRANSFER_MESSAGES) and self._addressed_to_autopilot(message):
            self._from_other(message, sender, now)

    def _addressed_to_autopilot(self, message: Message) -> bool:
        system = getattr(message, "target_system", 0)
        component = getattr(message, "target_component", 0)
        return system in (0, self.autopilot[0]) and component in (0, self.autopilot[1])

    def _raise(self, reason: Reason) -> None:
        if reason not in self._pending:
            self.alarms += 1
        self._pending.add(reason)

    def _mission_current(self, m: MissionCurrent) -> None:
        for name, value, mission_type in (
            ("mission", m.mission_id, MissionType.MISSION),
            ("fence", m.fence_id, MissionType.FENCE),
        ):
            if int(mission_type) not in self._types:
                continue
            previous = self._ids.get(name)
            self._ids[name] = value
            if value != 0 and previous is not None and value != previous and value not in self._own_ids:
                self._raise(Reason.MISSION_ID)
        if m.total != 0:  # 0: the extension is absent (MAVLink 1, old firmware)
            if self._total is not None and m.total != self._total:
                self._raise(Reason.TOTAL_CHANGED)
            self._total = m.total
        if m.mission_state != MISSION_STATE_UNKNOWN:
            previous_state = self._state
            self._state = m.mission_state
            if previous_state is not None and _new_list_explains(previous_state, m.mission_state):
                self._raise(Reason.STATE_CHANGED)

    def _from_other(self, m: Message, sender: tuple[int, int], now: float) -> None:
        self._last_traffic = now
        mission_type = int(getattr(m, "mission_type", 0))
        key = (sender[0], sender[1], mission_type)
        if isinstance(m, MissionCount | MissionClearAll):
            self._uploads[key] = now  # an upload (or clear) begins
        elif isinstance(m, MissionItemInt) and key in self._uploads:
            self._uploads[key] = now

    def _from_autopilot(self, m: Message, now: float) -> None:
        target = (getattr(m, "target_system", 0), getattr(m, "target_component", 0))
        if target == self.own:
            return  # our own transfer
        self._last_traffic = now
        mission_type = int(getattr(m, "mission_type", 0))
        key = (target[0], target[1], mission_type)
        if isinstance(m, MissionRequest) and key in self._uploads:
            self._uploads[key] = now
        elif isinstance(m, MissionAck) and key in self._uploads:
            del self._uploads[key]
            if m.result == MissionResult.ACCEPTED and mission_type in self._types:
                self._raise(Reason.UPLOAD_SEEN)

    # -- deciding ----------------------------------------------------------------------------

    def _expire(self, now: float) -> None:
        for key, last in list(self._uploads.items()):
            if now - last >= self.stale_s:
                del self._uploads[key]

    def busy(self, now: float) -> bool:
        """True while someone else's transfer is going on (or ended less than ``idle_s`` ago)."""
        self._expire(now)
        if self._uploads:
            return True
        # the same sum as ``next_deadline``: woken at that deadline, the link is idle (a difference
        # ``now - last < idle`` can round below ``idle`` there and cost another wait)
        return self._last_traffic is not None and now < self._last_traffic + self.idle_s

    def due(self, now: float) -> Check | None:
        """The check to run now, if one is pending or the poll timer ran out and the link is idle."""
        if not self._pending and now < self._next_poll:
            return None
        if self.busy(now):
            return None
        reasons = set(self._pending)
        if now >= self._next_poll:
            reasons.add(Reason.POLL)
        self._pending.clear()
        self._next_poll = now + self.poll_interval_s
        # Due times are compared with a little slack: a poll woken at its deadline must not
        # miss a full check due a rounding error later.
        full = reasons != {Reason.POLL} or now >= self._next_full - 1e-6
        if full:
            self._next_full = now + self.full_poll_interval_s
        self.handed_out += 1
        return Check(frozenset(reasons), now, full)

    def next_deadline(self, now: float) -> float:
        """When ``due`` may next return a check (for the service loop's wait)."""
        self._expire(now)
        wake = now if self._pending else self._next_poll
        if self._uploads:
            wake = max(wake, min(self._uploads.values()) + self.stale_s)
        if self._last_traffic is not None:
            wake = max(wake, self._last_traffic + self.idle_s)
        return wake

    @property
    def own_ids(self) -> frozenset[int]:
        """The plan ids of our own uploads (from their ACKs): never an alarm."""
        return frozenset(self._own_ids)

    @property
    def pending(self) -> frozenset[Reason]:
        """Reasons waiting for the next check."""
        return frozenset(self._pending)

    # -- what a check found --------------------------------------------------------------------

    def is_new(self, content_hash: str) -> bool:
        """True when a downloaded list is neither the one last handled nor one we uploaded."""
        return content_hash != self._known_hash and content_hash not in self._own_hashes

    def handled(self, content_hash: str) -> None:
        """The service has dealt with this list (left it, warned about it): do not redo it."""
        self._known_hash = content_hash

    def downloaded(self, mission_type: MissionType, opaque_id: int) -> None:
        """A download read the list whose plan id is ``opaque_id`` (0: the autopilot sends none).

        That id is what MISSION_CURRENT reports for the list just handled, so it is the
        baseline: a later MISSION_CURRENT with another id is a new upload, even if it is the
        first MISSION_CURRENT since the link was opened.
        """
        if opaque_id == 0 or int(mission_type) not in self._types:
            return
        self._ids["fence" if mission_type == MissionType.FENCE else "mission"] = opaque_id

    def uploaded(self, content_hash: str, opaque_id: int) -> None:
        """We uploaded a list: its read-back hash and its plan id are ours."""
        self._known_hash = content_hash
        self._own_hashes.add(content_hash)
        if opaque_id:
            self._own_ids.add(opaque_id)
            self._ids["mission"] = opaque_id
        # Our upload changes total and state: learn them afresh rather than raise an alarm.
        self._total = None
        self._state = None

    def obstacles_changed(self) -> None:
        """The obstacles changed: no list counts as handled, not even our own upload."""
        self._known_hash = None
        self._own_hashes.clear()
        self._pending.add(Reason.OBSTACLES)

    def retry(self) -> None:
        """The check failed (DENIED, timeout, link trouble): keep a check pending."""
        self._pending.add(Reason.RETRY)

    def reset_link(self) -> None:
        """The link was re-opened: re-learn the baselines, and check the vehicle's list again."""
        self._total = None
        self._state = None
        self._ids.clear()
        self._uploads.clear()
        self._last_traffic = None
        self._pending.add(Reason.STARTUP)


def _new_list_explains(previous: int, state: int) -> bool:
    if previous == state:
        return False
    if MISSION_STATE_NO_MISSION in (previous, state):
        return True
    return state == MISSION_STATE_NOT_STARTED and previous in _STARTED_STATES
