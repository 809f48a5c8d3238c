"""The generated MAV_CMD table agrees with the MAVLink definitions pymavlink ships."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega

from quicknav_mav.mission import Command, has_location, is_destination
from quicknav_mav.mission.commands_table import COMMANDS


def test_table_matches_pymavlink_has_location() -> None:
    enums = ardupilotmega.enums["MAV_CMD"]
    disagree = {
        value: COMMANDS[value][0]
        for value, entry in enums.items()
        if value in COMMANDS and bool(entry.has_location) != COMMANDS[value][1]
    }
    assert disagree == {}


def test_table_covers_every_pymavlink_command() -> None:
    enums = ardupilotmega.enums["MAV_CMD"]
    missing = sorted(v for v, e in enums.items() if v not in COMMANDS and not e.name.endswith("ENUM_END"))
    assert missing == []


@pytest.mark.parametrize(
    ("command", "location", "destination"),
    [
        (Command.NAV_WAYPOINT, True, True),
        (Command.NAV_TAKEOFF, True, True),
        (Command.NAV_LAND, True, True),
        (Command.NAV_SPLINE_WAYPOINT, True, True),
        (Command.NAV_RETURN_TO_LAUNCH, False, False),
        (Command.DO_LAND_START, True, False),
        (Command.DO_SET_ROI_LOCATION, True, False),
        (Command.DO_JUMP, False, False),
        (Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION, True, False),
        (31337, False, False),
    ],
)
def test_known_commands(command: int, location: bool, destination: bool) -> None:
    assert has_location(command) is location
    assert is_destination(command) is destination
