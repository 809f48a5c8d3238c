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
Read for a report (``parse_flight_record(text, path=...)``), a line of a known kind must also
hold the fields the report draws from, of the right type: otherwise one ``UserInputError``
names the file, the line and the field.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import UserInputError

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


_NUMBER = (int, float)
_REQUIRED: dict[str, tuple[tuple[str, str], ...]] = {
    # kind: (field, what it must be): "number", "number?" (or null), "text", "text?", "route", "list"
    "position": (("t", "number"), ("lat", "number"), ("lon", "number")),
    "obstacle": (
        ("t", "number"),
        ("op", "text"),
        ("id", "text?"),
        ("lat", "number?"),
        ("lon", "number?"),
        ("half_size_m", "number?"),
    ),  # fmt: skip
    "replan": (("t", "number"), ("latency_s", "number"), ("before", "route"), ("after", "route")),
    "blocked": (("t", "number"), ("code", "text"), ("item", "number?"), ("obstacles", "list")),
}


def _fits(value: Any, what: str) -> bool:
    if what.endswith("?") and value is None:
        return True
    what = what.rstrip("?")
    if what == "number":
        return isinstance(value, _NUMBER) and not isinstance(value, bool) and math.isfinite(value)
    if what == "text":
        return isinstance(value, str)
    if what == "list":
        return isinstance(value, list)
    return isinstance(value, list) and all(  # a route: [seq, lat, lon] rows
        isinstance(row, list) and len(row) == 3 and all(_fits(v, "number") for v in row) for row in value
    )


def _check(event: dict[str, Any], path: str, line: int) -> None:
    for name, what in _REQUIRED.get(str(event.get("kind")), ()):
        if not _fits(event.get(name), what):
            shown = {"number": "a number", "text": "a string", "list": "a list",
                     "route": "a list of [seq, lat, lon]"}[what.rstrip("?")]  # fmt: skip
            missing = "missing" if name not in event else f"{json.dumps(event[name])[:40]} is not {shown}"
            raise UserInputError(f"{event['kind']} line: {missing}", path=path, line=line, field=name)


def parse_flight_record(text: str, *, path: str | None = None) -> FlightRecord:
    """Every line of a flight record (unknown kinds are ignored, for newer writers).

    With ``path`` (a report reading it), each line of a known kind is checked too.

    Raises:
        UserInputError: only with ``path``: a line of a known kind lacks a field or has one of
            the wrong type (names the path, the line and the field).
    """
    record = FlightRecord()
    lists = {"position": record.positions, "obstacle": record.obstacles, "replan": record.replans,
             "blocked": record.blocked}  # fmt: skip
    for number, line in enumerate(text.splitlines(), start=1):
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
            if path is not None:
                _check(event, path, number)
            target.append(event)
    return record
