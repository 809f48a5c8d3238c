"""Pure edits: inserting items keeps seq contiguous and every reference on its item."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.mission.edit import SeqMap, insert_items
from quicknav_mav.mission.model import ComplexBlock, Extras, Mission, MissionItem
from quicknav_mav.mission.validate import seq_references as seq_reference_fields
from quicknav_mav.mission.validate import validate_mission
from tests.mission.strategies import missions
from tests.rewrite.rows import do, home_item, wp

NEW = MissionItem(command=16, frame=3, x=-35.0, y=149.0, z=10.0, param4=None)


def marked(item: MissionItem, marker: int) -> MissionItem:
    return item.with_changes(extras=Extras.from_dict({"marker": marker}))


def marker_of(item: MissionItem) -> int | None:
    value = item.extras.get("marker")
    return None if value is None else int(value)


@st.composite
def missions_with_references(draw: st.DrawFn) -> Mission:
    count = draw(st.integers(min_value=1, max_value=25))
    items: list[MissionItem] = []
    for index in range(count):
        kind = draw(st.sampled_from(["wp", "wp", "jump", "tag", "roi", "roi_next", "speed"]))
        if kind == "wp":
            item = wp(-35.36 + index * 1e-4, 149.16, 20.0, current=draw(st.sampled_from([0, 0, 1])))
        elif kind == "jump":
            item = do(177, draw(st.integers(1, count)), draw(st.sampled_from([-1, 0, 1, 3])))
        elif kind == "tag":
            item = do(601, draw(st.integers(1, 5)), 1)
        elif kind == "roi":
            item = do(201, 2, draw(st.integers(1, count)))  # MAV_ROI_WPINDEX: param2 is a seq
        elif kind == "roi_next":
            item = do(201, 1, 3)  # MAV_ROI_WPNEXT: param2 is not a seq
        else:
            item = do(178, 1, 5)
        items.append(marked(item, index + 1))
    return Mission(home=home_item(), items=tuple(items))


@st.composite
def insertions_for(draw: st.DrawFn, mission: Mission) -> dict[int, list[MissionItem]]:
    seqs = draw(st.lists(st.integers(1, len(mission) + 1), max_size=6, unique=True))
    return {
        seq: [NEW.with_changes(z=float(seq), current=draw(st.sampled_from([0, 1])))] * draw(st.integers(0, 3))
        for seq in seqs
    }


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_insertion_keeps_items_in_order_and_references_on_the_same_item(data):
    mission = data.draw(missions_with_references())
    insertions = data.draw(insertions_for(mission))
    edited = insert_items(mission, insertions)
    seq_map = SeqMap.for_insertions(insertions)

    assert len(edited) == len(mission) + sum(len(v) for v in insertions.values())
    assert edited.home == mission.home
    # Every original item survives, in order, at its mapped seq.
    for index in range(len(mission)):
        new_seq = seq_map(Mission.seq_of(index))
        assert marker_of(edited.item_at(new_seq)) == index + 1
    # Inserted items sit right in front of the item they were inserted before.
    for before, new_items in insertions.items():
        if not new_items:
            continue
        end = seq_map(before) if before <= len(mission) else len(edited) + 1
        block = [edited.item_at(seq) for seq in range(end - len(new_items), end)]
        assert [marker_of(item) for item in block] == [None] * len(new_items)
        assert all(item.current == 0 for item in block)
    # References point at the same logical item; tags and non-seq params are untouched.
    for index, old in enumerate(mission.items):
        new = edited.item_at(seq_map(Mission.seq_of(index)))
        fields = seq_reference_fields(old)
        for name in fields:
            target = int(getattr(old, name))
            assert marker_of(edited.item_at(int(getattr(new, name)))) == marker_of(mission.item_at(target))
        untouched = {"param1", "param2", "param3", "param4"} - set(fields)
        assert all(getattr(new, name) == getattr(old, name) for name in untouched)
    # The current flag is where it was.
    assert sum(item.current for item in edited) == sum(item.current for item in mission)


def test_jump_targets_follow_their_item_not_the_inserted_points():
    mission = Mission(
        home=home_item(),
        items=(
            wp(-35.362, 149.165),
            wp(-35.361, 149.165),
            do(177, 2, 1),
            do(201, 2, 2),
            do(600, 2),
            do(601, 2, 1),
        ),
    )
    edited = insert_items(mission, {2: [NEW, NEW], 7: [NEW]})
    assert [item.command for item in edited] == [16, 16, 16, 16, 177, 201, 600, 601, 16]
    assert edited.item_at(5).param1 == 4.0  # DO_JUMP now targets the old seq 2 at seq 4
    assert edited.item_at(6).param2 == 4.0  # DO_SET_ROI WPINDEX follows it too
    assert edited.item_at(7).param1 == 2.0 and edited.item_at(8).param1 == 2.0  # tags are left alone


def test_broken_references_are_left_for_validation_to_report():
    mission = Mission(home=home_item(), items=(wp(-35.362, 149.165), do(177, 9, 1), do(177, 0, 1)))
    edited = insert_items(mission, {1: [NEW]})
    assert edited.item_at(3).param1 == 9.0 and edited.item_at(4).param1 == 0.0


def test_items_of_a_complex_block_are_never_split():
    block = ComplexBlock("survey", "{}")
    items = (
        wp(-35.362, 149.165),
        wp(-35.361, 149.165).with_changes(block=0),
        wp(-35.360, 149.165).with_changes(block=0),
        wp(-35.359, 149.165),
    )
    mission = Mission(home=home_item(), items=items, blocks=(block,))
    with pytest.raises(ValueError, match="inside complex item 0"):
        insert_items(mission, {3: [NEW]})
    # In front of the block and right after it is fine.
    edited = insert_items(mission, {2: [NEW], 4: [NEW]})
    assert [item.block for item in edited] == [None, None, 0, 0, None, None]


@pytest.mark.parametrize("before", [0, 4, -1])
def test_insertion_outside_the_mission_is_refused(before):
    mission = Mission(home=home_item(), items=(wp(-35.362, 149.165), wp(-35.361, 149.165)))
    with pytest.raises(ValueError, match="seqs 1..2"):
        insert_items(mission, {before: [NEW]})


def test_appending_and_an_empty_edit():
    mission = Mission(home=home_item(), items=(wp(-35.362, 149.165),))
    assert insert_items(mission, {}) == mission
    assert insert_items(mission, {2: []}) == mission
    assert insert_items(mission, {2: [NEW]}).items == (mission.items[0], NEW)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_edits_of_any_valid_mission_stay_valid(data):
    """Over the shared mission strategy (any command, frame and number): an edited mission
    still passes validation, keeps seq contiguous and every reference on its item."""
    mission = data.draw(missions(min_items=1))
    insertions = data.draw(insertions_for(mission))
    edited = insert_items(mission, insertions)
    validate_mission(edited)
    seq_map = SeqMap.for_insertions(insertions)
    for index, old in enumerate(mission.items):
        new = edited.item_at(seq_map(Mission.seq_of(index)))
        for name in seq_reference_fields(old):
            value = getattr(old, name)
            assert edited.item_at(int(getattr(new, name))) == _renumbered(
                mission.item_at(int(value)), edited, seq_map, mission
            )


def _renumbered(item: MissionItem, edited: Mission, seq_map: SeqMap, mission: Mission) -> MissionItem:
    """``item`` as it appears in ``edited`` (its own references renumbered)."""
    index = mission.items.index(item)
    return edited.item_at(seq_map(Mission.seq_of(index)))
