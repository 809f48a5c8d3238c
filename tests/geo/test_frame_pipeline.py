"""The frames' written-out PROJ pipelines are the ones pyproj's CRS lookup builds.

``geo.frame`` builds its Transformers from pipeline strings (no proj.db lookup, which would keep
about 2 MB resident in the daemon). This holds them to ``Transformer.from_crs`` between EPSG:4326
and the same azimuthal equidistant CRS, the way the frames were built before: the same operation,
the points within 1e-6 m, everywhere on Earth and to the frame's whole radius.
"""

from __future__ import annotations

import math

import pyproj
from hypothesis import given, settings
from hypothesis import strategies as st

from quicknav_mav.geo.frame import MAX_RADIUS_M, LocalFrame

# Origins as missions hold them (degE7): PROJ's CRS lookup prints an origin with a fixed number of
# decimals, so a float such as 9.47e-10 degrees becomes 0 there while the frame keeps it; on
# degE7 values both are exact, and any difference left is the pipeline's.
LAT = st.integers(-890_000_000, 890_000_000).map(lambda e7: e7 / 1e7)
LON = st.integers(-1_800_000_000, 1_800_000_000).map(lambda e7: e7 / 1e7)


def _reference(lat0: float, lon0: float) -> tuple[pyproj.Transformer, pyproj.Transformer]:
    local = pyproj.CRS.from_proj4(f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +datum=WGS84 +units=m +no_defs")
    wgs84 = pyproj.CRS.from_epsg(4326)
    return (
        pyproj.Transformer.from_crs(wgs84, local, always_xy=True),
        pyproj.Transformer.from_crs(local, wgs84, always_xy=True),
    )


@settings(max_examples=200, deadline=None)
@given(LAT, LON, st.floats(0.0, 2 * math.pi), st.floats(0.0, MAX_RADIUS_M * 0.999))  # inside, after rounding
def test_the_pipeline_frame_projects_as_the_crs_lookup_does(
    lat0: float, lon0: float, bearing: float, radius_m: float
) -> None:
    frame = LocalFrame(lat0, lon0)
    forward, inverse = _reference(lat0, lon0)
    x, y = radius_m * math.sin(bearing), radius_m * math.cos(bearing)
    lon_ref, lat_ref = inverse.transform(x, y)
    lat, lon = frame.to_geodetic(x, y)
    assert abs(lat - lat_ref) < 1e-11 and abs(((lon - lon_ref + 180) % 360) - 180) < 1e-11
    x_ref, y_ref = forward.transform(lon_ref, lat_ref)
    got = frame.to_local(lat_ref, lon_ref)
    assert math.hypot(got[0] - x_ref, got[1] - y_ref) < 1e-6


def test_the_pipeline_is_the_operation_the_lookup_chooses() -> None:
    lat0, lon0 = -35.363261, 149.16523
    forward, inverse = _reference(lat0, lon0)
    # PROJ's definition of what from_crs chose, word for word, is what the frame writes out.
    ours = LocalFrame(lat0, lon0)
    assert ours._forward.definition == forward.definition  # noqa: SLF001 - the derived state itself
    assert ours._inverse.definition == inverse.definition  # noqa: SLF001
