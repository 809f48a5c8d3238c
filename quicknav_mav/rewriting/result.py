"""What a rewrite returns: the new mission, and per leg what was found and done.

Layer: use case (rewriting). Standard library, ``mission``, ``geo`` only; no I/O.
``report.py`` renders these as text and JSON; the names here are the JSON field names.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from ..geo.frame import LocalFrame
from ..geo.shapes import Box
from ..mission.fence import FenceZone
from ..mission.legs import LegGap, LegKind
from ..mission.model import FlightPlan, Mission

__all__ = [
    "FlightSummary",
    "InsertedPoint",
    "LegFlight",
    "LegOutcome",
    "LegStatus",
    "RewriteResult",
    "RewriteSettings",
    "RewriteWarning",
    "SafeZone",
]


class LegStatus(Enum):
    """What the rewriter found on a leg and did about it."""

    CLEAR = "clear"
    """The straight leg enters no safe zone; untouched."""
    REWRITTEN = "rewritten"
    """It crossed safe zones; avoidance waypoints were inserted."""
    BLOCKED = "blocked"
    """It crosses safe zones but cannot be rewritten (RTL, a finite DO_JUMP, inside a survey)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SafeZone:
    """One obstacle as the planner sees it.

    Args:
        id: the obstacle's id.
        box: its safe zone in the local frame, metres, before ``clearance_m`` is added.
        ring: the zone's four corners (SW, SE, NE, NW) as (lat, lon) degrees, for maps.
        height_m: top above home, metres; None = infinitely tall.
        source: where the obstacle was read from.
        footprint_m: the obstacle itself in the local frame, metres: a polygon's vertices, a
            circle as a 36-gon, a local box's corners; empty for a point obstacle (its box's
            centre is the point). For plots.
        accuracy_m: the horizontal accuracy ``box`` includes, metres (0: none given).
        flags: the obstacle's flags (``mission.obstacles.FLAGS``), and ``amsl-without-home``
            when an AMSL height could not be used because home's AMSL altitude is unknown.
    """

    id: str
    box: Box
    ring: tuple[tuple[float, float], ...]
    height_m: float | None
    source: str | None
    footprint_m: tuple[tuple[float, float], ...] = ()
    accuracy_m: float = 0.0
    flags: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True, kw_only=True)
class InsertedPoint:
    """One avoidance waypoint the rewriter inserted.

    Args:
        seq: its seq in the rewritten mission.
        lat_deg, lon_deg: its position (rounded to 1e-7 degrees, MAVLink's wire precision).
        alt_m: its altitude, metres, in ``frame``.
        frame: its MAV_FRAME (3, GLOBAL_RELATIVE_ALT, unless ``--altitude leg`` follows a
            terrain or AMSL leg).
        x_m, y_m: where the planner put it in the local frame, metres.
        obstacle_ids: the obstacle(s) whose corner it is (merged boxes name several).
        corner: which corner of that box, 1 NW, 2 NE, 3 SW, 4 SE (the paper's ap_k).
    """

    seq: int
    lat_deg: float
    lon_deg: float
    alt_m: float
    frame: int
    x_m: float
    y_m: float
    obstacle_ids: tuple[str, ...]
    corner: int


@dataclass(frozen=True, slots=True, kw_only=True)
class LegOutcome:
    """One leg of the input mission and what became of it.

    Args:
        kind: transit, jump or rtl.
        from_seq, to_seq, via_seq: the leg in the input's numbering (see ``mission.legs.Leg``).
        new_from_seq, new_to_seq, new_via_seq: the same items in the rewritten mission.
        status: clear, rewritten or blocked.
        detected: ids of the obstacles the straight leg crosses.
        inserted: the avoidance waypoints, in flight order.
        straight_length_m: geodesic length of the straight leg, metres.
        length_m: geodesic length of the leg as rewritten, metres.
        speed_m_s: the horizontal speed in effect on the leg (see ``RewriteSettings``).
        altitude_m: the lowest altitude above home the leg flies at, metres, as used to decide
            which obstacles block it; None when it cannot be known (terrain frames).
        route: the leg as flown after the rewrite, (lat, lon) degrees, endpoints included.
        fallback: the quicknav planner could not clear the leg and ``shortest`` planned it.
        label: the leg in the input's numbering, ``"2 -> 3"``, ``"8 -> home (RTL 9)"``.
    """

    kind: LegKind
    from_seq: int
    to_seq: int
    via_seq: int | None
    new_from_seq: int
    new_to_seq: int
    new_via_seq: int | None
    status: LegStatus
    detected: tuple[str, ...]
    inserted: tuple[InsertedPoint, ...]
    straight_length_m: float
    length_m: float
    speed_m_s: float
    altitude_m: float | None
    route: tuple[tuple[float, float], ...]
    fallback: bool = False
    label: str = ""


@dataclass(frozen=True, slots=True, kw_only=True)
class RewriteWarning:
    """Something the operator must know: a meaning that changed, or a risk left in place.

    Args:
        code: a stable identifier (``docs/rewrite.md`` lists them all).
        message: one line, naming the item and obstacle.
        seq: the input item it is about, if any.
        obstacle_ids: the obstacles involved, if any.
        fence_zone_ids: the geofence zones involved, if any (``mission.fence`` ids).
        point: the (lat, lon) it is about, degrees, if any (where a leg leaves the fence).
    """

    code: str
    message: str
    seq: int | None = None
    obstacle_ids: tuple[str, ...] = ()
    fence_zone_ids: tuple[str, ...] = ()
    point: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class RewriteSettings:
    """What the rewrite used, so that the report can say so.

    Args:
        planner: ``quicknav``, ``shortest`` or ``bruteforce``.
        altitude: the avoidance altitude above home, metres, or ``"leg"``.
        clearance_m: how much every safe zone grew before planning, metres.
        rounding_margin_m: the extra growth for planning detours only, so that rounding the
            inserted points to 1e-7 degrees can never put them inside a zone, metres.
        default_speed_m_s: the speed before any DO_CHANGE_SPEED, metres per second.
        speed_source: where ``default_speed_m_s`` came from.
        fence_policy: ``warn``, ``error`` or ``strict`` (``fence_check.FencePolicy``).
        fence_rule: how inclusion zones combined, ``all`` or ``any``; None without a fence.
        vehicle: the firmware the inserted waypoints were written for (``firmware.Vehicle``
            value); None: firmware-neutral.
        autopilot: MAV_AUTOPILOT the legs were found for (3 ArduPilot, 12 PX4), None when not
            known (then both autopilots' readings of jumps and takeoffs are checked).
    """

    planner: str
    altitude: float | str
    clearance_m: float
    rounding_margin_m: float
    default_speed_m_s: float
    speed_source: str
    fence_policy: str = "error"
    fence_rule: str | None = None
    vehicle: str | None = None
    autopilot: int | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class LegFlight:
    """How close the path the vehicle flies comes to the safe zones on one input leg.

    Args:
        min_clearance_m: the smallest distance from the leg's flight envelope (its rewritten
            pieces and the corners the firmware flies at their ends) to a safe zone that blocks
            at its altitude, metres; None when no zone is within ``flown.SEARCH_M`` of it.
        zone_id: the zone at that distance.
        ok: at least the requested clearance.
        corners_cut: corners of the leg the firmware leaves the polyline at.
        lever: what brought it there: ``none``, ``grow`` (its detour planned round zones grown
            by ``grown_m`` more), ``hold`` (a 1 s hold on its avoidance points: a Copter or
            Rover stops there), ``radius`` (a 1 m acceptance radius on them: a Plane flies
            over them) or ``move`` (its avoidance points moved outward for the turns flown
            through them, by up to ``moved_m``; ``grown_m`` says any growth kept as well).
        grown_m: the extra growth of its detour's zones, metres.
        moved_m: how far its furthest moved avoidance point moved, metres.
        why: for a leg flown too close, why no lever brought it to the clearance:
            ``waypoint`` (the turn at one of the mission's own waypoints, ``why_seq``, which
            no placement moves, reaches the zone: ``reach_m`` from that waypoint at most),
            ``mission-leg`` (a leg of the mission's own, never rewritten: only warned),
            ``blocked`` (its straight line runs through the zone; no detour was planned), or
            ``no-placement`` (the levers found no placement of its avoidance points that
            clears). None when the leg keeps the clearance.
        why_seq: with ``waypoint``, that waypoint's seq in the input mission.
        reach_m: with ``waypoint``, how far from it the turn there may take the vehicle, metres.
        turn_radius_m: with ``waypoint``, the vehicle's tightest turn there, metres.
    """

    min_clearance_m: float | None
    zone_id: str | None
    ok: bool
    corners_cut: int
    lever: str = "none"
    grown_m: float = 0.0
    moved_m: float = 0.0
    why: str | None = None
    why_seq: int | None = None
    reach_m: float | None = None
    turn_radius_m: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class FlightSummary:
    """The flight model's part of a rewrite.

    Args:
        vehicle: the ``--vehicle`` name (``copter``, ``px4-mc``...).
        parameters: the parameters used and where each came from (one line).
        source: where the parameters came from (a file, the vehicle, ``firmware defaults``).
        lever: the lever setting (``auto``, ``grow``, ``fields``, ``none``).
        policy: ``warn`` or ``error``.
        legs: one entry per input leg (``RewriteResult.legs``), None where not measured.
    """

    vehicle: str
    parameters: str
    source: str
    lever: str
    policy: str
    legs: tuple[LegFlight | None, ...]

    @property
    def violations(self) -> int:
        """Input legs whose flown path comes closer than the clearance."""
        return sum(1 for leg in self.legs if leg is not None and not leg.ok)


@dataclass(frozen=True, slots=True, kw_only=True)
class RewriteResult:
    """The rewritten mission and everything the report needs.

    Args:
        mission: the rewritten mission (the input itself when nothing changed).
        plan: the input ``FlightPlan`` with its mission replaced, when a plan was given.
        original: the input mission.
        legs: one outcome per leg of the input, in mission order.
        gaps: positioned items reached from an unknown position (their leg is not checked).
        warnings: in the order found.
        zones: the obstacles' safe zones (empty when no obstacles were given).
        frame: the local frame, or None when nothing needed projecting.
        settings: what was used.
        fence: the geofence zones every leg was checked against (empty: no fence).
        flight: the flown clearance per leg, when a vehicle's flight model was used.
    """

    mission: Mission
    plan: FlightPlan | None
    original: Mission
    legs: tuple[LegOutcome, ...]
    gaps: tuple[LegGap, ...]
    warnings: tuple[RewriteWarning, ...]
    zones: tuple[SafeZone, ...]
    frame: LocalFrame | None
    settings: RewriteSettings
    fence: tuple[FenceZone, ...] = ()
    flight: FlightSummary | None = None

    @property
    def inserted_count(self) -> int:
        """How many avoidance waypoints were inserted."""
        return sum(len(leg.inserted) for leg in self.legs)

    @property
    def changed(self) -> bool:
        """True when the rewritten mission differs from the input."""
        return self.mission != self.original
