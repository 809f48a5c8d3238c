"""Over loopback UDP: another ground station uploads a list of the same length, and the daemon,
polling with MISSION_COUNT between its full polls, still rewrites it.

ArduPilot sends the upload's final ACK only to the uploader and its MISSION_COUNT has no plan
id, so only the full poll (``full_poll_interval``) can see it; on PX4 the plan id in
MISSION_COUNT (and in MISSION_CURRENT) changes with the items.
"""

from __future__ import annotations

import pytest

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.watcher import Reason
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig

from .e2e_rig import e2e_rig, wait_for
from .helpers import CLEAR, CROSSING

FULL_POLL_S = 1.5


@pytest.mark.parametrize(("flavour", "vehicle"), [("ardupilot", "copter"), ("px4", "px4-mc")])
def test_a_same_length_upload_by_another_ground_station_is_rewritten(flavour: str, vehicle: str) -> None:
    assert len(CLEAR.items) == len(CROSSING.items)
    with e2e_rig(flavour, vehicle=vehicle, mission=CLEAR) as rig:
        daemon = rig.start_daemon(full_poll_interval=FULL_POLL_S)
        wait_for(lambda: daemon.stats.checks >= 3, 10.0, "the daemon's first polls")
        gcs = MissionClient(
            UdpLink.connect("127.0.0.1", rig.gcs_port),
            RealClock(),
            config=TransferConfig(timeout_s=0.3, item_timeout_s=0.08),
            source_component=190,
        )
        try:
            gcs.upload(CROSSING, verify=False)
            uploaded_at = daemon.stats.checks
            wait_for(
                lambda: daemon.stats.count(Outcome.UPLOADED) >= 1 and rig.rewritten_after_ground_station(daemon),
                FULL_POLL_S + 5.0,
                "the rewrite of the same-length upload",
            )
        finally:
            gcs.connection.link.close()
        report = next(r for r in daemon.stats.outcomes if r.outcome is Outcome.UPLOADED)
        assert daemon.stats.checks > uploaded_at
        if flavour == "ardupilot":
            assert report.reasons == {Reason.POLL}  # nothing else on this port says it
        assert len(rig.mock.mission().items) > len(CROSSING.items)  # the avoidance points are there
