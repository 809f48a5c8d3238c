"""The in-flight re-planner's PX4 upload flags its target whatever the last HEARTBEAT the client
saw said: a HEARTBEAT lost while the vehicle armed must not make the upload flag seq 0, which
PX4 would fly to (``mavlink_mission.cpp``: the flagged item becomes current)."""

from __future__ import annotations

import pytest

from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.rewriting.current_item import with_current
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

from .flying import mission, without_home


@pytest.mark.parametrize(("flying", "expected"), [(True, 3), (None, 0)])
def test_a_px4_upload_flags_the_target_when_the_caller_knows_the_vehicle_flies(flying: bool | None, expected: int) -> None:
    listen = UdpLink.listen("127.0.0.1", 0)
    flown = without_home(mission())
    # The vehicle as the client last heard it: disarmed (the HEARTBEAT that armed it was lost).
    mock = MockAutopilot([listen], RealClock(), flavour="px4", mission=flown, armed=False)
    mock.engine.current_seq = 3
    link = UdpLink.connect("127.0.0.1", listen.local_address[1])
    with AutopilotThread(mock):
        client = MissionClient(link, RealClock(), config=TransferConfig(timeout_s=0.3))
        uploaded = with_current(flown.with_items((*flown.items[:4], *flown.items[3:])), 3)
        client.upload(uploaded, original=with_current(flown, 3), flying=flying)
        assert mock.engine.current_seq == expected  # None: the ground-station habit, seq 0
    link.close()
