"""compare_missions: exactly the documented differences are tolerated, and nothing else."""

from __future__ import annotations

import pytest

from quicknav_mav.mavlink.codec import Flavour, f32
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.mission.model import Command, Frame, Mission, MissionItem, MissionType

ARDUPILOT = VerifyPolicy.for_flavour(Flavour.ARDUPILOT)
PX4 = VerifyPolicy.for_flavour(Flavour.PX4)


def wp(**changes) -> MissionItem:
    base = {"command": Command.NAV_WAYPOINT, "frame": Frame.GLOBAL_RELATIVE_ALT_INT, "x": 47.1234567,
            "y": 8.7654321, "z": 12.34, "param1": 0.1}  # fmt: skip
    base.update(changes)
    return MissionItem(**base)


def one(item: MissionItem, mission_type: MissionType = MissionType.MISSION) -> Mission:
    return Mission(items=(item.with_changes(mission_type=mission_type),), mission_type=mission_type)


@pytest.mark.parametrize("policy", [ARDUPILOT, PX4], ids=["ardupilot", "px4"])
def test_wire_rounding_and_frame_synonyms_are_never_a_mismatch(policy: VerifyPolicy) -> None:
    sent = one(wp(z=12.3456789, param1=0.123456789, x=47.12345674))
    back = one(wp(z=f32(12.3456789), param1=f32(0.123456789), x=47.1234567, frame=Frame.GLOBAL_RELATIVE_ALT))
    assert compare_missions(sent, back, policy) == []


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"command": Command.NAV_LOITER_UNLIM}, "command"),
        ({"param1": 0.2}, "param1"),
        ({"param4": None}, "param4"),
        ({"x": 47.1234568}, "x"),  # one degE7 step
        ({"y": 8.7654322}, "y"),
        ({"z": 12.36}, "z"),
        ({"frame": Frame.GLOBAL}, "frame"),  # relative vs AMSL is never a synonym
    ],
)
@pytest.mark.parametrize("policy", [ARDUPILOT, PX4], ids=["ardupilot", "px4"])
def test_everything_else_is_a_mismatch(changes: dict, field: str, policy: VerifyPolicy) -> None:
    differences = compare_missions(one(wp()), one(wp(**changes)), policy)
    assert len(differences) == 1 and f"seq 1 (NAV_WAYPOINT): {field} sent" in differences[0]


def test_ardupilot_tolerances() -> None:
    assert compare_missions(one(wp(z=10.004)), one(wp(z=10.0)), ARDUPILOT) == []  # cm storage
    assert compare_missions(one(wp(autocontinue=0)), one(wp(autocontinue=1)), ARDUPILOT) == []
    home_a, home_b = wp(x=1.0), wp(x=2.0)
    assert (
        compare_missions(Mission(home=home_a, items=(wp(),)), Mission(home=home_b, items=(wp(),)), ARDUPILOT)
        == []
    )
    fence_sent = one(wp(command=5003, frame=Frame.GLOBAL_RELATIVE_ALT, z=30.0), MissionType.FENCE)
    fence_back = one(wp(command=5003, frame=Frame.GLOBAL, z=0.0), MissionType.FENCE)
    assert compare_missions(fence_sent, fence_back, ARDUPILOT) == []
    assert compare_missions(fence_sent, fence_back, PX4) != []


def test_px4_is_exact() -> None:
    assert compare_missions(one(wp(z=10.004)), one(wp(z=10.0)), PX4)
    assert compare_missions(one(wp(autocontinue=0)), one(wp(autocontinue=1)), PX4)
    assert compare_missions(
        Mission(home=wp(x=1.0), items=(wp(),)),
        Mission(home=wp(x=2.0), items=(wp(),)),
        VerifyPolicy(compare_home=True),
    )


def test_count_and_type_differences_are_reported() -> None:
    two = Mission(items=(wp(), wp()))
    assert compare_missions(two, one(wp()), PX4) == ["sent 2 items, read back 1"]
    assert "mission type sent MISSION, read back FENCE" in compare_missions(
        Mission(), Mission(mission_type=MissionType.FENCE), PX4
    )
