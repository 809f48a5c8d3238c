"""Typed access to decoded ``.plan`` JSON, with errors that name the item and the field.

Layer: adapters (formats). Standard library, ``errors`` only; no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import PlanFormatError

__all__ = ["Where", "json_number"]

JsonObject = dict[str, Any]


@dataclass(frozen=True, slots=True)
class Where:
    """A place in a ``.plan`` file: the file and a JSON path such as ``mission.items[3]``."""

    path: str | None
    item: str | None = None

    def at(self, item: str) -> Where:
        return Where(self.path, item)

    def error(self, message: str, field: str | None = None) -> PlanFormatError:
        return PlanFormatError(message, path=self.path, item=self.item, field=field)

    def obj(self, value: Any, field: str | None = None) -> JsonObject:
        if not isinstance(value, dict):
            raise self.error(f"expected a JSON object, got {_kind(value)}", field)
        return value

    def get_obj(self, parent: Mapping[str, Any], key: str) -> JsonObject:
        if key not in parent:
            raise self.error(f"missing key {key!r}", key)
        return self.obj(parent[key], key)

    def array(self, value: Any, field: str, length: int | tuple[int, ...] | None = None) -> list[Any]:
        if not isinstance(value, list):
            raise self.error(f"expected a JSON array, got {_kind(value)}", field)
        if length is not None:
            allowed = (length,) if isinstance(length, int) else length
            if len(value) not in allowed:
                want = " or ".join(str(n) for n in allowed)
                raise self.error(f"expected {want} values, got {len(value)}", field)
        return value

    def number(self, value: Any, field: str, *, nullable: bool = False) -> float | None:
        if value is None and nullable:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float):
            wanted = "a number or null" if nullable else "a number"
            raise self.error(f"expected {wanted}, got {_kind(value)}", field)
        result = float(value)
        if not math.isfinite(result):
            raise self.error(f"{value!r} is not a finite number", field)
        return result

    def real(self, value: Any, field: str) -> float:
        result = self.number(value, field)
        assert result is not None
        return result

    def integer(self, value: Any, field: str) -> int:
        number = self.real(value, field)
        if not number.is_integer():
            raise self.error(f"expected a whole number, got {value!r}", field)
        return int(number)

    def boolean(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(f"expected true or false, got {_kind(value)}", field)
        return value

    def version(self, parent: Mapping[str, Any], allowed: tuple[int, ...], what: str) -> int:
        if "version" not in parent:
            raise self.error(f"{what} has no 'version'; expected {_one_of(allowed)}", "version")
        value = parent["version"]
        if isinstance(value, bool) or not isinstance(value, int | float) or value not in allowed:
            raise self.error(
                f"{what} version {value!r} is not supported; expected {_one_of(allowed)}", "version"
            )
        return int(value)

    def lat_lon(self, value: Any, field: str) -> tuple[float, float]:
        pair = self.array(value, field, (2, 3))
        lat = self.real(pair[0], field)
        lon = self.real(pair[1], field)
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise self.error(f"({lat}, {lon}) is not a latitude/longitude in degrees", field)
        return lat, lon


def _one_of(allowed: tuple[int, ...]) -> str:
    return " or ".join(str(v) for v in allowed)


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return "an array"
    return "an object"


def json_number(value: float | None) -> float | int | None:
    """A model number as QGroundControl writes it: whole values as integers, None as null."""
    if value is None:
        return None
    if value.is_integer() and abs(value) < 2.0**53 and not (value == 0.0 and math.copysign(1.0, value) < 0):
        return int(value)
    return value


def ordered_object(known: Mapping[str, Any], extras: Mapping[str, Any]) -> JsonObject:
    """One JSON object from the keys we write and the kept unknown keys.

    Keys are sorted, as QGroundControl writes them, unless that would reorder the unknown keys
    relative to each other: then those come first, in their original order, so a read gives
    back the same ``Extras``. Where a key is in both, the kept value wins.
    """
    merged = {k: v for k, v in known.items() if k not in extras}
    if list(extras) == sorted(extras):
        merged.update(extras)
        return {k: merged[k] for k in sorted(merged)}
    return {**extras, **{k: merged[k] for k in sorted(merged)}}
