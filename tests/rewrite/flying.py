"""Test helpers for planning for the flown path: random scenes, envelopes measured independently
of ``rewriting.flown``, and flying a rewritten mission through the kinematic models."""

from __future__ import annotations

import math
import random

from hypothesis import strategies as st

from quicknav_mav.flight import PathPoint, Vehicle, VehicleParams, flight_envelope, profile_of
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.geo.shapes import Box, Point2
from quicknav_mav.mission.legs import LegKind, find_legs
from quicknav_mav.mission.model import Mission
from quicknav_mav.mission.obstacles import ObstacleSet, ObstacleSpec, PointShape
from quicknav_mav.rewrite import RewriteResult
from tests.flight.kinematic_fixed_wing import fly_fixed_wing
from tests.flight.kinematic_px4_mc import fly_px4_mc
from tests.flight.kinematic_scurve import fly_scurve
from tests.rewrite.rows import home_item, wp

HOME = (-35.363261, 149.165230)
FRAME = LocalFrame(*HOME)


def scene(rng: random.Random, *, scale_m: float, obstacles: int = 3) -> tuple[Mission, ObstacleSet]:
    """A mission of 3 to 5 waypoints over ``scale_m`` metres and obstacles on its legs."""
    points = [(0.0, 0.0)]
    for _ in range(rng.randint(2, 4)):
        points.append((rng.uniform(-scale_m, scale_m), rng.uniform(-scale_m, scale_m)))
    items = tuple(wp(*FRAME.to_geodetic(x, y), 10.0) for x, y in points[1:])
    specs = []
    for k in range(obstacles):
        leg = rng.randrange(len(points) - 1)
        (ax, ay), (bx, by) = points[leg], points[leg + 1]
        t = rng.uniform(0.35, 0.65)
        x = ax + t * (bx - ax) + rng.uniform(-2, 2)
        y = ay + t * (by - ay) + rng.uniform(-2, 2)
        half = rng.uniform(1.0, max(1.5, scale_m / 25))
        if any(abs(px - x) < half + 3 and abs(py - y) < half + 3 for px, py in points):
            continue
        specs.append(ObstacleSpec(id=f"o{k}", shape=PointShape(*FRAME.to_geodetic(x, y)), half_size_m=half))
    return Mission(home=home_item(*HOME), items=items), ObstacleSet(obstacles=tuple(specs))


@st.composite
def scenes(draw: st.DrawFn, scale_m: float) -> tuple[Mission, ObstacleSet]:
    return scene(random.Random(draw(st.integers(0, 2**32 - 1))), scale_m=scale_m)


def seq_chains(mission: Mission, frame: LocalFrame) -> list[tuple[list[PathPoint], list[int]]]:
    """The mission's transit legs joined where one ends at the next one's start: the paths the
    vehicle flies without a jump in between, each point with the item fields its firmware may
    honour (a NAV_WAYPOINT's hold time and acceptance radius), and the seqs of the points."""

    def point(seq: int, lat: float, lon: float) -> PathPoint:
        local = Point2(*frame.to_local(lat, lon))
        if seq == 0:
            return PathPoint(local)
        item = mission.item_at(seq)
        if item.command != 16:
            return PathPoint(local)
        return PathPoint(local, hold_s=item.param1 or 0.0, radius_m=item.param2 or 0.0)

    out: list[tuple[list[PathPoint], list[int]]] = []
    last_to: int | None = None
    for leg in find_legs(mission).legs:
        start = point(leg.from_seq, leg.start.lat_deg, leg.start.lon_deg)
        end = point(leg.to_seq, leg.end.lat_deg, leg.end.lon_deg)
        if leg.kind is LegKind.TRANSIT and out and last_to == leg.from_seq:
            out[-1][0].append(end)
            out[-1][1].append(leg.to_seq)
        else:
            out.append(([start, end], [leg.from_seq, leg.to_seq]))
        last_to = leg.to_seq
    return [(c, seqs) for c, seqs in out if len(c) > 2 or c[0].point != c[-1].point]


def chains(mission: Mission, frame: LocalFrame) -> list[list[PathPoint]]:
    """The paths of ``seq_chains``, without their seqs."""
    return [c for c, _ in seq_chains(mission, frame)]


def envelope_clearance(result: RewriteResult, params: VehicleParams) -> list[float]:
    """The distance of every leg of every flown chain of the rewritten mission to the nearest
    safe zone, measured with ``flight_envelope`` directly (not with ``rewriting.flown``)."""
    assert result.frame is not None
    profile = profile_of(params)
    out = []
    for chain in chains(result.mission, result.frame):
        envelope = flight_envelope(chain, profile)
        for leg in range(envelope.leg_count()):
            out.append(
                min((envelope.leg_distance_to_box(leg, z.box) for z in result.zones), default=math.inf)
            )
    return out


def flown_margins(
    result: RewriteResult, vehicle: Vehicle, params: VehicleParams
) -> list[tuple[float, float]]:
    """Fly every chain of the rewritten mission with the kinematic model: per chain, (how close
    its recorded track comes to the zones that block at any height, the least it may come
    according to the report: the smallest flown clearance reported for the legs it flies, or
    the requested clearance when that is smaller)."""
    assert result.frame is not None and result.flight is not None
    clearance = result.settings.clearance_m
    zones = [z for z in result.zones if z.height_m is None]
    out = []
    for chain, seqs in seq_chains(result.mission, result.frame):
        flown = set(seqs)
        bound = clearance
        for outcome, leg in zip(result.legs, result.flight.legs, strict=True):
            members = {outcome.new_from_seq, outcome.new_to_seq, *(p.seq for p in outcome.inserted)}
            if leg is not None and leg.min_clearance_m is not None and members & flown:
                bound = min(bound, leg.min_clearance_m)
        track = fly(vehicle, params, chain)
        closest = min((box_distance(p, z.box) for p in track for z in zones), default=math.inf)
        out.append((closest, bound))
    return out


def box_distance(point: tuple[float, float], box: Box) -> float:
    """Signed distance from a point to a box: negative inside, by its depth."""
    x, y = point
    dx = max(box.xmin - x, 0.0, x - box.xmax)
    dy = max(box.ymin - y, 0.0, y - box.ymax)
    if dx == 0 and dy == 0:
        return -min(x - box.xmin, box.xmax - x, y - box.ymin, box.ymax - y)
    return math.hypot(dx, dy)


def fly(vehicle: Vehicle, params: VehicleParams, path: list[PathPoint]) -> list[tuple[float, float]]:
    """Fly ``path`` with the test-side kinematic model of ``vehicle`` (its parameters); a
    Copter stops where a point has a hold time of 1 s or more."""
    # A point on top of the last one (a takeoff at home) is reached at once: no leg to fly.
    kept = [p for k, p in enumerate(path) if k == 0 or p.point != path[k - 1].point]
    holds = {i for i, p in enumerate(kept) if p.hold_s >= 1}
    path = kept
    points = [(p.point.x, p.point.y) for p in path]
    profile = profile_of(params)
    if vehicle in (Vehicle.COPTER, Vehicle.ROVER):
        return fly_scurve(
            points,
            radius=profile.radius_m,  # type: ignore[union-attr]
            speed=profile.speed_m_s,  # type: ignore[union-attr]
            accel=profile.accel_m_s2,  # type: ignore[union-attr]
            jerk=profile.jerk_m_s3,  # type: ignore[union-attr]
            tj=profile.jerk_ramp_s,  # type: ignore[union-attr]
            # Rover's corner acceleration is its WP_ACCEL; Copter 4.5+ allows twice the leg's
            accel_corner=profile.accel_m_s2 if vehicle is Vehicle.ROVER else None,  # type: ignore[union-attr]
            holds=holds,
        )
    if vehicle is Vehicle.PX4_MC:
        return fly_px4_mc(
            points,
            acceptance=params.value("NAV_ACC_RAD"),
            cruise=params.value("MPC_XY_CRUISE"),
            accel=params.value("MPC_ACC_HOR"),
            jerk=params.value("MPC_JERK_AUTO"),
            traj_p=params.value("MPC_XY_TRAJ_P"),
        )
    if vehicle is Vehicle.PX4_FW:
        return fly_fixed_wing(
            points,
            law="npfg",
            speed=params.value("FW_AIRSPD_TRIM"),
            period=params.value("NPFG_PERIOD"),
            damping=params.value("NPFG_DAMPING"),
            roll_limit_deg=params.value("FW_R_LIM"),
            radius=params.value("NAV_ACC_RAD"),
        )
    assert vehicle is Vehicle.PLANE
    return fly_fixed_wing(
        points,
        law="l1",
        speed=params.value("AIRSPEED_CRUISE"),
        period=params.value("NAVL1_PERIOD"),
        damping=params.value("NAVL1_DAMPING"),
        roll_limit_deg=params.value("ROLL_LIMIT_DEG"),
        radius=params.value("WP_RADIUS"),
    )


def warned_and_named(result: RewriteResult) -> set[int]:
    """The seqs ``flown-clearance`` warnings name; asserts every leg the flight summary finds
    too close is among them (never falsely clear)."""
    assert result.flight is not None
    warned = {w.seq for w in result.warnings if w.code == "flown-clearance"}
    for outcome, leg in zip(result.legs, result.flight.legs, strict=True):
        if leg is not None and not leg.ok:
            assert outcome.to_seq in warned  # never falsely clear
    return {seq for seq in warned if seq is not None}
