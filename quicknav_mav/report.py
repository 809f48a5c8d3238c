"""The rewrite report: per leg what was found and done, totals, flight time, warnings.

Layer: use case (presentation of a ``RewriteResult``). Imports ``rewriting`` and the standard
library only; pure (builds strings and JSON-ready dicts, never writes them).

The JSON field names are a stable interface, documented in ``docs/rewrite.md``; a change that
renames or removes one bumps ``REPORT_VERSION``.

Flight time is distance / speed per leg at the speed in effect on that leg (DO_CHANGE_SPEED,
else the plan's hover or cruise speed, else 5 m/s), each leg counted once (a loop's legs once,
whatever its repeat count), without acceleration, hold times or loiters: a comparison between
the straight and the rewritten mission, not a flight plan's endurance figure.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

from .mission.numbering import offset, shown
from .mission.obstacles import PolygonShape
from .rewriting.flown import SEARCH_M
from .rewriting.result import FlightSummary, LegFlight, LegOutcome, LegStatus, RewriteResult

__all__ = ["REPORT_FORMAT", "REPORT_VERSION", "dump_report_json", "format_report", "report_dict"]

REPORT_FORMAT = "quicknav-mav rewrite report"
REPORT_VERSION = 1

_OK = LegFlight(min_clearance_m=None, zone_id=None, ok=True, corners_cut=0)

_ASSUMPTIONS = (
    "distances are geodesic (WGS84) between the positions the vehicle flies to",
    "flight time = distance / the speed in effect on each leg, each leg counted once (loops once), "
    "without acceleration, hold times or loiters",
    "RTL legs fly straight home from the last position, at least at that position's altitude",
)


def _round(value: float | None, digits: int = 3) -> float | None:
    # null for a value that is not finite (a flight time at a DO_CHANGE_SPEED of 1e-320 m/s):
    # JSON has no infinity.
    return None if value is None or not math.isfinite(value) else round(value, digits)


def _leg_time_s(leg: LegOutcome, length_m: float) -> float:
    return length_m / leg.speed_m_s


def _leg_dict(leg: LegOutcome) -> dict[str, Any]:
    return {
        "kind": leg.kind.value,
        "label": leg.label,
        "from_seq": leg.from_seq,
        "to_seq": leg.to_seq,
        "via_seq": leg.via_seq,
        "new_from_seq": leg.new_from_seq,
        "new_to_seq": leg.new_to_seq,
        "new_via_seq": leg.new_via_seq,
        "status": leg.status.value,
        "detected": list(leg.detected),
        "inserted": [
            {
                "seq": p.seq,
                "lat": p.lat_deg,
                "lon": p.lon_deg,
                "alt_m": p.alt_m,
                "frame": p.frame,
                "x_m": _round(p.x_m),
                "y_m": _round(p.y_m),
                "obstacle_ids": list(p.obstacle_ids),
                "corner": p.corner,
            }
            for p in leg.inserted
        ],
        "straight_length_m": _round(leg.straight_length_m),
        "length_m": _round(leg.length_m),
        "added_m": _round(leg.length_m - leg.straight_length_m),
        "speed_m_s": leg.speed_m_s,
        "straight_time_s": _round(_leg_time_s(leg, leg.straight_length_m), 2),
        "time_s": _round(_leg_time_s(leg, leg.length_m), 2),
        "altitude_m": _round(leg.altitude_m),
        "fallback": leg.fallback,
    }


def _flight_leg(flight: LegFlight | None) -> dict[str, Any] | None:
    if flight is None:
        return None
    return {
        "min_clearance_m": _round(flight.min_clearance_m),
        "zone_id": flight.zone_id,
        "ok": flight.ok,
        "corners_cut": flight.corners_cut,
        "lever": flight.lever,
        "grown_m": flight.grown_m,
        "moved_m": flight.moved_m,
        "why": flight.why,
        "why_seq": flight.why_seq,
        "reach_m": flight.reach_m,
        "turn_radius_m": flight.turn_radius_m,
    }


def _flight_dict(summary: FlightSummary) -> dict[str, Any]:
    return {
        "vehicle": summary.vehicle,
        "parameters": summary.parameters,
        "source": summary.source,
        "lever": summary.lever,
        "policy": summary.policy,
        "violations": summary.violations,
        "search_m": SEARCH_M,
    }


def _flown_text(flight: LegFlight | None) -> str:
    if flight is None:
        return "-"
    if flight.min_clearance_m is None:
        return f">{SEARCH_M:g}"
    lever = {"none": "", "grow": " grow", "hold": " hold", "radius": " radius", "move": " move"}[flight.lever]
    return f"{flight.min_clearance_m:.2f}{'' if flight.ok else '!'}{lever}"


def _totals(result: RewriteResult) -> dict[str, Any]:
    legs = result.legs
    straight = sum(leg.straight_length_m for leg in legs)
    flown = sum(leg.length_m for leg in legs)
    detected = {oid for leg in legs for oid in leg.detected}
    return {
        "legs": len(legs),
        "rewritten": sum(leg.status is LegStatus.REWRITTEN for leg in legs),
        "blocked": sum(leg.status is LegStatus.BLOCKED for leg in legs),
        "unchecked": len(result.gaps),
        "inserted": result.inserted_count,
        "obstacles": len(result.zones),
        "obstacles_detected": len(detected),
        "straight_length_m": _round(straight),
        "length_m": _round(flown),
        "added_m": _round(flown - straight),
        "straight_time_s": _round(sum(_leg_time_s(leg, leg.straight_length_m) for leg in legs), 2),
        "time_s": _round(sum(_leg_time_s(leg, leg.length_m) for leg in legs), 2),
    }


def _fence_dict(result: RewriteResult) -> dict[str, Any] | None:
    if not result.fence:
        return None
    zones = []
    for zone in result.fence:
        shape = zone.shape
        entry: dict[str, Any] = {
            "id": zone.id,
            "kind": "inclusion" if zone.inclusion else "exclusion",
            "group": zone.group,
            "seqs": [zone.first_seq, zone.last_seq],
        }
        if isinstance(shape, PolygonShape):
            entry["polygon"] = [{"lat": lat, "lon": lon} for lat, lon in shape.vertices]
        else:
            centre = None if zone.around_home else {"lat": shape.lat_deg, "lon": shape.lon_deg}
            entry["circle"] = {"centre": centre, "radius_m": shape.radius_m}
        zones.append(entry)
    settings = result.settings
    return {"rule": settings.fence_rule, "policy": settings.fence_policy, "zones": zones}


def report_dict(
    result: RewriteResult,
    *,
    source: str | None = None,
    output: str | None = None,
    attributions: Sequence[str] = (),
) -> dict[str, Any]:
    """One mission's report as JSON-ready data (field names: ``docs/rewrite.md``).

    Args:
        source: the input file, for the report.
        output: the file the mission was written to, if any.
        attributions: what the obstacle data's licences require to be shown (ODbL...).
    """
    settings = result.settings
    frame = result.frame
    entry = {
        "input": source,
        "output": output,
        "planner": settings.planner,
        "altitude": settings.altitude,
        "clearance_m": settings.clearance_m,
        "autopilot": settings.autopilot,
        "rounding_margin_m": settings.rounding_margin_m,
        "speed": {"default_m_s": settings.default_speed_m_s, "source": settings.speed_source},
        "frame": None
        if frame is None
        else {
            "projection": "aeqd",
            "origin": {"lat": frame.origin_lat_deg, "lon": frame.origin_lon_deg},
            "origin_name": frame.origin_name,
            "max_radius_m": frame.max_radius_m,
        },
        "obstacles": [
            {
                "id": zone.id,
                "source": zone.source,
                "height_m": zone.height_m,
                "box_m": [_round(v) for v in zone.box.as_tuple()],
                "accuracy_m": _round(zone.accuracy_m),
                "flags": list(zone.flags),
            }
            for zone in result.zones
        ],
        "attributions": list(attributions),
        # The texts (labels, messages) number items as the source does; the seq fields are the
        # model's (home 0). -1: a .waypoints file without a home row, whose rows count from 0.
        "text_seq_offset": offset(),
        "legs": [
            {**_leg_dict(leg), **({} if result.flight is None else {"flight": _flight_leg(flight)})}
            for leg, flight in zip(
                result.legs, result.flight.legs if result.flight else [None] * len(result.legs), strict=True
            )
        ],
        "unchecked": [{"seq": gap.seq, "reason": gap.reason} for gap in result.gaps],
        "totals": _totals(result),
        "fence": _fence_dict(result),
        "warnings": [
            {
                "code": w.code,
                "message": w.message,
                "seq": w.seq,
                "obstacle_ids": list(w.obstacle_ids),
                "fence_zone_ids": list(w.fence_zone_ids),
                "point": None if w.point is None else {"lat": w.point[0], "lon": w.point[1]},
            }
            for w in result.warnings
        ],
        "assumptions": list(_ASSUMPTIONS),
    }
    if result.flight is not None:  # planned for the flown path (--vehicle): how it was flown
        entry["flight"] = _flight_dict(result.flight)
    return entry


def dump_report_json(reports: Sequence[dict[str, Any]]) -> str:
    """The ``--report`` file: every mission's ``report_dict`` in one JSON document."""
    document = {"format": REPORT_FORMAT, "version": REPORT_VERSION, "missions": list(reports)}
    return json.dumps(document, indent=2, allow_nan=False) + "\n"


def _duration(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "unbounded"
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    if hours:
        return f"{hours} h {minutes:02d} min"
    return f"{minutes} min {secs:02d} s" if minutes else f"{secs} s"


def _accuracy_lines(result: RewriteResult) -> list[str]:
    """Which zones the obstacles' horizontal accuracy grew, the detected ones by name."""
    buffered = [zone for zone in result.zones if zone.accuracy_m > 0]
    if not buffered:
        return []
    detected = {oid for leg in result.legs for oid in leg.detected}
    lines = [
        f"  accuracy buffer: {len(buffered)} safe zone(s) include their obstacle's horizontal accuracy "
        f"(up to {max(zone.accuracy_m for zone in buffered):.1f} m)"
    ]
    on_route = [zone for zone in buffered if zone.id in detected]
    for zone in on_route[:10]:
        flags = f" [{', '.join(zone.flags)}]" if zone.flags else ""
        lines.append(f"    {zone.id}: +{zone.accuracy_m:.1f} m{flags}")
    if len(on_route) > 10:
        lines.append(f"    ... and {len(on_route) - 10} more on the route")
    return lines


def format_report(
    result: RewriteResult,
    *,
    source: str | None = None,
    output: str | None = None,
    attributions: Sequence[str] = (),
) -> str:
    """The report as text for a terminal: the legs that are not clear, totals, warnings."""
    settings = result.settings
    totals = _totals(result)
    altitude = "follow each leg" if settings.altitude == "leg" else f"{settings.altitude:g} m above home"
    head = f"{source or 'mission'}" + (f" -> {output}" if output else "")
    # A mission with a leg left crossing, or a leg that could not be checked, never reads as
    # clear: the first line says how many.
    caveats = "".join(
        f", {count} {what}"
        for count, what in (
            (totals["blocked"], "leg(s) left crossing an obstacle"),
            (totals["unchecked"], "leg(s) not checked"),
        )
        if count
    )
    lines = [
        f"{head}: {totals['rewritten']} of {totals['legs']} legs rewritten, {totals['inserted']} waypoints inserted, "
        f"{totals['obstacles_detected']} of {totals['obstacles']} obstacles on the route{caveats}",
        f"  planner {settings.planner}, clearance {settings.clearance_m:g} m, avoidance altitude {altitude}",
    ]
    if result.fence:
        inclusion = sum(zone.inclusion for zone in result.fence)
        lines.append(
            f"  geofence: {inclusion} inclusion and {len(result.fence) - inclusion} exclusion zone(s), "
            f"inside {'every' if settings.fence_rule == 'all' else 'one'} inclusion zone, "
            f"policy {settings.fence_policy}"
        )
    summary = result.flight
    flights = dict(zip((id(leg) for leg in result.legs), summary.legs, strict=True)) if summary else {}
    if summary is not None:
        lines.append(
            f"  flown as {summary.vehicle} ({summary.source}): {summary.violations} leg(s) closer than the "
            f"clearance; lever {summary.lever}, policy {summary.policy}"
        )
    visible = [
        leg
        for leg in result.legs
        if leg.status is not LegStatus.CLEAR or (summary is not None and not (flights[id(leg)] or _OK).ok)
    ]
    if visible:
        flown_head = f" {'flown m':>12}" if summary is not None else ""
        lines.append(
            f"  {'leg (input seqs)':<22} {'status':<10} {'obstacles':<28} {'new seqs':<13} {'before m':>9} {'after m':>9}"
            + flown_head
        )
        for leg in visible:
            seqs = [shown(p.seq) for p in leg.inserted]
            inserted = "-" if not seqs else (f"{seqs[0]}" if len(seqs) == 1 else f"{seqs[0]}-{seqs[-1]}")
            obstacles = ", ".join(leg.detected)
            if len(obstacles) > 28:
                obstacles = obstacles[:25] + "..."
            flown = f" {_flown_text(flights[id(leg)]):>12}" if summary is not None else ""
            lines.append(
                f"  {leg.label:<22} {leg.status.value:<10} {obstacles:<28} {inserted:<13} "
                f"{leg.straight_length_m:>9.1f} {leg.length_m:>9.1f}" + flown
            )
    clear = len(result.legs) - len(visible)
    if clear:
        lines.append(f"  {clear} clear leg(s) not shown")
    added = totals["added_m"]
    percent = f", {100 * added / totals['straight_length_m']:+.1f}%" if totals["straight_length_m"] else ""
    lines.append(
        f"  distance {totals['straight_length_m']:,.1f} m -> {totals['length_m']:,.1f} m ({added:+,.1f} m{percent}); "
        f"flight time {_duration(totals['straight_time_s'])} -> {_duration(totals['time_s'])} "
        f"from {settings.default_speed_m_s:g} m/s ({settings.speed_source})"
    )
    for gap in result.gaps:
        if not any(w.code == "leg-unchecked" and w.seq == gap.seq for w in result.warnings):
            lines.append(f"  note: the leg into item {shown(gap.seq)} is not checked: {gap.reason}")
    for warning in result.warnings:
        lines.append(f"  warning [{warning.code}]: {warning.message}")
    lines.extend(_accuracy_lines(result))
    lines.extend(f"  data: {credit}" for credit in attributions)
    return "\n".join(lines) + "\n"
