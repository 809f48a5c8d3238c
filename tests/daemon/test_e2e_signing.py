"""MAVLink 2 signing end to end over loopback UDP: daemon, mock autopilot and a ground station.

Everything is configured through public options: ``MockAutopilot(signing=...)`` (one link id per
port), ``Daemon(signing=...)`` and ``MissionClient(signing=LinkSigning(...))``.
"""

from __future__ import annotations

import time

import pytest

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.errors import TransferTimeout
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mavlink.signing import LinkSigning, SigningConfig, SigningKey
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.testing.autopilot import MockAutopilot

from .e2e_rig import e2e_rig, wait_for
from .helpers import CLEAR, CROSSING

KEY = SigningKey.from_passphrase("quicknav test fleet")
WRONG = SigningKey.from_passphrase("another fleet")


def signed(require: bool = True) -> SigningConfig:
    """The mock's signing: port 0 (ground station) signs with link id 0, port 1 with 1."""
    return SigningConfig(key=KEY, link_id=0, require_signing=require)


def ground_station(port: int, key: SigningKey | None, *, flavour: str) -> MissionClient:
    client = MissionClient(
        UdpLink.connect("127.0.0.1", port),
        RealClock(),
        flavour=Flavour(flavour),
        config=TransferConfig(timeout_s=0.2, item_timeout_s=0.05, retries=2),
        attempts=1,
        heartbeat_timeout_s=3.0,
        signing=None
        if key is None
        else LinkSigning(SigningConfig(key=key, link_id=9), unix_time_s=time.time()),
    )
    return client


def held_items(mock: MockAutopilot) -> int:
    return len(mock.mission().items)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_signed_daemon_works_with_a_signed_mock(flavour: str) -> None:
    with e2e_rig(flavour, mission=CLEAR, signing=signed()) as rig:
        states = rig.mock.signing
        daemon = rig.start_daemon(signing=SigningConfig(key=KEY, link_id=1))
        wait_for(lambda: daemon.stats.checks >= 1, 15.0, "the signed daemon's first check")
        gcs = ground_station(rig.gcs_port, KEY, flavour=flavour)
        try:
            gcs.upload(CROSSING)
        finally:
            gcs.connection.close()
        wait_for(lambda: daemon.stats.count(Outcome.UPLOADED) >= 1, 20.0, "the rewrite over signed links")
        assert held_items(rig.mock) > len(CROSSING.items)
        assert states[1].counters.good > 0 and states[1].counters.rejected == 0
        assert daemon.signing is not None and daemon.signing.counters.good > 0


@pytest.mark.parametrize(
    ("flavour", "key"), [("ardupilot", None), ("px4", WRONG)], ids=["unsigned", "wrong-key"]
)
def test_an_upload_without_the_vehicles_key_is_rejected(flavour: str, key: SigningKey | None) -> None:
    with e2e_rig(flavour, mission=CLEAR, signing=signed()) as rig:
        gcs = ground_station(rig.gcs_port, key, flavour=flavour)
        try:
            with pytest.raises(TransferTimeout):
                gcs.upload(CROSSING)
        finally:
            gcs.connection.close()
        refused = rig.mock.signing[0].counters
        assert held_items(rig.mock) == len(CLEAR.items)
        assert rig.mock.completed == []
        assert refused.rejected > 0 and refused.good == 0
        if key is not None:
            assert refused.bad > 0
            # The ground station, for its part, refuses the autopilot's frames.
            assert gcs.connection.stats.messages == 0
