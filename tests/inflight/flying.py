"""A flying mock and an in-flight daemon, and the checks every in-flight case makes.

The mission (north/east metres from the mock's home, 20 m up): take off over home, fly 200 m
north (item 3), a DO_CHANGE_SPEED, 200 m east (item 5), 200 m south (item 6), then RTL. An
obstacle (a 12 m safe zone) appears when the vehicle is at a chosen point, through the daemon's
obstacle feed:

* ``ahead``: on the leg east (items 3 -> 5) while the vehicle flies north;
* ``current``: on the leg north, 170 m up, while the vehicle is 20 m up it (its zone about 6.8 s
  away at 20 m/s: a re-upload that loses frames still fits; at 140 m, 5.3 s, a Plane with 10 %
  loss was told too late and kept its mission, which is what the daemon must do then);
* ``flown``: on the leg north while the vehicle flies east;
* ``around``: centred on the vehicle.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import Any

from quicknav_mav.formats.obstacle_feed import FeedCommand
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import Frame, Mission, MissionItem
from quicknav_mav.mission.obstacles import ObstacleSpec, PointShape
from quicknav_mav.testing.autopilot import MockAutopilot

from ..daemon.helpers import HOME_LAT, HOME_LON, at, waypoint

ALT_M = 20.0
HALF_M = 12.0
LEG_M = 200.0
SPEED_M_S = 20.0
CLEARANCE_M = 2.0


def mission() -> Mission:
    takeoff = MissionItem(command=22, frame=Frame.GLOBAL_RELATIVE_ALT, x=0.0, y=0.0, z=ALT_M)
    speed = MissionItem(
        command=178, frame=Frame.MISSION, param1=1.0, param2=SPEED_M_S, param3=-1.0, x=0.0, y=0.0, z=0.0
    )
    rtl = MissionItem(command=20, frame=Frame.MISSION, x=0.0, y=0.0, z=0.0)
    items = (
        takeoff,
        waypoint(0, 0, ALT_M),
        waypoint(LEG_M, 0, ALT_M),
        speed,
        waypoint(LEG_M, LEG_M, ALT_M),
        waypoint(0, LEG_M, ALT_M),
        rtl,
    )
    home = MissionItem(command=16, frame=Frame.GLOBAL, x=HOME_LAT, y=HOME_LON, z=584.0)
    return Mission(items=items, home=home)


WAYPOINTS = [(0.0, 0.0), (LEG_M, 0.0), (LEG_M, LEG_M), (0.0, LEG_M)]
"""The positioned waypoints, in order (items 2, 3, 5, 6)."""


@dataclass(frozen=True)
class Case:
    name: str
    trigger: tuple[float, float, float]
    """(north, east, within metres): when the vehicle is this near that point, the obstacle appears."""
    obstacle: tuple[float, float] | None
    """(north, east) of the obstacle; None: where the vehicle is."""
    heading_north: bool


CASES = {
    "ahead": Case("ahead", (60, 0, 10), (LEG_M, 100), True),
    "current": Case("current", (20, 0, 10), (170, 0), True),
    "flown": Case("flown", (LEG_M, 80, 10), (100, 0), False),
    "around": Case("around", (80, 0, 10), None, True),
}


def local(frame: LocalFrame, lat: float, lon: float) -> tuple[float, float]:
    """(north, east) metres."""
    x, y = frame.to_local(lat, lon)
    return y, x


@functools.cache
def home_frame() -> LocalFrame:
    """One projection for every check (building a pyproj transformer costs ~20 ms)."""
    return LocalFrame(HOME_LAT, HOME_LON, origin_name="home")


def near(mock: MockAutopilot, north: float, east: float, within: float) -> bool:
    flight = mock.flight
    assert flight is not None
    if not flight.track:
        return False
    s = flight.track[-1]
    n, e = local(home_frame(), s.lat_deg, s.lon_deg)
    return abs(n - north) <= within and abs(e - east) <= within and s.alt_m > ALT_M - 1


def add_obstacle(north: float, east: float, obstacle_id: str = "crane-1") -> FeedCommand:
    lat, lon = at(north, east)
    spec = ObstacleSpec(id=obstacle_id, shape=PointShape(lat, lon), half_size_m=HALF_M)
    return FeedCommand("add", obstacle=spec, obstacle_id=obstacle_id)


def vehicle_at(mock: MockAutopilot) -> tuple[float, float]:
    flight = mock.flight
    assert flight is not None
    s = flight.track[-1]
    return local(home_frame(), s.lat_deg, s.lon_deg)


# -- what every case checks --------------------------------------------------------------------


def entered_zone(
    mock: MockAutopilot, centre: tuple[float, float], *, after_s: float
) -> list[tuple[float, float]]:
    """Track points (north, east) inside the obstacle's safe zone, from ``after_s`` (clock) on."""
    flight = mock.flight
    assert flight is not None
    frame = home_frame()
    inside = []
    for s in flight.track:
        if s.t_s < after_s:
            continue
        n, e = local(frame, s.lat_deg, s.lon_deg)
        if abs(n - centre[0]) < HALF_M and abs(e - centre[1]) < HALF_M:
            inside.append((round(n, 1), round(e, 1)))
    return inside


def reached_waypoints(mock: MockAutopilot, *, after_s: float = 0.0) -> list[tuple[float, float]]:
    """The original waypoints (north, east) the vehicle completed, in order (avoidance points
    and other items left out)."""
    flight = mock.flight
    assert flight is not None
    frame = home_frame()
    out: list[tuple[float, float]] = []
    for r in flight.reached:
        if r.t_s < after_s or r.command != 16:
            continue
        n, e = local(frame, r.lat_deg, r.lon_deg)
        for wn, we in WAYPOINTS:
            if abs(n - wn) < 3.0 and abs(e - we) < 3.0:
                out.append((wn, we))
    return out


def do_items_in_place(final: Mission) -> bool:
    """The DO_CHANGE_SPEED still follows the waypoint 200 m north, before anything else."""
    seqs = [i for i, item in enumerate(final.items) if item.command == 178]
    if len(seqs) != 1:
        return False
    before = final.items[seqs[0] - 1]
    north_lat, _ = at(LEG_M, 0)
    return before.command == 16 and abs((before.x or 0) - north_lat) < 1e-6


def kwargs_for(vehicle: str) -> dict[str, Any]:
    return {"vehicle": vehicle}


def without_home(m: Mission) -> Mission:
    return replace(m, home=None)
