"""Content hashes of missions, to tell a new upload from the mission we already handled.

Layer: edge (daemon), but pure: standard library and the mission model only.

The hash covers what the vehicle flies: every item's command, frame, params, position,
autocontinue and mission type, in order. It leaves out the home item (ArduPilot moves it when the
GPS fix improves or the vehicle arms, which is not a new mission) and the ``current`` flag
(ArduPilot derives it from the running mission). Compare hashes of lists read from the same
autopilot: both then went through the same storage rounding.
"""

from __future__ import annotations

import hashlib

from ..mission.model import Mission

__all__ = ["mission_hash", "plan_hash"]


def mission_hash(mission: Mission) -> str:
    """A hex SHA-256 of the items' flown content (home and ``current`` excluded)."""
    digest = hashlib.sha256()
    digest.update(f"type={int(mission.mission_type)};n={len(mission.items)};".encode())
    for item in mission.items:
        digest.update(repr(item.wire_fields()).encode())
        digest.update(b";")
    return digest.hexdigest()


def plan_hash(mission: Mission, fence: Mission | None) -> str:
    """The hash of a mission together with the fence whose exclusion zones it avoids."""
    if fence is None:
        return mission_hash(mission)
    return hashlib.sha256(f"{mission_hash(mission)}+{mission_hash(fence)}".encode()).hexdigest()
