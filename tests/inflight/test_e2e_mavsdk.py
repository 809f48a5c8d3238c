"""End to end with MAVSDK as the ground station watching a flight: the mock flies its mission
over loopback UDP (sped up), the daemon re-plans in flight when the live feed reports an
obstacle ahead, and MAVSDK, on the autopilot's ground-station port, sees the new mission (PX4:
by the mission id MISSION_CURRENT carries; ArduPilot: the list it downloads) and the daemon's
STATUSTEXT routed by the autopilot."""

from __future__ import annotations

import json
import socket
from dataclasses import replace
from typing import Any

import pytest

from quicknav_mav.daemon.feed_socket import FeedSocket
from quicknav_mav.daemon.lifecycle import StopRequest
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mission.obstacles import ObstacleSet
from quicknav_mav.testing.autopilot_flight import FlightSettings

from ..daemon.e2e_rig import FAST, e2e_rig, mavsdk_gcs, wait_for
from ..daemon.helpers import at, settings
from .flying import CLEARANCE_M, HALF_M, LEG_M, SPEED_M_S, mission, without_home

DAEMON_COMPONENT = 191


@pytest.mark.timeout(90)
@pytest.mark.parametrize(("flavour", "vehicle"), [("ardupilot", "copter"), ("px4", "px4-mc")])
def test_mavsdk_sees_the_in_flight_re_plan_and_its_statustext(flavour: str, vehicle: str) -> None:
    flown = mission() if flavour == "ardupilot" else without_home(mission())
    flight = FlightSettings(speed_m_s=SPEED_M_S, climb_m_s=5.0, speedup=3.0, fly=True)
    with e2e_rig(flavour, mission=flown, vehicle=vehicle, flight=flight) as rig, mavsdk_gcs(rig.gcs_port) as gcs:
        mission_ids: list[int] = []

        def on_current(message: Any, _user: Any) -> None:
            mission_ids.append(int(json.loads(message.fields_json).get("mission_id", 0)))

        gcs._direct.subscribe_message("MISSION_CURRENT", on_current)  # noqa: SLF001 - the rig's MAVSDK plugin
        feed = FeedSocket("udp:127.0.0.1:0")
        address = feed.address
        assert isinstance(address, tuple)
        port = rig.companion_port
        daemon = Daemon(
            replace(settings(**FAST), connect=f"udpout:127.0.0.1:{port}", in_flight=True, clearance=CLEARANCE_M),
            ObstacleSet(),
            open_link=lambda: UdpLink.connect("127.0.0.1", port),
            clock=rig.clock,
            stop=StopRequest(),
            feed=feed,
        )
        rig.daemons.append((daemon, _serve(daemon, rig.errors)))
        wait_for(
            lambda: daemon.vehicle is not None and daemon.vehicle.flying_mission and daemon.vehicle.fix is not None,
            15.0,
            "the daemon to see the vehicle fly",
        )
        before_id = rig.mock.opaque_id()
        lat, lon = at(LEG_M, LEG_M / 2)  # on the leg east, ahead of the vehicle flying north
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sender.settimeout(2.0)
        try:
            message = {"op": "add", "obstacle": {"id": "crane-1", "lat": lat, "lon": lon, "half_size_m": HALF_M}}
            sender.sendto(json.dumps(message).encode(), address)
            assert json.loads(sender.recv(65536))["ok"] is True
        finally:
            sender.close()
        wait_for(lambda: rig.uploads_by_companion() >= 1, 10.0, "the in-flight re-plan")
        wait_for(
            lambda: any(t.startswith("QuickNav: re-planned") for t in gcs.texts_from(DAEMON_COMPONENT)),
            15.0,
            "the daemon's STATUSTEXT at MAVSDK",
        )
        if flavour == "px4":
            new_id = rig.mock.opaque_id()
            assert new_id != before_id
            wait_for(lambda: new_id in mission_ids, 15.0, "MISSION_CURRENT with the new mission id at MAVSDK")
        else:
            items = gcs.download()
            assert len(items) == len(flown.items) + 1 + 2  # home, the items, two avoidance points


def _serve(daemon: Daemon, errors: list[BaseException]) -> Any:
    import threading

    def run() -> None:
        try:
            daemon.run()
        except BaseException as exc:  # noqa: BLE001 - re-raised by the rig
            errors.append(exc)

    thread = threading.Thread(target=run, name="daemon", daemon=True)
    thread.start()
    return thread
