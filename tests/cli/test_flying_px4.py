"""A PX4 vehicle in flight is never sent back to seq 0 by an upload: it goes on to the item it was
flying to (or that leg's first avoidance point), as PX4 takes the item flagged ``current``
(mavlink_mission.cpp) and keeps its index when none is (mission_base.cpp)."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats import write_flight_plan
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mission.model import Command, FlightPlan, Frame, Mission, MissionItem
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

FAST = ["--timeout", "0.3", "--item-timeout", "0.08"]
LAT, LON = -35.3632621, 149.1652374
M_LON = 1 / 90_600  # about a metre of longitude here


def _waypoint(east_m: float) -> MissionItem:
    return MissionItem(
        command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL_RELATIVE_ALT, x=LAT, y=round(LON + east_m * M_LON, 7), z=20.0
    )


# Items 1..5 (PX4 wire seq 0..4) due east; the mast sits on the leg into item 4 (wire seq 3).
MISSION = Mission(items=tuple(_waypoint(east) for east in (0, 100, 200, 300, 400)))
OBSTACLES = f"obstacles:\n  - id: mast\n    lat: {LAT}\n    lon: {LON + 250 * M_LON}\n    half_size_m: 10\n"


def _vehicle(*, armed: bool, current_seq: int) -> tuple[MockAutopilot, str]:
    link = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([link], RealClock(), flavour="px4", mission=MISSION, armed=armed)
    mock.engine.current_seq = current_seq  # the vehicle flies the leg into wire seq 3
    return mock, f"udpout:127.0.0.1:{link.local_address[1]}"


def test_a_flying_px4_goes_on_to_the_detour_of_the_leg_it_flies(tmp_path: Path, capsys) -> None:
    obstacles = tmp_path / "o.yaml"
    obstacles.write_text(OBSTACLES)
    mock, url = _vehicle(armed=True, current_seq=3)
    with AutopilotThread(mock):
        argv = ["rewrite", "--connect", url, "--obstacles", str(obstacles), "--allow-armed", *FAST]
        assert main(argv) == 0
        stored = mock.mission()
        current = mock.engine.current_seq
    assert len(stored.items) > len(MISSION.items)
    # The leg it flies (into item 4) got the detour: it goes on to that detour's first point,
    # wire seq 3 again, which is now the avoidance point, not item 1 and not the old item 4.
    assert current == 3
    assert stored.items[3].y not in {item.y for item in MISSION.items}
    assert stored.items[current + 1 :] and stored.items[-1].y == MISSION.items[-1].y
    assert "verified" in capsys.readouterr().out


def test_a_flying_px4_with_no_detour_on_its_leg_goes_on_to_the_same_item(tmp_path: Path) -> None:
    obstacles = tmp_path / "o.yaml"
    obstacles.write_text(OBSTACLES)
    mock, url = _vehicle(armed=True, current_seq=4)  # past the mast already: flying into item 5
    with AutopilotThread(mock):
        assert main(["rewrite", "--connect", url, "--obstacles", str(obstacles), "--allow-armed", *FAST]) == 0
        stored = mock.mission()
        current = mock.engine.current_seq
    assert stored.items[current].y == MISSION.items[4].y  # item 5, wherever it is now


@pytest.mark.parametrize(("armed", "expected"), [(True, 2), (False, 0)])
def test_a_file_uploaded_to_a_px4_flags_no_item_in_flight(armed: bool, expected: int, tmp_path: Path) -> None:
    source = tmp_path / "new.waypoints"
    write_flight_plan(source, FlightPlan(mission=Mission(items=MISSION.items[:4])))
    mock, url = _vehicle(armed=armed, current_seq=2)
    with AutopilotThread(mock):
        assert main(["upload", "--connect", url, str(source), *FAST]) == 0
        assert len(mock.mission().items) == 4
        # In flight nothing is flagged and PX4 keeps its index; on the ground seq 0, as QGC does.
        assert mock.engine.current_seq == expected
