"""End to end over loopback UDP: MAVSDK uploads, the daemon rewrites, MAVSDK reads it back.

The mock autopilot serves two ports (ground station, companion) with ArduPilot's or PX4's own
timers, and routes between them, so MAVSDK hears the daemon's STATUSTEXT as a ground station
would on a real vehicle. The daemon polls every 0.3 s.
"""

from __future__ import annotations

import re

import pytest

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.rewriting.flyable import MAX_GROWTH_M

from .e2e_rig import e2e_rig, mavsdk_gcs, wait_for
from .helpers import CROSSING, OBSTACLES, OTHER_CROSSING

# Hang guards, not timings: how soon the daemon notices and rewrites an upload is measured by
# ``python -m benchmarks --only detection`` (docs/daemon.md) and, on the fake clock, exactly by
# tests/daemon/test_detection.py; a real-time budget of 2 s here failed on a loaded machine.
CLEAN_GUARD_S = 20.0
LOSSY_GUARD_S = 40.0
TEXT_GUARD_S = 10.0
REWRITTEN = re.compile(r"^QuickNav: (\d+) avoidance points?, \+(\d+) m$")
DAEMON_COMPONENT = 191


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


def rewrite_texts(gcs) -> list[re.Match[str]]:
    """The daemon's "QuickNav: N avoidance points, +X m" lines as MAVSDK received them."""
    found = (REWRITTEN.match(text) for text in gcs.texts_from(DAEMON_COMPONENT))
    return [match for match in found if match is not None]


@pytest.mark.parametrize(
    ("flavour", "vehicle", "loss"),
    [
        ("ardupilot", "copter", 0.0),
        ("ardupilot", "copter", 0.1),
        ("px4", "px4-mc", 0.0),
        ("px4", "px4-mc", 0.1),
        # the other builds' storage rules and default streams, on a clean link
        ("ardupilot", "plane", 0.0),
        ("ardupilot", "rover", 0.0),
        ("px4", "px4-fw", 0.0),
    ],
    ids=["ardupilot-clean", "ardupilot-loss10", "px4-clean", "px4-loss10", "plane-clean", "rover-clean",
         "px4-fw-clean"],
)  # fmt: skip
def test_mavsdk_upload_is_rewritten(flavour: str, vehicle: str, loss: float) -> None:
    with (
        e2e_rig(flavour, loss=loss, vehicle=vehicle) as rig,
        mavsdk_gcs(rig.gcs_port, attempts=6 if loss else 1) as gcs,
    ):
        daemon = rig.start_daemon()
        wait_for(lambda: daemon.stats.checks >= 1, 15.0, "the daemon's first check")
        gcs.upload(CROSSING, flavour)
        # With 10% loss each way ArduPilot's own 1 s re-request paces every lost item, and a
        # lost final ACK costs the client one upload attempt.
        budget = LOSSY_GUARD_S if loss else CLEAN_GUARD_S
        wait_for(
            lambda: daemon.stats.count(Outcome.UPLOADED) >= 1 and rig.rewritten_after_ground_station(daemon),
            budget,
            "the rewrite",
        )
        items = gcs.download()
        points = avoidance_points(items, flavour)
        assert len(points) > len(CROSSING.items)
        # A plane's detour may be grown by up to MAX_GROWTH_M for its turns (docs/flight.md).
        reach = 40.0 + (MAX_GROWTH_M if vehicle in ("plane", "px4-fw") else 0.0)
        assert any(near_obstacle(p, "tower", within_m=reach) for p in points)
        # The ground station is told, through the autopilot's routing, by the daemon itself.
        # (A STATUSTEXT is sent once, so on the lossy link it may be the one frame lost.)
        if not loss:
            wait_for(lambda: len(rewrite_texts(gcs)) >= 1, TEXT_GUARD_S, "the daemon's STATUSTEXT at MAVSDK")
            told = rewrite_texts(gcs)[0]
            rewrite = next(r for r in daemon.stats.outcomes if r.outcome is Outcome.UPLOADED)
            assert int(told.group(1)) == rewrite.inserted > 0

        # A different mission is rewritten too.
        first_rewrites = daemon.stats.count(Outcome.UPLOADED)
        gcs.upload(OTHER_CROSSING, flavour)
        wait_for(
            lambda: (
                daemon.stats.count(Outcome.UPLOADED) > first_rewrites and rig.rewritten_after_ground_station(daemon)
            ),
            budget,
            "the second rewrite",
        )
        points = avoidance_points(gcs.download(), flavour)
        assert len(points) > len(OTHER_CROSSING.items)
        assert any(near_obstacle(p, "mast", within_m=reach) for p in points)

        # Nothing happens when nothing changed: several more checks, no more uploads.
        checks, uploads = daemon.stats.checks, daemon.stats.count(Outcome.UPLOADED)
        stored = len(rig.mock.completed)
        wait_for(lambda: daemon.stats.checks >= checks + 3, 15.0, "three more checks")
        assert daemon.stats.count(Outcome.UPLOADED) == uploads
        assert len(rig.mock.completed) == stored  # nothing was uploaded meanwhile
        if not loss:
            assert uploads == 2 and len(rewrite_texts(gcs)) == 2


def test_mavsdk_hears_the_daemon_heartbeat_through_the_autopilot() -> None:
    """On a real vehicle a ground station sees the companion as a component of the vehicle."""
    with e2e_rig("ardupilot") as rig, mavsdk_gcs(rig.gcs_port) as gcs:
        rig.start_daemon()
        wait_for(lambda: DAEMON_COMPONENT in gcs.heartbeat_components(), 15.0, "the daemon's HEARTBEAT")
