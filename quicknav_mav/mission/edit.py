"""Pure edits on missions: insert items and renumber every reference into the sequence.

Layer: core (mission). Standard library and the mission model only; never ``geo`` or I/O.
Every function returns a new ``Mission``; nothing is mutated.

What "every reference" means is decided in one place, ``mission.validate.seq_references``:
DO_JUMP's target (param1), DO_SET_ROI's waypoint index (param2, in MAV_ROI_WPINDEX mode) and
DO_SET_MISSION_CURRENT's seq (param1). Tag-based jumps (JUMP_TAG 600, DO_JUMP_TAG 601) hold a
tag, not a seq, and are left alone: that is what they are for.

A reference keeps pointing at the *same item* after an insertion: a DO_JUMP that targeted seq 5
targets the old item 5 at its new seq, never an item inserted in front of it.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .model import HOME_SEQ, Mission, MissionItem
from .validate import seq_references

__all__ = ["SeqMap", "insert_items", "remove_items", "renumber_references"]


@dataclass(frozen=True, slots=True)
class SeqMap:
    """Old seq -> new seq after inserting items before some seqs.

    Args:
        before_seqs: sorted seqs that have items inserted in front of them (may repeat nothing).
        counts: how many items go in front of each of ``before_seqs``.
    """

    before_seqs: tuple[int, ...]
    counts: tuple[int, ...]

    @classmethod
    def for_insertions(cls, insertions: Mapping[int, Sequence[MissionItem]]) -> SeqMap:
        keys = tuple(sorted(seq for seq, items in insertions.items() if items))
        return cls(keys, tuple(len(insertions[seq]) for seq in keys))

    def __call__(self, seq: int) -> int:
        """The new seq of the item that had ``seq``. Home (0) never moves."""
        if seq == HOME_SEQ:
            return seq
        shift = sum(self.counts[: bisect_right(self.before_seqs, seq)])
        return seq + shift


def renumber_references(item: MissionItem, seq_map: SeqMap, item_count: int) -> MissionItem:
    """``item`` with every seq it holds mapped through ``seq_map``.

    References outside ``1..item_count`` (broken ones, which validation reports) are left as
    they are, so an edit never turns a broken mission into a differently broken one.
    """
    changes: dict[str, float] = {}
    for name in seq_references(item):
        value = getattr(item, name)
        if value is None or value != int(value) or not 1 <= int(value) <= item_count:
            continue
        new = seq_map(int(value))
        if new != int(value):
            changes[name] = float(new)
    return item.with_changes(**changes) if changes else item


def insert_items(mission: Mission, insertions: Mapping[int, Sequence[MissionItem]]) -> Mission:
    """Insert new items in front of existing ones, renumbering every seq reference.

    Args:
        mission: the mission to edit.
        insertions: ``before_seq -> items``: the items go, in order, just in front of the item
            that has ``before_seq`` now (``len(mission) + 1`` appends at the end).

    Returns:
        The new mission. Inserted items are not in any complex block and never carry the
        ``current`` flag (it is cleared), so the mission keeps the current item it had. Seqs
        the inserted items themselves hold are taken as already in the new numbering.

    Raises:
        ValueError: a ``before_seq`` is outside ``1..len(mission) + 1``, or falls inside a
            complex block (whose items are never edited).
    """
    count = len(mission.items)
    for before_seq in insertions:
        if not 1 <= before_seq <= count + 1:
            raise ValueError(f"cannot insert before seq {before_seq}: the mission has seqs 1..{count}")
        index = before_seq - 1
        if 0 < index < count:
            left, right = mission.items[index - 1].block, mission.items[index].block
            if left is not None and left == right:
                raise ValueError(
                    f"cannot insert before seq {before_seq}: it is inside complex item {left}, "
                    "whose items are never edited"
                )
    seq_map = SeqMap.for_insertions(insertions)
    items: list[MissionItem] = []
    for index, item in enumerate(mission.items):
        items.extend(_fresh(new) for new in insertions.get(index + 1, ()))
        items.append(renumber_references(item, seq_map, count))
    items.extend(_fresh(new) for new in insertions.get(count + 1, ()))
    return mission.with_items(tuple(items))


def _fresh(item: MissionItem) -> MissionItem:
    changes: dict[str, object] = {}
    if item.current:
        changes["current"] = 0
    if item.block is not None:
        changes["block"] = None
    return item.with_changes(**changes) if changes else item


def remove_items(mission: Mission, seqs: frozenset[int] | set[int]) -> Mission:
    """Remove the items at ``seqs``, renumbering every seq reference (the inverse of
    ``insert_items`` for the items it inserted).

    Raises:
        ValueError: a seq outside ``1..len(mission)``, an item inside a complex block, or a
            reference (a DO_JUMP target...) that points at a removed item.
    """
    count = len(mission.items)
    for seq in seqs:
        if not 1 <= seq <= count:
            raise ValueError(f"cannot remove seq {seq}: the mission has seqs 1..{count}")
        if mission.item_at(seq).block is not None:
            raise ValueError(f"cannot remove seq {seq}: it belongs to a complex item, whose items are never edited")
    new_of: dict[int, int] = {HOME_SEQ: HOME_SEQ}
    kept = 0
    for seq in range(1, count + 1):
        if seq not in seqs:
            kept += 1
            new_of[seq] = kept
    items: list[MissionItem] = []
    for index, item in enumerate(mission.items):
        if index + 1 in seqs:
            continue
        changes: dict[str, float] = {}
        for name in seq_references(item):
            value = getattr(item, name)
            if value is None or value != int(value) or not 1 <= int(value) <= count:
                continue
            target = new_of.get(int(value))
            if target is None:
                raise ValueError(f"item {index + 1} refers to seq {int(value)}, which is being removed")
            if target != int(value):
                changes[name] = float(target)
        items.append(item.with_changes(**changes) if changes else item)
    return mission.with_items(tuple(items))
