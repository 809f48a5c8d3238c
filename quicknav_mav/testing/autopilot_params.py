"""The mock autopilot's parameters: each firmware's defaults, overridable, served as the firmware does.

Layer: testing (stands in for the vehicle; imports the flight model's defaults and ``mavlink``
messages). The mock's dispatcher hands every PARAM_REQUEST_READ / PARAM_REQUEST_LIST to
``ParamServer.answer`` and sends what it returns.

Rules, each from the firmware:

* a read by name answers one PARAM_VALUE; a name the vehicle does not have gets no answer
  (ArduPilot ``GCS_MAVLINK::param_io_timer`` returns when ``AP_Param::find`` fails; PX4
  ``MavlinkParametersManager::handle_message`` calls ``send_param(PARAM_INVALID)``, which sends
  nothing);
* a read by index answers that parameter, or nothing past the end;
* a list request answers every parameter in order; PX4 first sends its ``_HASH_CHECK``
  (``send_one``: a UINT32 hash, index -1);
* values: ArduPilot sends every value as a float with the parameter's type
  (``GCS_MAVLINK::mav_param_type``); PX4 sends integer parameters byte for byte in the float
  field (``send_param``: ``param_get`` copies the int32's bits), type INT32;
* ``param_count`` is the number of parameters; ``param_index`` their position.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field

from ..flight.vehicles import DEFAULTS, Vehicle, is_px4
from ..mavlink.messages import Message, OtherMessage

__all__ = ["PARAM_MESSAGES", "ParamServer", "parse_param_overrides"]

PARAM_MESSAGES = frozenset({"PARAM_REQUEST_READ", "PARAM_REQUEST_LIST"})

_REAL32 = 9
_INT32 = 6
_UINT32 = 5

# A few parameters every build has beside the flight model's, so that a list looks like one
# and an integer parameter exercises the PX4 byte-for-byte encoding.
_EXTRA: dict[Vehicle, dict[str, tuple[float, int]]] = {
    Vehicle.COPTER: {"FRAME_CLASS": (1, 2), "SYSID_THISMAV": (1, 4), "RTL_ALT": (1500, 6)},
    Vehicle.PLANE: {"SYSID_THISMAV": (1, 4), "RTL_AUTOLAND": (0, 2)},
    Vehicle.ROVER: {"SYSID_THISMAV": (1, 4), "MODE1": (0, 2)},
    Vehicle.PX4_MC: {"SYS_AUTOSTART": (4001, _INT32), "MAV_SYS_ID": (1, _INT32)},
    Vehicle.PX4_FW: {"SYS_AUTOSTART": (2100, _INT32), "MAV_SYS_ID": (1, _INT32)},
}


def parse_param_overrides(specs: list[str] | tuple[str, ...]) -> dict[str, float]:
    """``["NAME=VALUE", ...]`` (the mock's ``--param``) as a dict.

    Raises:
        ValueError: a spec is not NAME=VALUE with a finite number; the message names it.
    """
    out: dict[str, float] = {}
    for spec in specs:
        name, sep, text = spec.partition("=")
        name = name.strip().upper()
        if not sep or not name or len(name) > 16:
            raise ValueError(f"--param {spec!r}: expected NAME=VALUE (a name of at most 16 characters)")
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"--param {spec!r}: {text!r} is not a number") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"--param {spec!r}: the value must be a finite number")
        out[name] = value
    return out


@dataclass
class ParamServer:
    """One vehicle's parameter table.

    Args:
        vehicle: whose defaults to serve (``flight.vehicles.DEFAULTS``); None: none.
        overrides: NAME -> value (``--param NAME=VALUE``); a new name is added as a float.
    """

    vehicle: Vehicle | None
    overrides: Mapping[str, float] = field(default_factory=dict)
    requests: int = field(default=0, init=False)
    """PARAM_REQUEST_* messages received (tests: was the vehicle asked at all)."""

    def __post_init__(self) -> None:
        # An autopilot the flight model does not know (MAVSDK's server) serves only the overrides.
        rows = DEFAULTS[self.vehicle] if self.vehicle is not None else ()
        table: dict[str, tuple[float, int]] = {row.name: (row.value, _REAL32) for row in rows}
        if self.vehicle is not None:
            table.update(_EXTRA.get(self.vehicle, {}))
        for name, value in self.overrides.items():
            kind = table.get(name, (0.0, _REAL32))[1]
            table[name] = (value, kind)
        self._names = sorted(table)
        self._table = table

    @property
    def px4(self) -> bool:
        return self.vehicle is not None and is_px4(self.vehicle)

    def value(self, name: str) -> float | None:
        entry = self._table.get(name)
        return None if entry is None else entry[0]

    def _value_message(self, name: str) -> Message:
        value, kind = self._table[name]
        wire = float(value)
        if self.px4 and kind != _REAL32:
            # PX4: the integer's bytes, read back as a float (MAV_PARAM_TYPE_INT32)
            wire = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        return OtherMessage(
            name="PARAM_VALUE",
            fields=(
                ("param_id", name.encode("ascii")),
                ("param_value", wire),
                ("param_type", kind),
                ("param_count", len(self._names)),
                ("param_index", self._names.index(name)),
            ),
        )

    def answer(self, message: OtherMessage) -> list[Message]:
        """The PARAM_VALUEs the firmware sends for a request (possibly none)."""
        self.requests += 1
        if message.name == "PARAM_REQUEST_LIST":
            out: list[Message] = []
            if self.px4:
                digest = zlib.crc32(repr(sorted(self._table.items())).encode()) & 0xFFFFFFFF
                out.append(
                    OtherMessage(
                        name="PARAM_VALUE",
                        fields=(
                            ("param_id", b"_HASH_CHECK"),
                            ("param_value", struct.unpack("<f", struct.pack("<I", digest))[0]),
                            ("param_type", _UINT32),
                            ("param_count", len(self._names)),
                            ("param_index", -1),
                        ),
                    )
                )
            out.extend(self._value_message(name) for name in self._names)
            return out
        if message.name != "PARAM_REQUEST_READ":
            return []
        index = message.get("param_index", -1)
        if isinstance(index, int) and index >= 0:
            return [self._value_message(self._names[index])] if index < len(self._names) else []
        raw = message.get("param_id", b"")
        name = (
            (raw.decode("ascii", "replace") if isinstance(raw, bytes) else str(raw)).split("\0", 1)[0].strip()
        )
        return [self._value_message(name)] if name in self._table else []
