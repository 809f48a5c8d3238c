"""Where a fixed-wing aircraft flies at a corner: ArduPlane's L1 and PX4's NPFG, bounded.

Layer: core (flight). Imports ``geo`` and this package only.

Firmware:

* **Where the turn starts.** ArduPlane starts the next leg when the aircraft is within the
  acceptance distance of the waypoint or crosses the line through it square to the leg
  (``Plane::verify_nav_wp``): the item's acceptance radius when set, else
  ``AP_L1_Control::turn_distance``, min(WP_RADIUS, L1 distance) scaled down linearly for turns
  under 90 degrees. PX4 uses max(NAV_ACC_RAD, NPFG's switch distance)
  (``Navigator::get_acceptance_radius``, ``NPFG::switchDistance``). The model's switch point S
  lies that far before W on the incoming leg (or at W).
* **How tight it turns.** The lateral acceleration is the guidance law's demand, capped by the
  bank limit: L1 asks at most 4 zeta^2 V^2 / L1 (``AP_L1_Control::update_waypoint``), NPFG at
  most 4 pi zeta / T * V (``NPFG::pGain``, ``lateralAccel``), and the bank limit allows
  g tan(limit) (``nav_roll_cd``, ``NPFG::updateRollSetpoint``). The tightest turn is therefore
  rho = max(V^2 / (g tan(limit)), the guidance's saturated radius); the demand falls as the
  heading comes round, so the turn is modelled as arcs of radius rho to ``WIDEST`` * rho, and,
  for a corner under 90 degrees, to rho / sin(theta) (the demand is the saturated one times
  the sine of the heading error it starts from).
* **Where it ends up.** An arc of radius rho from S turning through theta ends at
  Q = S + rho (sin theta u1 + (1 - cos theta) n): outside the next leg by
  rho (1 - cos theta) - d sin theta when the turn started too late (d < rho tan(theta / 2)).
  From there the guidance converges onto the leg: the offset stays within a band of its own
  size on its side as far as the next waypoint, and swings to the other side by at most
  ``SWING`` of it.
* **Gentle corners** (under 30 degrees) barely change the demand: the aircraft may also hold
  its heading for the roll lag and about one guidance distance past W, then converge back.
* **Legs it skips** (``skips``): a next leg no longer than the switch distance at its end
  plus the roll lag is over as soon as it begins. ArduPlane then turns towards the later legs'
  lines (arcs towards their directions, the swing past them, the linear loop's excursion
  across them), as one turn while the heading changes add up to 135 degrees at most.
* **Reached still turning** (the last corner's turning piece reaches past this one's switch
  point along the leg): a heading error of up to the last turn either way, so the turn is
  also flown from headings that far off the leg.
* **Corners it cannot fly as turns** (a heading change over 135 degrees, alone or with the
  last corner's while still turning from it; a skip PX4 makes, or one onto more than 135
  degrees): the aircraft may loop either way, so the bound is the circle of the switch
  distance plus a full turning circle around W, and its hull with the next waypoint. A loop
  reached while still in the last one is the same manoeuvre: its own size, joined to the last
  one's circle (the offset one loop hands on is not added to the next, or the loops would
  grow along every cluster of corners).
"""

from __future__ import annotations

import math

from ..geo.shapes import Point2
from .polygons import ConvexPolygon
from .profiles import GRAVITY_M_S2, FixedWingProfile
from .skips import Ahead, foot
from .turns import STRAIGHT_RAD, Turn, turn_at

__all__ = [
    "CLOSING",
    "LINEAR_MARGIN",
    "ROLL_LAG_S",
    "SHARPEST_RAD",
    "SWING",
    "WIDEST",
    "fixed_wing_regions",
    "turn_radius_m",
]

# The widest arc of a turn, as a multiple of the tightest one. The guidance's demand is full
# while the heading error is large and falls as it comes round; 2 covers the turns the
# test-side L1 and NPFG models fly for speeds of 12-30 m/s, periods 8-25 s and bank limits
# 30-60 degrees (tests/flight), with the linear loop's excursion (``LINEAR_MARGIN``) for the
# gentler corners, where the demand is never saturated.
WIDEST = 2.0

# The roll loop's time constant: ArduPlane RLL2SRV_TCONST and PX4 NPFG_ROLL_TC, both 0.5 s by
# default.
ROLL_LAG_S = 0.5

# Under this heading change (radians) a corner also gets the straight-on piece.
GENTLE_RAD = math.radians(30)

# The linear loop's excursion after a corner under 90 degrees, times this: 1.25 covers the
# test-side models' tracks (their worst is 1.1 times the linear figure, at 10-20 degrees).
LINEAR_MARGIN = 1.25

# Past this heading change (radians) a turn is treated as a possible loop either way.
SHARPEST_RAD = math.radians(135)

# How far the return onto the next leg swings past it, as a share of the offset it starts
# from. Linear theory gives exp(-pi zeta / sqrt(1 - zeta^2)), under 10 % for zeta >= 0.6; the
# capture from a large offset (L1 heads in at 45 degrees) and the roll lag swing further.
SWING = 0.75


def turn_radius_m(profile: FixedWingProfile, speed_m_s: float) -> float:
    """The tightest turn the guidance flies at ``speed_m_s``, metres."""
    bank = speed_m_s**2 / (GRAVITY_M_S2 * math.tan(math.radians(profile.roll_limit_deg)))
    if profile.law == "l1":
        guidance = profile.guidance_distance_m(speed_m_s) / (4 * profile.damping**2)
    else:
        guidance = speed_m_s * profile.period_s / (4 * math.pi * profile.damping)
    return max(bank, guidance)


def _arc_points(turn: Turn, start: Point2, radius: float) -> list[Point2]:
    """The polygon circumscribing the arc of ``radius`` from ``start`` turning through the
    corner's angle (its vertices are tangent intersections, so it contains the arc)."""
    n_in = turn.inner_normal_in()
    u1 = turn.u1
    steps = max(2, math.ceil(turn.turn_rad / (math.pi / 8)))
    delta = turn.turn_rad / steps
    grow = 1.0 / math.cos(delta / 2)
    cx = start.x + radius * n_in[0]
    cy = start.y + radius * n_in[1]
    points = [start]
    for k in range(steps):
        phi = (k + 0.5) * delta
        rx = radius * (math.sin(phi) * u1[0] - math.cos(phi) * n_in[0])
        ry = radius * (math.sin(phi) * u1[1] - math.cos(phi) * n_in[1])
        points.append(Point2(cx + grow * rx, cy + grow * ry))
    end = turn.turn_rad
    points.append(
        Point2(
            cx + radius * (math.sin(end) * u1[0] - math.cos(end) * n_in[0]),
            cy + radius * (math.sin(end) * u1[1] - math.cos(end) * n_in[1]),
        )
    )
    return points


_CIRCLE_SIDES = 16


def _circle(center: Point2, radius: float) -> list[Point2]:
    """A 16-gon circumscribing the circle of ``radius`` around ``center``."""
    grow = radius / math.cos(math.pi / _CIRCLE_SIDES)
    step = 2 * math.pi / _CIRCLE_SIDES
    return [
        Point2(center.x + grow * math.cos(k * step), center.y + grow * math.sin(k * step))
        for k in range(_CIRCLE_SIDES)
    ]


# How fast, at least, an aircraft far off its leg closes on it, as a share of the distance it
# flies: L1 captures at up to 45 degrees (``AP_L1_Control::update_waypoint``: Nu1 capped at
# asin(0.7071)), NPFG heads straight at a path more than its track error bound away
# (``NPFG::bearingVec``); 0.5 leaves room for turning onto that heading.
CLOSING = 0.5


def _settling_m(profile: FixedWingProfile, speed_m_s: float, offset_m: float) -> float:
    """How far an aircraft ``offset_m`` off its leg flies before the offset has died out: the
    capture at CLOSING of the distance down to the guidance distance, then one guidance period
    of the linear loop (whose first swing past the leg comes within it)."""
    capture = max(offset_m - profile.guidance_distance_m(speed_m_s), 0.0) / CLOSING
    return capture + speed_m_s * profile.period_s


def _left_m(profile: FixedWingProfile, speed_m_s: float, offset_m: float, run_m: float) -> float:
    """How far off its leg an aircraft ``offset_m`` off it may still be after ``run_m`` metres:
    all of it until it has settled (``_settling_m``); from then on the linear loop's envelope,
    at most min(offset, guidance distance) exp(-zeta omega t) / sqrt(1 - zeta^2) with t the
    time since, times LINEAR_MARGIN."""
    settle = _settling_m(profile, speed_m_s, offset_m)
    if run_m <= settle:
        return offset_m
    zeta = min(max(profile.damping, 0.05), 0.999)
    omega = 2 * math.pi / profile.period_s
    decay = (
        LINEAR_MARGIN * math.exp(-zeta * omega * (run_m - settle) / speed_m_s) / math.sqrt(1 - zeta * zeta)
    )
    return min(offset_m, min(offset_m, profile.guidance_distance_m(speed_m_s)) * decay)


def _balloon(turn: Turn, radius: float, far_radius: float) -> ConvexPolygon:
    """The circle of ``radius`` around W and, on the next waypoint, the circle of
    ``far_radius``: an aircraft that loops may still be converging onto the leg when it
    reaches B."""
    far = turn.point(ahead_m=turn.length_out_m)
    return ConvexPolygon.hull_of(_circle(turn.w, radius) + _circle(far, far_radius))


def fixed_wing_regions(
    profile: FixedWingProfile,
    turn: Turn,
    *,
    speed_m_s: float,
    item_radius_m: float,
    carried: tuple[ConvexPolygon, ...],
    offset_in_m: float = 0.0,
    run_in_m: float | None = None,
    ahead: Ahead | None = None,
    carried_turn_rad: float = math.pi,
) -> tuple[tuple[ConvexPolygon, ...], float]:
    """The pieces a fixed-wing aircraft may occupy at ``turn``, beyond the legs.

    Args:
        profile: ArduPlane L1 or PX4 NPFG guidance numbers.
        turn: the corner.
        speed_m_s: the faster of the two legs' speeds (ground speed).
        item_radius_m: the waypoint's param2 (0: none).
        carried: the previous corner's turning piece (where the aircraft may still be turning).
        offset_in_m: how far off the incoming leg the aircraft may still be when it gets here
            (the previous corner's return has not always died out).
        run_in_m: how far the path runs straight into W (the incoming leg and any legs before
            it on the same line); by default the incoming leg.
        ahead: the legs past W the aircraft accepts at once (``envelope``); by default the
            outgoing leg is taken as skipped onto a reversal.
        carried_turn_rad: the heading change of the corner ``carried`` comes from (by default
            taken as a full reversal).

    Returns:
        The pieces (the turning piece first, when there is one), and how far off the outgoing
        leg the aircraft may still be at its end.
    """
    e_in = max(offset_in_m, 0.0)
    far = turn.point(ahead_m=turn.length_out_m)
    if turn.turn_rad < STRAIGHT_RAD:
        if e_in <= 0:
            return (), 0.0
        # Straight on: the previous corner's return carries on along this leg (on either side:
        # a straight corner has no inner side, so the leg's left normal is used).
        nx, ny = -turn.u2[1] * e_in, turn.u2[0] * e_in
        band = [Point2(p.x + sign * nx, p.y + sign * ny) for p in (turn.w, far) for sign in (1.0, -1.0)]
        return (ConvexPolygon.hull_of(band),), e_in
    # ArduPlane moves on to W's leg only at the previous waypoint, so its switch point is on
    # the incoming leg. PX4 accepts a waypoint as soon as it is within the switch distance, so
    # through straight-on waypoints it may switch (and start turning) further back on the line.
    run = turn.length_in_m if run_in_m is None or profile.law == "l1" else max(run_in_m, turn.length_in_m)
    d = min(profile.switch_distance_m(speed_m_s, turn.turn_rad, item_radius_m), run)
    tightest = turn_radius_m(profile, speed_m_s)
    widest = WIDEST * tightest
    # Still turning from the last corner when it reaches this one's switch point: the last
    # corner's turning piece reaches past S along the incoming leg.
    still_turning = any(region.area_m2 > 0 and _reach_along_m(region, turn) > -d for region in carried)
    # Still finishing a gentle corner (under 30 degrees) is a heading error of that much, not a
    # reason to loop: the turn is flown as one that much sharper.
    # Still finishing a sharper one is a heading error of up to that much either way at S: the
    # turn is flown from headings that far off the leg, unless both together make a reversal.
    previous_busy = (
        still_turning and carried_turn_rad >= GENTLE_RAD and (carried_turn_rad + turn.turn_rad > SHARPEST_RAD)
    )
    heading_error = carried_turn_rad if still_turning else 0.0
    # A next leg shorter than two widest turning circles leaves no room to settle after a real
    # turn; after a gentle one (under 30 degrees) the aircraft is all but on it, unless the leg
    # is so short that it is accepted at once (the switch distance and the roll lag).
    # A leg so short that the aircraft accepts its end at once (within the switch distance and
    # the roll lag) makes it head for the legs after it. After gentle corners (under 30 degrees
    # together) that is one turn that much sharper, towards those legs' lines; otherwise the
    # aircraft may have to loop.
    skips = ahead if ahead is not None else Ahead(skipped=True, turn_rad=math.pi, lines=())
    # (ArduPlane only: PX4's switch distance, tens of metres, skips a whole cluster of avoidance
    # points at once, and the test-side NPFG model cuts across them by more than this bounds.)
    gentle_skip = skips.skipped and profile.law == "l1" and turn.turn_rad + skips.turn_rad <= SHARPEST_RAD
    cramped = skips.skipped and not gentle_skip
    aims: list[Point2] = []  # where on the later legs' lines it may head
    aimed = 0.0  # how far from B those lines run
    if gentle_skip:
        heading_error += skips.turn_rad
        for a, b in skips.lines:
            aims.extend(foot(p, a, b) for p in (turn.along_in(d), turn.w, far))
            on_line = foot(far, a, b)
            aimed = max(aimed, math.hypot(on_line.x - far.x, on_line.y - far.y))
    if turn.turn_rad > SHARPEST_RAD or cramped or previous_busy:
        # A turn the aircraft cannot fly as a turn: a reversal, a next leg shorter than its
        # turning circle, or a corner it reaches still turning from the last one. It may loop
        # either way (L1 keeps the side it first chose, ``_prevent_indecision``): anywhere
        # within its switch distance plus a full turning circle of W, then on to B.
        # Reached while still in the last corner's loop, this is the same manoeuvre: the loop
        # is its own size around W, and the last one's circle stays part of it. Adding the
        # offset the last loop hands on would grow the loops along every cluster of corners.
        in_loop = still_turning and any(_is_loop(region) for region in carried)
        radius = d + 2 * widest + speed_m_s * ROLL_LAG_S + (0.0 if previous_busy or in_loop else e_in)
        # The loop itself goes first: it is where the aircraft may still be turning when it
        # reaches the next corner (the hull with B's circle is only converging onto the leg).
        loop = ConvexPolygon.hull_of(_circle(turn.w, radius))
        joined = tuple(ConvexPolygon.hull_of([*region.ring, *loop.ring]) for region in carried if in_loop)
        far_radius = _left_m(profile, speed_m_s, SWING * radius, max(turn.length_out_m - radius, 0.0))
        return (loop, _balloon(turn, radius, far_radius), *joined), far_radius
    # The bank builds through the roll loop's lag, so the turn itself begins between the switch
    # point and ROLL_LAG_S of flight later (past W when the switch is that close to it), from
    # wherever within the incoming offset the aircraft is.
    starts = [
        turn.along_in(back, inner_m=side)
        for back in (d, d - speed_m_s * ROLL_LAG_S)
        for side in ((0.0, e_in, -e_in) if e_in > 0 else (0.0,))
    ]
    variants = _headings(turn, carried_turn_rad if still_turning and carried_turn_rad >= GENTLE_RAD else 0.0)
    arcs = [
        (variant, start, radius)
        for variant in variants
        for start in starts
        for radius in _radii(variant, tightest, widest)
    ]
    turn_points: list[Point2] = [turn.w]
    if turn.turn_rad < math.pi / 2:
        # The guidance follows the next leg's line, not its segment: switched d before W, the
        # aircraft may first ease towards that line where it runs outside the corner, d sin(theta)
        # off the incoming leg at S.
        turn_points.append(turn.along_in(d, inner_m=-d * turn.sin_turn - e_in))
    turn_points.extend(aims)
    # Heading for a later leg's line, it turns towards that line's direction instead.
    for a, b in skips.lines if gentle_skip else ():
        length = math.hypot(b.x - a.x, b.y - a.y)
        towards = turn_at(
            turn.along_in(turn.length_in_m),
            turn.w,
            Point2(turn.w.x + (b.x - a.x) / length, turn.w.y + (b.y - a.y) / length),
        )
        if towards is None or towards.turn_rad < STRAIGHT_RAD:
            continue
        nx, ny = -(b.y - a.y) / length, (b.x - a.x) / length
        # It moves on to that line within the switch distance of the line's start, so up to
        # that much further back than S.
        early = min(d + math.hypot(a.x - turn.w.x, a.y - turn.w.y), run)
        sides = (0.0, e_in, -e_in) if e_in > 0 else (0.0,)
        for start in starts + [turn.along_in(early, inner_m=side) for side in sides]:
            for radius in _radii(towards, tightest, widest):
                arc = _arc_points(towards, start, radius)
                turn_points.extend(arc)
                # ... and swings past that line by SWING of where it arrives off it.
                end = arc[-1]
                on_line = foot(end, a, b)
                aims.append(
                    Point2(on_line.x + SWING * (on_line.x - end.x), on_line.y + SWING * (on_line.y - end.y))
                )
        # Below the bank limit, the linear loop's excursion across that line.
        excursion = _linear_excursion_m(profile, speed_m_s, min(towards.turn_rad, math.pi / 2))
        for p in (turn.w, far):
            on_line = foot(p, a, b)
            aims.extend(
                Point2(on_line.x + sign * excursion * nx, on_line.y + sign * excursion * ny)
                for sign in (1.0, -1.0)
            )
    for variant, start, radius in arcs:
        turn_points.extend(_arc_points(variant, start, radius))
    pieces = [ConvexPolygon.hull_of(turn_points)]
    # After the turn: from each arc's end, the guidance's return onto the next leg, which
    # swings past it by at most SWING of the offset it starts from and may not have died out
    # by B.
    n_in = turn.inner_normal_out()
    post: list[Point2] = [turn.w, far]
    residual = 0.0
    for variant, start, radius in arcs:
        end = _arc_points(variant, start, radius)[-1]
        along = (end.x - turn.w.x) * turn.u2[0] + (end.y - turn.w.y) * turn.u2[1]
        offset = (end.x - turn.w.x) * n_in[0] + (end.y - turn.w.y) * n_in[1]  # + inside, - outside
        side = 1.0 if offset >= 0 else -1.0
        size = abs(offset)
        swing = SWING * size
        post.append(end)
        post.append(turn.point(ahead_m=along, inner_m=-side * swing))
        # The return dies out along a long enough leg: the band keeps its width until the
        # aircraft has settled, then narrows to what is left at B.
        settled = along + _settling_m(profile, speed_m_s, size)
        left = _left_m(profile, speed_m_s, size, turn.length_out_m - along)
        if left < size:
            residual = max(residual, left)
            post.append(turn.point(ahead_m=settled, inner_m=side * size))
            post.append(turn.point(ahead_m=settled, inner_m=-side * swing))
            post.append(turn.point(ahead_m=turn.length_out_m, inner_m=side * left))
            post.append(turn.point(ahead_m=turn.length_out_m, inner_m=-side * left))
            continue
        residual = max(residual, size, swing)
        post.append(turn.point(ahead_m=turn.length_out_m, inner_m=side * size))
        post.append(turn.point(ahead_m=turn.length_out_m, inner_m=-side * swing))
    if turn.turn_rad < math.pi / 2:
        # Below the bank limit the guidance behaves as the linear second-order loop it is tuned
        # as: a heading error theta is a lateral speed V sin(theta) across the new leg, and the
        # loop, of natural frequency 2 pi / period and damping zeta, carries the aircraft out
        # by at most V sin(theta) / omega exp(-zeta phi / sqrt(1 - zeta^2)),
        # phi = atan(sqrt(1 - zeta^2) / zeta), before it comes back (LINEAR_MARGIN on top).
        excursion = _linear_excursion_m(profile, speed_m_s, min(turn.turn_rad + heading_error, math.pi / 2))
        post.append(turn.point(inner_m=-excursion))
        left = _left_m(profile, speed_m_s, excursion, turn.length_out_m)
        if left < excursion:
            settled = _settling_m(profile, speed_m_s, excursion)
            post.append(turn.point(ahead_m=settled, inner_m=-excursion))
            post.append(turn.point(ahead_m=settled, inner_m=SWING * excursion))
        post.append(turn.point(ahead_m=turn.length_out_m, inner_m=-left))
        post.append(turn.point(ahead_m=turn.length_out_m, inner_m=min(SWING * excursion, left)))
        residual = max(residual, left)
    post.extend(aims)
    residual = max(residual, aimed)
    pieces.append(ConvexPolygon.hull_of(post))
    if turn.turn_rad < GENTLE_RAD:
        # A gentle corner barely moves the demand: the aircraft may hold its heading for the roll
        # lag and about one guidance distance past W before it is back on the leg.
        past_m = speed_m_s * ROLL_LAG_S + profile.guidance_distance_m(speed_m_s)
        pieces.append(
            ConvexPolygon.hull_of(
                [
                    turn.w,
                    turn.along_in(-past_m),
                    turn.point(
                        ahead_m=min(turn.length_out_m, past_m + profile.guidance_distance_m(speed_m_s))
                    ),
                ]
            )
        )
    return tuple(pieces), residual


def _linear_excursion_m(profile: FixedWingProfile, speed_m_s: float, turn_rad: float) -> float:
    omega = 2 * math.pi / profile.period_s
    zeta = min(max(profile.damping, 0.05), 0.999)  # a smaller damping only overstates it
    root = math.sqrt(1 - zeta * zeta)
    peak = math.exp(-zeta * math.atan2(root, zeta) / root)
    return LINEAR_MARGIN * speed_m_s * math.sin(turn_rad) / omega * peak


def _radii(turn: Turn, tightest: float, widest: float) -> tuple[float, float]:
    """The tightest and widest arcs of ``turn``. A gentle corner is turned gently: the demand
    is the saturated one times sin(heading error), so the arc may be as wide as the tightest
    one over sin(theta)."""
    gentle = tightest / max(turn.sin_turn, 1e-3) if turn.turn_rad < math.pi / 2 else widest
    return tightest, max(widest, gentle)


def _headings(turn: Turn, error_rad: float) -> list[Turn]:
    """``turn``, and where the aircraft reaches it up to ``error_rad`` off the incoming leg's
    heading either way, the same corner as turned from those headings."""
    out = [turn]
    if error_rad <= 0:
        return out
    for sign in (1.0, -1.0):
        c, s = math.cos(sign * error_rad), math.sin(sign * error_rad)
        ux = c * turn.u1[0] - s * turn.u1[1]
        uy = s * turn.u1[0] + c * turn.u1[1]
        before = Point2(turn.w.x - ux * turn.length_in_m, turn.w.y - uy * turn.length_in_m)
        variant = turn_at(before, turn.w, turn.point(ahead_m=turn.length_out_m))
        if variant is not None and variant.turn_rad >= STRAIGHT_RAD:
            out.append(variant)
    return out


def _is_loop(region: ConvexPolygon) -> bool:
    """True for a loop's circle (``_circle``): its vertices all equally far from their mean."""
    if len(region.ring) != _CIRCLE_SIDES:
        return False
    cx = sum(x for x, _ in region.ring) / _CIRCLE_SIDES
    cy = sum(y for _, y in region.ring) / _CIRCLE_SIDES
    radii = [math.hypot(x - cx, y - cy) for x, y in region.ring]
    return max(radii) - min(radii) <= 1e-6 * max(max(radii), 1.0)


def _reach_along_m(region: ConvexPolygon, turn: Turn) -> float:
    """How far past W, along the incoming leg, ``region`` reaches (negative: short of W)."""
    ux, uy = turn.u1
    wx, wy = turn.w.x, turn.w.y
    return max((x - wx) * ux + (y - wy) * uy for x, y in region.ring)
