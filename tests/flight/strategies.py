"""Hypothesis strategies for flown paths: polylines with corners of every sharpness, and each
firmware's parameters over the ranges the issue names (and around them)."""

from __future__ import annotations

import math

from hypothesis import strategies as st


@st.composite
def polylines(
    draw: st.DrawFn, *, min_leg_m: float, max_leg_m: float, corners: int = 3, max_turn_deg: float = 172.0
) -> list[tuple[float, float]]:
    """A path of ``corners + 2`` points: legs ``min_leg_m``..``max_leg_m`` long, each corner a
    heading change of up to ``max_turn_deg`` either way (rounded to 1 mm)."""
    heading = draw(st.floats(0, 2 * math.pi))
    points = [(0.0, 0.0)]
    for k in range(corners + 1):
        if k:
            heading += math.radians(draw(st.floats(-max_turn_deg, max_turn_deg)))
        length = draw(st.floats(min_leg_m, max_leg_m))
        x, y = points[-1]
        points.append((round(x + length * math.cos(heading), 3), round(y + length * math.sin(heading), 3)))
    return points


@st.composite
def detour_paths(draw: st.DrawFn, *, speed_m_s: float) -> list[tuple[float, float]]:
    """A path shaped like a rewritten mission: long legs (3-15 s of flight) joined by clusters
    of one to three avoidance points a sidestep of up to 40 m off the line and 2-40 m apart,
    each cluster followed by a turn of up to 120 degrees (rounded to 1 mm)."""
    heading = draw(st.floats(0, 2 * math.pi))
    points = [(0.0, 0.0)]

    def step(forward: float, side: float) -> None:
        x, y = points[-1]
        cos, sin = math.cos(heading), math.sin(heading)
        points.append((x + forward * cos - side * sin, y + forward * sin + side * cos))

    for _ in range(draw(st.integers(1, 3))):
        step(draw(st.floats(3 * speed_m_s, 15 * speed_m_s)), 0.0)
        for _ in range(draw(st.integers(1, 3))):
            step(draw(st.floats(2, 40)), draw(st.floats(-40, 40)))
        heading += math.radians(draw(st.floats(-120, 120)))
    step(draw(st.floats(3 * speed_m_s, 15 * speed_m_s)), 0.0)
    return [(round(x, 3), round(y, 3)) for x, y in points]


copter_params = st.fixed_dictionaries(
    {
        "WPNAV_RADIUS": st.floats(50, 1000),  # 0.5 to 10 m, in cm
        "WPNAV_SPEED": st.floats(200, 1500),
        "WPNAV_ACCEL": st.floats(100, 500),
        "WPNAV_JERK": st.floats(0.5, 5),
        "ATC_INPUT_TC": st.floats(0.05, 0.5),
    }
)

rover_params = st.fixed_dictionaries(
    {
        "WP_RADIUS": st.floats(0.5, 5),
        "TURN_RADIUS": st.floats(0, 3),
        "WP_SPEED": st.floats(0.5, 5),
        "WP_ACCEL": st.floats(0.5, 3),
        "WP_JERK": st.just(0.0) | st.floats(0.5, 5),  # 0: the firmware uses the acceleration
    }
)

# The acceleration-to-jerk ratio is kept at 1.5 s or less (the default is 0.75 s): beyond it
# the test-side model's jerk-limited velocity loop oscillates along a leg, which PX4's
# planned (not fed back) velocity profile does not.
px4_mc_params = st.floats(2, 5).flatmap(
    lambda accel: st.fixed_dictionaries(
        {
            "NAV_ACC_RAD": st.floats(1, 20),
            "MPC_XY_CRUISE": st.floats(2, 12),
            "MPC_ACC_HOR": st.just(accel),
            "MPC_JERK_AUTO": st.floats(max(2.0, accel / 1.5), 10),
            "MPC_XY_TRAJ_P": st.floats(0.3, 1.0),
        }
    )
)

plane_params = st.fixed_dictionaries(
    {
        "AIRSPEED_CRUISE": st.floats(12, 30),
        "NAVL1_PERIOD": st.floats(12, 25),
        "NAVL1_DAMPING": st.floats(0.6, 0.9),
        "ROLL_LIMIT_DEG": st.floats(30, 55),
        "WP_RADIUS": st.floats(20, 150),
    }
)

px4_fw_params = st.fixed_dictionaries(
    {
        "FW_AIRSPD_TRIM": st.floats(12, 30),
        "NPFG_PERIOD": st.floats(8, 15),
        "NPFG_DAMPING": st.floats(0.6, 0.9),
        "FW_R_LIM": st.floats(35, 60),
        "NAV_ACC_RAD": st.floats(5, 30),
    }
)
