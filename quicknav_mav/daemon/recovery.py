"""Putting the original mission back after the daemon cut its own upload (a forced stop).

Layer: edge (daemon). Uses the ``MissionClient`` and the ``GuardLink``; no sockets of its own.

On ArduPilot the original goes back at once: MISSION_COUNT truncated the stored list when the
cut upload began (``MissionItemProtocol_Waypoints::truncate``), so the vehicle cannot still hold
it, and the same sender may restart an open upload with a new MISSION_COUNT
(``MissionItemProtocol::handle_mission_count``), where a download would be DENIED until the
firmware's own 8 s upload timeout. PX4 stages an upload and swaps it in only when complete, so
there the vehicle's list is read first (DENIED while busy is waited out, within
``RESTORE_BUDGET_S``) and nothing is uploaded when it still holds the original.
An upload left unfinished by a kill is found through the journal (``daemon.journal``) by the
next check: ``recover_unfinished`` completes it or puts the original back.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import TYPE_CHECKING

from ..errors import LinkError, LinkTimeout, MissionResultError, QuicknavError
from ..mavlink.client import MissionClient
from ..mavlink.codec import Flavour
from ..mavlink.messages import MissionResult, StatusText
from ..mavlink.verify import VerifyPolicy, stored_mission
from ..mission.model import Mission, MissionType
from .hashing import plan_hash
from .journal import PendingUpload, VehicleHolds, classify
from .lifecycle import GuardLink
from .notify import SEVERITY_WARNING
from .outcome import CheckReport, Outcome, with_outcome

if TYPE_CHECKING:
    from .cycle import CheckRunner

SEVERITY_CRITICAL = 2

__all__ = ["RESTORE_BUDGET_S", "recover_unfinished", "restore_after_cut"]

log = logging.getLogger("quicknav_mav.daemon")

RESTORE_BUDGET_S = 20.0
"""How long a restore after a forced stop may wait for the autopilot to drop the cut upload."""


def restore_after_cut(client: MissionClient, guard: GuardLink, original: Mission) -> bool:
    """After a cut upload: put back ``original`` (the list read at the start of the check), verified.

    Returns:
        True when the vehicle holds ``original`` again (or never lost it); False when the
        restore failed (logged CRITICAL: the journal must stay for the next start).
    """
    guard.abortable = False
    clock = client.clock
    deadline = clock.monotonic() + RESTORE_BUDGET_S
    try:
        if client.flavour is Flavour.ARDUPILOT:
            client.upload(original, verify=True, original=original)
            log.warning(
                "upload cut by shutdown; the original mission was put back", extra={"event": "restored"}
            )
            return True
        while True:
            try:
                current = client.download(MissionType.MISSION)
                break
            except MissionResultError as exc:
                if exc.result != MissionResult.DENIED or clock.monotonic() >= deadline:
                    raise
                _wait(client, 1.0)
        if plan_hash(current, None) == plan_hash(original, None):
            log.warning(
                "upload cut by shutdown; the vehicle still has its mission", extra={"event": "aborted"}
            )
            return True
        client.upload(original, verify=True, original=current)
        log.warning("upload cut by shutdown; the original mission was put back", extra={"event": "restored"})
        return True
    except (QuicknavError, LinkError) as exc:
        log.critical(
            "upload cut by shutdown and restoring failed: %s; CHECK THE MISSION",
            exc,
            extra={"event": "restore_failed"},
        )
        return False
    finally:
        guard.abortable = True


def _wait(client: MissionClient, seconds: float) -> None:
    """Let ``seconds`` pass on the link's clock, reading (and dropping) what arrives."""
    clock = client.clock
    until = clock.monotonic() + seconds
    while clock.monotonic() < until:
        try:
            client.connection.recv(until - clock.monotonic())
        except LinkTimeout:
            pass


def recover_unfinished(
    runner: CheckRunner, pending: PendingUpload, mission: Mission, fence: Mission | None
) -> CheckReport | None:
    """An upload an earlier run (or connection) left unfinished: see ``daemon.journal``.

    Returns the check's report, or None to handle ``mission`` as any list.
    """
    client = runner.client
    # Both lists as this firmware keeps them (NaN yaw reads back 0 on ArduPilot...): a list the
    # vehicle holds is then recognised whatever form it was written down in.
    kept = replace(
        pending,
        original=stored_mission(pending.original, client.target, client.flavour),
        rewritten=stored_mission(pending.rewritten, client.target, client.flavour),
    )
    holds = classify(mission, kept, VerifyPolicy.for_flavour(client.flavour))
    fields = {"event": "journal", "holds": holds.value, "items": len(mission.items)}
    if holds is VehicleHolds.NEW:
        runner.journal.finish()
        runner.watcher.uploaded(plan_hash(mission, fence), 0)
        log.warning("the upload cut by the last stop had completed: the vehicle holds the rewrite",
                    extra=fields)  # fmt: skip
        runner.send_text(
            StatusText(severity=SEVERITY_WARNING, text="QuickNav: upload before restart complete")
        )
        return CheckReport(Outcome.UNCHANGED, items_before=len(mission.items))
    if holds is not VehicleHolds.CUT:
        runner.journal.finish()
        log.info("an upload was cut by the last stop; the vehicle holds %s", "its original list"
                 if holds is VehicleHolds.ORIGINAL else "a newer list", extra=fields)  # fmt: skip
        return None
    log.critical(
        "the vehicle holds a half-uploaded mission (%d items) left by the last stop: completing the "
        "upload of the rewrite, or putting the original (%d items) back",
        len(mission.items), len(pending.original.items), extra=fields,
    )  # fmt: skip
    runner.send_text(StatusText(severity=SEVERITY_CRITICAL, text="QuickNav: half-uploaded mission; fixing"))
    original = pending.original
    report = runner.rewrite_and_upload(original, fence, plan_hash(original, fence), vehicle_list=mission)
    if report.outcome in (Outcome.UPLOADED, Outcome.ABORTED, Outcome.RETRY):
        return report  # whole again, or the journal stays for the next check
    if report.outcome is Outcome.ARMED:
        runner.send_text(StatusText(severity=SEVERITY_CRITICAL, text="QuickNav: half mission; CHECK MISSION"))
        return report
    # Nothing to upload after all (clear, refused, dry run): put the operator's list back.
    try:
        runner.client.upload(original, verify=True, original=original)
    except (QuicknavError, LinkError) as exc:
        log.critical("putting the original back failed: %s; CHECK THE MISSION", exc,
                     extra={"event": "restore_failed"})  # fmt: skip
        runner.watcher.retry()
        return with_outcome(report, Outcome.RETRY)
    runner.journal.finish()
    log.warning("the original mission was put back", extra={"event": "restored"})
    runner.send_text(StatusText(severity=SEVERITY_WARNING, text="QuickNav: original mission restored"))
    return report
