"""A ``.plan`` written after a rewrite has doJumpIds unique across the whole plan, the expanded
items of a survey included: QGroundControl writes every item's doJumpId as its sequence number
(``MissionItem::save``), and a detour inserted before a survey shifts the survey's numbers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.cli import main
from quicknav_mav.formats.plan import dump_plan, parse_plan
from quicknav_mav.mission.model import FlightPlan, Mission, MissionItem
from tests.mission.strategies import flight_plans

ROOT = Path(__file__).resolve().parents[2]
SURVEY = (
    ROOT / "tests" / "data" / "corpus" / "plan" / "mavsdk__test_plans-qgroundcontrol_sample_with_survey.plan"
)


def _all_jump_ids(plan: dict[str, Any]) -> list[int]:
    ids = []
    for item in plan["mission"]["items"]:
        if item["type"] == "SimpleItem":
            ids.append(item["doJumpId"])
        else:
            ids.extend(inner["doJumpId"] for inner in item["TransectStyleComplexItem"]["Items"])
    return ids


def test_a_detour_before_a_survey_gives_no_duplicate_doJumpId(tmp_path: Path) -> None:
    source = json.loads(SURVEY.read_text())
    home = source["mission"]["plannedHomePosition"]
    first = source["mission"]["items"][1]["TransectStyleComplexItem"]["Items"][0]["params"]
    # An obstacle halfway along the leg from home to the survey's first waypoint.
    obstacles = tmp_path / "o.yaml"
    obstacles.write_text(
        "safe_margin_m: 5.0\nobstacles:\n"
        f"  - id: mid\n    lat: {(home[0] + first[4]) / 2}\n    lon: {(home[1] + first[5]) / 2}\n"
    )
    out = tmp_path / "out.plan"
    report = tmp_path / "r.json"
    args = ["convert", str(SURVEY), "--obstacles", str(obstacles), "-o", str(out), "--report", str(report)]
    assert main(args) == 0
    inserted = sum(len(leg["inserted"]) for leg in json.loads(report.read_text())["missions"][0]["legs"])
    assert inserted > 0  # the detour lies before the survey, so the survey's numbers shift
    ids = _all_jump_ids(json.loads(out.read_text()))
    assert len(ids) == len(set(ids))
    assert ids == list(range(1, len(ids) + 1))  # each item's seq, as QGroundControl writes it
    # And it reads back as the same mission, its survey intact.
    again = parse_plan(out.read_text())
    assert [b.kind for b in again.mission.blocks] == ["survey"]


@settings(max_examples=60, deadline=None)
@given(flight_plans(), st.integers(0, 3), st.data())
def test_inserted_items_never_duplicate_a_doJumpId(plan: FlightPlan, count: int, data: st.DataObject) -> None:
    items = list(plan.mission.items)
    # Insert at a block boundary (blocks stay contiguous), as the rewriter does.
    spots = [
        i
        for i in range(len(items) + 1)
        if i in (0, len(items)) or items[i - 1].block != items[i].block or items[i].block is None
    ]
    at = data.draw(st.sampled_from(spots))
    new = [MissionItem(command=16, frame=3, x=1.0, y=2.0, z=10.0) for _ in range(count)]
    shifted = [
        item.with_changes(param1=item.param1 + count)
        if item.command == 177 and item.param1 is not None and item.param1 > at
        else item
        for item in items
    ]
    edited = Mission(
        items=tuple(shifted[:at] + new + shifted[at:]), home=plan.mission.home, blocks=plan.mission.blocks
    )
    out = json.loads(
        dump_plan(FlightPlan(mission=edited, fence=plan.fence, rally=plan.rally, settings=plan.settings))
    )
    ids = _all_jump_ids(out)
    assert len(ids) == len(set(ids))
