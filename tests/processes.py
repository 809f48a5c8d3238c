"""Reading a mock autopilot's list from a test (the ``procs`` fixture is in ``tests/conftest.py``)."""

from __future__ import annotations

import time

from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mission.model import Mission

__all__ = ["vehicle_list"]


def vehicle_list(port: int) -> Mission:
    """The MISSION list of the mock autopilot listening on ``port``, read by the test itself."""
    link = UdpLink.connect("127.0.0.1", port)
    try:
        client = MissionClient(link, RealClock(), heartbeat_timeout_s=10.0, config=TransferConfig(timeout_s=0.5))
        deadline = time.monotonic() + 20.0
        while True:  # ArduPilot denies reads while a cut upload is still open (up to 8 s)
            try:
                return client.download()
            except Exception:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
    finally:
        link.close()
