"""How close the flown path comes to the safe zones: the envelope of a rewritten mission, per leg.

Layer: use case (rewriting). ``flight``, ``mission``, ``geo`` only; pure.

Every leg of the rewritten mission is flown as the firmware flies it (``flight.envelope``): its
straight line plus the corner pieces at both ends, where the corner joins it to the legs
before and after (every such pair, when jumps give a leg several). The legs of one input leg
(its start, avoidance points and end) are measured together, and the report gets, per input
leg, the smallest distance from that envelope to any safe zone that blocks at its altitude
(the zones as the obstacles define them, before ``--clearance``: the clearance is what is
being checked). The measurements of one rewrite share a ``FlownMemo`` (``flown_zones``): a leg
flown exactly as in an earlier measurement keeps that answer instead of being measured again.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..flight import FlightProfile, PathPoint
from ..flight.envelope import FlightEnvelope
from ..flight.polygons import signed_segment_box_distance
from ..flight.profiles import SCurveProfile
from ..geo.frame import LocalFrame
from ..geo.shapes import Box, Point2
from ..mission.legs import Leg, LegKind, find_legs
from ..mission.model import Command, Mission, Position
from .altitude import blocks, home_amsl_m, relative_alt_m
from .flown_zones import FlownMemo, Zones, closest_zone
from .result import LegFlight, LegOutcome, SafeZone

__all__ = ["SEARCH_M", "FlownMemo", "LegFlight", "describe", "flown_clearances", "path_point"]

SEARCH_M = 30.0
"""Zones farther than this (beyond the requested clearance) from a leg's envelope are not
measured: the leg's flown clearance is then reported as at least that much."""

_TOLERANCE_M = 1e-6


def path_point(item_command: int, params: tuple[float | None, float | None], point: Point2) -> PathPoint:
    """The fields of a mission item its firmware may honour at a corner: a NAV_WAYPOINT's hold
    time (param1) and acceptance radius (param2)."""
    if item_command != Command.NAV_WAYPOINT:
        return PathPoint(point)
    hold, radius = params
    return PathPoint(point, hold_s=hold or 0.0, radius_m=radius or 0.0)


@dataclass(frozen=True, slots=True)
class _Flown:
    leg: Leg
    start: PathPoint
    end: PathPoint
    altitude_m: float | None


def _point(mission: Mission, frame: LocalFrame, seq: int, position: Position) -> PathPoint:
    local = Point2(*frame.to_local(position.lat_deg, position.lon_deg))
    if seq == 0 or seq > len(mission.items):
        return PathPoint(local)
    item = mission.item_at(seq)
    return path_point(item.command, (item.param1, item.param2), local)


def _altitude(leg: Leg, home_amsl: float | None) -> float | None:
    ends = (relative_alt_m(leg.start, home_amsl), relative_alt_m(leg.end, home_amsl))
    return None if None in ends else min(e for e in ends if e is not None)


def _lower(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else min(a, b)


def _excluded(zones: Zones, flown: _Flown) -> set[int]:
    """Zones an end of the leg lies inside and flies above: the planner does not plan round
    them (``climbs-over``), so they are not measured either."""
    out: set[int] = set()
    for end in (flown.start, flown.end):
        for i in zones.near(Box(end.point.x, end.point.y, end.point.x, end.point.y), 0.0):
            zone = zones.zones[i]
            if zone.box.contains_point(end.point, 0.0) and not blocks(zone.height_m, flown.altitude_m):
                out.add(i)
    return out


def _crossed(zones: Zones, flown: _Flown) -> set[int]:
    """Zones the leg's straight line itself runs into at its altitude."""
    a, b = flown.start.point, flown.end.point
    bounds = Box(min(a.x, b.x), min(a.y, b.y), max(a.x, b.x), max(a.y, b.y))
    return {
        i
        for i in zones.near(bounds, 0.0)
        if blocks(zones.zones[i].height_m, flown.altitude_m)
        and signed_segment_box_distance((a.x, a.y), (b.x, b.y), zones.zones[i].box) < 0
    }


def _envelopes(
    flown: list[_Flown],
    k: int,
    preds: list[int],
    succs: list[int],
    ending_at: dict[int, list[int]],
    memo: FlownMemo,
    profile: FlightProfile,
    speed: float,
    as_run: tuple[int, int] | None = None,
) -> list[tuple[FlightEnvelope, int]]:
    """Every local path through leg k (one predecessor and that one's first predecessor, one
    successor), with the index of leg k in it; but the one through ``as_run`` (the leg's
    predecessor and successor in its run, -1 for none), whose corners at leg k are the run's."""
    out: list[tuple[FlightEnvelope, int]] = []
    before_choices: list[tuple[int, list[PathPoint]]] = []
    for p in preds or [-1]:
        if p < 0:
            before_choices.append((p, []))
            continue
        chain = [flown[p].start]
        grand = [
            q
            for q in ending_at.get(flown[p].leg.from_seq, [])
            if q != p and flown[q].end.point == flown[p].start.point
        ]
        if grand:
            chain.insert(0, flown[grand[0]].start)
        before_choices.append((p, chain))
    for p, before in before_choices:
        for s in succs or [-1]:
            if (p, s) == as_run:
                continue
            after = [] if s < 0 else [flown[s].end]
            path = [*before, flown[k].start, flown[k].end, *after]
            out.append((memo.envelope(path, profile, speed), len(before)))
    return out


def _union(boxes: Sequence[Box]) -> Box:
    return Box(
        min(b.xmin for b in boxes),
        min(b.ymin for b in boxes),
        max(b.xmax for b in boxes),
        max(b.ymax for b in boxes),
    )


def _runs(flown: list[_Flown]) -> list[list[int]]:
    """The legs in mission order, joined into runs where one ends where the next starts."""
    runs: list[list[int]] = []
    for k, f in enumerate(flown):
        if (
            runs
            and flown[runs[-1][-1]].leg.to_seq == f.leg.from_seq
            and flown[runs[-1][-1]].end.point == f.start.point
        ):
            runs[-1].append(k)
        else:
            runs.append([k])
    return runs


def flown_clearances(
    mission: Mission,
    outcomes: Sequence[LegOutcome],
    frame: LocalFrame,
    zones: Sequence[SafeZone],
    profile: FlightProfile,
    *,
    clearance_m: float,
    speed_m_s: float,
    memo: FlownMemo | None = None,
) -> tuple[LegFlight | None, ...]:
    """The flown clearance of each input leg (``outcomes``, in order) of ``mission`` (the
    rewritten mission).

    Args:
        mission: the rewritten mission.
        outcomes: what the rewrite did per input leg (new seqs, inserted points).
        frame, zones: the rewrite's local frame and safe zones.
        profile: the vehicle's guidance numbers.
        clearance_m: the requested clearance, metres.
        speed_m_s: the speed the corners are flown at (the fastest the mission flies).
        memo: shared by the measurements of one rewrite (``FlownMemo``): legs flown as in an
            earlier measurement keep its answer. The answers are the same without it.

    Returns:
        One entry per outcome; None for a leg the rewritten mission does not fly as a leg.
    """
    home_amsl = home_amsl_m(mission)
    legs = find_legs(mission).legs
    flown = [
        _Flown(
            leg=leg,
            start=_point(mission, frame, leg.from_seq, leg.start),
            end=_point(mission, frame, leg.to_seq, leg.end),
            altitude_m=_altitude(leg, home_amsl),
        )
        for leg in legs
    ]
    reach = max(clearance_m, 0.0) + SEARCH_M
    memo = memo if memo is not None else FlownMemo()
    index = memo.prepared(zones, profile, reach, speed_m_s)
    ending_at: dict[int, list[int]] = {}
    starting_at: dict[int, list[int]] = {}
    for k, f in enumerate(flown):
        ending_at.setdefault(f.leg.to_seq, []).append(k)
        starting_at.setdefault(f.leg.from_seq, []).append(k)
    # Each leg is flown in every context it has: the whole run of legs it belongs to (the
    # envelope carries state along a run: a plane's return, a multicopter's heading error) and,
    # where jumps give it other neighbours, each local path through it. The closest counts.
    contexts: list[list[tuple[FlightEnvelope, int]]] = [[] for _ in flown]
    # An S-curve corner depends on its three points and the speed alone (``scurve_regions``):
    # the local path through a leg's neighbours in its run gives that leg the run's own pieces.
    local = isinstance(profile, SCurveProfile)
    as_run: list[tuple[int, int] | None] = [None] * len(flown)
    for run in _runs(flown):
        path = [flown[run[0]].start, *(flown[k].end for k in run)]
        envelope = memo.envelope(path, profile, speed_m_s)
        for i, k in enumerate(run):
            contexts[k].append((envelope, i))
            if local:
                as_run[k] = (run[i - 1] if i else -1, run[i + 1] if i + 1 < len(run) else -1)

    def crossed_by(other: int) -> frozenset[int]:
        # What a leg's line runs into depends on its ends and altitude alone.
        f = flown[other]
        key = (f.start.point, f.end.point, f.altitude_m)
        found = memo.crossed.get(key)
        if found is None:
            found = memo.crossed[key] = frozenset(_crossed(index, f))
        return found

    def excluded(f: _Flown) -> frozenset[int]:
        key = (f.start.point, f.end.point, f.altitude_m)
        found = memo.excluded.get(key)
        if found is None:
            found = memo.excluded[key] = frozenset(_excluded(index, f))
        return found

    per_leg: list[tuple[float | None, str | None, int]] = []
    for k, f in enumerate(flown):
        preds = [
            p for p in ending_at.get(f.leg.from_seq, []) if p != k and flown[p].end.point == f.start.point
        ]
        succs = [
            s for s in starting_at.get(f.leg.to_seq, []) if s != k and flown[s].start.point == f.end.point
        ]
        altitude = f.altitude_m
        for other in preds + succs:
            altitude = _lower(altitude, flown[other].altitude_m)
        # A zone a neighbouring leg's own line runs into is that leg's to report (it is
        # blocked, or flown as the firmware decides: an RTL): the corner joining them is not
        # what brings this leg there.
        skip = excluded(f).union(*(crossed_by(other) for other in preds + succs))
        envelopes = contexts[k] + _envelopes(
            flown, k, preds, succs, ending_at, memo, profile, speed_m_s, as_run[k]
        )
        cut = max(sum(1 for c in envelope.corners_at(i) if c.cut) for envelope, i in envelopes)
        keys = [(envelope.leg_key(i), altitude, skip) for envelope, i in envelopes]
        missing = {
            key: envelope.leg_view(i)
            for (envelope, i), key in zip(envelopes, keys, strict=True)
            if key not in memo.views
        }
        if missing:
            # One index query for the leg's unmeasured contexts (they overlap almost entirely),
            # then each keeps the zones within reach of its own bounds.
            candidates = index.near(_union([view.bounds for view in missing.values()]), reach)
            for key, view in missing.items():
                memo.views[key] = closest_zone(index, view, candidates, skip, altitude, reach)
        # The closest over the contexts; on a tie, the first context's (then the first zone's).
        best: float | None = None
        best_zone: int | None = None
        for key in keys:
            gap, zone = memo.views[key]
            if gap is not None and (best is None or gap < best):
                best, best_zone = gap, zone
        per_leg.append((best, None if best_zone is None else index.zones[best_zone].id, cut))
    out: list[LegFlight | None] = []
    for outcome in outcomes:
        members = {outcome.new_from_seq, outcome.new_to_seq, *(p.seq for p in outcome.inserted)}
        if outcome.new_via_seq is not None and outcome.kind is not LegKind.TRANSIT:
            members.add(outcome.new_via_seq)
        # The rewritten pieces run new_from -> avoidance points -> new_to, in that order.
        starts = members - {outcome.new_to_seq} if outcome.new_to_seq != outcome.new_from_seq else members
        ends = members - {outcome.new_from_seq} if outcome.new_to_seq != outcome.new_from_seq else members
        mine = [
            k
            for k in sorted(k for seq in starts for k in starting_at.get(seq, ()))
            if (f := flown[k]).leg.from_seq in starts
            and f.leg.to_seq in ends
            and (f.leg.kind is outcome.kind or (bool(outcome.inserted) and f.leg.kind is LegKind.TRANSIT))
        ]
        if not mine:
            out.append(None)
            continue
        values = [per_leg[k] for k in mine]
        measured = [(d, z) for d, z, _ in values if d is not None]
        distance: float | None = None
        zone_id: str | None = None
        if measured:
            distance, zone_id = min(measured, key=lambda dz: dz[0])
        out.append(
            LegFlight(
                min_clearance_m=distance,
                zone_id=zone_id,
                ok=distance is None or distance >= clearance_m - _TOLERANCE_M,
                corners_cut=max(c for _, _, c in values),
            )
        )
    return tuple(out)


def describe(flight: LegFlight | None) -> str:
    """``"flown 1.42 m from mast-1"``, ``"flown clear (no zone within 30 m)"``, ``""``."""
    if flight is None:
        return ""
    if flight.min_clearance_m is None:
        return f"flown clear (no zone within {SEARCH_M:g} m)"
    distance = flight.min_clearance_m
    if distance < 0:
        return f"flown {-distance:.2f} m into {flight.zone_id}"
    return f"flown {distance:.2f} m from {flight.zone_id}" if math.isfinite(distance) else ""
