"""The daemon's flight record: one JSON object per line, what happened in flight and when.

Layer: adapters (formats). Pure: ``dump_record_line`` / ``parse_flight_record`` on text; the
daemon appends lines through ``files.LineLog`` (``flight_record`` setting), and
``parse_flight_record`` reads them back. Every line has ``kind`` and ``t`` (Unix seconds, the companion's clock):

* ``position``: ``lat``, ``lon`` (degrees), ``alt`` (m above home), ``seq`` (the item flown to,
  model numbering), ``mode``; at most one a second;
* ``obstacle``: ``op`` (add, move, remove, expire, clear), ``id``, ``lat``, ``lon`` (a point's),
  ``half_size_m``;
* ``replan``: the in-flight re-plan's log fields (``latency_s``, ``items_before``/``after``,
  ``inserted``, ``first_changed_seq``...) and ``before`` / ``after``: the positioned items of
  the list before and after, as ``[seq, lat, lon]``;
* ``blocked``: ``code``, ``item``, ``obstacles``: what a re-plan could not make clear.

A line that is not a JSON object (a partial last line after a crash) is skipped and counted.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

__all__ = ["FlightRecord", "dump_record_line", "parse_flight_record"]


def dump_record_line(event: dict[str, Any]) -> str:
    """One record line (compact JSON; NaN and infinities become null)."""
    return json.dumps(_finite(event), separators=(",", ":"), allow_nan=False)


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


@dataclass(slots=True)
class FlightRecord:
    """A record read back, by kind, in file order; ``skipped`` lines that were not objects."""

    positions: list[dict[str, Any]] = field(default_factory=list)
    obstacles: list[dict[str, Any]] = field(default_factory=list)
    replans: list[dict[str, Any]] = field(default_factory=list)
    blocked: list[dict[str, Any]] = field(default_factory=list)
    skipped: int = 0


def parse_flight_record(text: str) -> FlightRecord:
    """Every line of a flight record (unknown kinds are ignored, for newer writers)."""
    record = FlightRecord()
    lists = {"position": record.positions, "obstacle": record.obstacles, "replan": record.replans,
             "blocked": record.blocked}  # fmt: skip
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError:
            record.skipped += 1
            continue
        if not isinstance(event, dict):
            record.skipped += 1
            continue
        target = lists.get(str(event.get("kind")))
        if target is not None:
            target.append(event)
    return record
