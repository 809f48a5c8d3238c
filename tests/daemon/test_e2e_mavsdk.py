"""End to end over loopback UDP: MAVSDK uploads, the daemon rewrites, MAVSDK reads it back.

The mock autopilot serves two ports (ground station, companion). The daemon polls every 0.3 s.
"""

from __future__ import annotations

import pytest

from quicknav_mav.daemon.cycle import Outcome

from .e2e_rig import e2e_rig, mavsdk_gcs, wait_for
from .helpers import CROSSING, OBSTACLES, OTHER_CROSSING

DETECT_S = 2.0
LOSSY_BUDGET_S = 10.0


def avoidance_points(items, flavour: str) -> list:
    """Downloaded items that are not in the uploaded missions (the inserted waypoints)."""
    skip = 1 if flavour == "ardupilot" else 0
    return [item for item in items[skip:] if item.command == 16]


def near_obstacle(item, name: str, within_m: float = 40.0) -> bool:
    lat, lon = item.x / 1e7, item.y / 1e7
    spec = next(s for s in OBSTACLES.obstacles if s.id == name)
    dlat = (lat - spec.shape.lat_deg) * 111_000
    dlon = (lon - spec.shape.lon_deg) * 90_600
    return (dlat**2 + dlon**2) ** 0.5 <= within_m


@pytest.mark.parametrize("loss", [0.0, 0.1], ids=["clean", "loss10"])
@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_mavsdk_upload_is_rewritten_within_two_seconds(flavour: str, loss: float) -> None:
    with e2e_rig(flavour, loss=loss) as rig, mavsdk_gcs(rig.gcs_port) as gcs:
        daemon = rig.start_daemon(loss=loss)
        wait_for(lambda: daemon.stats.checks >= 1, 5.0, "the daemon's first check")
        gcs.upload(CROSSING, flavour)
        # On a clean link within 2 s. With 10% loss a lost final ACK costs the client one
        # upload attempt (its retries run out, 8 x 0.4 s), so allow for one failed attempt.
        budget = LOSSY_BUDGET_S if loss else DETECT_S
        wait_for(lambda: daemon.stats.count(Outcome.UPLOADED) >= 1, budget, "the rewrite")
        items = gcs.download()
        points = avoidance_points(items, flavour)
        assert len(points) > len(CROSSING.items)
        assert any(near_obstacle(p, "tower") for p in points)

        # A different mission is rewritten too.
        gcs.upload(OTHER_CROSSING, flavour)
        wait_for(lambda: daemon.stats.count(Outcome.UPLOADED) >= 2, budget, "the second rewrite")
        points = avoidance_points(gcs.download(), flavour)
        assert len(points) > len(OTHER_CROSSING.items)
        assert any(near_obstacle(p, "mast") for p in points)

        # Nothing happens when nothing changed: several more checks, no more uploads.
        checks = daemon.stats.checks
        wait_for(lambda: daemon.stats.checks >= checks + 3, 5.0, "three more checks")
        assert daemon.stats.count(Outcome.UPLOADED) == 2
