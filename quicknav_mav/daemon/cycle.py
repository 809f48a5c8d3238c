"""One check: download, compare, rewrite, upload and verify, tell the ground station.

Layer: edge (daemon). Uses the ``MissionClient`` (mavlink), ``rewrite_mission`` (use case) and
the fence-to-obstacles conversion (formats); no sockets or files of its own.

The outcome of a check is one of ``Outcome``; the service loop turns it into back-off, retries
and (with ``--once``) the exit status. The safety rules live here:

* nothing is uploaded when the rewrite changes nothing, or in a dry run;
* nothing is uploaded while the vehicle is armed (unless allowed): the check is retried later;
* a rewrite that is impossible leaves the mission as it is and sends a WARNING naming the item;
* every rewrite is checked against the vehicle's FENCE list (``daemon.fence``); one the fence
  policy refuses is never uploaded: the mission stays as the operator uploaded it, the log has a
  ``fence_breach`` event naming the item and the zone, and the ground station a WARNING;
* an upload is only reported once the read-back matches (``MissionClient.upload(verify=True)``,
  which restores the original on failure); the list this check downloaded is the original
  (``upload(original=...)``), so the vehicle is not read twice;
* on a forced stop in the middle of the upload the transfer is cut, and the mission read at the
  start of the check is put back (verified) before the daemon exits;
* in flight (``in_flight``) only what the vehicle has not flown yet is re-planned, by
  ``daemon.inflight``; a half-uploaded list found while armed is left alone (CRITICAL).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from datetime import UTC, datetime
from functools import partial
from typing import Any

from ..errors import (
    FenceBreachError,
    LinkClosed,
    MissionResultError,
    MissionStateUnknown,
    PlanningError,
    QuicknavError,
    RemoteProtocolError,
    UserInputError,
)
from ..formats import fence_obstacles
from ..formats.obstacle_sources import ObstacleSources
from ..mavlink.client import MissionClient, UploadReport
from ..mavlink.home import request_home
from ..mavlink.messages import MissionResult, StatusText
from ..mavlink.probe import ListMark
from ..mavlink.wire_items import Flavour
from ..mission.legs import ARDUPILOT
from ..mission.model import Mission, MissionType, Position
from ..mission.nearby import Area, area_around
from ..mission.obstacles import ObstacleSet
from ..rewrite import RewriteResult, rewrite_mission
from ..rewriting.blocked_guard import refuse_blocked
from ..rewriting.current_item import resume_at
from ..rewriting.flyable import rewrite_flyable
from ..rewriting.near import NEAR_MARGIN_M, rewrite_near
from .config import DEFAULT_FENCE_POLICY, DaemonSettings, fence_required
from .fence import VehicleFence, breach_of, fence_rule_for
from .flight import VehicleFlight
from .hashing import mission_hash, plan_hash
from .inflight import InFlightReplanner
from .journal import PendingUpload, UploadJournal
from .lifecycle import GuardLink, StopRequest
from .notify import (
    SEVERITY_WARNING,
    armed_text,
    blocked_text,
    failure_text,
    fence_breach_text,
    fence_unreadable_text,
    fence_warning_text,
    flight_text,
    home_unknown_text,
    rewritten_text,
    summary,
    unchecked_from_home,
)
from .outcome import CheckReport, Outcome, with_outcome
from .recovery import recover_unfinished, restore_after_cut
from .watcher import Check, MissionWatcher, Reason

__all__ = ["CheckReport", "CheckRunner", "Outcome"]

log = logging.getLogger("quicknav_mav.daemon")

SEVERITY_CRITICAL = 2
_TRANSIENT_RESULTS = frozenset({MissionResult.ERROR, MissionResult.OPERATION_CANCELLED})
_MAX_TRANSIENT_FAILURES = 3


class CheckRunner:
    """Runs checks for one connection to the autopilot.

    Args:
        client: the transfer client on the guarded link.
        guard: that link (for aborts).
        settings: the daemon's settings.
        obstacles: the obstacles from files.
        watcher: told what each check found.
        stop: the stop request (a forced stop aborts an upload).
        send_text: sends a STATUSTEXT to the ground station.
        armed: whether the vehicle is armed now.
        sources: obstacle files read near each mission (``formats.obstacle_sources``), the
            same way ``convert`` reads them, with geozones active now (and for the flight).
        journal: where an upload under way is written down (``daemon.journal``).
        inflight: the in-flight re-planner (``daemon.inflight``), when ``in_flight`` is on.
    """

    def __init__(
        self,
        client: MissionClient,
        guard: GuardLink,
        settings: DaemonSettings,
        obstacles: ObstacleSet,
        watcher: MissionWatcher,
        stop: StopRequest,
        send_text: Callable[[StatusText], None],
        armed: Callable[[], bool],
        *,
        sources: ObstacleSources | None = None,
        journal: UploadJournal | None = None,
        inflight: InFlightReplanner | None = None,
    ) -> None:
        self.sources = sources
        self.inflight = inflight
        """Re-plans a flying vehicle's mission (``in_flight``); None: an armed vehicle is left alone."""
        self.client = client
        self.guard = guard
        self.settings = settings
        self.obstacles = obstacles
        self.watcher = watcher
        self.stop = stop
        self.send_text = send_text
        self.armed = armed
        self.journal = journal or UploadJournal(None)
        self._armed_told: str | None = None
        self._failures: dict[str, int] = {}
        self.fence = VehicleFence(client, required=fence_required(settings))
        """The vehicle's fence on this connection (read with every new list and every alarm)."""
        self._last_read: tuple[str, Mission | None] | None = None
        self._fence_refused = False
        clock = client.clock
        self.flight = VehicleFlight(
            settings, client, lambda message: watcher.observe(message, clock.monotonic())
        )
        """The flight model's parameters, read from the vehicle once on this connection."""
        self._began = (0.0, dict(client.phase_s))  # a check's start, and the transfer time so far
        self._mission_mark: ListMark | None = None
        """The last MISSION download's count and plan id (a light poll compares them)."""
        self._items_read = 0
        self._content: str | None = None
        """The plan hash of the lists last read."""
        self._plan_s = 0.0
        self._denied = 0
        """Reads refused in a row (DENIED: another sender's upload is open)."""

    def run(self, check: Check) -> CheckReport:
        """Download, compare and, for a new list, rewrite and upload it.

        Raises:
            LinkError: the link failed (the service re-opens it); never for a forced stop.
        """
        self._began = (self.client.clock.monotonic(), dict(self.client.phase_s))
        try:
            with self._timed_poll(check):
                changed = self._counts_changed(check)
                if changed is not None and not changed:
                    log.debug(
                        "mission unchanged (MISSION_COUNT as last read)",
                        extra={"event": "unchanged", "reasons": _reasons(check), "light": True},
                    )
                    return CheckReport(Outcome.UNCHANGED, items_before=self._items_read)
                mission, fence = self._download(check, fence_changed=bool(changed))
                self._denied = 0
        except (MissionResultError, RemoteProtocolError) as exc:
            self.watcher.retry()
            # DENIED to a read is the autopilot busy with someone else's transfer (a ground
            # station uploading): expected, and the retry reads what it uploaded.
            busy = isinstance(exc, MissionResultError) and exc.result == MissionResult.DENIED
            # Read again every ``busy_retry`` while the upload lasts: said once, not each time.
            self._denied = self._denied + 1 if busy else 0
            log.log(
                (logging.INFO if self._denied <= 1 else logging.DEBUG) if busy else logging.WARNING,
                "cannot read the mission%s: %s",
                " yet (another transfer is in progress; trying again)" if busy else "",
                exc,
                extra={"event": "download_failed"},
            )
            return CheckReport(Outcome.RETRY, busy=busy)
        except LinkClosed:
            if self.stop.forced:
                return CheckReport(Outcome.ABORTED)  # nothing was changed yet
            raise
        pending = self.journal.pending()
        if pending is not None and pending.system == self.client.target_system:
            recovered = recover_unfinished(self, pending, mission, fence)
            if recovered is not None:
                return recovered
        content = self._content = plan_hash(mission, fence)
        if not self.watcher.is_new(content):
            log.debug("mission unchanged", extra={"event": "unchanged", "reasons": _reasons(check)})
            return CheckReport(Outcome.UNCHANGED, items_before=len(mission.items))
        log.info(
            "new mission on the vehicle: %d items",
            len(mission.items),
            extra={"event": "new_mission", "items": len(mission.items), "reasons": _reasons(check)},
        )
        report = self.rewrite_and_upload(mission, fence, content)
        # Until the operator's list passes the fence check, every poll reads the fence again:
        # on ArduPilot a wider fence is seen only that way.
        self._fence_refused = report.outcome in (Outcome.FENCE_BREACH, Outcome.NO_FENCE)
        return report

    @contextmanager
    def _timed_poll(self, check: Check) -> Iterator[None]:
        """For the timed poll alone, no busy polling. The poll usually finds the list it read
        last time, and nobody waits for it: polling the socket for each item's answer would
        spend more CPU than the whole download otherwise costs (measured against the mock with
        752 items every 5 s: 2.3 % of a core instead of 1.4 %; docs/performance.md). Alarms and
        uploads keep the configured ``busy_poll``."""
        config = self.client.config
        if check.reasons != {Reason.POLL} or not config.busy_poll_s:
            yield
            return
        self.client.config = replace(config, busy_poll_s=0.0)
        try:
            yield
        finally:
            self.client.config = config

    def _counts_changed(self, check: Check) -> bool | None:
        """For a timed poll that may be light: whether a list's MISSION_COUNT (count, plan id)
        differs from its last download's. None: the check downloads anyway.

        A poll is light between two full ones (``Check.full``), and always where every list's
        mark says what it holds: a plan id (PX4's CRC32 of the items changes with any item), or
        a count of 0. ArduPilot gives no plan id, so an upload of the same length shows only in
        the full poll's download; the count still catches every other upload where
        MISSION_CURRENT does not stream. Three datagrams per list instead of two per item.
        """
        if check.reasons != {Reason.POLL} or self._fence_refused or self._mission_mark is None:
            return None
        if self._content is None or self.watcher.is_new(self._content):
            return None  # the list last read was not dealt with (yet): read it again
        marks = {MissionType.MISSION: self._mission_mark}
        if self.fence.mark is not None and self.fence.unavailable is None:
            marks[MissionType.FENCE] = self.fence.mark
        if check.full and not all(m.opaque_id or not m.count for m in marks.values()):
            return None
        for mission_type, mark in marks.items():
            if self.client.count(mission_type) != mark:
                return True
        return False

    def _download(self, check: Check, *, fence_changed: bool = False) -> tuple[Mission, Mission | None]:
        started = self.client.clock.monotonic()
        mission = self.client.download(MissionType.MISSION)
        self._mission_mark = ListMark(self.client.last_download_count, self.client.last_download_opaque_id)
        self._items_read = len(mission.items)
        if self.inflight is not None:  # the time per item in-flight uploads are timed by
            self.inflight.measured(self.client.clock.monotonic() - started, len(mission.items) + 1)
        # The plan id of what was read is the MISSION_CURRENT baseline: an upload that lands
        # before the next MISSION_CURRENT is then a change, not the baseline (PX4; 0 elsewhere).
        self.watcher.downloaded(MissionType.MISSION, self.client.last_download_opaque_id)
        flown = mission_hash(mission)
        last = self._last_read
        if (
            last is not None
            and last[0] == flown
            and not check.alarm
            and not self._fence_refused
            and not fence_changed
        ):
            # A timed poll that finds the list it read last time: the fence read with it still
            # stands, and a second download per poll would double the time the vehicle is busy
            # (PX4 ignores a ground station's MISSION_COUNT meanwhile). A fence change raises an
            # alarm on PX4 (fence_id) and behind a router; after a fence refusal it is read anyway.
            return mission, last[1]
        fence = self.fence.read()
        if fence is not None:
            self.watcher.downloaded(MissionType.FENCE, self.fence.opaque_id)
        self._last_read = (flown, fence)
        return mission, fence

    def _obstacles(self, fence: Mission | None) -> ObstacleSet:
        if fence is None:
            return self.obstacles
        from_fence = fence_obstacles(
            fence, source="vehicle fence", safe_margin_m=self.obstacles.safe_margin_m
        )
        return self.obstacles.merged_with(from_fence) if self.obstacles.obstacles else from_fence

    def _rewrite(
        self, mission: Mission, fence: Mission | None, policy: str, home: Position | None = None
    ) -> RewriteResult:
        own = self._obstacles(fence if self.settings.obstacles_from_fence else None)
        options: dict[str, Any] = {
            "planner": self.settings.planner,
            # Unset: the default altitude, guarded against detours far below their legs.
            "altitude": 10.0 if self.settings.altitude is None else self.settings.altitude,
            "max_descent_m": self.settings.max_descent if self.settings.altitude is None else None,
            "clearance_m": self.settings.clearance,
            "fence": fence if fence is not None and fence.items else None,
            "fence_policy": policy,
            "fence_rule": fence_rule_for(self.settings.fence_rule, self.client.flavour),
            "vehicle_home": home,
            "target": self.client.target,  # inserted waypoints in the form this firmware keeps
            # How its jumps and takeoffs are read: ArduPilot's, or both readings when not ArduPilot.
            "autopilot": ARDUPILOT if self.client.flavour is Flavour.ARDUPILOT else None,
        }
        flight = self.flight.options()
        rewrite: Callable[..., RewriteResult] = (
            rewrite_mission if flight is None else partial(rewrite_flyable, flight=flight)
        )
        sources = self.sources
        if sources is None or not sources.paths:
            return rewrite(mission, own, **options)
        sources.at = datetime.now(UTC)  # the edge reads the wall clock: geozones active now

        def fetch(area: Area, duration_s: float) -> ObstacleSet:
            found = sources.fetch(area, duration_s)
            return found.merged_with(own) if own.obstacles else found

        near = rewrite_near(
            mission, fetch, margin_m=self.settings.clearance + NEAR_MARGIN_M, rewrite=rewrite, **options
        )
        for line in sources.summaries:
            log.info(
                "%s", line.line(), extra={"event": "obstacles_read", "path": line.path, "kept": line.kept}
            )
        return near.result

    def _obstacles_near(self, mission: Mission, fence: Mission | None) -> ObstacleSet:
        """Every obstacle near the whole mission: files, fence, the live feed (in flight)."""
        own = self._obstacles(fence if self.settings.obstacles_from_fence else None)
        sources = self.sources
        if sources is None or not sources.paths:
            return own
        sources.at = datetime.now(UTC)
        points = [(i.x, i.y) for i in mission.items if i.position is not None and i.x is not None and i.y is not None]
        home = mission.home_position
        if home is not None:
            points.append((home.lat_deg, home.lon_deg))
        area = area_around([points], self.settings.clearance + NEAR_MARGIN_M)
        found = sources.fetch(area, 3600.0)
        if not own.obstacles:
            return found
        # The live feed may name an obstacle as a file does: the newer report wins.
        ids = {spec.id for spec in own.obstacles}
        files = replace(found, obstacles=tuple(s for s in found.obstacles if s.id not in ids))
        return files.merged_with(own)

    def _vehicle_home(self, mission: Mission) -> Position | None:
        """HOME_POSITION, asked for when the mission has no home of its own (PX4)."""
        if mission.home_position is not None:
            return None
        home = request_home(self.client)
        log.info(
            "vehicle home: %s",
            "unknown" if home is None else f"{home.lat_deg:.7f}, {home.lon_deg:.7f}, {home.alt_m:.1f} m AMSL",
            extra={"event": "vehicle_home", "known": home is not None},
        )
        return home

    def rewrite_and_upload(
        self, mission: Mission, fence: Mission | None, content: str, *, vehicle_list: Mission | None = None
    ) -> CheckReport:
        """Rewrite ``mission`` and upload it; ``vehicle_list``: what the vehicle holds, when that
        is not ``mission`` (a half-uploaded list being repaired: the rewrite is uploaded even if
        it changes nothing)."""
        before = len(mission.items)
        if fence is None and self.fence.required:
            self.watcher.handled(content)  # warn once per mission; a reconnect tries again
            self.send_text(fence_unreadable_text())
            log.warning(
                "mission left unchanged: the fence check was asked for and the vehicle's fence "
                "cannot be read (%s)",
                self.fence.unavailable,
                extra={"event": "fence_unavailable_unchanged", "reason": self.fence.unavailable},
            )
            return CheckReport(Outcome.NO_FENCE, items_before=before)
        if self.inflight is not None and vehicle_list is None and self.armed():
            inflight = self.inflight
            if inflight.home is None:
                inflight.home = self._vehicle_home(mission)
            obstacles = self._obstacles_near(mission, fence)
            return inflight.handle(mission, fence, content, obstacles, inflight.home)
        policy = self.settings.fence_policy or DEFAULT_FENCE_POLICY
        home = self._vehicle_home(mission)
        planning = self.client.clock.monotonic()
        try:
            result = self._rewrite(mission, fence, policy, home)
            refuse_blocked(result, self.settings.blocked_policy)
        except FenceBreachError as exc:
            return self._refused_by_fence(mission, fence, content, exc, home)
        except (UserInputError, PlanningError) as exc:
            self.watcher.handled(content)  # warn once, not at every poll
            self.send_text(failure_text(exc))
            log.warning(
                "mission left unchanged: %s",
                exc,
                extra={"event": "rewrite_impossible", "item": _item(exc), "error": type(exc).__name__},
            )
            return CheckReport(Outcome.IMPOSSIBLE, items_before=before)
        self._plan_s = self.client.clock.monotonic() - planning
        for warning in result.warnings:
            log.warning("%s", warning.message, extra={"event": "rewrite_warning", "code": warning.code})
        unchecked = home_unknown_text(result) if mission.home_position is None and home is None else None
        if unchecked is not None:
            gaps, rtls = unchecked_from_home(result)
            log.warning(
                "home unknown (the mission has none and the vehicle sent no HOME_POSITION): the legs "
                "into item(s) %s and the RTL leg(s) of item(s) %s are NOT checked against obstacles",
                ", ".join(map(str, gaps)) or "none",
                ", ".join(map(str, rtls)) or "none",
                extra={"event": "home_unknown", "unchecked_items": gaps, "rtl_items": rtls},
            )
        for text in (unchecked, blocked_text(result), fence_warning_text(result), flight_text(result)):
            if text is not None:
                self.send_text(text)
        points, added = summary(result)
        report = CheckReport(
            Outcome.CLEAR,
            items_before=before,
            items_after=len(result.mission.items),
            inserted=points,
            added_m=added,
        )
        if not result.changed and vehicle_list is None:
            self.watcher.handled(content)
            where = "" if unchecked is None else " where checked (see home_unknown)"
            log.info(
                "route clear of obstacles%s: nothing to upload",
                where,
                extra={"event": "clear", "items": before},
            )
            return report
        fields = {"items_before": before, "items_after": len(result.mission.items), "inserted": points}
        if self.settings.dry_run:
            self.watcher.handled(content)
            self.send_text(rewritten_text(result, dry_run=True))
            log.info(
                "dry run: would upload %d items (%d avoidance points, +%.0f m)",
                len(result.mission.items),
                points,
                added,
                extra={"event": "dry_run", **fields, "added_m": round(added, 1)},
            )
            return with_outcome(report, Outcome.DRY_RUN)
        if self.armed():  # in flight only ``inflight`` uploads, and never a whole rewrite
            # Checked after the download and rewrite, so that the ground station learns at once
            # that its new mission was not rewritten; the service re-checks on disarming.
            if self._armed_told != content:
                self._armed_told = content
                self.send_text(armed_text())
                log.warning("vehicle armed: new mission not rewritten", extra={"event": "armed"})
            return with_outcome(report, Outcome.ARMED)
        return self._upload(mission, fence, result, report)

    def _refused_by_fence(
        self,
        mission: Mission,
        fence: Mission | None,
        content: str,
        error: FenceBreachError,
        home: Position | None,
    ) -> CheckReport:
        """The fence policy refused the rewrite: leave the list, log the breach, warn the GCS."""
        self.watcher.handled(content)  # warn once, not at every poll
        try:  # the same rewrite under "warn" names the zones and the point (only for the log)
            warned: RewriteResult | None = self._rewrite(mission, fence, "warn", home)
        except QuicknavError:
            warned = None
        breach = breach_of(error, warned)
        self.send_text(fence_breach_text(breach))
        log.warning(
            "mission left unchanged: %s",
            error.message,
            extra={**breach.log_fields(), "policy": self.settings.fence_policy or DEFAULT_FENCE_POLICY},
        )
        return CheckReport(Outcome.FENCE_BREACH, items_before=len(mission.items), breach=breach)

    def _upload(
        self, mission: Mission, fence: Mission | None, result: RewriteResult, report: CheckReport
    ) -> CheckReport:
        self.guard.deadline_cuts = False  # an upload ends (or restores) on its own, never half-way
        try:
            # The list was read a moment ago: no second read before the upload.
            uploaded = self._uploading(resume_at(result), mission)  # where a flying PX4 goes on
        except LinkClosed:
            if not self.stop.forced:
                raise  # the journal stays: the next connection finds out what the vehicle holds
            if restore_after_cut(self.client, self.guard, mission):
                self.journal.finish()
            return with_outcome(report, Outcome.ABORTED)
        except MissionStateUnknown as exc:
            self.watcher.retry()  # the journal stays: the next check completes the upload
            self.send_text(
                StatusText(severity=SEVERITY_CRITICAL, text="QuickNav: upload failed; CHECK MISSION")
            )
            log.critical("%s", exc, extra={"event": "mission_state_unknown"})
            return with_outcome(report, Outcome.RETRY)
        except MissionResultError as exc:
            self.journal.finish()  # refused, then restored or unchanged: a whole list again
            if exc.result == MissionResult.DENIED:
                self.watcher.retry()
                log.warning("upload denied: %s", exc, extra={"event": "denied"})
                return with_outcome(report, Outcome.RETRY)
            content = plan_hash(mission, fence)
            failures = self._failures[content] = self._failures.get(content, 0) + 1
            # PX4 answers ERROR when its own transfer timer runs out (a lossy link), and a
            # cancelled transfer is not the list's fault: retry those a few times.
            if exc.result in _TRANSIENT_RESULTS and failures < _MAX_TRANSIENT_FAILURES:
                self.watcher.retry()
                log.warning("upload failed (%d): %s", failures, exc, extra={"event": "upload_failed"})
                return with_outcome(report, Outcome.RETRY)
            self.watcher.handled(content)
            self.send_text(
                StatusText(severity=SEVERITY_WARNING, text=f"QuickNav: upload refused ({exc.result})")
            )
            log.error("upload refused: %s", exc, extra={"event": "rejected", "result": exc.result})
            return with_outcome(report, Outcome.REJECTED)
        except RemoteProtocolError as exc:
            self.journal.finish()  # the client restored the original, or found it unchanged
            self.watcher.retry()
            log.warning("upload failed: %s", exc, extra={"event": "upload_failed"})
            return with_outcome(report, Outcome.RETRY)
        self.journal.finish()
        read_back = uploaded.read_back if uploaded.read_back is not None else result.mission
        self.watcher.uploaded(plan_hash(read_back, fence), uploaded.opaque_id)
        self._last_read = (mission_hash(read_back), fence)  # the fence it was checked against
        self.send_text(rewritten_text(result))
        log.info(
            "uploaded the rewritten mission: %d avoidance points, +%.0f m",
            report.inserted,
            report.added_m,
            extra={
                "event": "uploaded",
                "items_before": report.items_before,
                "items_after": report.items_after,
                "inserted": report.inserted,
                "added_m": round(report.added_m, 1),
                "attempts": uploaded.attempts,
                "opaque_id": uploaded.opaque_id,
                **self._split(),
            },
        )
        return with_outcome(report, Outcome.UPLOADED)

    def _split(self) -> dict[str, float]:
        """Where this check's time went, seconds: the downloads (mission and fence), the rewrite,
        the upload, the read-back, and all of it since the check began."""
        began, before = self._began
        spent = self.client.phase_s

        def phase(name: str) -> float:
            return round(spent.get(name, 0.0) - before.get(name, 0.0), 3)

        return {
            "download_s": phase("download"),
            "plan_s": round(self._plan_s, 3),
            "upload_s": phase("upload"),
            "read_back_s": phase("verify"),
            "total_s": round(self.client.clock.monotonic() - began, 3),
        }

    def _uploading(self, rewritten: Mission, original: Mission) -> UploadReport:
        # Written down before the first MISSION_COUNT: a kill from here on leaves a record.
        self.journal.begin(PendingUpload(self.client.target_system, original, rewritten))
        try:
            return self.client.upload(rewritten, verify=True, original=original)
        finally:
            self.guard.deadline_cuts = True


def _reasons(check: Check) -> str:
    return ",".join(sorted(reason.value for reason in check.reasons))


def _item(error: QuicknavError) -> str | None:
    return None if error.item is None else str(error.item)
