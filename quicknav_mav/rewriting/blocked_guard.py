"""``--blocked-policy``: what a rewrite that leaves legs crossing (or unchecked) is allowed to do.

Layer: use case (rewriting). Pure: a finished ``RewriteResult`` in, nothing or an error out.

A rewrite can end with legs it could not clear: an RTL leg, a finite jump, a leg inside a survey
(``blocked``, each with its warning code), or legs it could not check at all (an item reached
from an unknown position, the first leg without a home: ``unchecked``). By default these are
warnings and the rest of the mission is still rewritten, which is the better mission to fly.
A script or a daemon that must never hand on a route still known to cross an obstacle asks for
a refusal instead:

* ``warn`` (default): warnings only;
* ``error``: refuse when any leg stays blocked;
* ``strict``: refuse also when any leg could not be checked.

A refusal is a ``BlockedLegError`` (exit status 2, nothing written or uploaded) naming every
such leg in the operator's numbering.
"""

from __future__ import annotations

from typing import Literal

from ..errors import BlockedLegError
from ..mission.numbering import shown
from .result import LegStatus, RewriteResult

__all__ = ["BLOCKED_POLICIES", "BlockedPolicy", "refuse_blocked"]

BlockedPolicy = Literal["warn", "error", "strict"]
BLOCKED_POLICIES: tuple[BlockedPolicy, ...] = ("warn", "error", "strict")


def refuse_blocked(result: RewriteResult, policy: str) -> None:
    """Raise ``BlockedLegError`` when ``policy`` forbids what ``result`` leaves in place.

    Raises:
        ValueError: an unknown policy (the CLI and the config loader offer only the three).
    """
    if policy not in BLOCKED_POLICIES:
        raise ValueError(f"unknown blocked policy {policy!r}")
    if policy == "warn":
        return
    problems = [
        f"leg {leg.label or f'{shown(leg.from_seq)} -> {shown(leg.to_seq)}'} crosses {', '.join(leg.detected) or '?'}"
        for leg in result.legs
        if leg.status is LegStatus.BLOCKED
    ]
    if policy == "strict":
        problems += [f"the leg into item {shown(gap.seq)} is not checked ({gap.reason})" for gap in result.gaps]
    if not problems:
        return
    first = next((leg for leg in result.legs if leg.status is LegStatus.BLOCKED), None)
    # An RTL leg flies to home; the item to name is the RTL (or jump) that makes it.
    item = shown(first.via_seq if first.via_seq is not None else first.to_seq) if first else shown(result.gaps[0].seq)
    raise BlockedLegError(
        f"{'; '.join(problems)}: refused (--blocked-policy {policy}; 'warn' rewrites the rest and names them)",
        obstacle_ids=() if first is None else first.detected,
        item=item,
        field="--blocked-policy",
    )
