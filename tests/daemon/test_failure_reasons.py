"""The STATUSTEXT for a mission the daemon cannot rewrite gives the reason the log gives."""

from __future__ import annotations

import logging

import pytest

from quicknav_mav.daemon.notify import MAX_TEXT, failure_text
from quicknav_mav.errors import (
    ConfigError,
    FenceFormatError,
    InvalidMissionError,
    NoPathError,
    PlannerLimitError,
    ProjectionError,
    QuicknavError,
    UnsupportedItemError,
    WaypointInObstacleError,
)

from .helpers import fake_rig, line_mission


@pytest.mark.parametrize(
    ("error", "text"),
    [
        (
            WaypointInObstacleError("inside", obstacle_ids=("tower",), item=2),
            "QuickNav: item 2 inside tower; unchanged",
        ),
        (NoPathError("no way round", item=3), "QuickNav: no path at item 3; unchanged"),
        (
            ProjectionError(
                "item 5 (NAV_WAYPOINT) at (-34, 149) lies 150 km from home; one local frame...", item=5
            ),
            "QuickNav: item 5 too far from home; unchanged",
        ),
        (
            ProjectionError("latitude/longitude (nan, 1) is not a finite number", item=4),
            "QuickNav: item 4 bad position; unchanged",
        ),
        (
            PlannerLimitError("bruteforce searches at most 200 boxes", item=6),
            "QuickNav: item 6 too big for planner; unchanged",
        ),
        (UnsupportedItemError("StructureScan", item=7), "QuickNav: item 7 unsupported; unchanged"),
        (FenceFormatError("polygon of 4 vertices has 3", item=2), "QuickNav: item 2 bad fence; unchanged"),
        (
            InvalidMissionError("jump to item 40 of 9", item=8, field="param1"),
            "QuickNav: item 8 bad param1; unchanged",
        ),
        (ConfigError("altitude nan", field="altitude"), "QuickNav: a leg bad altitude; unchanged"),
        (QuicknavError("something else", item=9), "QuickNav: cannot rewrite item 9; unchanged"),
    ],
)
def test_each_failure_says_why_in_a_few_words(error: QuicknavError, text: str) -> None:
    sent = failure_text(error)
    assert sent.text == text and len(sent.text) <= MAX_TEXT and sent.severity == 4


def test_a_mission_too_far_from_home_is_refused_with_that_reason(caplog) -> None:
    far = line_mission((0, 0), (150_000, 0))  # its second waypoint is 150 km north of home
    caplog.set_level(logging.WARNING, logger="quicknav_mav")
    with fake_rig("ardupilot", mission=far) as rig:
        daemon = rig.daemon(once=True)
        assert daemon.run() == 2
        assert rig.mock.completed == []  # nothing uploaded: the vehicle keeps its mission
    warnings = [t.text for t in daemon.stats.texts if t.severity == 4]
    assert warnings == ["QuickNav: item 2 too far from home; unchanged"]
    logged = [r.getMessage() for r in caplog.records if getattr(r, "event", None) == "rewrite_impossible"]
    assert len(logged) == 1 and "item 2 (NAV_WAYPOINT) at" in logged[0] and "149.9 km from home" in logged[0]  # the log's reason, in full


def test_a_detour_far_below_its_leg_waits_for_the_altitude_choice() -> None:
    high = line_mission((0, 0), (200, 0))  # through the tower, at 20 m: 10 m above the default
    high = high.with_items(tuple(item.with_changes(z=60.0) for item in high.items))
    with fake_rig("ardupilot", mission=high) as rig:
        daemon = rig.daemon(once=True)  # altitude unset: 10 m above home, guarded
        assert daemon.run() == 2
        assert rig.mock.completed == []  # the vehicle keeps its mission
    assert [t.text for t in daemon.stats.texts if t.severity == 4] == ["QuickNav: item 2 needs --altitude; unchanged"]
    with fake_rig("ardupilot", mission=high) as rig:
        assert rig.daemon(once=True, altitude="leg").run() == 0  # chosen: uploaded
        assert len(rig.mock.mission().items) > len(high.items)
        assert {item.z for item in rig.mock.mission().items[1:-1]} == {60.0}
    with fake_rig("ardupilot", mission=high) as rig:
        assert rig.daemon(once=True, max_descent=60.0).run() == 0  # more descent allowed
