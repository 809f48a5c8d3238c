"""Rewriting laws over random missions and obstacles (hypothesis)."""

from __future__ import annotations

from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from quicknav_mav.errors import NoPathError, WaypointInObstacleError
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.mission.obstacles import LocalBoxShape, ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewrite import rewrite_mission
from tests.rewrite.checks import check_rewrite, crossing_interval, zones_of
from tests.rewrite.rows import do, home_item, wp

HOME = (-35.363261, 149.165230)
FRAME = LocalFrame(*HOME)
coordinate = st.integers(-300, 300).map(float)


@st.composite
def missions(draw: st.DrawFn) -> Mission:
    items: list[MissionItem] = [
        MissionItem(command=22, frame=3, x=0.0, y=0.0, z=draw(st.sampled_from([10.0, 20.0])))
    ]
    for _ in range(draw(st.integers(1, 7))):
        extra = draw(st.sampled_from(["none", "none", "speed", "camera", "delay", "jump"]))
        if extra == "speed":
            items.append(do(178, 1, draw(st.sampled_from([3.0, 8.0]))))
        elif extra == "camera":
            items.append(do(206, draw(st.sampled_from([0.0, 20.0]))))
        elif extra == "delay":
            items.append(do(112, 5))
        elif extra == "jump" and len(items) > 2:
            items.append(do(177, draw(st.integers(2, len(items))), draw(st.sampled_from([-1, 0, 2]))))
        lat, lon = FRAME.to_geodetic(draw(coordinate), draw(coordinate))
        items.append(wp(lat, lon, draw(st.sampled_from([10.0, 20.0, 40.0]))))
    if draw(st.booleans()):
        items.append(do(20))
    return Mission(home=home_item(*HOME, 584.0), items=tuple(items))


@st.composite
def obstacle_sets(draw: st.DrawFn) -> ObstacleSet:
    specs = []
    for index in range(draw(st.integers(0, 6))):
        x, y = draw(coordinate), draw(coordinate)
        height = draw(st.sampled_from([None, None, 15.0]))
        if draw(st.booleans()):
            lat, lon = FRAME.to_geodetic(x, y)
            shape: PointShape | LocalBoxShape = PointShape(lat, lon)
        else:
            shape = LocalBoxShape(x, y, x + draw(st.integers(1, 40)), y + draw(st.integers(1, 40)))
        specs.append(
            ObstacleSpec(
                id=f"o{index}", shape=shape, half_size_m=float(draw(st.integers(1, 12))), height_m=height
            )
        )
    return ObstacleSet(obstacles=tuple(specs))


def _row(command: int, frame: int, p1: float, p2: float, lat: float, lon: float, alt: float) -> MissionItem:
    return MissionItem(command=command, frame=frame, param1=p1, param2=p2, x=lat, y=lon, z=alt)


# Found: a detour before a DO_JUMP that never jumps (repeat 0) and that another jump lands on was
# told as "before a DO_JUMP which repeats forever", and the moved item was not named.
_HOME_LAT, _HOME_LON = -35.363261, 149.16523
_NO_OP_JUMP = Mission(
    home=MissionItem(command=16, frame=0, x=_HOME_LAT, y=_HOME_LON, z=584.0),
    items=(
        _row(22, 3, 0, 0, 0.0, 0.0, 10.0), _row(178, 0, 1, 3.0, 0.0, 0.0, 0.0), _row(16, 3, 0, 0, _HOME_LAT, _HOME_LON, 10.0),
        _row(16, 3, 0, 0, -35.36323396012085, _HOME_LON, 10.0), _row(177, 0, 2, 0, 0.0, 0.0, 0.0),
        _row(16, 3, 0, 0, _HOME_LAT, _HOME_LON, 10.0), _row(177, 0, 5, -1, 0.0, 0.0, 0.0),
        *(_row(16, 3, 0, 0, _HOME_LAT, _HOME_LON, 10.0) for _ in range(3)),
    ),
)  # fmt: skip
_NO_OP_JUMP_ZONE = ObstacleSet(
    obstacles=(ObstacleSpec(id="o0", shape=LocalBoxShape(xmin_m=0.0, ymin_m=1.0, xmax_m=1.0, ymax_m=2.0), half_size_m=1.0),),
    safe_margin_m=1.0,
)


@example(_NO_OP_JUMP, _NO_OP_JUMP_ZONE, "quicknav", 10.0, 0.0)
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    missions(),
    obstacle_sets(),
    st.sampled_from(["quicknav", "shortest"]),
    st.sampled_from([10.0, "leg"]),
    st.sampled_from([0.0, 2.0]),
)
def test_rewrite_is_safe_faithful_and_idempotent(mission, obstacles, planner, altitude, clearance):
    try:
        result = rewrite_mission(
            mission, obstacles, planner=planner, altitude=altitude, clearance_m=clearance
        )
    except WaypointInObstacleError as error:
        # Then the named waypoint really is inside a named zone (checked independently).
        seq = int(error.item or 0)
        position = mission.home_position if seq == 0 else mission.item_at(seq).position
        if position is not None and (position.lat_deg, position.lon_deg) == (0.0, 0.0):
            position = mission.home_position  # the takeoff climbs over home
        assert position is not None
        point = FRAME.to_local(position.lat_deg, position.lon_deg)
        zones = {zone.id: zone for zone in zones_of(obstacles, FRAME, clearance)}
        assert error.obstacle_ids and all(
            crossing_interval(point, point, zones[oid]) for oid in error.obstacle_ids
        )
        assume(False)
        return
    except NoPathError:
        assume(False)
        return
    check_rewrite(result, obstacles)
    again = rewrite_mission(
        result.mission, obstacles, planner=planner, altitude=altitude, clearance_m=clearance
    )
    assert again.inserted_count == 0 and again.mission == result.mission
