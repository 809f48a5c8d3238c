"""The geofence check of a rewrite: which legs leave the fence, whose fault, and what it costs.

Layer: use case (rewriting). ``mission`` and ``geo`` only; pure.

Every leg is checked as the rewritten mission flies it: its route through the avoidance points
when it was rewritten, else the straight leg (RTL and jump legs included). A leg that leaves
the fence is

* ``detour-leaves-fence`` when the rewrite made it leave: the straight leg stayed inside, the
  detour does not. An error under the ``error`` (default) and ``strict`` policies: the
  autopilot would breach its fence and RTL on a detour we inserted.
* ``leg-leaves-fence`` when the input mission already flew outside there (its straight leg
  leaves too). A warning, an error only under ``strict``: refusing it would stop a plain
  format conversion of a mission the operator may mean to fly with the fence disabled.

Before either, the engine gives a detour that leaves the fence a second chance with the other
planner (``fence-replanned``). Zones that cannot be tested are named (``fence-unchecked``).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import FenceBreachError, ProjectionError, QuicknavError
from ..geo.frame import LocalFrame
from ..mission.fence import FenceZone, fence_zones
from ..mission.legs import Leg
from ..mission.model import Mission, Position
from ..mission.numbering import shown
from .fence_check import FenceExit, FenceGeometry, FencePolicy, FenceRule
from .result import LegOutcome, LegStatus, RewriteSettings, RewriteWarning

__all__ = ["FenceGuard", "fence_only_frame", "fence_zones_of", "make_guard"]


class FenceGuard:
    """Checks flown routes against a fence and applies the policy.

    Args:
        geometry: the fence in the mission's local frame.
        frame: that frame (to project routes and unproject points).
        policy: what a breach does.
    """

    def __init__(self, geometry: FenceGeometry, frame: LocalFrame, policy: FencePolicy) -> None:
        self.geometry = geometry
        self.frame = frame
        self.policy = policy

    def route_exit(self, route: Sequence[tuple[float, float]]) -> FenceExit | None:
        """Where a (lat, lon) route first breaks the fence, or None."""
        return self.geometry.first_exit(self.frame.to_local_many(list(route)))

    def skipped_warnings(self) -> list[RewriteWarning]:
        return [
            RewriteWarning(
                code="fence-unchecked",
                message=f"{zone.label} is not checked: {reason}",
                fence_zone_ids=(zone.id,),
            )
            for zone, reason in self.geometry.skipped
        ]

    def outcome_warnings(self, outcomes: Sequence[LegOutcome]) -> list[RewriteWarning]:
        """One warning per leg that leaves the fence, in mission order.

        Raises:
            FenceBreachError: the policy refuses a breach; names the first such leg, the point
                and the zone, and how many more legs break the fence.
        """
        warnings: list[RewriteWarning] = []
        refused: list[RewriteWarning] = []
        for outcome in outcomes:
            found = self.route_exit(outcome.route)
            if found is None:
                continue
            straight = (outcome.route[0], outcome.route[-1])
            ours = outcome.status is LegStatus.REWRITTEN and self.route_exit(straight) is None
            warning = self._warning(outcome, found, ours)
            warnings.append(warning)
            if self.policy is FencePolicy.STRICT or (ours and self.policy is FencePolicy.ERROR):
                refused.append(warning)
        if refused:
            first = refused[0]
            more = f" ({len(refused) - 1} more leg(s) too)" if len(refused) > 1 else ""
            hint = (
                "move the waypoints or the obstacles so that the detour has room inside the fence, or "
                "pass --fence-policy warn to write the mission anyway"
                if first.code == "detour-leaves-fence"
                else "fix the mission or the fence, or pass --fence-policy error to accept legs the input "
                "mission already flies outside the fence"
            )
            raise FenceBreachError(f"{first.message}{more}; {hint}", item=first.seq, field="fence")
        return warnings

    def _warning(self, outcome: LegOutcome, found: FenceExit, ours: bool) -> RewriteWarning:
        lat, lon = self.frame.to_geodetic(*found.point)
        where = f"({lat:.7f}, {lon:.7f})"
        inserted = outcome.inserted
        if found.at_vertex and 0 < found.index <= len(inserted):
            where = f"avoidance point seq {shown(inserted[found.index - 1].seq)} {where}"
        elif found.at_vertex:
            seq = outcome.from_seq if found.index == 0 else outcome.to_seq
            where = f"{'home' if seq == 0 else f'item {shown(seq)}'} {where}"
        if ours:
            return RewriteWarning(
                code="detour-leaves-fence",
                message=(
                    f"leg {outcome.label}: the detour around obstacle(s) {', '.join(outcome.detected)} leaves "
                    f"the geofence at {where}, {found.describe()}; the autopilot would breach its fence there"
                ),
                seq=outcome.to_seq,
                obstacle_ids=outcome.detected,
                fence_zone_ids=found.zone_ids,
                point=(lat, lon),
            )
        flown = (
            "the input mission's straight leg left it too"
            if outcome.status is LegStatus.REWRITTEN
            else "as it does in the input mission"
        )
        return RewriteWarning(
            code="leg-leaves-fence",
            message=(
                f"leg {outcome.label} leaves the geofence at {where}, {found.describe()} ({flown}); "
                "the autopilot would breach its fence there"
            ),
            seq=outcome.to_seq,
            fence_zone_ids=found.zone_ids,
            point=(lat, lon),
        )


def fence_zones_of(fence: Mission | None) -> tuple[FenceZone, ...]:
    """The fence's zones (none without a fence); a broken fence names the "fence list"."""
    if fence is None:
        return ()
    try:
        return fence_zones(fence)
    except QuicknavError as exc:
        exc.message = f"fence list: {exc.message}"
        raise


def fence_only_frame(
    frame: LocalFrame, legs: tuple[Leg, ...]
) -> tuple[LocalFrame | None, list[RewriteWarning]]:
    """With a fence but no obstacles, a mission too large for one frame still converts: the
    fence is then not checked, and a warning says so."""
    try:
        for leg in legs:
            frame.check(leg.start.lat_deg, leg.start.lon_deg, f"the start of leg {leg.label}")
            frame.check(leg.end.lat_deg, leg.end.lon_deg, f"the end of leg {leg.label}")
    except ProjectionError as exc:
        return None, [
            RewriteWarning(code="fence-unchecked", message=f"the geofence is not checked: {exc.message}")
        ]
    return frame, []


def make_guard(
    zones: tuple[FenceZone, ...], frame: LocalFrame | None, home: Position | None, settings: RewriteSettings
) -> FenceGuard | None:
    """The guard for a rewrite's settings, or None when there is no fence or no frame.

    Args:
        home: the mission's home or the vehicle's, the centre of home circles (5005).
    """
    if not zones or frame is None or settings.fence_rule is None:
        return None
    at = None if home is None else (home.lat_deg, home.lon_deg)
    geometry = FenceGeometry(zones, frame, FenceRule(settings.fence_rule), at)
    return FenceGuard(geometry, frame, FencePolicy(settings.fence_policy))
