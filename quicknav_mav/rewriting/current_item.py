"""Which item of a rewritten mission a flying vehicle goes on to (its ``current`` flag).

Layer: use case (rewriting). Pure: imports the mission model and ``result``.

PX4 takes the uploaded item flagged ``current`` as the item to fly to next
(``mavlink_mission.cpp``, ``handle_mission_item_both``: ``_transfer_current_seq``), and keeps its
own index when none is flagged (``mission_base.cpp``, ``MissionBase::updateMavlinkMission``:
``current_seq < 0`` keeps the old one). Flagging seq 0, as every ground station does on the
ground, sends a vehicle in flight back to the first item; keeping the index points into a list
whose items moved. A downloaded mission carries the vehicle's current item (PX4 sends
``current = 1`` on it), and the rewrite keeps that flag on the same item. The vehicle is flying
the leg into that item, so it goes on to that leg's first avoidance point if the leg now has a
detour, else to the item itself. (ArduPilot ignores the flag on upload and keeps its index;
the MAVLink client sends the flag only to an armed PX4, ``MissionClient.upload``.)
"""

from __future__ import annotations

from ..mission.model import Mission
from .result import RewriteResult

__all__ = ["resume_at", "with_current"]


def resume_at(result: RewriteResult) -> Mission:
    """``result.mission`` with ``current`` on the one item a flying vehicle goes on to (none when
    the downloaded mission said nothing)."""
    mission = result.mission
    original = [Mission.seq_of(i) for i, item in enumerate(result.original.items) if item.current]
    flagged = [i for i, item in enumerate(mission.items) if item.current]
    if not original or not flagged:
        return with_current(mission, None)
    target = Mission.seq_of(flagged[0])
    into = [
        leg
        for leg in result.legs
        if leg.to_seq == original[0] and leg.from_seq < original[0] and leg.inserted
    ]
    if into:
        leg = max(into, key=lambda leg: leg.from_seq)  # the leg flown in order, not a jump's
        target = min(point.seq for point in leg.inserted)
    return with_current(mission, Mission.index_of(target))


def with_current(mission: Mission, index: int | None) -> Mission:
    """``mission`` with ``current`` on item ``index`` only (none with None): what the MAVLink
    client flags on upload to a flying PX4 (the in-flight re-planner flags its target so)."""
    items = tuple(
        item if bool(item.current) == (i == index) else item.with_changes(current=int(i == index))
        for i, item in enumerate(mission.items)
    )
    return mission if items == mission.items else mission.with_items(items)
