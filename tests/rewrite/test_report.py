"""The report: stable JSON fields, totals and flight time, readable text; and a few more rules."""

from __future__ import annotations

import json

import pytest

from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.mission.model import MissionItem
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.report import REPORT_VERSION, dump_report_json, format_report, report_dict
from quicknav_mav.rewrite import LegStatus, rewrite_mission
from tests.cli.test_convert_cli import MISSIONS
from tests.rewrite.checks import check_rewrite
from tests.rewrite.test_rewrite import TAKEOFF, at, do, mast, mission, obstacles

LEG_FIELDS = {
    "kind", "label", "from_seq", "to_seq", "via_seq", "new_from_seq", "new_to_seq", "new_via_seq", "status",
    "detected", "inserted", "straight_length_m", "length_m", "added_m", "speed_m_s",
    "straight_time_s", "time_s", "altitude_m", "fallback",
}  # fmt: skip
MISSION_FIELDS = {
    "input", "output", "planner", "altitude", "clearance_m", "autopilot", "rounding_margin_m", "speed", "frame",
    "obstacles", "attributions", "text_seq_offset", "legs", "unchecked", "totals", "fence", "warnings", "assumptions",
}  # fmt: skip
WARNING_FIELDS = {"code", "message", "seq", "obstacle_ids", "fence_zone_ids", "point"}


@pytest.fixture(scope="module")
def example():  # type: ignore[no-untyped-def]
    plan = read_flight_plan(MISSIONS / "example.plan")
    return rewrite_mission(plan, read_obstacles(MISSIONS / "example-obstacles.yaml"), clearance_m=2.0)


def test_json_fields_are_the_documented_ones(example) -> None:  # type: ignore[no-untyped-def]
    document = json.loads(dump_report_json([report_dict(example, source="example.plan", output="out.plan")]))
    assert document["version"] == REPORT_VERSION
    entry = document["missions"][0]
    assert set(entry) == MISSION_FIELDS
    assert all(set(leg) == LEG_FIELDS for leg in entry["legs"])
    assert entry["warnings"] and all(set(w) == WARNING_FIELDS for w in entry["warnings"])
    assert set(entry["legs"][0]["inserted"][0]) == {
        "seq", "lat", "lon", "alt_m", "frame", "x_m", "y_m", "obstacle_ids", "corner",
    }  # fmt: skip
    assert entry["frame"]["projection"] == "aeqd" and entry["frame"]["origin_name"] == "home"
    assert entry["speed"] == {"default_m_s": 5.0, "source": "the plan's hoverSpeed"}
    # The docs list every field; keep them in step.
    docs = (MISSIONS.parent / "docs" / "rewrite.md").read_text()
    for name in MISSION_FIELDS | LEG_FIELDS | WARNING_FIELDS | set(entry["totals"]):
        assert f"`{name}`" in docs, name


def test_totals_and_flight_time_follow_the_mission_speed(example) -> None:  # type: ignore[no-untyped-def]
    entry = report_dict(example)
    legs = entry["legs"]
    totals = entry["totals"]
    assert totals["inserted"] == 8 and totals["rewritten"] == 4 and totals["obstacles_detected"] == 4
    assert totals["length_m"] == pytest.approx(sum(leg["length_m"] for leg in legs), abs=0.01)
    # DO_CHANGE_SPEED (seq 2) sets 6 m/s from the first leg on; before it the plan's 5 m/s.
    assert [leg["speed_m_s"] for leg in legs] == [6.0] * len(legs)
    assert totals["time_s"] == pytest.approx(totals["length_m"] / 6.0, abs=0.05)
    assert totals["added_m"] > 0


def test_text_report_lists_the_rewritten_legs_and_warnings(example) -> None:  # type: ignore[no-untyped-def]
    text = format_report(example, source="example.plan", output="out.plan")
    assert text.splitlines()[0] == (
        "example.plan -> out.plan: 4 of 8 legs rewritten, 8 waypoints inserted, 4 of 5 obstacles on the route, "
        "1 leg(s) not checked"
    )
    assert "1 -> 3" in text and "mast-1" in text and "4 clear leg(s) not shown" in text
    assert "warning [camera-distance]" in text
    assert "flight time" in text and "from 5 m/s (the plan's hoverSpeed)" in text


def test_a_climb_over_an_obstacle_is_warned_not_rewritten() -> None:
    # The leg climbs from 5 m to 30 m and ends over a 20 m obstacle: the rewrite cannot end a
    # detour inside its footprint, so it leaves the leg and says so.
    m = mission(MissionItem(command=22, frame=3, x=0.0, y=0.0, z=5.0), at(0, 200, 30.0))
    obs = obstacles(mast("roof", 0, 200, height=20.0))
    result = rewrite_mission(m, obs)
    warning = next(w for w in result.warnings if w.code == "climbs-over")
    assert warning.seq == 2 and warning.obstacle_ids == ("roof",)
    assert result.inserted_count == 0


@pytest.mark.parametrize(("end_alt", "crosses"), [(25.0, False), (21.0, True)])
def test_a_descent_into_the_zone_an_end_flies_above_is_blocked_and_named(end_alt: float, crosses: bool) -> None:
    # Leg 1 -> 2 flies from 5 m up to end_alt over a 20 m roof 20 m wide (plus its margin): it
    # enters the roof's zone at 90 % of its length. Rising to 25 m it is then at 23 m, above the
    # top: only the "not planned round" note. Rising to 21 m it is at 19.4 m, inside the zone:
    # blocked and named, never shown clear.
    m = mission(MissionItem(command=22, frame=3, x=0.0, y=0.0, z=5.0), at(0, 200, 5.0), at(0, 400, end_alt))
    result = rewrite_mission(m, obstacles(mast("roof", 0, 400, half=20.0, height=20.0)))
    leg = next(leg for leg in result.legs if (leg.from_seq, leg.to_seq) == (2, 3))
    warned = {w.code for w in result.warnings if w.seq == 3}
    if crosses:
        assert leg.status is LegStatus.BLOCKED and leg.detected == ("roof",)
        assert warned == {"climb-crosses"} and "1 leg(s) left crossing" in format_report(result).splitlines()[0]
    else:
        assert leg.status is LegStatus.CLEAR and warned == {"climbs-over"}
    assert result.inserted_count == 0


def test_a_jump_landing_inside_a_leg_still_flies_straight_to_its_destination() -> None:
    # DO_JUMP (seq 6) lands on the DO_CHANGE_SPEED (seq 2) of the blocked leg 1 -> 3: the
    # detour goes before seq 2, so the jump's leg 5 -> 3 is flown as before.
    m = mission(TAKEOFF, do(178, 1, 7), at(0, 200), at(-100, 200), at(-100, 0), do(177, 2, 1))
    obs = obstacles(mast("m", 0, 100))
    result = rewrite_mission(m, obs)
    check_rewrite(result, obs)
    assert [item.command for item in result.mission.items[:4]] == [22, 16, 16, 178]
    assert result.mission.item_at(8).param1 == 4.0  # the jump still lands on the DO_CHANGE_SPEED
    assert any(w.code == "jump-lands-in-leg" and w.seq == 2 for w in result.warnings)
    assert rewrite_mission(result.mission, obs).inserted_count == 0


def test_unchecked_legs_are_reported() -> None:
    m = mission(
        TAKEOFF,
        at(0, 200),
        at(50, 200),
        do(177, 2, -1),
        do(189),
        at(-50, 0),
        MissionItem(command=21, frame=3, x=0.0, y=0.0, z=0.0),
    )
    result = rewrite_mission(m, ObstacleSet())
    entry = report_dict(result)
    assert entry["unchecked"] == [{"seq": 6, "reason": result.gaps[0].reason}]
    assert "note: the leg into item 6 is not checked" in format_report(result)
    assert all(leg.status is LegStatus.CLEAR for leg in result.legs)
