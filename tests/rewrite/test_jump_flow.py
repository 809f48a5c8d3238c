"""Every leg the vehicle flies is checked: jumps, chained jumps, jumps to DO items and to items at
0, 0, repeat counts 0, -1 and n, DO_JUMP_TAG (issue 15 item 1).

The property test builds random missions with jumps and random obstacles, rewrites them, then
flies the *rewritten* mission with ``tests.mission.firmware_sim`` (an independent simulator with
real jump counters, ArduPilot's and PX4's) and asserts that every leg it flies is clear of every
safe zone, or is a leg the report names as crossing (blocked, with a warning) or not checked.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from quicknav_mav.errors import NoPathError, WaypointInObstacleError
from quicknav_mav.formats import read_flight_plan, read_obstacles
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.report import format_report
from quicknav_mav.rewrite import LegStatus, RewriteResult, rewrite_mission
from tests.mission.firmware_sim import DO_JUMP_TAG, Firmware, Flown, fly
from tests.rewrite.checks import crossing_interval, zones_of
from tests.rewrite.rows import do, home_item, wp

HOSTILE = Path(__file__).resolve().parents[1] / "data" / "hostile"
HOME = (-35.363261, 149.165230)
FRAME = LocalFrame(*HOME)
_NAMING = (
    "jump-not-rewritten", "shared-destination", "rtl-crosses", "block-crosses", "takeoff-crosses", "climb-crosses",
)  # fmt: skip


# -- the independent side: what the simulated flight crosses, and whether the report names it --


def _crosses(result: RewriteResult, obstacles: ObstacleSet, leg: Flown) -> list[str]:
    frame = result.frame
    if frame is None:
        return []
    a = frame.to_local(leg.start.lat_deg, leg.start.lon_deg)
    b = frame.to_local(leg.end.lat_deg, leg.end.lon_deg)
    za, zb = leg.start.alt_m, leg.end.alt_m  # every generated altitude is above home
    hits = []
    for zone in zones_of(obstacles, frame, result.settings.clearance_m):
        interval = crossing_interval(a, b, zone)
        if interval is None:
            continue
        if zone.height_m is not None and za is not None and zb is not None:
            if min(za + t * (zb - za) for t in interval) > zone.height_m:
                continue
        hits.append(zone.id)
    return hits


def _input_seqs(result: RewriteResult) -> tuple[dict[int, int], set[int]]:
    inserted = {p.seq for leg in result.legs for p in leg.inserted}
    old_of = {0: 0}
    new = 0
    for old in range(1, len(result.original.items) + 1):
        new += 1
        while new in inserted:
            new += 1
        old_of[new] = old
    return old_of, inserted


def _named(result: RewriteResult, leg: Flown) -> bool:
    """The report names this flown leg as crossing (blocked, with a warning) or not checked."""
    old_of, inserted = _input_seqs(result)
    if leg.from_seq in inserted or leg.to_seq in inserted:
        return False  # a leg of a detour we inserted must be clear
    origin, target = old_of[leg.from_seq], old_of[leg.to_seq]
    start, end = (leg.start.lat_deg, leg.start.lon_deg), (leg.end.lat_deg, leg.end.lon_deg)
    for outcome in result.legs:
        if (
            outcome.status is LegStatus.BLOCKED
            and (outcome.from_seq, outcome.to_seq) == (origin, target)
            and (outcome.route[0], outcome.route[-1]) == (start, end)
        ):
            return any(w.code in _NAMING and f"leg {outcome.label} " in w.message for w in result.warnings)
    return any(gap.seq == target for gap in result.gaps)


def _unreported(result: RewriteResult, obstacles: ObstacleSet, firmware: Firmware) -> list[str]:
    home = result.mission.home_position
    assert home is not None
    bad = []
    for leg in fly(result.mission, home=home, firmware=firmware):
        hits = _crosses(result, obstacles, leg)
        if hits and not _named(result, leg):
            bad.append(f"{firmware.value}: {leg.from_seq} -> {leg.to_seq} crosses {hits}")
    return bad


# -- the hostile file ---------------------------------------------------------------------------


def test_the_hostile_jump_back_to_a_takeoff_at_zero_zero_is_reported_crossing() -> None:
    plan = read_flight_plan(HOSTILE / "jump00.waypoints")
    obstacles = read_obstacles(HOSTILE / "jump00.yaml")
    result = rewrite_mission(plan, obstacles)
    # The jump (seq 5) lands on the takeoff at 0, 0, which climbs where the vehicle is (over
    # item 4), so the next leg flies from item 4's position to item 2, diagonally through the
    # mast's zone. Before, the report said "0 of 1 obstacles on the route".
    leg = next(leg for leg in result.legs if leg.label == "1 -> 2 (jump 5)")
    assert leg.status is LegStatus.BLOCKED and leg.detected == ("mast-diag",)
    assert leg.route[0] == (plan.mission.item_at(4).x, plan.mission.item_at(4).y)
    warning = next(w for w in result.warnings if w.code == "jump-not-rewritten")
    assert "leg 1 -> 2 (jump 5) crosses obstacle(s) mast-diag" in warning.message
    assert "also reached this way on leg 1 -> 2," in warning.message  # the first pass, from home
    assert "1 leg(s) left crossing an obstacle" in format_report(result).splitlines()[0]
    assert _unreported(result, obstacles, Firmware.ARDUPILOT) == []


def test_a_jump_whose_target_is_another_jump_is_followed() -> None:
    plan = read_flight_plan(HOSTILE / "jump00.waypoints")
    items = list(plan.mission.items)
    # 5: DO_JUMP to 6, 6: DO_JUMP to 1 (the takeoff at 0, 0), then RTL.
    items[4] = items[4].with_changes(param1=6.0, param2=1.0)
    items.insert(5, do(177, 1, 1))
    mission = Mission(home=plan.mission.home, items=tuple(items))
    obstacles = read_obstacles(HOSTILE / "jump00.yaml")
    result = rewrite_mission(mission, obstacles)
    leg = next(leg for leg in result.legs if leg.label == "1 -> 2 (jump 5 -> 6)")
    assert leg.status is LegStatus.BLOCKED and leg.detected == ("mast-diag",)
    assert any("leg 1 -> 2 (jump 5 -> 6) crosses" in w.message for w in result.warnings)
    assert _unreported(result, obstacles, Firmware.ARDUPILOT) == []


# -- rules one by one ---------------------------------------------------------------------------


def at(x: float, y: float, alt: float = 20.0) -> MissionItem:
    lat, lon = FRAME.to_geodetic(x, y)
    return wp(lat, lon, alt)


def mast(name: str, x: float, y: float, half: float = 5.0) -> ObstacleSpec:
    lat, lon = FRAME.to_geodetic(x, y)
    return ObstacleSpec(id=name, shape=PointShape(lat, lon), half_size_m=half)


def mission(*items: MissionItem) -> Mission:
    return Mission(home=home_item(*HOME, 584.0), items=items)


TAKEOFF = MissionItem(command=22, frame=3, x=0.0, y=0.0, z=20.0)


def test_a_jump_to_a_do_item_flies_on_to_the_next_position() -> None:
    # 4: DO_JUMP (forever, ArduPilot) to 5, a DO_CHANGE_SPEED: the program runs it and flies on
    # to 6, from 3. Only that path steps from 5 into 6, so the detour goes right before 6,
    # after the DO item, as on any leg.
    m = mission(TAKEOFF, at(0, 100), at(100, 100), do(177, 5, -1), do(178, 1, 5), at(100, -100))
    obs = ObstacleSet(obstacles=(mast("m", 100, 0),))
    result = rewrite_mission(m, obs, autopilot=3)
    leg = next(leg for leg in result.legs if leg.label == "3 -> 6 (jump 4)")
    assert leg.status is LegStatus.REWRITTEN and [p.seq for p in leg.inserted] == [6, 7]
    assert [item.command for item in result.mission.items[3:5]] == [177, 178]
    assert _unreported(result, obs, Firmware.ARDUPILOT) == []


def test_repeat_zero_is_never_taken_and_a_missing_tag_ends_the_mission() -> None:
    m = mission(TAKEOFF, at(0, 100), do(177, 2, 0), do(601, 9, 1), at(100, 100))
    result = rewrite_mission(m, ObstacleSet(obstacles=(mast("far", 500, 500),)))
    assert [leg.label for leg in result.legs] == ["1 -> 2"]  # item 5 is never flown in sequence
    warning = next(w for w in result.warnings if w.code == "jump-unresolved")
    assert warning.seq == 4 and "tag 9, which no JUMP_TAG carries" in warning.message
    assert [gap.seq for gap in result.gaps] == [5]  # flown only when set there


def test_a_forever_cycle_with_no_nav_item_is_named() -> None:
    m = mission(TAKEOFF, at(0, 100), do(177, 4, -1), do(177, 3, -1), at(100, 100))
    result = rewrite_mission(m, ObstacleSet(obstacles=(mast("far", 500, 500),)), autopilot=3)
    warning = next(w for w in result.warnings if w.code == "jump-unresolved")
    assert "repeat forever around items 3..4, which hold no NAV item" in warning.message


def test_a_jump_tag_is_a_jump_to_the_lowest_matching_tag() -> None:
    m = mission(TAKEOFF, at(0, 100), do(600, 7), at(100, 100), do(600, 7), at(100, -100), do(601, 7, 1))
    result = rewrite_mission(m, ObstacleSet(obstacles=(mast("gate", 50, 100),)))
    jump = next(leg for leg in result.legs if leg.kind.value == "jump")
    assert (jump.from_seq, jump.to_seq, jump.via_seq) == (6, 4, 7)
    assert _unreported(result, ObstacleSet(obstacles=(mast("gate", 50, 100),)), Firmware.ARDUPILOT) == []


# -- the property -------------------------------------------------------------------------------

coordinate = st.integers(-200, 200).map(float)


@st.composite
def jump_missions(draw: st.DrawFn) -> Mission:
    """Takeoffs and loiters at 0, 0, waypoints, DO items, DO_JUMPs (to anything: positions, DO
    items, jumps, 0, 0 items; repeat -1, 0 or n), JUMP_TAGs and DO_JUMP_TAGs, RTL."""
    kinds = draw(
        st.lists(
            st.sampled_from(
                [
                    "wp",
                    "wp",
                    "wp",
                    "takeoff00",
                    "takeoffpos",
                    "loiter00",
                    "speed",
                    "jump",
                    "jump",
                    "tag",
                    "dotag",
                    "rtl",
                ]
            ),
            min_size=2,
            max_size=11,
        )
    )
    if draw(st.booleans()):
        kinds.insert(0, "takeoff00")
    tags = [1, 2]
    items: list[MissionItem | str] = []
    for kind in kinds:
        if kind == "wp":
            items.append(at(draw(coordinate), draw(coordinate), draw(st.sampled_from([10.0, 20.0, 40.0]))))
        elif kind == "takeoffpos":
            lat, lon = FRAME.to_geodetic(draw(coordinate), draw(coordinate))
            items.append(MissionItem(command=22, frame=3, x=lat, y=lon, z=20.0))
        elif kind == "takeoff00":
            items.append(
                MissionItem(command=22, frame=3, x=0.0, y=0.0, z=draw(st.sampled_from([10.0, 20.0])))
            )
        elif kind == "loiter00":
            items.append(MissionItem(command=18, frame=3, param1=1.0, x=0.0, y=0.0, z=20.0))
        elif kind == "speed":
            items.append(do(178, 1, 5))
        elif kind == "tag":
            items.append(do(600, draw(st.sampled_from(tags))))
        elif kind == "rtl":
            items.append(do(20))
        else:
            items.append(kind)  # filled in below, once the length is known
    n = len(items)
    done: list[MissionItem] = []
    for item in items:
        if item == "jump":
            done.append(do(177, draw(st.integers(1, n)), draw(st.sampled_from([-1, 0, 1, 2]))))
        elif item == "dotag":
            done.append(do(601, draw(st.sampled_from([*tags, 3])), draw(st.sampled_from([-1, 0, 1, 2]))))
        else:
            assert isinstance(item, MissionItem)
            done.append(item)
    return mission(*done)


@st.composite
def obstacle_sets(draw: st.DrawFn) -> ObstacleSet:
    specs = []
    for index in range(draw(st.integers(1, 5))):
        lat, lon = FRAME.to_geodetic(draw(coordinate), draw(coordinate))
        specs.append(
            ObstacleSpec(
                id=f"o{index}",
                shape=PointShape(lat, lon),
                half_size_m=float(draw(st.integers(3, 20))),
                height_m=draw(st.sampled_from([None, None, 15.0])),
            )
        )
    return ObstacleSet(obstacles=tuple(specs))


# Found against the old find_legs: the jump back to a takeoff at 0, 0 re-flies leg 1 -> 2 from
# item 2's own position, through the detour planned for the first pass from home.
_OLD_FAILURE = (
    mission(
        MissionItem(command=22, frame=3, x=0.0, y=0.0, z=10.0),
        wp(-35.36320692024159, 149.16523, 10.0),
        do(177, 1, -1),
    ),
    ObstacleSet(
        obstacles=(ObstacleSpec(id="o0", shape=PointShape(-35.36323396012085, 149.16523), half_size_m=3.0),)
    ),
)


# Found against plan_leg before its 3D check: the takeoff ends above a 15 m mast's zone, and the
# next leg descends through it to 10 m on PX4 (which flies to the takeoff's position): shown clear.
_CLIMB_FAILURE = (
    Mission(
        home=MissionItem(command=16, frame=0, x=-35.363261, y=149.16523, z=584.0),
        items=(
            MissionItem(command=22, frame=3, x=-35.36325198670697, y=149.16523, z=20.0),
            wp(-35.363261, 149.16523, 10.0),
            wp(-35.363261, 149.16523, 10.0),
            MissionItem(command=22, frame=3, x=-35.363261, y=149.16523, z=20.0),
            do(177, 1, -1),
        ),
    ),
    ObstacleSet(
        obstacles=(
            ObstacleSpec(id="o0", shape=PointShape(-35.36323396012085, 149.16523), half_size_m=3.0, height_m=15.0),
        ),
        safe_margin_m=1.0,
    ),
)


@example(*_CLIMB_FAILURE, None, "quicknav")
@example(*_OLD_FAILURE, 3, "quicknav")
@example(*_OLD_FAILURE, None, "quicknav")
@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(
    jump_missions(),
    obstacle_sets(),
    st.sampled_from([None, 3, 12]),
    st.sampled_from(["quicknav", "shortest"]),
)
def test_every_leg_flown_is_clear_or_named(
    mission: Mission, obstacles: ObstacleSet, autopilot, planner
) -> None:  # type: ignore[no-untyped-def]
    try:
        result = rewrite_mission(mission, obstacles, autopilot=autopilot, planner=planner)
    except (WaypointInObstacleError, NoPathError):
        assume(False)
        return
    firmwares = [] if autopilot == 12 else [Firmware.ARDUPILOT]
    if autopilot != 3 and not any(item.command == DO_JUMP_TAG for item in mission.items):
        firmwares += [Firmware.PX4_BOARD, Firmware.PX4_SITL]  # PX4 refuses DO_JUMP_TAG
    for firmware in firmwares:
        assert _unreported(result, obstacles, firmware) == []
    # And a second rewrite inserts nothing.
    assert (
        rewrite_mission(result.mission, obstacles, autopilot=autopilot, planner=planner).inserted_count == 0
    )


@pytest.mark.parametrize("jump_slots", [1, 15])
def test_the_simulator_honours_arduPilots_jump_counter_limit(jump_slots: int) -> None:
    # Two finite jumps; with one counter slot the second is never taken (ArduPilot's
    # get_jump_times_run returns AP_MISSION_JUMP_TIMES_MAX when _jump_tracking is full).
    m = mission(TAKEOFF, at(0, 100), do(177, 2, 1), at(100, 100), do(177, 4, 1), at(100, -100))
    home = m.home_position
    assert home is not None
    flown = [(leg.from_seq, leg.to_seq) for leg in fly(m, home=home, jump_slots=jump_slots)]
    expected = (
        [(1, 2), (2, 2), (2, 4), (4, 4), (4, 6)] if jump_slots == 15 else [(1, 2), (2, 2), (2, 4), (4, 6)]
    )
    assert flown == expected


def test_convert_states_the_autopilot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from quicknav_mav.cli import main
    from quicknav_mav.formats import write_flight_plan
    from quicknav_mav.mission.model import FlightPlan

    # A back-edge that repeats forever crosses a mast: rewritten before the DO_JUMP on
    # ArduPilot, only reported when the autopilot is not known (-1 may fall through on PX4).
    m = mission(TAKEOFF, at(0, 0), at(0, 200), at(100, 200), at(100, 0), do(177, 2, -1), at(50, -50))
    source = tmp_path / "loop.waypoints"
    write_flight_plan(source, FlightPlan(mission=m))
    yaml = tmp_path / "gate.yaml"
    lat, lon = FRAME.to_geodetic(50, 0)
    yaml.write_text(f"obstacles:\n  - {{id: gate, lat: {lat!r}, lon: {lon!r}, half_size_m: 5}}\n")
    assert main(["convert", str(source), "--obstacles", str(yaml), "--autopilot", "ardupilot"]) == 0
    assert "warning [jump-detour]" in capsys.readouterr().out
    assert main(["convert", str(source), "--obstacles", str(yaml)]) == 0
    out = capsys.readouterr().out
    assert "warning [jump-not-rewritten]" in out and "repeats forever only on ArduPilot" in out
    assert main(["convert", str(source), "--obstacles", str(yaml), "--autopilot", "px4"]) == 0
    assert "warning [jump-not-rewritten]" in capsys.readouterr().out
