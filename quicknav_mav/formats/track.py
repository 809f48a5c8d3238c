"""Flown tracks as CSV: one row per sample (time, position, the item flown to, mode).

Layer: adapters (formats). Pure text: ``dump_track_csv`` / ``parse_track_csv``; the mock
autopilot records tracks (``--track FILE.csv``); tests and plots read them back. Columns, in order::

    t_s,lat_deg,lon_deg,alt_m,seq,mode,armed

``t_s`` is seconds (the recorder's clock; a sped-up mock's simulated seconds are not in the
file), ``alt_m`` metres above home, ``seq`` the wire seq of the item flown to, ``armed`` 0 or 1.
Coordinates are written with 9 decimals (0.1 mm), so nothing a plot or a zone test needs is lost.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable
from dataclasses import dataclass

from ..errors import UserInputError

__all__ = ["TRACK_COLUMNS", "TrackPoint", "dump_track_csv", "parse_track_csv"]

TRACK_COLUMNS = ("t_s", "lat_deg", "lon_deg", "alt_m", "seq", "mode", "armed")


@dataclass(frozen=True, slots=True)
class TrackPoint:
    """One sample of a flown track."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    seq: int
    mode: str
    armed: bool


def dump_track_csv(points: Iterable[TrackPoint]) -> str:
    """The track as CSV text with a header row."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(TRACK_COLUMNS)
    for p in points:
        writer.writerow(
            (
                f"{p.t_s:.3f}",
                f"{p.lat_deg:.9f}",
                f"{p.lon_deg:.9f}",
                f"{p.alt_m:.3f}",
                p.seq,
                p.mode,
                int(p.armed),
            )
        )
    return out.getvalue()


def parse_track_csv(text: str, *, path: str = "<track>") -> tuple[TrackPoint, ...]:
    """Read a track written by ``dump_track_csv``.

    Raises:
        UserInputError: a missing column, or a row whose field is not a number (names the line
            and the field).
    """
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None or tuple(h.strip() for h in header) != TRACK_COLUMNS:
        raise UserInputError(
            f"expected the header {','.join(TRACK_COLUMNS)}", path=path, line=1, field="header"
        )
    points: list[TrackPoint] = []
    for line, row in enumerate(reader, start=2):
        if not row:
            continue
        if len(row) != len(TRACK_COLUMNS):
            raise UserInputError(
                f"expected {len(TRACK_COLUMNS)} fields, got {len(row)}", path=path, line=line
            )
        values: list[float] = []
        for name, text_value in zip(TRACK_COLUMNS[:5], row[:5], strict=True):
            try:
                value = float(text_value)
            except ValueError:
                raise UserInputError(
                    f"{text_value!r} is not a number", path=path, line=line, field=name
                ) from None
            if not math.isfinite(value):
                raise UserInputError(
                    f"{text_value!r} is not a finite number", path=path, line=line, field=name
                )
            values.append(value)
        points.append(
            TrackPoint(
                values[0], values[1], values[2], values[3], int(values[4]), row[5], row[6].strip() == "1"
            )
        )
    return tuple(points)
