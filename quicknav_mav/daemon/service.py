"""``Daemon``: the companion-computer service loop.

Layer: edge (daemon). Owns one link at a time (opened by an injected factory), one clock, and
nothing else: no threads, no signal handlers (the CLI installs those and calls
``stop.request()``). The loop is a plain ``recv(timeout)`` loop (STYLE section 6):

1. Open the link (``open_link()``); on failure back off (exponential, capped) and try again.
2. Identify as MAV_TYPE_ONBOARD_CONTROLLER (sysid/compid from the settings, 191 by default) with
   a HEARTBEAT every second, also during transfers (``GuardLink``).
3. Find the autopilot: a HEARTBEAT from component 1 (and ``target_system``, if set) whose
   ``autopilot`` is not MAV_AUTOPILOT_INVALID. Its ``autopilot`` field gives the flavour (home at
   seq 0 or not) unless the settings force one; its ``base_mode`` says whether it is armed.
   Ask it for MISSION_CURRENT on our port (``streams.StreamRequest``: SET_MESSAGE_INTERVAL,
   else REQUEST_DATA_STREAM), which an ArduCopter does not stream there unasked.
4. Feed every message to the ``MissionWatcher``; when it hands out a check, run it
   (``cycle.CheckRunner``): download, compare, rewrite, upload, verify, STATUSTEXT.
5. No HEARTBEAT from the autopilot for ``reconnect_after`` seconds, or a link error: close the
   link and go back to 1. A stop request ends the loop after the transfer under way.

With ``once`` the first check that reaches an outcome ends the run; its outcome gives the exit
status (0 done, 2 rewrite impossible or refused by the fence policy, 3 link failure or a fence
that the check needs and the vehicle does not give).

In flight (``in_flight``, docs/inflight.md) the loop also keeps the vehicle's position, target
and mode (``VehicleState``, asking for GLOBAL_POSITION_INT too), reads the live obstacle feed
(``feed``, ``feed_socket``) between messages, and retries a re-plan that waited for the vehicle
to move on (``InFlightReplanner``).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from ..errors import EXIT_LINK, EXIT_USER, LinkClosed, LinkError, LinkTimeout
from ..firmware import Vehicle
from ..formats.obstacle_sources import ObstacleSources
from ..mavlink.client import MissionClient
from ..mavlink.codec import Flavour
from ..mavlink.connection import MavConnection
from ..mavlink.link import Clock, Link
from ..mavlink.messages import Heartbeat, MavAutopilot, Message, StatusText
from ..mavlink.protocol import TransferConfig
from ..mavlink.signing import LinkSigning, SigningConfig
from ..mission.obstacles import ObstacleSet
from .backoff import Backoff
from .config import DaemonSettings, full_poll_interval_s
from .cycle import CheckReport, CheckRunner, Outcome
from .feed import FeedEvent, ObstacleFeed
from .feed_socket import FeedSocket
from .inflight import InFlightReplanner
from .journal import UploadJournal
from .lifecycle import GuardLink, StopRequest
from .memory import release_memory
from .notify import empty_obstacles_text
from .streams import StreamRequest
from .systemd import NullNotifier, ServiceNotifier
from .vehicle_state import VehicleState
from .watcher import MissionWatcher

__all__ = ["Daemon", "DaemonStats"]

log = logging.getLogger("quicknav_mav.daemon")

MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_STATE_ACTIVE = 4
MAV_MODE_FLAG_SAFETY_ARMED = 128
AUTOPILOT_COMPONENT = 1
_MAX_WAIT_S = 1.0
_FEED_WAIT_S = 0.05
"""With a live obstacle feed the loop looks at its socket at least this often (seconds)."""
GLOBAL_POSITION_INT_ID = 33
MAV_DATA_STREAM_POSITION = 6
_EXIT = {
    Outcome.UNCHANGED: 0,
    Outcome.CLEAR: 0,
    Outcome.UPLOADED: 0,
    Outcome.DRY_RUN: 0,
    Outcome.ABORTED: 0,
    Outcome.IMPOSSIBLE: EXIT_USER,
    Outcome.FENCE_BREACH: EXIT_USER,
    Outcome.NO_FENCE: EXIT_LINK,
    Outcome.ARMED: EXIT_USER,
    Outcome.REJECTED: EXIT_LINK,
    Outcome.DEFERRED: 0,
}
_NOT_FINAL = (Outcome.RETRY, Outcome.DEFERRED)
BUSY_WINDOW_S = 4.0
"""How long refused reads are tried again every ``busy_retry``: half of ArduPilot's 8 s upload
timeout (``MissionItemProtocol::update``: ``upload_timeout_ms``)."""


@dataclass(slots=True)
class DaemonStats:
    """What the daemon did so far (for tests, logs and the demo)."""

    connections: int = 0
    checks: int = 0
    outcomes: list[CheckReport] = field(default_factory=list)
    texts: list[StatusText] = field(default_factory=list)

    def count(self, outcome: Outcome) -> int:
        return sum(1 for report in self.outcomes if report.outcome is outcome)


def _progress(phase: str, done: int, total: int) -> None:
    log.debug("%s: %d/%d", phase, done, total)


class _Session:
    """One opened link: its guard, connection, and (once found) the autopilot and client."""

    def __init__(self, link: Link, guard: GuardLink, connection: MavConnection, now: float) -> None:
        self.link = link
        self.guard = guard
        self.connection = connection
        self.client: MissionClient | None = None
        self.runner: CheckRunner | None = None
        self.autopilot: Heartbeat | None = None
        self.flavour: Flavour | None = None
        self.last_heard = now
        self.armed = False
        self.address: object = None
        """Where the autopilot's HEARTBEATs come from (UDP); its state is read from there only."""
        self.spoofed = 0
        self.streams: StreamRequest | None = None
        self.position_streams: StreamRequest | None = None
        self.vehicle: VehicleState | None = None
        """The flying vehicle's state (``in_flight`` only)."""
        self.inflight: InFlightReplanner | None = None


class Daemon:
    """Watch the autopilot's mission and rewrite every new one around the obstacles.

    Args:
        settings: what to do (``config.DaemonSettings``).
        obstacles: the obstacles read from the settings' files.
        open_link: opens the link to the autopilot (called again to reconnect).
        clock: the clock the links time their ``recv`` with.
        signing: MAVLink 2 signing of our link, if any.
        stop: the stop request the CLI's signal handlers set.
        wall_time: Unix time in seconds, for signing timestamps.
        sleep: waits between reconnection attempts (default: the stop request's interruptible
            wait; a test on a fake clock passes ``clock.advance``).
        sources: obstacle files of any format read near each mission (``convert``'s loader);
            checked for changes before every check (size, modification time, SIGHUP): a change
            re-reads them and checks the vehicle's list again, even the daemon's own upload.
        notifier: told when the daemon is ready, what it is doing, and (once a second, from
            the HEARTBEAT and between reconnection attempts) that its loop is alive.
        feed: the live obstacle feed's socket (``obstacle_feed``), opened by the CLI.
        record: takes one dict per flight event for the flight record (``flight_record``).
    """

    def __init__(
        self,
        settings: DaemonSettings,
        obstacles: ObstacleSet,
        *,
        open_link: Callable[[], Link],
        clock: Clock,
        signing: SigningConfig | None = None,
        stop: StopRequest | None = None,
        wall_time: Callable[[], float] = time.time,
        sleep: Callable[[float], object] | None = None,
        sources: ObstacleSources | None = None,
        feed: FeedSocket | None = None,
        record: Callable[[dict[str, object]], None] | None = None,
        notifier: ServiceNotifier | None = None,
    ) -> None:
        self.settings = settings
        self.notifier: ServiceNotifier = notifier or NullNotifier()
        """systemd's readiness, status and watchdog (``daemon.systemd``); nothing by default."""
        self.file_obstacles = obstacles
        self.obstacles = obstacles
        self.sources = sources
        self.open_link = open_link
        self.clock = clock
        self.stop = stop or StopRequest()
        self.wall_time = wall_time
        self._sleep = sleep or self.stop.wait
        self.signing = None if signing is None else LinkSigning(signing, unix_time_s=wall_time())
        now = clock.monotonic()
        self.watcher = MissionWatcher(
            now,
            poll_interval_s=settings.poll_interval,
            full_poll_interval_s=full_poll_interval_s(settings),
            idle_s=settings.idle,
            autopilot=(settings.target_system or 1, AUTOPILOT_COMPONENT),
            own=(settings.sysid, settings.compid),
            watch_fence=True,  # every rewrite is checked against the fence
        )
        self.transfer_backoff = Backoff(initial_s=1.0, max_s=settings.backoff_max)
        self._denied_since: float | None = None
        """When the autopilot began refusing reads (DENIED), for ``BUSY_WINDOW_S``."""
        self.link_backoff = Backoff(initial_s=0.5, max_s=settings.backoff_max)
        self.stats = DaemonStats()
        self.journal = UploadJournal(settings.state_dir)
        """Where an upload under way is written down (``daemon.journal``); None: not kept."""
        self._session: _Session | None = None
        self.feed_socket = feed
        self.feed: ObstacleFeed | None = None
        """The obstacles the feed reported (with ``feed``)."""
        if feed is not None or settings.replans_in_flight:
            self.feed = ObstacleFeed(
                safe_margin_m=obstacles.safe_margin_m, reserved_ids=frozenset(s.id for s in obstacles.obstacles)
            )
        self._feed_version = 0
        self.record: Callable[[dict[str, object]], None] | None = None
        """Appends one flight event (with ``t``, Unix seconds) to the flight record, if kept."""
        if record is not None:
            keep = record
            self.record = lambda event: keep({"t": round(self.wall_time(), 3), **event})
        self._recorded_fix = -1e9
        self._once_deadline: float | None = None
        """With ``once``: when the run gives up (``once_timeout`` after the start)."""
        self._told_empty_obstacles = False

    @property
    def vehicle(self) -> VehicleState | None:
        """The flying vehicle's state on the current connection (``in_flight`` only)."""
        return self._session.vehicle if self._session is not None else None

    # -- the outer loop: links -------------------------------------------------------------------

    def run(self) -> int:
        """Serve until stopped (or, with ``once``, until the current mission is handled).

        Returns:
            The exit status: 0, or with ``once`` 2 (rewrite impossible) / 3 (link failure).
        """
        log.info(
            "quicknav-mav daemon starting",
            extra={
                "event": "start",
                "connect": self.settings.connect,
                "sysid": self.settings.sysid,
                "compid": self.settings.compid,
                "dry_run": self.settings.dry_run,
                "signing": self.signing is not None,
            },
        )
        status = 0
        if self.settings.once:
            self._once_deadline = self.clock.monotonic() + self.settings.once_timeout
        self.notifier.ready(f"looking for the autopilot on {self.settings.connect}")
        try:
            while not self.stop.requested:
                try:
                    link = self.open_link()
                except LinkError as exc:
                    if self.settings.once:
                        log.error("cannot open the link: %s", exc, extra={"event": "link_error"})
                        return EXIT_LINK
                    self._wait_before_reconnect(exc)
                    continue
                self.stats.connections += 1
                try:
                    result = self._serve(link)
                except LinkError as exc:
                    if self.settings.once:
                        if self._once_expired():
                            return self._once_timed_out()
                        log.error("link failed: %s", exc, extra={"event": "link_error"})
                        return EXIT_LINK
                    self._wait_before_reconnect(exc)
                    continue
                finally:
                    link.close()
                    self._session = None
                if result is not None:
                    status = result
                    break
        finally:
            if self.signing is not None:
                self.signing.close(self.wall_time())
            self.notifier.stopping(f"stopped: {self.stop.reason or 'done'}")
            if self.feed_socket is not None:
                self.feed_socket.close()
            log.info("quicknav-mav daemon stopped", extra={"event": "stop", "reason": self.stop.reason})
        return status

    def _once_expired(self) -> bool:
        return self._once_deadline is not None and self.clock.monotonic() >= self._once_deadline

    def _once_timed_out(self) -> int:
        """``--once`` ran out of time: say what it was waiting for; status 3."""
        session = self._session
        if session is None or session.autopilot is None:
            waiting = "no autopilot was found"
        elif not self.stats.checks:
            waiting = "the mission was never read"
        else:
            last = self.stats.outcomes[-1].outcome.value if self.stats.outcomes else "none"
            waiting = f"{self.stats.checks} checks, none with an outcome (last: {last})"
        log.error(
            "daemon --once gave up after %g s (once_timeout): %s; the vehicle's mission was not changed",
            self.settings.once_timeout,
            waiting,
            extra={"event": "once_timeout", "checks": self.stats.checks},
        )
        return EXIT_LINK

    def _wait_before_reconnect(self, error: LinkError) -> None:
        until = self.link_backoff.failed(self.clock.monotonic())
        delay = max(until - self.clock.monotonic(), 0.0)
        log.warning(
            "link trouble: %s; reconnecting in %.1f s",
            error,
            delay,
            extra={"event": "reconnect", "delay_s": round(delay, 2)},
        )
        self.notifier.status(f"link trouble, reconnecting in {delay:.0f} s: {error}")
        end = self.clock.monotonic() + delay
        for _ in range(math.ceil(delay / _MAX_WAIT_S)):  # in slices: the watchdog hears from us
            left = end - self.clock.monotonic()
            if left <= 0 or self.stop.requested:
                break
            self._sleep(min(left, _MAX_WAIT_S))
            self.notifier.watchdog()

    # -- one link --------------------------------------------------------------------------------

    def _serve(self, link: Link) -> int | None:
        """Run on one link until stopped (None), or the ``once`` check is done (its status).

        Raises:
            LinkError: the link failed or the autopilot went silent (re-open).
        """
        guard = GuardLink(link, self.clock, self._beat, self.stop)
        guard.deadline = self._once_deadline
        connection = self._connection(guard)
        session = _Session(link, guard, connection, self.clock.monotonic())
        self._session = session
        self.watcher.reset_link()
        while not self.stop.requested:
            now = self.clock.monotonic()
            if self._once_expired():
                return self._once_timed_out()
            # Silence, not a missed HEARTBEAT: during a transfer the client reads the link.
            if now - max(session.last_heard, guard.last_received) > self.settings.reconnect_after:
                raise LinkTimeout(f"no HEARTBEAT from the autopilot in {self.settings.reconnect_after:g} s")
            self._send_all(session, session.streams.poll(now) if session.streams is not None else [])
            if session.position_streams is not None:
                self._send_all(session, session.position_streams.poll(now))
            self._read_feed(session, now)
            report = self._maybe_check(session, now)
            if report is None and session.inflight is not None and session.inflight.due(now):
                report = self._record(session.inflight.retry())
            if report is not None:
                if self.settings.once and report.outcome not in _NOT_FINAL:
                    return _EXIT.get(report.outcome, 0)
                if report.outcome is Outcome.ABORTED:
                    return 0
                continue
            try:
                batch = session.connection.recv(self._wait_s(session, now))
            except LinkTimeout:
                continue
            except LinkClosed:
                if self.stop.forced:
                    return 0
                if self._once_expired():
                    return self._once_timed_out()
                raise
            sender = session.guard.last_sender
            for message in batch:
                self._on_message(session, message, sender)
        return 0

    def _connection(self, link: Link) -> MavConnection:
        return MavConnection(
            link,
            self.clock,
            source_system=self.settings.sysid,
            source_component=self.settings.compid,
            signing=self.signing,
        )

    def _wait_s(self, session: _Session, now: float) -> float:
        # The same silence the loop reconnects on: a transfer that read (and consumed) the
        # HEARTBEATs for longer than ``reconnect_after`` must not leave a wake-up in the past,
        # which on a fake clock waits for nothing and spins.
        wake = max(session.last_heard, session.guard.last_received) + self.settings.reconnect_after
        if session.runner is not None:
            wake = min(wake, max(self.watcher.next_deadline(now), self.transfer_backoff.not_before))
        for streams in (session.streams, session.position_streams):
            streams_due = streams.deadline() if streams is not None else None
            if streams_due is not None:
                wake = min(wake, streams_due)
        if session.inflight is not None and session.inflight.pending is not None:
            wake = min(wake, session.inflight.pending.next_try)
        longest = _MAX_WAIT_S
        if self.feed_socket is not None:
            longest = _FEED_WAIT_S
        if self.feed is not None:
            expiry = self.feed.next_expiry()
            if expiry is not None:
                wake = min(wake, expiry)
        return min(max(wake - now, 0.0), longest)

    # -- in flight -------------------------------------------------------------------------------

    def _armed(self, session: _Session) -> bool:
        """Armed by its last HEARTBEAT, or (in flight mode) seen flying by its last position: a
        lost HEARTBEAT must not make a flying vehicle look disarmed, which would get it a whole
        rewrite instead of the in-flight re-plan."""
        vehicle = session.vehicle
        return session.armed or (vehicle is not None and vehicle.airborne(self.clock.monotonic()))

    def _read_feed(self, session: _Session, now: float) -> None:
        """Answer the feed's datagrams; a change re-plans (the mission is checked again)."""
        feed, sock = self.feed, self.feed_socket
        if feed is None:
            return
        if sock is not None:
            for data, sender in sock.receive():
                sock.answer(sender, feed.handle(data, now))
        feed.expire(now)
        version, self._feed_version = self._feed_version, feed.version
        if feed.version == version:
            return
        for event in feed.events[-(feed.version - version):]:
            self._feed_event(event)
        merged = feed.obstacles()
        self.obstacles = (
            self.file_obstacles.merged_with(merged) if self.file_obstacles.obstacles else merged
        ) if merged.obstacles else self.file_obstacles
        if session.runner is not None:
            session.runner.obstacles = self.obstacles
        if session.inflight is not None:
            session.inflight.reported_at = feed.reported_at
        self.watcher.obstacles_changed()

    def _feed_event(self, event: FeedEvent) -> None:
        shape = event.obstacle.shape if event.obstacle is not None else None
        where = {"lat": getattr(shape, "lat_deg", None), "lon": getattr(shape, "lon_deg", None)}
        log.info("obstacle feed: %s %s", event.op, event.obstacle_id or "",
                 extra={"event": "obstacle_feed", "op": event.op, "id": event.obstacle_id, **where})  # fmt: skip
        if self.record is not None:
            half = event.obstacle.half_size_m if event.obstacle is not None else None
            self.record({"kind": "obstacle", "op": event.op, "id": event.obstacle_id, "half_size_m": half,
                         **where})  # fmt: skip

    def _record(self, report: CheckReport) -> CheckReport:
        self.stats.checks += 1
        self.stats.outcomes.append(report)
        return report

    def _maybe_check(self, session: _Session, now: float) -> CheckReport | None:
        if session.runner is None or not self.transfer_backoff.ready(now):
            return None
        if self.sources is not None and self.sources.changed():
            log.info("obstacle files changed: reading them again", extra={"event": "obstacles_changed"})
            self.sources.forget()
            self.watcher.obstacles_changed()
            if session.inflight is not None:
                session.inflight.reported_at = now
        check = self.watcher.due(now)
        if check is None:
            return None
        self.stats.checks += 1
        report = replace(session.runner.run(check), at=check.at, reasons=check.reasons)
        if report.outcome not in (Outcome.UNCHANGED, Outcome.RETRY):
            release_memory()  # a rewrite ran: its garbage would keep the idle daemon at its peak
        self.stats.outcomes.append(report)
        self.notifier.status(f"last check: {report.outcome.value} ({report.items_before} items)")
        if not report.busy:
            self._denied_since = None
        if report.outcome in (Outcome.ARMED, Outcome.DEFERRED):
            pass  # no back-off: disarming (or the vehicle moving on) triggers the next check
        elif report.outcome is Outcome.RETRY and report.busy and self._reading_again_soon(now):
            # ArduPilot refuses a read only while it receives someone's upload, and says so at
            # once: asking again soon finds the end of that upload, where the doubling back-off
            # (1, 2, 4 s...) would find it up to a back-off late.
            until = self.transfer_backoff.wait(self.clock.monotonic(), self.settings.busy_retry)
            log.debug("reading again in %.1f s", until - self.clock.monotonic(), extra={"event": "backoff"})
        elif report.outcome is Outcome.RETRY:
            until = self.transfer_backoff.failed(self.clock.monotonic())
            log.info("retrying in %.1f s", until - self.clock.monotonic(), extra={"event": "backoff"})
        else:
            self.transfer_backoff.succeeded()
        return report

    def _reading_again_soon(self, now: float) -> bool:
        """True while the reads have been refused for less than ``BUSY_WINDOW_S``: an upload
        still open after that may be a stalled one, which ArduPilot drops after 8 s leaving a
        list half old, half new; the daemon then backs off as before instead of reading it the
        moment it is dropped."""
        if self._denied_since is None:
            self._denied_since = now
        return now - self._denied_since < BUSY_WINDOW_S

    # -- messages --------------------------------------------------------------------------------

    def _on_message(self, session: _Session, message: Message, sender: object = None) -> None:
        now = self.clock.monotonic()
        if self._spoofed(session, message, sender):
            return
        if isinstance(message, Heartbeat) and self._is_autopilot(message):
            session.last_heard = now
            was_armed = session.armed
            session.armed = bool(message.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
            if was_armed and not session.armed and session.runner is not None:
                self.watcher.retry()  # a mission left alone while armed is handled now
            flavour = self._flavour_of(message)
            if session.client is None:
                session.address = sender
                self._found_autopilot(session, message, flavour)
            elif flavour is not session.flavour:
                # An autopilot does not change firmware while connected: the numbering stays
                # the one of the first HEARTBEAT (a reconnect learns it again).
                log.debug("HEARTBEAT.autopilot %d ignored: the flavour stays %s", message.autopilot,
                          session.flavour.value if session.flavour else "?")  # fmt: skip
        self._route_streams(session, message, now)
        self._observe_vehicle(session, message, now)
        self.watcher.observe(message, now)

    def _during_transfer(self, session: _Session, message: Message) -> None:
        """A message from the autopilot the client read during one of our transfers: the stream
        requests and the vehicle state still get it. (Dropped, a COMMAND_ACK answering our
        SET_MESSAGE_INTERVAL made the request fall back, and a flying vehicle's positions and
        HEARTBEATs went unseen for as long as checks ran back to back, so that a loaded daemon
        in flight could wait for a position that never reached it.)"""
        now = self.clock.monotonic()
        if isinstance(message, Heartbeat):
            session.last_heard = now
        self._route_streams(session, message, now)
        self._observe_vehicle(session, message, now)

    def _route_streams(self, session: _Session, message: Message, now: float) -> None:
        if session.streams is not None:
            self._send_all(session, session.streams.handle(message))
            if session.streams.outcome is not None and session.position_streams is None and session.vehicle is not None:
                # One request at a time: a COMMAND_ACK does not say which message it is for.
                self._ask_positions(session, session.streams.target, now)
            elif session.position_streams is not None:
                self._send_all(session, session.position_streams.handle(message))
        elif session.position_streams is not None:
            self._send_all(session, session.position_streams.handle(message))

    def _ask_positions(self, session: _Session, target: tuple[int, int], now: float) -> None:
        """Ask for GLOBAL_POSITION_INT (Copter streams none on a port that did not ask)."""
        session.position_streams = StreamRequest(
            target, rate_hz=self.settings.position_rate,
            message_id=GLOBAL_POSITION_INT_ID, stream_id=MAV_DATA_STREAM_POSITION, name="GLOBAL_POSITION_INT",
        )  # fmt: skip
        self._send_all(session, session.position_streams.start(now))

    def _observe_vehicle(self, session: _Session, message: Message, now: float) -> None:
        state = session.vehicle
        found = session.autopilot
        if state is None or found is None:
            return
        if (message.src_system, message.src_component) != (found.src_system, AUTOPILOT_COMPONENT):
            return
        state.observe(message, now)
        if self.record is not None and state.fix is not None and state.fix.at == now and now - self._recorded_fix >= 1.0:
            self._recorded_fix = now
            fix = state.fix
            self.record({"kind": "position", "lat": fix.lat_deg, "lon": fix.lon_deg,
                         "alt": round(fix.alt_m, 2), "seq": state.target_seq, "mode": state.mode})  # fmt: skip

    def _spoofed(self, session: _Session, message: Message, sender: object) -> bool:
        """True for a frame with the autopilot's ids from another address than its own (UDP):
        vehicle state (armed, flavour, mission state) comes from the vehicle only."""
        found = session.autopilot
        if found is None or session.address is None or sender is None or sender == session.address:
            return False
        if (message.src_system, message.src_component) != (found.src_system, AUTOPILOT_COMPONENT):
            return False
        session.spoofed += 1
        if session.spoofed == 1:
            log.warning(
                "frames claiming to be the autopilot (system %d) from %s, not from the vehicle at %s: "
                "ignored; where others can reach the link, use MAVLink 2 signing (--require-signing)",
                found.src_system, sender, session.address, extra={"event": "spoofed", "sender": str(sender)},
            )  # fmt: skip
        return True

    def _send_all(self, session: _Session, messages: list[Message]) -> None:
        for message in messages:
            session.connection.send(message)

    def _is_autopilot(self, heartbeat: Heartbeat) -> bool:
        if heartbeat.src_component != AUTOPILOT_COMPONENT or heartbeat.autopilot == MavAutopilot.INVALID:
            return False
        wanted = self.settings.target_system
        if wanted is not None:
            return heartbeat.src_system == wanted
        found = self._session.autopilot if self._session is not None else None
        return found is None or heartbeat.src_system == found.src_system

    def _flavour_of(self, heartbeat: Heartbeat) -> Flavour:
        if self.settings.flavour is not None:
            return Flavour(self.settings.flavour)
        return Flavour.from_autopilot(heartbeat.autopilot)

    def _found_autopilot(self, session: _Session, heartbeat: Heartbeat, flavour: Flavour) -> None:
        session.autopilot = heartbeat
        session.flavour = flavour
        config = TransferConfig(
            timeout_s=self.settings.timeout,
            item_timeout_s=self.settings.item_timeout,
            retries=self.settings.retries,
            busy_poll_s=self.settings.busy_poll,
        )
        client = MissionClient(
            session.guard,
            self.clock,
            flavour=flavour,
            target_system=heartbeat.src_system,
            target_component=AUTOPILOT_COMPONENT,
            source_system=self.settings.sysid,
            source_component=self.settings.compid,
            config=config,
            signing=self.signing,
            progress=_progress,
            vehicle=Vehicle.from_heartbeat(heartbeat.autopilot, heartbeat.type),
        )
        client.autopilot.address = session.address  # the same pin during transfers
        client.observe = lambda message: self._during_transfer(session, message)
        session.client = client
        session.connection = client.connection
        self.watcher.autopilot = (heartbeat.src_system, AUTOPILOT_COMPONENT)
        if self.settings.replans_in_flight:
            session.vehicle = VehicleState(client.target.vehicle, home_on_wire=flavour.home_on_wire)
            session.vehicle.observe(heartbeat, self.clock.monotonic())
            session.inflight = InFlightReplanner(
                client, self.settings, session.vehicle, self.watcher, self.journal, self.send_text,
                observe=lambda m: self._observe_vehicle(session, m, self.clock.monotonic()),
                record=self.record,
            )  # fmt: skip
        session.runner = CheckRunner(
            client,
            session.guard,
            self.settings,
            self.obstacles,
            self.watcher,
            self.stop,
            self.send_text,
            lambda: self._armed(session),
            sources=self.sources,
            journal=self.journal,
            inflight=session.inflight,
        )
        if session.inflight is not None:  # re-planned in flight for the path flown, as before take-off
            session.inflight.flight = session.runner.flight.options
        self.notifier.status(f"autopilot found: system {heartbeat.src_system}, {flavour.value} numbering")
        log.info(
            "autopilot found: system %d, %s numbering",
            heartbeat.src_system,
            flavour.value,
            extra={"event": "autopilot", "system": heartbeat.src_system, "flavour": flavour.value},
        )
        if self.settings.mission_current_rate > 0 and session.streams is None:
            session.streams = StreamRequest(
                (heartbeat.src_system, AUTOPILOT_COMPONENT), rate_hz=self.settings.mission_current_rate
            )
            self._send_all(session, session.streams.start(self.clock.monotonic()))
        elif session.vehicle is not None and session.position_streams is None:
            self._ask_positions(session, (heartbeat.src_system, AUTOPILOT_COMPONENT), self.clock.monotonic())
        self._warn_empty_obstacles()

    def _warn_empty_obstacles(self) -> None:
        """An obstacle file without obstacles: logged and told to the ground station, once."""
        empty = tuple(dict.fromkeys(self.obstacles.empty_sources))
        if not empty or self._told_empty_obstacles:
            return
        self._told_empty_obstacles = True
        for source in empty:
            log.warning(
                "%s holds no obstacles; nothing from it is avoided (an empty or wrong file?)",
                source,
                extra={"event": "obstacles_empty", "source": source},
            )
        self.send_text(empty_obstacles_text(empty))

    # -- sending ---------------------------------------------------------------------------------

    def _beat(self) -> None:
        self.notifier.watchdog()  # once a second, inside transfers too (``GuardLink``)
        session = self._session
        if session is None:
            return
        session.connection.send(
            Heartbeat(
                type=MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot=MavAutopilot.INVALID,
                base_mode=0,
                custom_mode=0,
                system_status=MAV_STATE_ACTIVE,
            )
        )
        if self.signing is not None:
            self.signing.tick(self.wall_time())

    def send_text(self, text: StatusText) -> None:
        """Send a STATUSTEXT to the ground station (through the autopilot's links)."""
        self.stats.texts.append(text)
        log.info("STATUSTEXT %s", text.text, extra={"event": "statustext", "severity": text.severity})
        session = self._session
        if session is not None:
            try:
                session.connection.send(text)
            except LinkError as exc:
                log.warning("cannot send STATUSTEXT: %s", exc)
