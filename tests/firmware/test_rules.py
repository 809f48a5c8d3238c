"""A test per row of the firmware table: the model, and the mock autopilot, answer each example.

Every ``firmware.rules.RULES`` example is run three ways: through the model (``stored``,
``refusal``), through the mock autopilot's engine for that vehicle (an upload of the item, then
a download, as events), and against ``docs/firmware.md`` (the row is tabled there).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.firmware import Firmware, Target, WireItem, refusal, stored
from quicknav_mav.firmware.rules import RULES, Rule
from quicknav_mav.firmware.vehicle import Vehicle
from quicknav_mav.testing.autopilot_ardupilot import ArduPilotEngine
from quicknav_mav.testing.autopilot_items import AckOut, Count, Item, ItemOut, Peer, Request, RequestList
from quicknav_mav.testing.autopilot_px4 import Px4Engine
from quicknav_mav.testing.autopilot_storage import Engine

DOCS = Path(__file__).resolve().parents[2] / "docs" / "firmware.md"
GCS = Peer(0, 255, 190)
CASES = [(rule, vehicle) for rule in RULES for vehicle in rule.vehicles]


def ids(case: tuple[Rule, Vehicle]) -> str:
    return f"{case[0].rule_id}-{case[1].value}"


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_the_model_answers_the_rows_example(case: tuple[Rule, Vehicle]) -> None:
    rule, vehicle = case
    target = Target(vehicle, rule.version)
    refused = refusal(rule.sent, target)
    if rule.rule_id == "ap-jump-target":  # a list rule: the engine's, not the item model's
        assert refused is None
        return
    if rule.refused is not None:
        assert refused is not None and (refused.result, refused.field) == rule.refused
    else:
        assert refused is None
        assert stored(rule.sent, target) == rule.stored


def engine_for(vehicle: Vehicle, version: tuple[int, int] | None) -> Engine:
    if vehicle.firmware is Firmware.ARDUPILOT:
        return ArduPilotEngine(vehicle=vehicle, version=version)
    return Px4Engine(vehicle=vehicle)


def upload_one(engine: Engine, item: WireItem) -> int:
    """Upload [home, item] (ArduPilot) or [item] (PX4); the final ACK's result."""
    items = [WireItem(frame=0, command=16, x=1, y=1, z=1.0), item] if isinstance(engine, ArduPilotEngine) else [item]
    out = engine.handle(Count(GCS, 0, len(items)), 0.0)
    for seq, wire in enumerate(items):
        out = engine.handle(Item(GCS, 0, seq, wire), 0.0)
    acks = [o for o in out if isinstance(o, AckOut)]
    assert acks, out
    return acks[-1].result


def download_last(engine: Engine) -> WireItem:
    count = engine.count(0)
    engine.handle(RequestList(GCS, 0), 0.0)
    out = engine.handle(Request(GCS, 0, count - 1), 0.0)
    items = [o for o in out if isinstance(o, ItemOut)]
    assert items, out
    return items[-1].item


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_the_mock_autopilot_answers_the_rows_example(case: tuple[Rule, Vehicle]) -> None:
    rule, vehicle = case
    engine = engine_for(vehicle, rule.version)
    result = upload_one(engine, rule.sent)
    if rule.refused is not None:
        assert result == rule.refused[0]
        return
    assert result == 0
    back = download_last(engine)
    expected = rule.stored
    assert expected is not None
    if vehicle.firmware is Firmware.PX4:
        back = WireItem(**{**{f: getattr(back, f) for f in back.__slots__}, "current": expected.current})
    assert back == expected


def test_every_row_is_in_the_documentation() -> None:
    text = DOCS.read_text()
    missing = [rule.rule_id for rule in RULES if f"`{rule.rule_id}`" not in text]
    assert not missing, f"rows missing from docs/firmware.md: {missing}"
    from tools.firmware_table import table

    assert table() in text, "docs/firmware.md's table is stale: python -m tools.firmware_table"


def test_rows_are_unique_and_cite_a_function() -> None:
    assert len({rule.rule_id for rule in RULES}) == len(RULES)
    assert all(rule.source.startswith(("libraries/", "src/")) and rule.function for rule in RULES)
