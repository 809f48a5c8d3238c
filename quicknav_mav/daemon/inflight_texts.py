"""What the in-flight re-planner tells the ground station (STATUSTEXT, at most 50 characters).

Layer: edge (daemon), pure. Every warning names the obstacle and the item (the seq the ground
station shows: ArduPilot's, and QGroundControl's for PX4); the obstacle id is shortened to fit,
never the item.
"""

from __future__ import annotations

from ..mavlink.messages import StatusText
from ..rewriting.inflight import InFlightPlan, InFlightProblem

__all__ = [
    "SEVERITY_INFO",
    "SEVERITY_WARNING",
    "action_text",
    "problem_text",
    "replanned_text",
    "too_late_text",
    "upload_failed_text",
]

SEVERITY_WARNING = 4
SEVERITY_INFO = 6
_MAX = 50


def _fit(template: str, obstacle: str) -> str:
    """``template`` with ``{o}`` replaced by the obstacle id, shortened so the whole fits."""
    room = _MAX - len(template.replace("{o}", ""))
    name = obstacle if len(obstacle) <= room else obstacle[: max(room - 1, 1)] + "~"
    return template.replace("{o}", name)[:_MAX]


def _first(ids: tuple[str, ...]) -> str:
    return ids[0] if ids else "obstacle"


def replanned_text(plan: InFlightPlan) -> StatusText:
    """INFO after a verified in-flight upload."""
    seq = plan.first_changed_seq or plan.target_seq
    if plan.inserted:
        text = f"QuickNav: re-planned, {plan.inserted} pts from item {seq}"
    else:
        text = f"QuickNav: re-planned, {plan.removed} pts removed"
    return StatusText(severity=SEVERITY_INFO, text=text[:_MAX])


def problem_text(problem: InFlightProblem, *, action: str | None = None) -> StatusText:
    """WARNING for what the re-plan cannot make clear: ``{obstacle} on item N; unchanged``."""
    seq = "?" if problem.seq is None else str(problem.seq)
    tail = "unchanged" if action is None else action.upper()
    if problem.code == "vehicle-inside":
        template = f"QuickNav: inside {{o}} at item {seq}; {tail}"
    elif problem.code == "jump-counter":
        template = f"QuickNav: {{o}}: loop at item {seq}; {tail}"
    else:
        template = f"QuickNav: {{o}} on item {seq}; {tail}"
    return StatusText(severity=SEVERITY_WARNING, text=_fit(template, _first(problem.obstacle_ids)))


def too_late_text(obstacle_ids: tuple[str, ...], seq: int, *, action: str | None = None) -> StatusText:
    """WARNING when the vehicle would reach the new zone before any upload took effect."""
    tail = "unchanged" if action is None else action.upper()
    return StatusText(
        severity=SEVERITY_WARNING,
        text=_fit(f"QuickNav: {{o}} too near item {seq}; {tail}", _first(obstacle_ids)),
    )


def upload_failed_text(obstacle_ids: tuple[str, ...], seq: int, *, action: str | None = None) -> StatusText:
    """WARNING when the in-flight upload failed and the vehicle kept (or got back) its list."""
    tail = "kept" if action is None else action.upper()
    return StatusText(
        severity=SEVERITY_WARNING,
        text=_fit(f"QuickNav: {{o}} item {seq}: upload failed; {tail}", _first(obstacle_ids)),
    )


def upload_stopped_text(obstacle_ids: tuple[str, ...], seq: int) -> StatusText:
    """WARNING when the upload stopped at its commit point: the vehicle kept its list (read
    back) and the re-plan is tried again."""
    return StatusText(
        severity=SEVERITY_WARNING,
        text=_fit(f"QuickNav: {{o}} item {seq}: upload stopped; kept", _first(obstacle_ids)),
    )


def action_text(action: str, result: int | None) -> StatusText:
    """What became of the configured action (``loiter``, ``rtl``)."""
    outcome = "sent" if result == 0 else ("no answer" if result is None else f"refused ({result})")
    return StatusText(severity=SEVERITY_WARNING, text=f"QuickNav: {action.upper()} {outcome}"[:_MAX])
