"""An ROI item whose mode (param1) is unset: PX4 refuses it, and the model says so instead of failing.

PX4's ``parse_mavlink_mission_item`` casts param1 with ``(int)``, undefined in C for NaN or an
infinity; the model takes such an item as refused (INVALID_PARAM1 on param1), in both frames,
so a plan with an empty ROI mode gets one line naming the field before anything is sent.
"""

from __future__ import annotations

import math

import pytest

from quicknav_mav.firmware.item import WireItem
from quicknav_mav.firmware.px4 import refusal

NAV_ROI, DO_SET_ROI = 80, 201
GLOBAL_RELATIVE_ALT, MISSION = 3, 2


@pytest.mark.parametrize("command", [NAV_ROI, DO_SET_ROI])
@pytest.mark.parametrize("frame", [GLOBAL_RELATIVE_ALT, MISSION])
@pytest.mark.parametrize("param1", [math.nan, math.inf, -math.inf])
def test_an_unset_roi_mode_is_refused_on_param1(command: int, frame: int, param1: float) -> None:
    refused = refusal(WireItem(frame=frame, command=command, param1=param1, x=-353632610, y=1491652300, z=20.0))
    assert refused is not None
    assert refused.field == "param1"


@pytest.mark.parametrize("command", [NAV_ROI, DO_SET_ROI])
def test_roi_none_with_a_position_is_taken(command: int) -> None:
    item = WireItem(frame=GLOBAL_RELATIVE_ALT, command=command, param1=0.0, x=-353632610, y=1491652300, z=20.0)
    assert refusal(item) is None
