"""The mission model (core layer): immutable items and missions, edits and validation.

Imports only the standard library and ``quicknav_mav.errors``; never ``geo``, pymavlink or I/O.
"""

from .model import (
    HOME_SEQ,
    NO_EXTRAS,
    AltFrame,
    Command,
    ComplexBlock,
    Extras,
    FlightPlan,
    Frame,
    Mission,
    MissionItem,
    MissionType,
    PlanSettings,
    Position,
    alt_frame_of,
    command_name,
    has_location,
    is_destination,
    is_global_frame,
)

__all__ = [
    "HOME_SEQ",
    "NO_EXTRAS",
    "AltFrame",
    "Command",
    "ComplexBlock",
    "Extras",
    "FlightPlan",
    "Frame",
    "Mission",
    "MissionItem",
    "MissionType",
    "PlanSettings",
    "Position",
    "alt_frame_of",
    "command_name",
    "has_location",
    "is_destination",
    "is_global_frame",
]
