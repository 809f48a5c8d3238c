"""Missions, obstacles and rigs shared by the daemon tests.

The missions sit at ArduPilot SITL's default home (CMAC, Canberra), which is where the mock
autopilot puts its home, so the rewriter's local frame is centred on it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any

from quicknav_mav.daemon.config import DaemonSettings
from quicknav_mav.daemon.lifecycle import StopRequest
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.firmware import Vehicle
from quicknav_mav.flight import VehicleParams
from quicknav_mav.mavlink.link import FakeClock, Link
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mission.model import Frame, Mission, MissionItem, MissionType
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewriting.flyable import FlightOptions, rewrite_flyable
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import drive_on_fake_clock

HOME_LAT, HOME_LON = -35.363262, 149.165237
M_LAT = 1 / 111_000  # about one metre of latitude, degrees
M_LON = 1 / 90_600  # about one metre of longitude at -35 degrees


def at(north_m: float, east_m: float) -> tuple[float, float]:
    return HOME_LAT + north_m * M_LAT, HOME_LON + east_m * M_LON


def waypoint(north_m: float, east_m: float, alt_m: float = 20.0) -> MissionItem:
    lat, lon = at(north_m, east_m)
    return MissionItem(command=16, frame=Frame.GLOBAL_RELATIVE_ALT, x=round(lat, 7), y=round(lon, 7), z=alt_m)


def line_mission(*points: tuple[float, float]) -> Mission:
    return Mission(items=tuple(waypoint(n, e) for n, e in points))


CROSSING = line_mission((0, 0), (200, 0))
"""Flies north through the tower at 100 m north."""
OTHER_CROSSING = line_mission((0, 0), (0, 200), (200, 200))
"""Flies east through the mast at 100 m east, then north."""
CLEAR = line_mission((0, -100), (200, -100))
"""West of everything."""
INSIDE = line_mission((0, 0), (100, 0), (200, 0))
"""Its second waypoint is inside the tower."""

OBSTACLES = ObstacleSet(
    obstacles=(
        ObstacleSpec(id="tower", shape=PointShape(*at(100, 0)), half_size_m=10.0),
        ObstacleSpec(id="mast", shape=PointShape(*at(0, 100)), half_size_m=10.0),
    ),
    safe_margin_m=2.0,
)


def settings(**changes: Any) -> DaemonSettings:
    # Polls sped up: a light one (MISSION_COUNT) a second, a full one every 2 s.
    base = DaemonSettings(
        connect="memory:", obstacles=("test",), poll_interval=1.0, full_poll_interval=2.0, idle=0.2
    )
    return replace(base, **changes)


@dataclass
class FakeRig:
    """A mock autopilot with a ground-station port and a companion port, on a fake clock."""

    clock: FakeClock
    mock: MockAutopilot
    gcs: Link
    companion_links: list[Link] = field(default_factory=list)
    stop: StopRequest = field(default_factory=StopRequest)

    def daemon(self, obstacles: ObstacleSet = OBSTACLES, **changes: Any) -> Daemon:
        opened = iter(self.companion_links)

        def open_link() -> Link:
            return next(opened)

        return Daemon(
            settings(**changes),
            obstacles,
            open_link=open_link,
            clock=self.clock,
            stop=self.stop,
            wall_time=lambda: 1_750_000_000.0 + self.clock.monotonic(),
            sleep=self.clock.advance,
        )

    def at_time(self, when_s: float, action: Callable[[], None]) -> None:
        self.clock.call_at(self.clock.monotonic() + when_s, action)


@contextmanager
def fake_rig(
    flavour: str = "ardupilot", mission: Mission | None = None, *, companions: int = 1, **kwargs: Any
) -> Iterator[FakeRig]:
    """``companions`` > 1 gives the daemon a fresh port for each reconnection."""
    clock = FakeClock()
    gcs, gcs_port = memory_link_pair(clock, names=("gcs", "telem1"))
    pairs = [memory_link_pair(clock, names=(f"companion{k}", f"telem{k + 2}")) for k in range(companions)]
    ports = [gcs_port, *(port for _, port in pairs)]
    mock = MockAutopilot(ports, clock, flavour=flavour, mission=mission, **kwargs)
    driver = drive_on_fake_clock(mock, clock)
    try:
        yield FakeRig(clock, mock, gcs, [link for link, _ in pairs])
    finally:
        driver.stop()
        for link in (gcs, *ports, *(link for link, _ in pairs)):
            link.close()


def daemon_rewrite(mission: Mission, flavour: str, obstacles: ObstacleSet = OBSTACLES, **options: Any) -> Mission:
    """What the daemon's default flight model plans for ``mission`` against the mock of
    ``flavour``: the rewrite for the path its vehicle (Copter or PX4 multicopter) flies with the
    firmware defaults the mock serves."""
    params = VehicleParams(Vehicle.default_for(flavour))
    return rewrite_flyable(mission, obstacles, flight=FlightOptions(params=params), **options).mission


def inserted_points(before: Mission, after: Mission) -> int:
    return len(after.items) - len(before.items)


# -- geofences (FENCE lists as a ground station uploads them), in the same north/east metres ---


def _fence_items(command: int, corners: list[tuple[float, float]]) -> list[MissionItem]:
    return [
        MissionItem(
            command=command,
            frame=Frame.GLOBAL,
            param1=float(len(corners)),
            x=round(at(n, e)[0], 7),
            y=round(at(n, e)[1], 7),
            mission_type=MissionType.FENCE,
        )
        for n, e in corners
    ]


def rect(north0: float, east0: float, north1: float, east1: float) -> list[tuple[float, float]]:
    return [(north0, east0), (north0, east1), (north1, east1), (north1, east0)]


def fence(*zones: tuple[int, list[tuple[float, float]]]) -> Mission:
    items = tuple(item for command, corners in zones for item in _fence_items(command, corners))
    return Mission(items=items, mission_type=MissionType.FENCE)


INCLUSION_POLYGON, EXCLUSION_POLYGON = 5001, 5002
CORRIDOR = fence((INCLUSION_POLYGON, rect(-20, -5, 220, 5)))
"""An inclusion corridor 10 m wide along CROSSING: any detour round the tower (±12 m) leaves it."""
SIDE_WALLS = fence(
    (INCLUSION_POLYGON, rect(-1000, -1000, 1000, 1000)),
    (EXCLUSION_POLYGON, rect(60, 6, 140, 2000)),
    (EXCLUSION_POLYGON, rect(60, -2000, 140, -6)),
)
"""Exclusion zones on both sides of the tower, wider than the inclusion zone: any detour round
the tower enters one."""
ROOMY = fence((INCLUSION_POLYGON, rect(-50, -60, 250, 60)))
"""An inclusion zone with room for the detour."""
ROOMY_AND_CORRIDOR = fence(
    (INCLUSION_POLYGON, rect(-50, -60, 250, 60)), (INCLUSION_POLYGON, rect(-20, -5, 220, 5))
)
"""Two inclusion zones: the detour is inside one (PX4's rule: allowed), not both (ArduPilot's)."""
SHORT = fence((INCLUSION_POLYGON, rect(-50, -60, 150, 60)))
"""Room for the detour, but CROSSING's own end (200 m north) is outside."""
