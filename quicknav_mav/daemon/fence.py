"""The vehicle's geofence on the vehicle path: read it, pick the rule, report a refused rewrite.

Layer: edge (daemon). Uses the ``MissionClient`` (mavlink) and the rewriter's result types; no
sockets or files of its own. ``daemon.cycle`` and ``quicknav-mav rewrite --connect`` share it.

Every rewrite on the vehicle path is checked against the FENCE list read from the vehicle, with
the offline converter's semantics (``rewriting.fence_check``): ``fence_policy`` ``error`` by
default (a detour the rewriter made that leaves the fence is refused, legs the operator's
mission already flies outside it are warnings), ``warn`` or ``strict``; ``fence_rule`` ``all``
on ArduPilot (inside every inclusion zone, ``AC_PolyFence_loader``) and ``any`` on PX4 (inside
one, ``Geofence::isInsidePolygonOrCircle``) unless given.

A vehicle may have no fence (an empty list: nothing to check) or refuse to send one: MAVLink 1
links (ArduPilot answers "Need mavlink2 for item transfer"), firmware without the FENCE mission
type (UNSUPPORTED), or an autopilot that never answers a FENCE request list. Unless the check was
asked for explicitly (``required``), that is said once per connection and the rewrite goes on
without the check; when it was, the caller refuses to rewrite.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from ..errors import FenceBreachError, MissionResultError, RemoteProtocolError
from ..mavlink.client import MissionClient
from ..mavlink.codec import Flavour
from ..mavlink.messages import MissionResult
from ..mavlink.probe import ListMark
from ..mission.model import Mission, MissionType
from ..rewrite import RewriteResult, RewriteWarning

__all__ = [
    "FENCE_WARNING_CODES",
    "FenceBreach",
    "VehicleFence",
    "breach_of",
    "fence_rule_for",
]

log = logging.getLogger("quicknav_mav.daemon")

FENCE_WARNING_CODES = frozenset({"detour-leaves-fence", "leg-leaves-fence"})
"""The rewrite warnings about a leg that leaves the geofence (``rewriting.fence_guard``)."""
TIMEOUTS_BEFORE_GIVING_UP = 3
"""Consecutive FENCE downloads that time out (while the mission downloads work) before the
daemon takes the vehicle for one that does not serve its fence."""


def fence_rule_for(rule: str | None, flavour: Flavour) -> str:
    """The rule to pass to ``rewrite_mission``: ``auto`` (or unset) is the autopilot's own."""
    if rule is None or rule == "auto":
        return "any" if flavour is Flavour.PX4 else "all"
    return rule


class VehicleFence:
    """Reads the FENCE list for each rewrite, and remembers a vehicle that cannot give one.

    Args:
        client: the transfer client.
        required: the check was asked for: a fence that cannot be read is the caller's reason
            to refuse (logged as an error), not a note.
        give_up_after: consecutive timeouts before the fence counts as unavailable (a daemon
            retries a timeout like any failed download; a one-shot command gives up at once).
    """

    def __init__(
        self, client: MissionClient, *, required: bool, give_up_after: int = TIMEOUTS_BEFORE_GIVING_UP
    ) -> None:
        self.client = client
        self.required = required
        self.give_up_after = give_up_after
        self.unavailable: str | None = None
        """Why the vehicle's fence cannot be read on this connection; None while it can."""
        self.opaque_id = 0
        """The plan id of the last FENCE download (PX4: ``MISSION_CURRENT.fence_id``)."""
        self._timeouts = 0
        self._told: str | None = None
        self.mark: ListMark | None = None
        """The last FENCE download's MISSION_COUNT (count, plan id); None before one."""

    def read(self) -> Mission | None:
        """The vehicle's FENCE list (possibly empty), or None when it cannot be read.

        Raises:
            MissionResultError: DENIED (the vehicle is busy with an upload: retry later).
            RemoteProtocolError: a timeout or protocol failure, fewer than ``give_up_after``
                times in a row (retry later).
            LinkError: the link failed.
        """
        if self.unavailable is not None:
            return None
        try:
            fence = self.client.download(MissionType.FENCE, phase="fence download")
        except MissionResultError as exc:
            if exc.result == MissionResult.DENIED:
                raise
            self._give_up(str(exc))
            return None
        except RemoteProtocolError as exc:
            self._timeouts += 1
            if self._timeouts < self.give_up_after:
                raise
            self._give_up(f"{exc} ({self._timeouts} times in a row)")
            return None
        self._timeouts = 0
        self.opaque_id = self.client.last_download_opaque_id
        self.mark = ListMark(self.client.last_download_count, self.opaque_id)
        self._tell_once(fence)
        return fence

    def _give_up(self, why: str) -> None:
        self.unavailable = why
        if self.required:
            log.error(
                "cannot read the vehicle's geofence: %s; the fence check was asked for, so missions "
                "are left as they are",
                why,
                extra={"event": "fence_unavailable", "required": True, "reason": why},
            )
        else:
            log.warning(
                "cannot read the vehicle's geofence: %s; rewriting without the fence check",
                why,
                extra={"event": "fence_unavailable", "required": False, "reason": why},
            )

    def _tell_once(self, fence: Mission) -> None:
        state = "none" if not fence.items else f"{len(fence.items)}"
        if state == self._told:
            return
        self._told = state
        if not fence.items:
            log.info(
                "the vehicle has no geofence: rewrites are not checked against one",
                extra={"event": "fence_absent"},
            )
        else:
            log.info(
                "vehicle geofence: %d items; every rewrite is checked against it",
                len(fence.items),
                extra={"event": "fence", "items": len(fence.items)},
            )


@dataclass(frozen=True, slots=True)
class FenceBreach:
    """A rewrite the fence policy refused, for the log, the STATUSTEXT and reports.

    Attributes:
        item: the operator's item (the leg's destination, in the mission as uploaded).
        message: the rewriter's one-line reason (leg, point, zone and what to do).
        zone_ids: the fence zones broken (``mission.fence`` ids, e.g. ``inclusion-poly-1``).
        obstacle_ids: the obstacles the refused detour went round.
        point: (lat, lon) where the route first leaves the fence, if known.
        code: ``detour-leaves-fence`` (our detour) or ``leg-leaves-fence`` (the input's own leg,
            refused by ``strict``).
    """

    item: int | None
    message: str
    zone_ids: tuple[str, ...] = ()
    obstacle_ids: tuple[str, ...] = ()
    point: tuple[float, float] | None = None
    code: str = ""

    def log_fields(self) -> dict[str, object]:
        """The JSON log event's fields (scalars: lists are comma-joined, as ``reasons`` is)."""
        lat, lon = self.point if self.point is not None else (None, None)
        return {
            "event": "fence_breach",
            "item": self.item,
            "fence_zones": ",".join(self.zone_ids),
            "obstacles": ",".join(self.obstacle_ids),
            "lat": None if lat is None else round(lat, 7),
            "lon": None if lon is None else round(lon, 7),
            "code": self.code,
        }


def breach_of(error: FenceBreachError, warned: RewriteResult | None) -> FenceBreach:
    """The refused breach, with its zones and point from ``warned``: the same rewrite with
    policy ``warn``, whose warnings carry them (the error carries only the item and message)."""
    item = error.item if isinstance(error.item, int) else None
    found: RewriteWarning | None = None
    if warned is not None:
        fence_warnings = [w for w in warned.warnings if w.code in FENCE_WARNING_CODES]
        found = next(
            (w for w in fence_warnings if w.seq == item), fence_warnings[0] if fence_warnings else None
        )
    if found is None:
        return FenceBreach(item=item, message=error.message)
    return FenceBreach(
        item=item,
        message=error.message,
        zone_ids=found.fence_zone_ids,
        obstacle_ids=found.obstacle_ids,
        point=found.point,
        code=found.code,
    )
