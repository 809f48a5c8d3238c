"""Number text for the text formats: strict reading, shortest exact writing.

Layer: adapters (formats). Standard library only; no I/O.

Writing uses Python's ``repr`` for floats, the shortest text that reads back to the same
double, so degE7 values (``-35.3632621``) and 8-decimal inputs survive exactly. pymavlink's
``%f`` keeps 6 decimals and loses up to 5e-7 degrees (about 5 cm). Whole numbers are written
without a fraction (``16``, ``0``, ``-0``) the way most WPL writers do.
"""

from __future__ import annotations

import math
import re

__all__ = ["format_number", "parse_float", "parse_int"]

_FLOAT = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INT = re.compile(r"[+-]?\d+")
# Beyond 2**53 not every whole number is a double; repr keeps those exact instead.
_WHOLE_LIMIT = 2.0**53


def parse_float(text: str) -> float | None:
    """A decimal number, or None for ``nan`` (any case). Raises ValueError otherwise.

    Python's ``float()`` alone is too lenient for a file format: it accepts ``1_000``,
    ``infinity`` and surrounding blanks.
    """
    if text.lower() in ("nan", "+nan", "-nan"):
        return None
    if not _FLOAT.fullmatch(text):
        raise ValueError(text)
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def parse_int(text: str) -> int:
    """A whole number; ``3.0`` and ``3.000000`` are accepted. Raises ValueError otherwise."""
    if _INT.fullmatch(text):
        return int(text)
    value = parse_float(text)
    if value is None or not value.is_integer():
        raise ValueError(text)
    return int(value)


def format_number(value: float | None) -> str:
    """The shortest text that reads back to exactly ``value``; ``nan`` for None."""
    if value is None:
        return "nan"
    value = float(value)
    if value == 0.0:
        return "-0" if math.copysign(1.0, value) < 0 else "0"
    if value.is_integer() and abs(value) < _WHOLE_LIMIT:
        return str(int(value))
    return repr(value)
