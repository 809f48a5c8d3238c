"""Why a leg is still flown too close: which of its turns reaches the zone, and whose it is.

Layer: use case (rewriting). ``flight``, ``mission``, ``geo`` and this package; pure.

For each leg no lever brought to the clearance, one of (``LegFlight.why``):

* ``blocked``: its straight line runs through the zone and no detour was planned (an RTL, a
  finite jump, a survey): the flown path goes through as deep as the line does.
* ``mission-leg``: a leg of the mission's own that was never rewritten: the rewriter never
  moves the mission's waypoints, so it only warns.
* ``waypoint``: after every lever, the corner piece that comes closest to the zone is the turn
  at one of the mission's own waypoints (``why_seq``, input numbering): the placements tried
  did not move that turn off the zone, and none moves the waypoint. (Before the levers the
  same attribution is no reason to skip them: the corpus' CHIAI legs start as ``waypoint`` and
  a move clears them, since the moved points change the turn at the waypoint too.) ``reach_m`` says how far from the
  waypoint the turn there may take the vehicle (the envelope's corner pieces at it),
  ``turn_radius_m`` the plane's tightest turn.
* ``no-placement``: the closest piece is at one of the leg's own avoidance points, and neither
  growth nor a move found a placement that clears.

The leg is found in the rewritten mission's runs of legs as ``flown`` flies it (the legs
joined where one ends where the next starts), and its envelope is that run's.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..flight import FlightProfile, PathPoint, flight_envelope
from ..flight.envelope import FlightEnvelope
from ..flight.fixed_wing import turn_radius_m
from ..flight.polygons import signed_box_distance
from ..flight.profiles import FixedWingProfile
from ..geo.frame import LocalFrame
from ..geo.shapes import Point2
from ..mission.legs import find_legs
from ..mission.model import Mission
from .flown import path_point
from .result import LegFlight, LegOutcome, LegStatus, RewriteResult, SafeZone

__all__ = ["WHY", "explain_too_close", "why_words"]

WHY = ("waypoint", "mission-leg", "blocked", "no-placement")


def _runs(mission: Mission, frame: LocalFrame) -> list[list[tuple[int, PathPoint]]]:
    """The rewritten mission's legs joined into runs, as (seq, path point) in flight order."""
    runs: list[list[tuple[int, PathPoint]]] = []
    for leg in find_legs(mission).legs:
        start = Point2(*frame.to_local(leg.start.lat_deg, leg.start.lon_deg))
        end = Point2(*frame.to_local(leg.end.lat_deg, leg.end.lon_deg))
        if runs and runs[-1][-1][0] == leg.from_seq and runs[-1][-1][1].point == start:
            runs[-1].append((leg.to_seq, _point(mission, leg.to_seq, end)))
        else:
            runs.append(
                [
                    (leg.from_seq, _point(mission, leg.from_seq, start)),
                    (leg.to_seq, _point(mission, leg.to_seq, end)),
                ]
            )
    return runs


def _point(mission: Mission, seq: int, local: Point2) -> PathPoint:
    if seq == 0 or seq > len(mission.items):
        return PathPoint(local)
    item = mission.item_at(seq)
    return path_point(item.command, (item.param1, item.param2), local)


def _find(
    runs: list[list[tuple[int, PathPoint]]], chain: list[int]
) -> tuple[list[tuple[int, PathPoint]], int] | None:
    for run in runs:
        seqs = [seq for seq, _ in run]
        for i in range(len(seqs) - len(chain) + 1):
            if seqs[i : i + len(chain)] == chain:
                return run, i
    return None


def _closest_corner(
    run: list[tuple[int, PathPoint]],
    at: int,
    count: int,
    zone: SafeZone,
    profile: FlightProfile,
    speed_m_s: float,
    envelopes: dict[int, FlightEnvelope],
) -> tuple[int, float, float] | None:
    """The corner of the run's points ``at`` .. ``at + count - 1`` whose pieces come closest to
    ``zone``: (its index in the run, that distance, how far its pieces reach from its point).
    ``envelopes`` keeps each run's envelope (by the run's identity) for the next leg of it."""
    envelope = envelopes.get(id(run))
    if envelope is None:
        path = [p for _, p in run]
        envelope = flight_envelope(path, profile, speeds_m_s=[speed_m_s] * (len(path) - 1))
        envelopes[id(run)] = envelope
    best: tuple[int, float, float] | None = None
    for corner in envelope.corners:
        if not at <= corner.index < at + count or not corner.regions:
            continue
        w = envelope.points[corner.index] if corner.index < len(envelope.points) else envelope.points[-1]
        distance = min(signed_box_distance(r.ring, zone.box) for r in corner.regions)
        reach = max(math.hypot(x - w.x, y - w.y) for r in corner.regions for x, y in r.ring)
        if best is None or distance < best[1]:
            best = (corner.index, distance, reach)
    return best


def explain_too_close(
    result: RewriteResult, legs: tuple[LegFlight | None, ...], profile: FlightProfile, speed_m_s: float
) -> tuple[LegFlight | None, ...]:
    """``legs`` with ``why`` (and for ``waypoint`` the waypoint, reach and turn radius) filled in
    on every leg flown closer than the clearance."""
    if result.frame is None or all(leg is None or leg.ok for leg in legs):
        return legs
    runs = _runs(result.mission, result.frame)
    zones = {zone.id: zone for zone in result.zones}
    inserted = {p.seq for o in result.legs for p in o.inserted}
    to_input = {o.new_from_seq: o.from_seq for o in result.legs} | {
        o.new_to_seq: o.to_seq for o in result.legs
    }
    envelopes: dict[int, FlightEnvelope] = {}
    out: list[LegFlight | None] = []
    for outcome, leg in zip(result.legs, legs, strict=True):
        if leg is None or leg.ok:
            out.append(leg)
            continue
        out.append(_explain(outcome, leg, runs, zones, inserted, to_input, profile, speed_m_s, envelopes))
    return tuple(out)


def _explain(
    outcome: LegOutcome,
    leg: LegFlight,
    runs: list[list[tuple[int, PathPoint]]],
    zones: dict[str, SafeZone],
    inserted: set[int],
    to_input: dict[int, int],
    profile: FlightProfile,
    speed_m_s: float,
    envelopes: dict[int, FlightEnvelope],
) -> LegFlight:
    if outcome.status is LegStatus.BLOCKED:
        return replace(leg, why="blocked")
    if outcome.status is LegStatus.CLEAR:
        return replace(leg, why="mission-leg")
    zone = zones.get(leg.zone_id or "")
    chain = [outcome.new_from_seq, *(p.seq for p in outcome.inserted), outcome.new_to_seq]
    found = _find(runs, chain) if zone is not None else None
    corner = None
    if found is not None and zone is not None:
        run, at = found
        corner = _closest_corner(run, at, len(chain), zone, profile, speed_m_s, envelopes)
    if corner is not None:
        index, _, reach = corner
        seq = found[0][index][0] if found is not None else -1
        if seq not in inserted and seq in to_input:
            radius = (
                round(turn_radius_m(profile, speed_m_s), 2) if isinstance(profile, FixedWingProfile) else None
            )
            return replace(
                leg, why="waypoint", why_seq=to_input[seq], reach_m=round(reach, 2), turn_radius_m=radius
            )
    return replace(leg, why="no-placement")


def why_words(leg: LegFlight) -> str:
    """The warning's clause for ``leg.why`` (empty when there is none)."""
    if leg.why == "waypoint":
        radius = "" if leg.turn_radius_m is None else f", tightest turn {leg.turn_radius_m:.1f} m"
        return (
            f"; why: the turn at waypoint {leg.why_seq}, one of the mission's own, reaches up to "
            f"{leg.reach_m:.1f} m from it{radius}, and no placement of avoidance points the levers "
            "tried moves that turn off the zone while the mission keeps that waypoint"
        )
    return {
        "mission-leg": "; why: a leg of the mission's own, never moved (only warned)",
        "blocked": "; why: its straight line runs through the zone and no detour was planned",
        "no-placement": "; why: no placement of its avoidance points was found that keeps the clearance",
    }.get(leg.why or "", "")
