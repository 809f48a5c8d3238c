"""Every corpus file: valid ones read, rewritten and read back exactly; malformed ones rejected."""

from __future__ import annotations

import filecmp
import hashlib
import json
from pathlib import Path

import pytest

from quicknav_mav import errors
from quicknav_mav.formats import read_fence, read_flight_plan
from quicknav_mav.formats.fence import parse_fence_text
from quicknav_mav.formats.plan import dump_plan, parse_plan
from quicknav_mav.formats.waypoints import dump_waypoints, parse_waypoints
from quicknav_mav.mission.model import MissionType
from tests.formats.corpus import COPY, CORPUS, MALFORMED, SHARED, corpus_files, valid_files

WPL_FILES = [n for n in valid_files("waypoints")]
PLAN_FILES = valid_files("plan") + [n for n in valid_files("fence") if n.endswith(".plan")]
FENCE_FILES = [n for n in valid_files("fence") if not n.endswith(".plan")]


def _rows(text: str) -> list[list[str]]:
    """An independent, naive WPL row reader: the raw field texts of every item row."""
    lines = [line.strip() for line in text.splitlines()]
    return [line.split() for line in lines[1:] if line and not line.startswith("#")]


def test_corpus_is_complete() -> None:
    assert len(corpus_files("waypoints", "plan", "fence")) == 61
    assert all((CORPUS / name).is_file() for name in MALFORMED)


def test_corpus_copy_is_the_upstream_data_unedited() -> None:
    # The copy against its recorded checksums always; against the shared corpus too when it is
    # next to the checkout, so that a drift either way fails.
    sums = dict(
        reversed(line.split(None, 1)) for line in (COPY / "SHA256SUMS").read_text().splitlines() if line
    )
    on_disk = sorted(
        str(p.relative_to(COPY)) for p in COPY.rglob("*") if p.is_file() and p.name != "SHA256SUMS"
    )
    assert sorted(sums) == on_disk
    for name, digest in sums.items():
        assert hashlib.sha256((COPY / name).read_bytes()).hexdigest() == digest, name
    if SHARED.is_dir():
        for name in sums:
            assert filecmp.cmp(SHARED / name, COPY / name, shallow=False), name


@pytest.mark.parametrize("name", WPL_FILES)
def test_waypoints_files_round_trip_exactly(name: str) -> None:
    text = (CORPUS / name).read_text()
    mission = parse_waypoints(text, path=name)
    assert parse_waypoints(dump_waypoints(mission)) == mission
    # Every number exactly as written (degE7 and beyond), checked against a naive reader.
    rows = _rows(text)
    listed = ([mission.home] if mission.home is not None else []) + list(mission.items)
    assert len(listed) == len(rows)
    for item, row in zip(listed, rows, strict=True):
        if item.command == 177 and mission.home is None:
            continue  # jump targets shift in files without a home row
        written = [float(v) for v in row[4:11]]
        ours = [item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z]
        assert ours == written
        assert round(item.x * 1e7) == round(float(row[8]) * 1e7)
        assert (item.command, item.frame, item.current, item.autocontinue) == (
            int(row[3]),
            int(row[2]),
            int(row[1]),
            int(row[11]),
        )


@pytest.mark.parametrize("name", WPL_FILES)
def test_waypoints_files_read_through_read_flight_plan(name: str) -> None:
    plan = read_flight_plan(CORPUS / name)
    assert plan.mission == parse_waypoints((CORPUS / name).read_text())


def test_mission_without_home_row_shifts_its_references() -> None:
    name = "waypoints/mavsdk__test_plans-mission_planner_sample.txt"
    mission = parse_waypoints((CORPUS / name).read_text())
    assert mission.home is None
    assert [i.command for i in mission.items] == [22, 16, 16, 20]
    assert mission.items[0].x == 47.3978101


@pytest.mark.parametrize("name", PLAN_FILES)
def test_plan_files_round_trip_exactly(name: str) -> None:
    text = (CORPUS / name).read_text()
    plan = parse_plan(text, path=name)
    assert parse_plan(dump_plan(plan)) == plan


# Files whose JSON changes on output, and why; every other plan is re-emitted value for value.
EXPECTED_JSON_CHANGES = {
    "plan/qgc__src-MissionManager-UnitTest-SectionTest.plan",  # legacy layout, v1 fence and rally
    "plan/mavsdk__test_plans-qgroundcontrol_sample_without_mission.plan",  # no mission key, v1 fence
    "plan/mavsdk__test_plans-qgroundcontrol_sample_with_digicam_control.plan",  # doJumpId 7 -> 1
    "fence/qgc__custom-res-geofences-ce_geofence_home_base.plan",  # rally v1 -> v2
}


@pytest.mark.parametrize("name", [n for n in PLAN_FILES if n not in EXPECTED_JSON_CHANGES])
def test_plan_files_are_re_emitted_value_for_value(name: str) -> None:
    # Unknown keys (UUID, MISSION_ITEM_ID, groupTag, globalPlanAltitudeMode, CameraCalc...) and the
    # survey ComplexItem come back unchanged.
    text = (CORPUS / name).read_text()
    assert json.loads(dump_plan(parse_plan(text))) == json.loads(text)


def test_legacy_plan_layout_is_converted_without_losing_values() -> None:
    name = "plan/qgc__src-MissionManager-UnitTest-SectionTest.plan"
    original = json.loads((CORPUS / name).read_text())
    out = json.loads(dump_plan(parse_plan((CORPUS / name).read_text())))
    for old, new in zip(original["mission"]["items"], out["mission"]["items"], strict=True):
        assert new["params"] == old["params"] + old["coordinate"]
        assert new["doJumpId"] == old["doJumpId"]
    assert out["geoFence"]["version"] == 2 and out["rallyPoints"]["version"] == 2


def test_unknown_plan_keys_are_kept() -> None:
    name = "fence/px4__test-mavsdk_tests-multicopter_mission_geofence_avoid.plan"
    out = json.loads(dump_plan(parse_plan((CORPUS / name).read_text())))
    assert out["UUID"] == "024f36c3946f05cba1ef5046e644fc91b6ffd007"
    assert [item.get("MISSION_ITEM_ID") for item in out["mission"]["items"]][:2] == ["1", "2"]
    assert out["mission"]["globalPlanAltitudeMode"] == 1


def test_survey_block_is_kept_verbatim() -> None:
    name = "plan/mavsdk__test_plans-qgroundcontrol_sample_with_survey.plan"
    text = (CORPUS / name).read_text()
    plan = parse_plan(text)
    assert [b.kind for b in plan.mission.blocks] == ["survey"]
    assert [i.block for i in plan.mission.items] == [None] + [0] * 12
    assert json.loads(plan.mission.blocks[0].json_text) == json.loads(text)["mission"]["items"][1]


@pytest.mark.parametrize("name", FENCE_FILES)
def test_fence_files_read_and_round_trip(name: str) -> None:
    fence = read_fence(CORPUS / name)
    assert fence.mission_type in (MissionType.FENCE, MissionType.RALLY)
    assert fence.items
    back = parse_fence_text(dump_waypoints(fence))
    assert [i.wire_fields() for i in back.items] == [i.wire_fields() for i in fence.items]
    assert back.home == fence.home
    assert read_flight_plan(CORPUS / name).mission.items == ()


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_files_are_rejected_with_location(name: str) -> None:
    kind, line, item, field = MALFORMED[name]
    with pytest.raises(errors.UserInputError) as caught:
        read_flight_plan(CORPUS / name)
    error = caught.value
    assert type(error).__name__ == kind
    assert error.path is not None and Path(error.path).name == Path(name).name
    assert (error.line, error.item, error.field) == (line, item, field)
    message = str(error)
    assert Path(name).name in message
    assert "\n" not in message
    if field is not None:
        assert field in message


def test_json_comment_error_names_line_and_column() -> None:
    name = "plan/px4__test-mavsdk_tests-fw_mission.plan"
    with pytest.raises(errors.PlanFormatError, match=r"line 82: invalid JSON at column \d+: .*comments"):
        read_flight_plan(CORPUS / name)


def test_structure_scan_passes_through_when_allowed() -> None:
    name = "plan/mavsdk__test_plans-qgroundcontrol_sample_with_structured_scan.plan"
    text = (CORPUS / name).read_text()
    plan = parse_plan(text, allow_unsupported=True)
    assert [b.kind for b in plan.mission.blocks] == ["StructureScan"]
    assert json.loads(dump_plan(plan)) == json.loads(text)
