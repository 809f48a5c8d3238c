"""The mock autopilot answers the firmware's edge cases as the firmware does (docs/firmware.md).

Each test names the firmware function it imitates. They run on the in-memory pair with a fake
clock (``memory_rig``): the answers are the point, not the transport.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from quicknav_mav.firmware import WireItem
from quicknav_mav.firmware.px4 import crc32part, plan_id
from quicknav_mav.mavlink.messages import (
    CommandAck,
    CommandLong,
    Heartbeat,
    MissionAck,
    MissionClearAll,
    MissionCurrent,
    OtherMessage,
)
from quicknav_mav.mission.model import Mission, MissionItem

from .conftest import LinkRig
from .test_autopilot_links import Ground, is_a, item

ROOT = Path(__file__).resolve().parents[2]


def command(number: int, *params: float) -> CommandLong:
    padded = (*params, *([0.0] * (7 - len(params))))
    return CommandLong(command=number, params=tuple(padded), target_system=1, target_component=1)  # type: ignore[arg-type]


def test_an_item_with_no_upload_open_is_answered_with_error(memory_rig: LinkRig) -> None:
    """GCS_MAVLINK::handle_mission_item: "if (!prot->receiving)" -> MAV_MISSION_ERROR."""
    memory_rig.autopilot(vehicle="copter")
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(item(1))
    ack = gcs.expect(is_a(MissionAck))
    assert isinstance(ack, MissionAck) and ack.result == 1


def test_clear_all_while_a_mission_runs_is_an_error(memory_rig: LinkRig) -> None:
    """MissionItemProtocol::handle_mission_clear_all -> AP_Mission::clear() is false while running."""
    mock = memory_rig.autopilot(vehicle="copter", mission=Mission(items=(wp(),)))
    mock.engine.mission_running = True  # type: ignore[attr-defined]
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(MissionClearAll(target_system=1, target_component=1))
    ack = gcs.expect(is_a(MissionAck))
    assert isinstance(ack, MissionAck) and ack.result == 1
    assert len(mock.mission().items) == 1
    mock.engine.mission_running = False  # type: ignore[attr-defined]
    gcs.send(MissionClearAll(target_system=1, target_component=1))
    ack = gcs.expect(is_a(MissionAck))
    assert isinstance(ack, MissionAck) and ack.result == 0 and mock.mission().items == ()


def wp(**changes: object) -> MissionItem:
    fields: dict[str, object] = {"command": 16, "frame": 3, "x": -35.3632, "y": 149.1652, "z": 20.0}
    fields.update(changes)
    return MissionItem(**fields)  # type: ignore[arg-type]


@pytest.mark.parametrize(("seq", "result", "current"), [(-1, 0, 1), (0, 0, 1), (2, 0, 2), (9, 2, None)])
def test_do_set_mission_current_as_ardupilot(memory_rig: LinkRig, seq: int, result: int, current: int | None) -> None:
    """GCS_MAVLINK::handle_command_do_set_mission_current: (uint32_t)param1 into is_valid_index,
    then AP_Mission::set_current_cmd (0 means 1). The cast is the flight controller's
    (``float_to_uint``): -1 becomes 0, so it starts at 1 (SITL on x86 makes it 65535: DENIED)."""
    memory_rig.autopilot(vehicle="copter", mission=Mission(items=(wp(), wp(x=-35.3633), wp(x=-35.3634))))
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(command(224, float(seq)))
    ack = gcs.expect(is_a(CommandAck))
    assert isinstance(ack, CommandAck) and ack.result == result
    if current is not None:
        reported = gcs.expect(is_a(MissionCurrent))
        assert isinstance(reported, MissionCurrent) and reported.seq == current


def test_do_set_mission_current_with_only_home_fails(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(vehicle="copter")
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(command(224, 0.0))
    ack = gcs.expect(is_a(CommandAck))
    assert isinstance(ack, CommandAck) and ack.result == 4  # FAILED: "_cmd_total == 1"


def test_mission_set_current_echoes_the_seq_asked_for(memory_rig: LinkRig) -> None:
    """GCS_MAVLINK::handle_mission_set_current sends back packet.seq, even 0."""
    mock = memory_rig.autopilot(vehicle="copter", mission=Mission(items=(wp(), wp(x=-35.3633))))
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(OtherMessage(name="MISSION_SET_CURRENT", fields=(("target_system", 1), ("target_component", 1), ("seq", 0))))
    reported = gcs.expect(is_a(MissionCurrent))
    assert isinstance(reported, MissionCurrent) and reported.seq == 0
    assert mock.engine.current_seq == 1


def test_nan_in_a_command_long_does_not_stop_the_mock(memory_rig: LinkRig) -> None:
    memory_rig.autopilot(vehicle="copter")
    gcs = Ground(memory_rig, memory_rig.ground)
    gcs.send(command(512, math.nan))
    ack = gcs.expect(is_a(CommandAck))
    assert isinstance(ack, CommandAck)
    gcs.send(Heartbeat(type=6, autopilot=8))
    gcs.expect(is_a(Heartbeat))


def reference_crc32part(data: bytes, crc: int) -> int:
    """NuttX libs/libc/misc/lib_crc32.c, bit by bit (the table is this loop unrolled)."""
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0xEDB88320 if crc & 1 else 0)
    return crc


@pytest.mark.parametrize("seed", [b"", b"\x00", b"quicknav", bytes(range(256))])
def test_crc32part_is_nuttxs(seed: bytes) -> None:
    assert crc32part(seed, 0) == reference_crc32part(seed, 0)
    assert crc32part(seed, 0xDEADBEEF) == reference_crc32part(seed, 0xDEADBEEF)


def test_px4_plan_id_counts_what_was_sent_not_current() -> None:
    a = WireItem(frame=6, command=16, x=1, y=2, z=3.0, current=1)
    b = WireItem(frame=6, command=16, x=1, y=2, z=3.0, current=0)
    assert plan_id([a]) == plan_id([b]) != plan_id([WireItem(frame=3, command=16, x=1, y=2, z=3.0)])
    assert plan_id([]) == 0


def test_home_flag_sets_the_vehicles_home(tmp_path: Path) -> None:
    """``--home LAT,LON,ALT[,HEADING]``, as SITL's: seq 0 and HOME_POSITION follow it."""
    from quicknav_mav.cli.mock_cmd import _home

    home, heading = _home("-35.3632621,149.1652374,584.07,353")
    assert home is not None and (home.x, home.y, home.z, heading) == (-353632621, 1491652374, 584.07, 353.0)
    with pytest.raises(Exception, match="--home"):
        _home("1,2")


def test_a_home_only_file_is_a_home(tmp_path: Path) -> None:
    """A .waypoints file holding only row 0 moves the home; it is not ignored."""
    from quicknav_mav.cli.mock_cmd import _file_home
    from quicknav_mav.formats import read_flight_plan

    path = tmp_path / "home.waypoints"
    path.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3977420\t8.5455940\t488.5\t1\n")
    mission = read_flight_plan(path).mission
    assert mission.items == () and mission.home is not None
    home = _file_home(mission)
    assert home is not None and (home.x, home.y, home.z) == (473977420, 85455940, 488.5)


def test_mock_cli_home_reads_back_at_seq_0(tmp_path: Path) -> None:
    path = tmp_path / "home.waypoints"
    path.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3977420\t8.5455940\t488.5\t1\n")
    code = (
        "import sys\n"
        "from quicknav_mav.cli.mock_cmd import _load, _vehicle\n"
        "from quicknav_mav.formats import read_flight_plan\n"
        "from quicknav_mav.mavlink.link import FakeClock\n"
        "from quicknav_mav.testing.autopilot import MockAutopilot\n"
        "import argparse\n"
        f"args = argparse.Namespace(home=None, mission={str(path)!r}, fence=None)\n"
        "mock = MockAutopilot([], FakeClock())\n"
        "_load(mock, read_flight_plan(args.mission).mission, args)\n"
        "home = mock.items()[0]\n"
        "print(home.x, home.y, home.z)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.split() == ["473977420", "85455940", "488.5"]
