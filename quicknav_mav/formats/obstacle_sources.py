"""Obstacle files of any format, read near a route, filtered by class and time: one loader.

Layer: adapters (formats). Reads through ``files`` (streamed for the DOF) and the ``.qno``
index; every reader returns a ``ScanResult``; this module applies the rest:

1. the format is told by content (``obstacle_sniff``); a fence file is not handled here (the
   CLI reads its exclusion zones as before);
2. the spatial filter runs inside the readers (``Near``), except for the obstacle YAML: the
   operator's own short list is used whole, as before;
3. geozones whose restriction class does not block (``block_classes``, PROHIBITED by default)
   and zones inactive during the flight's window (``at`` + duration, ``rewriting.near``) are
   dropped and counted;
4. a DOF change file cancels the OAS numbers it marks OLD/DISMANTLE/REMOVE in the files given
   before it; ids repeated across files get ``~2``, ``~3``;
5. obstacles without their own margin take the first YAML file's ``safe_margin_m`` (else 1 m).

``ObstacleSources`` is what ``convert`` and the daemon share: ``fetch(area, duration_s)`` reads
(and caches: a file is read again only when the area grows beyond what was read, grown by
``CACHE_REACH_M``, or when it changed on disk), ``summaries`` says per file what was read and
dropped and why, ``changed()`` compares every file's size and modification time.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime
from typing import Any

from ..errors import ObstacleFileError, UserInputError
from ..mission.nearby import Area
from ..mission.obstacles import (
    BLOCK_CLASSES,
    DEFAULT_BLOCK,
    ObstacleSet,
    ObstacleSpec,
    Restriction,
    block_classes,
)
from ..mission.schedule import active_during, flight_window
from .files import decode_text, file_fingerprint, iter_lines, read_bytes, read_head
from .obstacle_geometry import unique_id
from .obstacle_scan import Near, ScanResult
from .obstacle_sniff import FORMATS, open_container, sniff_format
from .obstacles import parse_obstacles
from .obstacles_aixm import scan_aixm
from .obstacles_dof import scan_dof, scan_dof_csv
from .obstacles_ed269 import scan_ed269, scan_ed318
from .obstacles_geojson import scan_geojson
from .obstacles_kml import scan_kml
from .obstacles_openair import scan_openair
from .obstacles_osm import scan_osm_pbf, scan_overpass

__all__ = [
    "BLOCK_CLASSES",
    "CACHE_REACH_M",
    "DEFAULT_BLOCK",
    "ObstacleSources",
    "SourceSummary",
    "block_classes",
    "scan_file",
    "sniff_file",
]

CACHE_REACH_M = 5000.0


@dataclass(frozen=True, slots=True)
class SourceSummary:
    """What one file gave: its format, records read, obstacles kept, and the drops by reason."""

    path: str
    format: str
    read: int
    kept: int
    dropped: tuple[tuple[str, int], ...]
    notes: tuple[str, ...]
    attribution: str | None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (the report's ``obstacle_sources`` entries, ``obstacles info --json``)."""
        return {
            "path": self.path,
            "format": self.format,
            "read": self.read,
            "kept": self.kept,
            "dropped": dict(self.dropped),
            "notes": list(self.notes),
            "attribution": self.attribution,
        }

    def line(self) -> str:
        """One line for a terminal."""
        drops = ", ".join(f"{count} {reason}" for reason, count in self.dropped) or "none dropped"
        return f"{self.path}: {self.format}, {self.read} records read, {self.kept} obstacles kept ({drops})"


def sniff_file(path: str) -> str:
    """The format of the file at ``path`` (``obstacle_sniff.FORMATS``), from its content."""
    head = read_head(path)
    if head[:4] == b"PK\x03\x04" or head[:2] == b"\x1f\x8b":
        data, inner = open_container(read_bytes(path), path)
        return sniff_format(data, inner)
    if head.lstrip(b"\xef\xbb\xbf \t\r\n")[:1] in (b"{", b"["):
        return sniff_format(read_bytes(path), path)  # JSON kinds differ deep inside the document
    return sniff_format(head, path)


def scan_file(path: str, near: Near | None, kind: str | None = None) -> tuple[ScanResult, float | None]:
    """Read one obstacle file of any format; (result, its YAML safe margin if it is YAML).

    Raises:
        ObstacleFileError: the file's content is wrong (names line/record and field);
        UserInputError: it cannot be read.
    """
    kind = kind or sniff_file(path)
    if kind == "dof" or kind == "dof-change":
        return scan_dof(iter_lines(path), path=path, near=near), None
    if kind == "qno":
        # sqlite3 only for an index: it keeps 1 MB resident in a daemon that reads none.
        from .obstacle_index import query_index

        specs, total = query_index(path, near)
        result = ScanResult(format=FORMATS["qno"], read=total, obstacles=specs)
        result.drop("far from the route", total - len(specs))
        return result, None
    data, inner = open_container(read_bytes(path), path)
    if kind == "yaml":
        loaded = parse_obstacles(decode_text(data, path), path=path)
        result = ScanResult(
            format=FORMATS["yaml"], read=len(loaded.obstacles), obstacles=list(loaded.obstacles)
        )
        return result, loaded.safe_margin_m
    readers = {
        "kml": scan_kml,
        "geojson": scan_geojson,
        "ed269": scan_ed269,
        "ed318": scan_ed318,
        "overpass": scan_overpass,
        "osm-pbf": scan_osm_pbf,
        "aixm": scan_aixm,
    }
    if kind in readers:
        return readers[kind](data, path=path, near=near), None
    if kind == "dof-csv":
        return scan_dof_csv(data.decode("latin-1"), path=path, near=near), None
    if kind == "openair":
        return scan_openair(_text(data), path=path, near=near), None
    raise ObstacleFileError(
        f"{FORMATS.get(kind, kind)} is not an obstacle source here", path=path, field="format"
    )


def _text(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # older OpenAir files are Latin-1


def _filter_nothing_read(result: ScanResult, path: str) -> None:
    """A file whose records all lack a geometry gave nothing usable: refuse it, said so."""
    if (
        result.read
        and not result.obstacles
        and result.dropped
        and all("geometry" in reason for reason in result.dropped)
    ):
        reasons = ", ".join(f"{count} {reason}" for reason, count in result.dropped.items())
        raise ObstacleFileError(f"the file holds no usable obstacle ({reasons})", path=path, field="geometry")


@dataclass
class _Cached:
    kind: str
    fingerprint: tuple[int, int]
    area: Area | None
    result: ScanResult
    margin: float | None


@dataclass
class ObstacleSources:
    """Obstacle files read the same way by ``convert`` and the daemon.

    Args:
        paths: the files, in order (a DOF change file after the file it changes).
        block_classes: the geozone restriction classes that block.
        at: when the flight starts (aware); None counts every scheduled zone as active.
    """

    paths: Sequence[str]
    block_classes: frozenset[Restriction] = DEFAULT_BLOCK
    at: datetime | None = None
    summaries: tuple[SourceSummary, ...] = ()
    _cache: dict[str, _Cached] = field(default_factory=dict)

    reload_requested: bool = False
    """Set (from a signal handler: SIGHUP) to read every file again at the next check."""

    def changed(self) -> bool:
        """True when a file was read before and its size or modification time differs now (or
        it is gone), or a reload was requested."""
        if self.reload_requested:
            return True
        for path, cached in self._cache.items():
            try:
                if file_fingerprint(path) != cached.fingerprint:
                    return True
            except UserInputError:
                return True
        return False

    def forget(self) -> None:
        """Drop what was read: the next ``fetch`` reads every file again."""
        self._cache.clear()
        self.reload_requested = False

    def _scan(self, path: str, area: Area | None) -> _Cached:
        cached = self._cache.get(path)
        fingerprint = file_fingerprint(path)
        if cached is not None and cached.fingerprint == fingerprint:
            if cached.area is None or (area is not None and cached.area.covers(area)):
                return cached
        kind = sniff_file(path) if cached is None or cached.fingerprint != fingerprint else cached.kind
        if kind == "fence":
            raise ObstacleFileError("a fence file is read by the caller, not here", path=path, field="format")
        wide = None if area is None or kind == "yaml" else area.grown(CACHE_REACH_M)
        result, margin = scan_file(path, None if wide is None else Near(wide, 1.0), kind)
        _filter_nothing_read(result, path)
        fresh = _Cached(kind, fingerprint, wide, result, margin)
        self._cache[path] = fresh
        return fresh

    def fetch(self, area: Area | None, duration_s: float = 0.0) -> ObstacleSet:
        """The obstacles that matter near ``area`` (None: all) during the flight.

        Args:
            area: the area around the route (``mission.nearby.area_around``).
            duration_s: the flight's estimated duration, seconds, for the time window.

        Raises:
            ObstacleFileError, UserInputError: a file is wrong or unreadable (names it).
        """
        scanned = [(path, self._scan(path, area)) for path in self.paths]
        margin = next((c.margin for _, c in scanned if c.margin is not None), 1.0)
        window = None if self.at is None else flight_window(self.at, duration_s)
        near = None if area is None else Near(area, margin)
        kept: list[list[ObstacleSpec]] = []
        summaries: list[SourceSummary] = []
        drops: list[Counter[str]] = []
        for path, cached in scanned:
            result = cached.result
            dropped = Counter(result.dropped)
            own: list[ObstacleSpec] = []
            for spec in result.obstacles:
                if cached.kind != "yaml" and near is not None and not near.keeps(spec):
                    dropped["far from the route"] += 1
                elif spec.restriction is not None and spec.restriction not in self.block_classes:
                    dropped[f"class {spec.restriction.value} does not block (--block-class)"] += 1
                elif window is not None and not active_during(spec.schedule, *window):
                    dropped["not active during the flight (--at)"] += 1
                else:
                    own.append(spec)
            if result.cancelled:
                for earlier, counter in zip(kept, drops, strict=True):
                    before = len(earlier)
                    earlier[:] = [s for s in earlier if s.id not in result.cancelled]
                    if len(earlier) != before:
                        counter[f"replaced or removed by {path}"] += before - len(earlier)
            kept.append(own)
            drops.append(dropped)
        seen: dict[str, int] = {}
        specs: list[ObstacleSpec] = []
        for (path, cached), own, dropped in zip(scanned, kept, drops, strict=True):
            for spec in own:
                unique = unique_id(spec.id, seen)
                specs.append(
                    spec
                    if unique == spec.id and spec.half_size_m is not None
                    else _margined(spec, unique, cached.margin or margin)
                )
            result = cached.result
            summaries.append(
                SourceSummary(
                    path=path,
                    format=result.format,
                    read=result.read,
                    kept=len(own),
                    dropped=tuple(sorted(dropped.items(), key=lambda kv: (-kv[1], kv[0]))),
                    notes=tuple(result.notes),
                    attribution=result.attribution,
                )
            )
        self.summaries = tuple(summaries)
        credits = tuple(dict.fromkeys(s.attribution for s in summaries if s.attribution))
        empty = tuple(s.path for s in summaries if s.read == 0)  # an empty file: warned about
        return ObstacleSet(
            obstacles=tuple(specs), safe_margin_m=margin, attributions=credits, empty_sources=empty
        )


def _margined(spec: ObstacleSpec, unique: str, margin: float) -> ObstacleSpec:
    return replace(spec, id=unique, half_size_m=margin if spec.half_size_m is None else spec.half_size_m)
