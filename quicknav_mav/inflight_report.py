"""What happened in flight, from the daemon's flight record: the story and its text summary.

Layer: adapters (beside ``report``), pure: a parsed flight record (``formats.flight_record``)
and, optionally, a separately recorded track in; a ``FlightStory`` and text out. The picture of
it (SVG, HTML) is ``inflight_map``; the command is ``inflight-report`` (``cli``).

Times are seconds from the record's first line (the companion's clock), so an obstacle's
appearance, each re-plan and each refusal line up with the track the record holds. A track read
from another file (the mock's ``--track`` CSV or ``.tlog``) keeps its own clock and is drawn as
it is; its times are not compared with the record's.

Mission versions: version 0 is the list the vehicle held before the first re-plan (that
re-plan's ``before``), version *k* the list the *k*-th re-plan left on the vehicle (its
``after``, as read back). Obstacle zones: each add or move of an obstacle places a square of its
half size around its point, from that time until it is moved, removed, expires or is cleared.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .formats.flight_record import FlightRecord

__all__ = [
    "FlightStory",
    "MissionVersion",
    "Refusal",
    "Replan",
    "TrackFix",
    "Zone",
    "build_story",
    "summary_text",
]

Route = tuple[tuple[int, float, float], ...]
"""Positioned items as (seq, lat, lon)."""


@dataclass(frozen=True, slots=True)
class TrackFix:
    """One point of the flown track: seconds (its source's clock), degrees."""

    t_s: float
    lat_deg: float
    lon_deg: float


@dataclass(frozen=True, slots=True)
class Zone:
    """Where one obstacle's safe zone stood, and when (seconds from the record's start)."""

    obstacle_id: str
    lat_deg: float
    lon_deg: float
    half_size_m: float | None
    from_s: float
    how: str
    """``add`` or ``move``: how it got there."""
    until_s: float | None = None
    ended_by: str | None = None
    """``move``, ``remove``, ``expire`` or ``clear``; None: still there at the record's end."""


@dataclass(frozen=True, slots=True)
class Replan:
    """One re-plan uploaded and verified."""

    t_s: float
    latency_s: float
    ack_latency_s: float | None
    items_before: int | None
    items_after: int | None
    inserted: int | None
    removed: int | None
    first_changed_seq: int | None
    target_seq: int | None
    set_current: str | None
    obstacles: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Refusal:
    """A re-plan refused or failed: its code (``vehicle-inside``, ``too-late``, ...)."""

    t_s: float
    code: str
    item: int | None
    obstacles: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class MissionVersion:
    """One list the vehicle held: version 0 the one before the first re-plan."""

    version: int
    from_s: float | None
    """When it went onto the vehicle (None: before the record, or its first re-plan)."""
    route: Route


@dataclass(frozen=True, slots=True)
class FlightStory:
    """A flight, ready to be told (``summary_text``) and drawn (``inflight_map``)."""

    track: tuple[TrackFix, ...]
    track_source: str
    duration_s: float
    positions: int
    zones: tuple[Zone, ...]
    obstacle_events: tuple[tuple[float, str, str], ...]
    """(t, op, id) for every obstacle line, in order."""
    replans: tuple[Replan, ...]
    refusals: tuple[Refusal, ...]
    versions: tuple[MissionVersion, ...]
    skipped_lines: int


def _opt_int(value: Any) -> int | None:
    return int(value) if isinstance(value, int | float) and not isinstance(value, bool) else None


def _opt_float(value: Any) -> float | None:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None


def _ids(value: Any) -> tuple[str, ...]:
    return tuple(str(v) for v in value) if isinstance(value, list) else ()


def _route(rows: Sequence[Sequence[float]]) -> Route:
    return tuple((int(seq), float(lat), float(lon)) for seq, lat, lon in rows)


def _zones(record: FlightRecord, start: float) -> tuple[list[Zone], list[tuple[float, str, str]]]:
    open_zones: dict[str, Zone] = {}
    done: list[Zone] = []
    events: list[tuple[float, str, str]] = []

    def close(obstacle_id: str, at: float, why: str) -> None:
        zone = open_zones.pop(obstacle_id, None)
        if zone is not None:
            done.append(_ended(zone, at, why))

    for event in record.obstacles:
        at, op = float(event["t"]) - start, str(event["op"])
        obstacle_id = event.get("id")
        events.append((at, op, "" if obstacle_id is None else str(obstacle_id)))
        if op == "clear":
            for known in list(open_zones):
                close(known, at, "clear")
            continue
        if obstacle_id is None:
            continue
        close(str(obstacle_id), at, op if op != "add" else "move")
        lat, lon = _opt_float(event.get("lat")), _opt_float(event.get("lon"))
        if op in ("add", "move") and lat is not None and lon is not None:
            half = _opt_float(event.get("half_size_m"))
            open_zones[str(obstacle_id)] = Zone(str(obstacle_id), lat, lon, half, at, op)
    return done + list(open_zones.values()), events


def _ended(zone: Zone, at: float, why: str) -> Zone:
    return Zone(
        zone.obstacle_id, zone.lat_deg, zone.lon_deg, zone.half_size_m, zone.from_s, zone.how, at, why
    )


def build_story(
    record: FlightRecord, *, track: Sequence[TrackFix] | None = None, track_source: str = "the flight record"
) -> FlightStory:
    """The story of ``record`` (checked by ``parse_flight_record(text, path=...)``); ``track``,
    when given, is drawn instead of the record's own positions (at most one a second)."""
    times = [float(e["t"]) for kind in (record.positions, record.obstacles, record.replans, record.blocked)
             for e in kind]  # fmt: skip
    start = min(times) if times else 0.0
    own = tuple(TrackFix(float(p["t"]) - start, float(p["lat"]), float(p["lon"])) for p in record.positions)
    zones, events = _zones(record, start)
    replans = tuple(
        Replan(
            t_s=float(r["t"]) - start,
            latency_s=float(r["latency_s"]),
            ack_latency_s=_opt_float(r.get("ack_latency_s")),
            items_before=_opt_int(r.get("items_before")),
            items_after=_opt_int(r.get("items_after")),
            inserted=_opt_int(r.get("inserted")),
            removed=_opt_int(r.get("removed")),
            first_changed_seq=_opt_int(r.get("first_changed_seq")),
            target_seq=_opt_int(r.get("target_seq")),
            set_current=None if r.get("set_current") is None else str(r.get("set_current")),
            obstacles=_ids(r.get("obstacles")),
        )  # fmt: skip
        for r in record.replans
    )
    versions: list[MissionVersion] = []
    if record.replans:
        versions.append(MissionVersion(0, None, _route(record.replans[0]["before"])))
    for k, (line, replan) in enumerate(zip(record.replans, replans, strict=True), start=1):
        versions.append(MissionVersion(k, replan.t_s, _route(line["after"])))
    refusals = tuple(
        Refusal(float(b["t"]) - start, str(b["code"]), _opt_int(b.get("item")), _ids(b.get("obstacles")))
        for b in record.blocked
    )
    return FlightStory(
        track=tuple(track) if track is not None else own,
        track_source=track_source,
        duration_s=(max(times) - start) if times else 0.0,
        positions=len(record.positions),
        zones=tuple(sorted(zones, key=lambda z: (z.from_s, z.obstacle_id))),
        obstacle_events=tuple(events),
        replans=replans,
        refusals=refusals,
        versions=tuple(versions),
        skipped_lines=record.skipped,
    )


def _n(count: int, word: str) -> str:
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


def _half(zone: Zone) -> str:
    return "" if zone.half_size_m is None else f", half size {zone.half_size_m:g} m"


def replan_line(r: Replan) -> str:
    """One re-plan as the summary and the HTML table say it."""
    on_vehicle = "" if r.ack_latency_s is None else f" (accepted {r.ack_latency_s:.3f} s)"
    sizes = (
        ""
        if r.items_before is None or r.items_after is None
        else f", {r.items_before} -> {r.items_after} items"
    )
    changes = f", {r.inserted or 0} inserted, {r.removed or 0} removed"
    where = "" if r.first_changed_seq is None else f", first change at item {r.first_changed_seq}"
    target = "" if r.target_seq is None else f", flying to item {r.target_seq}"
    how = "" if r.set_current is None else f", current item: {r.set_current}"
    obstacles = f", obstacles {', '.join(r.obstacles)}" if r.obstacles else ""
    return f"latency {r.latency_s:.3f} s{on_vehicle}{sizes}{changes}{where}{target}{how}{obstacles}"


def refusal_line(r: Refusal) -> str:
    """One refusal as the summary and the HTML table say it."""
    item = "" if r.item is None else f" at item {r.item}"
    obstacles = f" ({', '.join(r.obstacles)})" if r.obstacles else ""
    return f"{r.code}{item}{obstacles}; the mission was left as it was"


_ENDINGS = {"remove": "removed", "expire": "expired", "clear": "cleared"}


def summary_text(story: FlightStory, source: str) -> str:
    """The text summary ``inflight-report`` prints: obstacles, re-plans with latency, refusals."""
    lines = [
        f"flight record {source}: {story.duration_s:.1f} s, {_n(story.positions, 'position')}, "
        f"{_n(len(story.obstacle_events), 'obstacle event')}, {_n(len(story.replans), 're-plan')}, "
        f"{_n(len(story.refusals), 'refusal')}"
        + (f"; {_n(story.skipped_lines, 'line')} skipped (not JSON objects)" if story.skipped_lines else ""),
        f"track: {_n(len(story.track), 'point')} from {story.track_source}",
    ]
    if story.zones or story.obstacle_events:
        lines.append("obstacles (seconds from the record's start):")
        for zone in story.zones:
            ended = "" if zone.ended_by is None else f", until +{zone.until_s:.1f} s ({zone.ended_by})"
            verb = "appeared" if zone.how == "add" else "moved here"
            lines.append(f"  +{zone.from_s:7.1f} s  {zone.obstacle_id} {verb} at {zone.lat_deg:.6f}, "
                         f"{zone.lon_deg:.6f}{_half(zone)}{ended}")  # fmt: skip
        for at, op, obstacle_id in story.obstacle_events:
            if op in _ENDINGS:
                lines.append(f"  +{at:7.1f} s  {obstacle_id or 'every obstacle'} {_ENDINGS[op]}")
    lines.append(f"re-plans: {len(story.replans)}")
    lines += [f"  +{r.t_s:7.1f} s  {replan_line(r)}" for r in story.replans]
    if story.replans:
        latencies = [r.latency_s for r in story.replans]
        lines.append(f"  latency median {statistics.median(latencies):.3f} s, worst {max(latencies):.3f} s")
    lines.append(f"refusals: {len(story.refusals)}")
    lines += [f"  +{r.t_s:7.1f} s  {refusal_line(r)}" for r in story.refusals]
    return "\n".join(lines) + "\n"
