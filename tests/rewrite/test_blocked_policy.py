"""``--blocked-policy``: a rewrite that leaves a leg crossing (or unchecked) is refused when asked."""

from __future__ import annotations

import pytest

from quicknav_mav.daemon.config import BLOCKED_POLICIES as CONFIG_POLICIES
from quicknav_mav.errors import BlockedLegError
from quicknav_mav.mission.model import Mission
from quicknav_mav.rewrite import LegStatus, rewrite_mission
from quicknav_mav.rewriting.blocked_guard import BLOCKED_POLICIES, refuse_blocked
from tests.rewrite.test_rewrite import TAKEOFF, at, do, mast, mission, obstacles

RTL_CROSSES = mission(TAKEOFF, at(0, 200), do(20))
"""Out 200 m north; the RTL leg home crosses the mast 100 m north (RTL is never rewritten)."""


def test_the_config_offers_the_policies_the_guard_knows() -> None:
    assert CONFIG_POLICIES == BLOCKED_POLICIES  # the CLI's --help reads the config's copy


def test_warn_lets_a_blocked_leg_through_and_error_refuses_it_naming_the_leg() -> None:
    result = rewrite_mission(RTL_CROSSES, obstacles(mast("m", 0, 100)))
    assert any(leg.status is LegStatus.BLOCKED for leg in result.legs)
    refuse_blocked(result, "warn")  # the default: the warning only
    for policy in ("error", "strict"):
        with pytest.raises(BlockedLegError) as caught:
            refuse_blocked(result, policy)
        assert "crosses m" in caught.value.message and "RTL" in caught.value.message
        assert caught.value.obstacle_ids == ("m",) and caught.value.field == "--blocked-policy"
        assert caught.value.exit_status == 2


def test_a_rewritten_mission_with_no_leg_left_crossing_passes_every_policy() -> None:
    crossing = mission(TAKEOFF, at(0, 0), at(0, 200))  # the mast on a transit leg: rewritten
    result = rewrite_mission(crossing, obstacles(mast("m", 0, 100)))
    assert result.inserted_count > 0 and not any(leg.status is LegStatus.BLOCKED for leg in result.legs)
    for policy in BLOCKED_POLICIES:
        refuse_blocked(result, policy)


def test_strict_refuses_a_leg_that_was_not_checked() -> None:
    # No home item and no vehicle home: the first leg (into item 1) cannot be checked.
    homeless = Mission(items=(at(0, 0), at(0, 200)))
    result = rewrite_mission(homeless, obstacles(mast("far", 500, 500)))
    assert result.gaps
    refuse_blocked(result, "error")  # nothing crosses
    with pytest.raises(BlockedLegError) as caught:
        refuse_blocked(result, "strict")
    assert "not checked" in caught.value.message and caught.value.obstacle_ids == ()


def test_an_unknown_policy_is_a_programming_error() -> None:
    result = rewrite_mission(RTL_CROSSES, obstacles(mast("m", 0, 100)))
    with pytest.raises(ValueError, match="unknown blocked policy"):
        refuse_blocked(result, "ignore")
