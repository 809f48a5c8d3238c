"""LocalFrame: round trips, independent cross-checks, and the documented limits."""

from __future__ import annotations

import math

import pymap3d
import pymap3d.vincenty
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

from quicknav_mav.errors import ProjectionError
from quicknav_mav.geo.frame import MAX_RADIUS_M, LocalFrame, geodesic_distance_m

GEOD = Geod(ellps="WGS84")
SITL_HOME = (-35.363261, 149.165230)

origins = st.tuples(st.floats(min_value=-85.0, max_value=85.0), st.floats(min_value=-180.0, max_value=180.0))
bearings = st.floats(min_value=0.0, max_value=360.0)
distances_50km = st.floats(min_value=0.0, max_value=50_000.0)

_FRAMES: dict[tuple[float, float], LocalFrame] = {}


def frame_at(lat: float, lon: float) -> LocalFrame:
    key = (lat, lon)
    if key not in _FRAMES:
        _FRAMES.clear()  # hypothesis rarely repeats an origin; keep memory flat
        _FRAMES[key] = LocalFrame(lat, lon)
    return _FRAMES[key]


def ground_error_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    return float(GEOD.inv(lon1, lat1, lon2, lat2)[2])


@settings(max_examples=200, deadline=None)
@given(origins, bearings, distances_50km)
def test_wgs84_to_local_and_back_within_a_millimetre(origin, bearing, distance):
    frame = frame_at(*origin)
    lon, lat, _ = GEOD.fwd(origin[1], origin[0], bearing, distance)
    x, y = frame.to_local(lat, lon)
    back_lat, back_lon = frame.to_geodetic(x, y)
    assert ground_error_m(lat, lon, back_lat, back_lon) < 1e-3
    # Azimuthal equidistant: the distance from the origin is kept exactly.
    assert math.hypot(x, y) == pytest.approx(distance, abs=1e-3)


@settings(max_examples=200, deadline=None)
@given(
    origins,
    st.floats(min_value=-35_000.0, max_value=35_000.0),
    st.floats(min_value=-35_000.0, max_value=35_000.0),
)
def test_local_to_wgs84_and_back_within_a_millimetre(origin, x, y):
    frame = frame_at(*origin)
    lat, lon = frame.to_geodetic(x, y)
    back_x, back_y = frame.to_local(lat, lon)
    assert math.hypot(back_x - x, back_y - y) < 1e-3


@pytest.mark.parametrize(
    ("lat", "lon"),
    [(-35.3629, 149.1651), (-35.3700, 149.1800), (-35.2000, 149.0000), (-35.0, 149.6)],
)
def test_polar_coordinates_match_pymap3d_vincenty(lat, lon):
    frame = LocalFrame(*SITL_HOME)
    x, y = frame.to_local(lat, lon)
    distance, azimuth = pymap3d.vincenty.vdist(SITL_HOME[0], SITL_HOME[1], lat, lon)
    assert math.hypot(x, y) == pytest.approx(float(distance), abs=1e-3)
    assert math.degrees(math.atan2(x, y)) % 360.0 == pytest.approx(float(azimuth) % 360.0, abs=1e-7)


@pytest.mark.parametrize(("lat", "lon"), [(-35.3629, 149.1651), (-35.3650, 149.1700), (-35.3550, 149.1600)])
def test_near_points_match_pymap3d_enu(lat, lon):
    # Within about 1 km a tangent plane and aeqd agree to micrometres (they part as d^3/R^2).
    frame = LocalFrame(*SITL_HOME)
    x, y = frame.to_local(lat, lon)
    east, north, _ = pymap3d.geodetic2enu(lat, lon, 0.0, SITL_HOME[0], SITL_HOME[1], 0.0)
    assert x == pytest.approx(east, abs=1e-3)
    assert y == pytest.approx(north, abs=1e-3)


def test_many_matches_one_by_one():
    frame = LocalFrame(*SITL_HOME)
    positions = [(-35.36, 149.17), (-35.37, 149.16), SITL_HOME]
    assert frame.to_local_many(positions) == [frame.to_local(*p) for p in positions]
    assert frame.to_local_many([]) == []
    assert frame.to_local(*SITL_HOME) == pytest.approx((0.0, 0.0), abs=1e-9)
    points = [(10.0, -20.0), (-3000.5, 250.25)]
    assert frame.to_geodetic_many(points) == [frame.to_geodetic(*p) for p in points]
    assert frame.to_geodetic_many([]) == []
    with pytest.raises(ProjectionError, match="beyond"):
        frame.to_geodetic_many([(0.0, 0.0), (MAX_RADIUS_M + 1, 0.0)])


def test_longitudes_stay_in_range_next_to_the_antimeridian():
    frame = LocalFrame(0.0, 180.0)
    for x in (1e-6, 5.0, -5.0):
        lat, lon = frame.to_geodetic(x, 1.0)
        assert -180.0 <= lon <= 180.0
        back = frame.to_local(lat, lon)
        assert math.hypot(back[0] - x, back[1] - 1.0) < 1e-3


def test_documented_accuracy_at_the_limit():
    """The module docstring's numbers: < 1 mm on a 20 m zone and < 2 cm bend on a 10 km leg."""
    frame = LocalFrame(*SITL_HOME)
    worst_bend = 0.0
    for azimuth in range(0, 360, 30):
        lon1, lat1, _ = GEOD.fwd(SITL_HOME[1], SITL_HOME[0], azimuth, MAX_RADIUS_M - 10_000)
        for turn in (0, 45, 90):
            lon2, lat2, _ = GEOD.fwd(lon1, lat1, azimuth + turn, 10_000)
            ax, ay = frame.to_local(lat1, lon1)
            bx, by = frame.to_local(lat2, lon2)
            length = math.hypot(bx - ax, by - ay)
            for lon, lat in GEOD.npts(lon1, lat1, lon2, lat2, 20):
                px, py = frame.to_local(lat, lon)
                worst_bend = max(worst_bend, abs((px - ax) * (by - ay) - (py - ay) * (bx - ax)) / length)
        # a 20 m chord across the radial direction at the limit
        lon3, lat3, _ = GEOD.fwd(SITL_HOME[1], SITL_HOME[0], azimuth, MAX_RADIUS_M)
        lon4, lat4, _ = GEOD.fwd(lon3, lat3, azimuth + 90, 20.0)
        cx, cy = frame.to_local(lat3, lon3)
        dx, dy = frame.to_local(lat4, lon4)
        assert math.hypot(dx - cx, dy - cy) == pytest.approx(20.0, abs=1e-3)
    assert worst_bend < 0.02


def test_check_accepts_inside_and_refuses_beyond_the_limit():
    frame = LocalFrame(*SITL_HOME, origin_name="home")
    lon, lat, _ = GEOD.fwd(SITL_HOME[1], SITL_HOME[0], 45.0, MAX_RADIUS_M - 1.0)
    frame.check(lat, lon, "item 3 (NAV_WAYPOINT)")
    lon, lat, _ = GEOD.fwd(SITL_HOME[1], SITL_HOME[0], 45.0, MAX_RADIUS_M + 1.0)
    with pytest.raises(ProjectionError, match=r"item 3 \(NAV_WAYPOINT\).*100\.0 km from home"):
        frame.check(lat, lon, "item 3 (NAV_WAYPOINT)")


def test_a_continental_leg_is_refused_with_a_clear_message():
    # copter_terrain_mission: home in Australia, waypoints in Japan.
    frame = LocalFrame(-35.363262, 149.165237, origin_name="home")
    with pytest.raises(ProjectionError) as info:
        frame.check(36.319240, 138.649993, "item 2 (NAV_WAYPOINT)")
    message = str(info.value)
    assert "item 2 (NAV_WAYPOINT)" in message
    assert "8,010" in message and "km from home" in message and "split it" in message


@pytest.mark.parametrize(
    ("lat", "lon"), [(math.nan, 149.0), (-35.0, math.inf), (91.0, 149.0), (-35.0, 180.5)]
)
def test_invalid_positions_raise_projection_error(lat, lon):
    frame = LocalFrame(*SITL_HOME)
    with pytest.raises(ProjectionError, match="latitude/longitude"):
        frame.to_local(lat, lon)
    with pytest.raises(ProjectionError):
        frame.to_local_many([(lat, lon)])
    with pytest.raises(ProjectionError):
        LocalFrame(lat, lon)


def test_unprojecting_beyond_the_limit_or_nan_is_refused():
    frame = LocalFrame(*SITL_HOME)
    with pytest.raises(ProjectionError, match="beyond"):
        frame.to_geodetic(MAX_RADIUS_M, 1.0)
    with pytest.raises(ProjectionError, match="not finite"):
        frame.to_geodetic(math.nan, 0.0)


def test_geodesic_distance():
    assert geodesic_distance_m(*SITL_HOME, *SITL_HOME) == 0.0
    # One degree of latitude at the equator is 110,574 m on WGS84.
    assert geodesic_distance_m(0.0, 0.0, 1.0, 0.0) == pytest.approx(110_574.4, abs=0.1)
