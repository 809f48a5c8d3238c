"""``InFlightReplanner``: re-plan what a flying vehicle has not flown yet, and upload it safely.

Layer: edge (daemon). Uses the MissionClient (mavlink), the pure re-plan
(``rewriting.inflight``), the firmware's in-flight rules (``firmware.inflight``) and the timing
rule (``inflight_timing``); no sockets or files of its own.

Called by a check (``cycle.CheckRunner``) when the vehicle is armed and ``in_flight`` is on:
the obstacles changed (a file, SIGHUP, the live feed) or a ground station uploaded a new list in
flight. What it guarantees (docs/inflight.md):

* Legs already flown are never touched: the re-plan starts at the vehicle's position and target
  and inserts nothing before the target (``rewriting.inflight``).
* The vehicle keeps flying toward the right item: on PX4 that item is uploaded with
  ``current = 1`` at its (unchanged) seq; on ArduPilot, when the item at the target's seq
  changed, MAV_CMD_DO_SET_MISSION_CURRENT for that seq follows the final ACK at once, and also
  after a restore (repeated only while the vehicle still flies to it).
* The upload starts only when it ends, at its worst at the configured risk (``inflight_bound``:
  the link's measured loss, the firmware's retry timers, the plan time and the position's age),
  before the vehicle could read an item not yet written, move on from its target, or reach the
  new zone (``inflight_timing``); otherwise it waits for the vehicle to pass its target, or,
  when the vehicle flies into the zone with no time left, it is too late.
* On ArduPilot the upload is checked again at its first changed item (``inflight_commit``):
  if the vehicle could by then read an unwritten changed item before the rest is written, the
  upload stops there, the vehicle keeps its old list (read back), and the re-plan is retried.
* When the new obstacles cannot be avoided (the vehicle or a waypoint inside a zone, no path, a
  jump loop around the vehicle, the upload failing), the mission stays as it was or is
  restored, the ground station gets a WARNING naming the obstacle and the item, and the
  configured action (``in_flight_action``: ``warn``, ``loiter``, ``rtl``) is taken once.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import LinkClosed, MissionResultError, MissionStateUnknown, RemoteProtocolError, UploadStopped
from ..firmware import Firmware
from ..firmware.inflight import has_change_detector
from ..firmware.modes import set_mode_params
from ..mavlink.client import MissionClient
from ..mavlink.commands import send_command
from ..mavlink.messages import Message, StatusText
from ..mavlink.wire_items import Flavour
from ..mission.legs import ARDUPILOT
from ..mission.model import Mission, Position
from ..mission.obstacles import ObstacleSet
from ..rewriting.current_item import with_current
from ..rewriting.flyable import FlightOptions
from ..rewriting.inflight import InFlightPlan, InFlightProblem, InFlightStatus, VehicleFix, replan_in_flight
from .config import DEFAULT_FENCE_POLICY, DaemonSettings
from .fence import fence_rule_for
from .hashing import mission_hash, plan_hash
from .inflight_bound import Bound, RetryTimers, command_attempts, upload_bound
from .inflight_commit import CommitGuard, commit_seq, moved_m
from .inflight_texts import (
    action_text,
    problem_text,
    replanned_text,
    too_late_text,
    upload_failed_text,
    upload_stopped_text,
)
from .inflight_timing import Decision, decide
from .journal import PendingUpload, UploadJournal
from .outcome import CheckReport, Outcome
from .vehicle_state import Fix, VehicleState
from .watcher import MissionWatcher

__all__ = ["InFlightReplanner"]

log = logging.getLogger("quicknav_mav.daemon")

CMD_DO_SET_MISSION_CURRENT = 224
CMD_DO_SET_MODE = 176
FIX_MAX_AGE_S = 3.0
"""A position older than this is not planned from (the vehicle is asked for 4 Hz)."""
RETRY_AFTER_S = 1.0
"""A waiting re-plan is tried again when the vehicle's target or mode changes, or after this."""
_DEFAULT_PER_ITEM_S = 0.05


@dataclass(slots=True)
class _Pending:
    mission: Mission
    fence: Mission | None
    content: str
    obstacles: ObstacleSet
    home: Position | None
    changed: int
    next_try: float
    for_state: bool = False
    """It waits for a position, a target or the mission mode: tried again as soon as all are known."""


class InFlightReplanner:
    """One connection's in-flight re-planner (see the module docstring).

    Args:
        client: the transfer client on the guarded link.
        settings: the daemon's settings (planner, clearance, fence, ``in_flight_action``).
        vehicle: the vehicle's state, fed by the service from the autopilot's own frames.
        watcher: told about our uploads (never an alarm) and what was handled.
        journal: where an upload under way is written down.
        send_text: sends a STATUSTEXT to the ground station.
        observe: where messages seen while waiting for a COMMAND_ACK go (the service's loop).
        record: called with one dict per event for the flight record (None: none kept).
    """

    def __init__(
        self,
        client: MissionClient,
        settings: DaemonSettings,
        vehicle: VehicleState,
        watcher: MissionWatcher,
        journal: UploadJournal,
        send_text: Callable[[StatusText], None],
        *,
        observe: Callable[[Message], None] | None = None,
        record: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        self.client = client
        self.settings = settings
        self.vehicle = vehicle
        self.watcher = watcher
        self.journal = journal
        self.send_text = send_text
        self.observe = observe
        self.record = record
        self.home: Position | None = None
        """The vehicle's home (HOME_POSITION), asked for once per connection."""
        self.reported_at: float | None = None
        """When the obstacles last changed (the feed, a file, SIGHUP): latencies count from it."""
        self.per_item_s = _DEFAULT_PER_ITEM_S
        """Measured seconds per item of the last transfers (download and upload)."""
        self.own_seqs: frozenset[int] = frozenset()
        self.own_hash: str | None = None
        self.pending: _Pending | None = None
        self.flight: Callable[[], FlightOptions | None] | None = None
        """The flight model's options (``CheckRunner.flight``: the vehicle's parameters, read once
        per connection); None or returning None: straight legs."""
        self.uploads = 0
        self._told: set[str] = set()
        self._acted: set[str] = set()

    # -- what the service asks --------------------------------------------------------------

    def measured(self, seconds: float, items: int) -> None:
        """A transfer of ``items`` items took ``seconds``: the time per item uploads are timed by."""
        if items > 0 and seconds > 0:
            self.per_item_s = seconds / (items + 2)

    def due(self, now: float) -> bool:
        """True when a waiting re-plan should be tried again."""
        pending = self.pending
        if pending is None:
            return False
        if self.vehicle.changed != pending.changed or now >= pending.next_try:
            return True
        return pending.for_state and self._ready(now)

    def _ready(self, now: float) -> bool:
        """The vehicle flies its mission and its position (recent) and target are known."""
        state = self.vehicle
        return (
            state.flying_mission
            and state.fix is not None
            and state.target_seq is not None
            and state.fresh(now, FIX_MAX_AGE_S)
        )

    def retry(self) -> CheckReport:
        """Try the waiting re-plan again (the vehicle moved on, or time passed)."""
        pending = self.pending
        assert pending is not None
        self.pending = None
        return self.handle(pending.mission, pending.fence, pending.content, pending.obstacles, pending.home)

    # -- one re-plan ------------------------------------------------------------------------

    def handle(
        self,
        mission: Mission,
        fence: Mission | None,
        content: str,
        obstacles: ObstacleSet,
        home: Position | None,
    ) -> CheckReport:
        """Re-plan ``mission`` (what the vehicle holds) from where the vehicle is."""
        now = self.client.clock.monotonic()
        self.pending = None
        before = len(mission.items)
        state = self.vehicle
        fix, target = state.fix, state.target_seq
        if fix is None or target is None or not self._ready(now):
            why = "not flying the mission" if not state.flying_mission else "no recent position or target"
            return self._wait(mission, fence, content, obstacles, home, now, why, for_state=True)
        own = self.own_seqs if self.own_hash == mission_hash(mission) else frozenset()
        flight = self.flight() if self.flight is not None else None  # read before the clock starts
        started = time.perf_counter()
        plan = replan_in_flight(
            mission,
            obstacles,
            fix=VehicleFix(lat_deg=fix.lat_deg, lon_deg=fix.lon_deg, alt_m=fix.alt_m, target_seq=target),
            own_seqs=own,
            vehicle_home=home,
            clearance_m=self.settings.clearance,
            flight=flight,
            **self._options(fence),
        )
        plan_ms = (time.perf_counter() - started) * 1000.0
        if plan.status is InFlightStatus.UNCHANGED:
            self.watcher.handled(content)
            log.info(
                "in flight: the route still to fly is clear",
                extra={"event": "inflight_clear", "target_seq": target},
            )
            return CheckReport(Outcome.CLEAR, items_before=before, items_after=before)
        if plan.status is InFlightStatus.BLOCKED:
            self.watcher.handled(content)
            self._problems(plan, content, act=True)
            return CheckReport(Outcome.IMPOSSIBLE, items_before=before, items_after=before)
        # The vehicle flies on while the plan is made (the flight model makes that longer: about
        # 1.5 s for 700 items): that time comes before the upload's.
        planning_s = max(self.client.clock.monotonic() - now, 0.0)
        storage, turned = self._bounds(plan, target, planning_s=planning_s, position_age_s=max(now - fix.at, 0.0))
        timing = decide(
            estimate_s=storage.bound_s,
            speed_m_s=state.timing_speed_m_s(),
            to_target_m=plan.to_target_m,
            to_new_target_m=plan.to_new_target_m,
            to_zone_m=plan.to_zone_m,
            current_leg_changes=plan.first_changed_seq == target,
            restarts_from_storage=has_change_detector(self.client.target.vehicle),
            zone_estimate_s=turned.bound_s,
        )
        fields = {
            # What the plan was made for: the flight model's vehicle, or straight legs.
            "flight_model": plan.result.flight.vehicle if plan.result and plan.result.flight else "off",
            "estimate_s": round(timing.estimate_s, 3),
            "planning_s": round(planning_s, 3),
            "deadline_s": None if timing.deadline_s is None else round(timing.deadline_s, 3),
            **storage.fields(),
            "turn_bound_s": round(turned.bound_s, 3),
        }
        if timing.decision is Decision.WAIT:
            log.info("in flight: waiting to upload: %s", timing.why,
                     extra={"event": "inflight_wait", "why": timing.why, "target_seq": target, **fields})  # fmt: skip
            return self._wait(mission, fence, content, obstacles, home, now, timing.why, quiet=True)
        if timing.decision is Decision.TOO_LATE:
            self.watcher.handled(content)
            key = f"late:{content}:{plan.obstacle_ids}"
            action = self._act(key)
            if key not in self._told:
                self._told.add(key)
                self.send_text(too_late_text(plan.obstacle_ids, target, action=action))
            log.warning("in flight: %s; the mission is left as it is", timing.why,
                        extra={"event": "inflight_too_late", "target_seq": target, "obstacles": list(plan.obstacle_ids), **fields})  # fmt: skip
            self._record_blocked("too-late", target, plan.obstacle_ids)
            return CheckReport(Outcome.IMPOSSIBLE, items_before=before, items_after=before)
        return self._upload(mission, fence, plan, plan_ms, fields, fix)

    def _bounds(
        self, plan: InFlightPlan, target: int, *, planning_s: float, position_age_s: float, items: int | None = None
    ) -> tuple[Bound, Bound]:
        """The upload's worst case at the configured risk (``inflight_bound``): until the list
        is written, and until the vehicle flies the new item (ArduPilot's DO_SET_MISSION_CURRENT
        after the final ACK, when the item flown to changed)."""
        client = self.client
        ardupilot = client.flavour is Flavour.ARDUPILOT
        timers = RetryTimers.for_firmware(
            client.target.vehicle.firmware,
            client_timeout_s=client.config.timeout_s,
            client_item_s=client.config.item_timeout_s,
        )
        common: dict[str, Any] = {
            # On the wire: home (ArduPilot) or nothing, counted as before; or what is left to send.
            "items": len(plan.mission.items) + 1 if items is None else items,
            "per_item_s": self.per_item_s,
            "loss_rate": self.loss_rate(),
            "timers": timers,
            "risk": self.settings.in_flight_risk,
            "planning_s": planning_s,
            "position_age_s": position_age_s,
            "fixed_s": self.settings.item_timeout,
            "ack_sent_once": ardupilot,
        }
        storage = upload_bound(**common)
        turned = upload_bound(**common, after_ack=ardupilot and plan.first_changed_seq == target)
        return storage, turned

    def _commit_guard(self, mission: Mission, plan: InFlightPlan, planned_from: Fix) -> CommitGuard:
        """The upload's guard at its first changed item: may the rest be written now?

        Yes only if the vehicle still flies to the plan's target and, from where it is now
        (every distance the plan measured shortened by how far the vehicle moved since: never
        longer than the truth), the rest of the upload ends at its worst (``inflight_bound``,
        the position's age counted) before the vehicle reaches what changes (``decide``)."""
        target = plan.target_seq
        commit = commit_seq(mission, plan.mission)
        total = len(plan.mission.items) + 1

        def check() -> bool:
            now = self.client.clock.monotonic()
            state = self.vehicle
            fix = state.fix
            if state.target_seq != target or fix is None or not state.flying_mission:
                why, timing = "the vehicle no longer flies to the plan's target", None
            else:
                moved = moved_m(planned_from.lat_deg, planned_from.lon_deg, fix.lat_deg, fix.lon_deg)
                storage, turned = self._bounds(plan, target, planning_s=0.0, position_age_s=max(now - fix.at, 0.0),
                                               items=total - commit)  # fmt: skip

                def left(distance_m: float | None) -> float | None:
                    return None if distance_m is None else max(distance_m - moved, 0.0)

                timing = decide(
                    estimate_s=storage.bound_s, zone_estimate_s=turned.bound_s, speed_m_s=state.timing_speed_m_s(),
                    to_target_m=left(plan.to_target_m), to_new_target_m=left(plan.to_new_target_m),
                    to_zone_m=left(plan.to_zone_m), current_leg_changes=plan.first_changed_seq == target,
                    restarts_from_storage=has_change_detector(self.client.target.vehicle),
                )  # fmt: skip
                why = timing.why
            ok = timing is not None and timing.decision is Decision.GO
            log.info("in flight: commit point at item %d: %s", commit, "go on" if ok else f"stop ({why})",
                     extra={"event": "inflight_commit_point", "commit_seq": commit, "go": ok, "why": why,
                            "bound_s": None if timing is None else round(timing.estimate_s, 3),
                            "deadline_s": None if timing is None or timing.deadline_s is None else round(timing.deadline_s, 3)})  # fmt: skip
            return ok

        return CommitGuard(commit, check)

    def loss_rate(self) -> float:
        """The share of the autopilot's frames lost on the way to us (``mavlink.link_loss``)."""
        client = self.client
        return client.connection.codec.loss.rate(client.target_system or 0, client.target_component or 0)

    def _options(self, fence: Mission | None) -> dict[str, Any]:
        client = self.client
        return {
            "planner": self.settings.planner,
            # Unset: the default altitude, guarded against detours far below their legs (as the
            # check before take-off, ``cycle.CheckRunner._rewrite``).
            "altitude": 10.0 if self.settings.altitude is None else self.settings.altitude,
            "max_descent_m": self.settings.max_descent if self.settings.altitude is None else None,
            "fence": fence if fence is not None and fence.items else None,
            "fence_policy": self.settings.fence_policy or DEFAULT_FENCE_POLICY,
            "fence_rule": fence_rule_for(self.settings.fence_rule, client.flavour),
            "target": client.target,
            "autopilot": ARDUPILOT if client.flavour is Flavour.ARDUPILOT else None,
        }

    def _wait(
        self,
        mission: Mission,
        fence: Mission | None,
        content: str,
        obstacles: ObstacleSet,
        home: Position | None,
        now: float,
        why: str,
        *,
        quiet: bool = False,
        for_state: bool = False,
    ) -> CheckReport:
        if not quiet:
            log.info("in flight: re-plan waits: %s", why, extra={"event": "inflight_wait", "why": why})
        self.pending = _Pending(
            mission, fence, content, obstacles, home, self.vehicle.changed, now + RETRY_AFTER_S, for_state
        )
        return CheckReport(Outcome.DEFERRED, items_before=len(mission.items))

    # -- the upload ---------------------------------------------------------------------------

    def _upload(
        self,
        mission: Mission,
        fence: Mission | None,
        plan: InFlightPlan,
        plan_ms: float,
        fields: dict[str, Any],
        planned_from: Fix,
    ) -> CheckReport:
        client = self.client
        clock = client.clock
        target = plan.target_seq
        ardupilot = client.flavour is Flavour.ARDUPILOT
        # Only a changed item *at* the target needs the command: Plane flies on to the copy in
        # memory, and Copter's detector restarts it; a change further on (within the detector's
        # window too) leaves the target as it was, and the detector's restart goes to the same
        # item. Sending it then would only risk a late repeat taking the vehicle back.
        set_current = ardupilot and plan.first_changed_seq == target
        method = "current flag" if client.target.vehicle.firmware is Firmware.PX4 else (
            "do_set_mission_current" if set_current else "none needed"
        )  # fmt: skip
        accepted_at: list[float] = []

        def after_accept() -> None:
            accepted_at.append(clock.monotonic())
            if set_current:
                result = send_command(
                    client,
                    CMD_DO_SET_MISSION_CURRENT,
                    (float(target), 0.0),
                    observe=self.observe,
                    # Enough sends that all of them are lost no more often than the bound's risk.
                    attempts=command_attempts(self.loss_rate(), self.settings.in_flight_risk),
                    # A repeat (its ACK lost) only while the vehicle has not moved on: a late
                    # one would send it back to an item it flew (MISSION_CURRENT says).
                    again=lambda: self.vehicle.target_seq in (None, target),
                )
                log.info("DO_SET_MISSION_CURRENT %d: %s", target, "no answer" if result is None else result,
                         extra={"event": "set_current", "seq": target, "result": result})  # fmt: skip

        # ArduPilot: the commit point (``inflight_commit``). PX4 swaps the list in whole at its
        # last item: it has no half-written window to guard.
        guard = self._commit_guard(mission, plan, planned_from) if ardupilot else None
        started = clock.monotonic()
        self.journal.begin(PendingUpload(client.target_system, mission, plan.mission))
        try:
            uploaded = client.upload(
                # The one current-item rule (``MissionClient._current_seq``) flags the target,
                # in the re-plan and in a restore alike (nothing is inserted before it).
                with_current(plan.mission, Mission.index_of(target)),
                verify=True,
                original=with_current(mission, Mission.index_of(target)),
                after_accept=after_accept,
                flying=True,  # whatever the last HEARTBEAT the client saw said
                guard=guard,
            )
        except UploadStopped as exc:
            # Stopped before its first change: the vehicle's list is the old one (read back).
            self.journal.finish()
            self.watcher.retry()
            self.send_text(upload_stopped_text(plan.obstacle_ids, target))
            log.warning(
                "in flight: upload stopped at its commit point: %s", exc,
                extra={"event": "inflight_upload_stopped", "error": str(exc), "commit_seq": guard.commit if guard else None,
                       "target_seq": target, "obstacles": list(plan.obstacle_ids), **fields},
            )  # fmt: skip
            self._record_blocked("upload-stopped", target, plan.obstacle_ids)
            return CheckReport(Outcome.RETRY, items_before=len(mission.items))
        except (MissionResultError, RemoteProtocolError, MissionStateUnknown) as exc:
            if not isinstance(exc, MissionStateUnknown):
                self.journal.finish()  # the client kept or restored the list the vehicle flew
            self.watcher.retry()
            key = f"failed:{plan_hash(mission, fence)}"
            action = self._act(key)
            self.send_text(upload_failed_text(plan.obstacle_ids, target, action=action))
            log.warning(
                "in flight: upload failed: %s",
                exc,
                extra={"event": "inflight_upload_failed", "error": str(exc)},
            )
            self._record_blocked("upload-failed", target, plan.obstacle_ids)
            return CheckReport(Outcome.RETRY, items_before=len(mission.items))
        except LinkClosed:
            raise  # the journal stays: the next connection finds out what the vehicle holds
        self.journal.finish()
        done = clock.monotonic()
        self.measured((done - started) / 2, len(plan.mission.items))  # an upload and its read-back
        read_back = uploaded.read_back if uploaded.read_back is not None else plan.mission
        self.own_hash = mission_hash(read_back)
        self.own_seqs = plan.own_seqs
        self.watcher.uploaded(plan_hash(read_back, fence), uploaded.opaque_id)
        self.uploads += 1
        self.send_text(replanned_text(plan))
        if plan.problems:
            self._problems(plan, plan_hash(read_back, fence), act=False)
        reported = self.reported_at if self.reported_at is not None else started
        event = {
            "event": "inflight_replan", "latency_s": round(done - reported, 4),
            "ack_latency_s": round((accepted_at[0] if accepted_at else done) - reported, 4),
            "upload_s": round(done - started, 4), "plan_ms": round(plan_ms, 2),
            "items_before": len(mission.items), "items_after": len(plan.mission.items),
            "inserted": plan.inserted, "removed": plan.removed, "target_seq": target,
            "first_changed_seq": plan.first_changed_seq, "set_current": method,
            "obstacles": list(plan.obstacle_ids), "attempts": uploaded.attempts, **fields,
        }  # fmt: skip
        log.info("in flight: re-planned and uploaded: %d -> %d items, %d avoidance points from item %s",
                 len(mission.items), len(plan.mission.items), plan.inserted, plan.first_changed_seq, extra=event)  # fmt: skip
        if self.record is not None:
            self.record({**event, "kind": "replan", "before": _route(mission), "after": _route(read_back)})
        return CheckReport(
            Outcome.UPLOADED,
            items_before=len(mission.items),
            items_after=len(plan.mission.items),
            inserted=plan.inserted,
        )

    # -- what cannot be made clear ----------------------------------------------------------

    def _problems(self, plan: InFlightPlan, content: str, *, act: bool) -> None:
        for problem in plan.problems:
            key = f"{content}:{problem.code}:{problem.seq}:{problem.obstacle_ids}"
            action = self._act(key) if act and _dangerous(problem) else None
            if key in self._told:
                continue
            self._told.add(key)
            self.send_text(problem_text(problem, action=action))
            log.warning("in flight: %s", problem.message, extra={
                "event": "inflight_blocked", "code": problem.code, "item": problem.seq,
                "obstacles": list(problem.obstacle_ids)})  # fmt: skip
            self._record_blocked(problem.code, problem.seq, problem.obstacle_ids)

    def _record_blocked(self, code: str, item: int | None, obstacle_ids: Sequence[str]) -> None:
        """A refusal in the flight record: a problem's code, ``too-late`` or ``upload-failed``."""
        if self.record is not None:
            self.record({"kind": "blocked", "code": code, "item": item, "obstacles": list(obstacle_ids)})

    def _act(self, key: str) -> str | None:
        """Take the configured action once per situation; its name, or None for ``warn``."""
        action = self.settings.in_flight_action
        if action == "warn":
            return None
        if key in self._acted:
            return action
        self._acted.add(key)
        params = set_mode_params(self.client.target.vehicle, "loiter" if action == "loiter" else "rtl")
        result = send_command(self.client, CMD_DO_SET_MODE, params, observe=self.observe)
        self.send_text(action_text(action, result))
        log.warning("in flight: action %s: %s", action, "no answer" if result is None else result,
                    extra={"event": "inflight_action", "action": action, "result": result})  # fmt: skip
        return action


def _dangerous(problem: InFlightProblem) -> bool:
    """Every problem on the route ahead: the vehicle would fly into a zone."""
    return problem.code != "no-target"


def _route(mission: Mission) -> list[list[float]]:
    """The positioned items as [seq, lat, lon] (for the flight record's before/after)."""
    return [
        [Mission.seq_of(index), item.x, item.y]
        for index, item in enumerate(mission.items)
        if item.is_destination
        and item.x is not None
        and item.y is not None
        and (item.x, item.y) != (0.0, 0.0)
    ]
