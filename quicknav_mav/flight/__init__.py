"""The path a vehicle flies, not the polyline: firmware corner behaviour and flight envelopes.

Layer: core (flight), between the use case (``rewriting``) and ``geo``: it imports ``geo``,
``errors`` and the standard library only, and does no I/O (no files, sockets, clock, logging
set-up or environment). ``docs/flight.md`` cites the firmware behind every formula.

* ``vehicles``: the vehicle types and the parameters each firmware's guidance reads, with
  their defaults and sources;
* ``profiles``: a vehicle's parameters (as read, over the defaults) and the numbers each
  guidance law takes from them;
* ``turns``, ``polygons``: the geometry of a corner and the convex pieces of an envelope;
* ``scurve``, ``px4_mc``, ``fixed_wing``: each firmware's corner, bounded;
* ``envelope``: a path's legs plus its corner pieces, and their distance to safe zones.
"""

from .envelope import CornerEnvelope, FlightEnvelope, PathPoint, flight_envelope, stops_at
from .profiles import (
    FixedWingProfile,
    FlightProfile,
    Px4McProfile,
    SCurveProfile,
    VehicleParams,
    alias_names,
    profile_of,
)
from .vehicles import (
    DEFAULTS,
    MODELLED,
    ParamDefault,
    Vehicle,
    is_px4,
    parse_vehicle,
    vehicle_from_heartbeat,
    vehicle_label,
)

__all__ = [
    "DEFAULTS",
    "MODELLED",
    "CornerEnvelope",
    "FixedWingProfile",
    "FlightEnvelope",
    "FlightProfile",
    "ParamDefault",
    "PathPoint",
    "Px4McProfile",
    "SCurveProfile",
    "Vehicle",
    "VehicleParams",
    "alias_names",
    "flight_envelope",
    "is_px4",
    "parse_vehicle",
    "profile_of",
    "stops_at",
    "vehicle_from_heartbeat",
    "vehicle_label",
]
