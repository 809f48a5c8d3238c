"""Vehicle state comes from the vehicle only: spoofed HEARTBEATs from a third address are ignored.

Regression: an unsigned HEARTBEAT ("disarmed") from a third address made the daemon upload to
an armed vehicle, and spoofed PX4 HEARTBEATs flipped its mission numbering 23 times. Real UDP:
the daemon listens (``udpin``), the mock autopilot (armed, ArduPilot) sends to it, and a third
socket floods it with HEARTBEATs that claim to be the autopilot (system 1, component 1),
disarmed and PX4.
"""

from __future__ import annotations

import socket
import threading
import time

from quicknav_mav.daemon.service import Daemon
from quicknav_mav.mavlink.codec import MavCodec
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.link_url import open_link
from quicknav_mav.mavlink.messages import Heartbeat
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

from .helpers import CROSSING, OBSTACLES, settings

PX4, QUADROTOR, STANDBY = 12, 2, 3


def test_spoofed_heartbeats_from_a_third_address_change_nothing() -> None:
    daemon_link = open_link("udpin:127.0.0.1:0")
    assert isinstance(daemon_link, UdpLink)
    port = daemon_link.local_address[1]
    vehicle_link = UdpLink.connect("127.0.0.1", port)
    mock = MockAutopilot([vehicle_link], RealClock(), flavour="ardupilot", mission=CROSSING, armed=True)
    opened = iter([daemon_link])
    daemon = Daemon(
        settings(poll_interval=0.5, idle=0.1, timeout=0.3),
        OBSTACLES,
        open_link=lambda: next(opened),
        clock=RealClock(),
    )
    spoof = MavCodec(1, 1).encode(
        Heartbeat(type=QUADROTOR, autopilot=PX4, base_mode=0, custom_mode=0, system_status=STANDBY)
    )
    done = threading.Event()

    def spoofer() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            while not done.is_set():
                sock.sendto(spoof, ("127.0.0.1", port))
                time.sleep(0.02)

    with AutopilotThread(mock):
        attacker = threading.Thread(target=spoofer, daemon=True)
        attacker.start()
        runner = threading.Thread(target=daemon.run, daemon=True)
        runner.start()
        time.sleep(4.0)
        daemon.stop.request("test over")
        runner.join(10)
        done.set()
        attacker.join(5)
        vehicle_link.close()
    assert not runner.is_alive()
    assert mock.completed == []  # nothing uploaded to the armed vehicle
    assert [t.text for t in daemon.stats.texts if "armed" in t.text] == ["QuickNav: armed; mission not rewritten"]
    assert daemon.stats.connections == 1  # no flip to PX4 numbering, no new client
    assert daemon.stats.outcomes and all(r.outcome.value == "armed" for r in daemon.stats.outcomes)
