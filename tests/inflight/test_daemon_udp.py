"""The in-flight cases over loopback UDP, on real time with the mock sped up (``--speedup``)
and 10 % of the companion link's frames lost both ways, the re-upload included.

The cases that upload, (a) an obstacle ahead (the mock at ``--speedup 3``) and (b) on the
current leg (``--speedup 2``: the vehicle is 86 m, at 40 m/s about 2 s, from the new zone when
it appears), for ArduPilot Copter and Plane and PX4; (c) and (d), which upload nothing, run with
loss on the fake clock in ``test_daemon_fake``. Each run flies 13-22 s.
"""

from __future__ import annotations

import pytest

from .checks import check_case
from .rigs import LOSSY_FIRST_LEG_M_S, fly_udp


@pytest.mark.timeout(240)
@pytest.mark.parametrize(
    ("vehicle", "case"),
    [
        ("copter", "ahead"),
        ("copter", "current"),
        ("plane", "ahead"),
        ("plane", "current"),
        ("px4-mc", "ahead"),
        ("px4-mc", "current"),
    ],
)
def test_an_obstacle_appearing_in_flight_over_lossy_udp(vehicle: str, case: str) -> None:
    speedup = 2.0 if case == "current" else 3.0
    # The first leg at LOSSY_FIRST_LEG_M_S of real time (the warning the bound asks for), the
    # rest at 20 m/s, sped up.
    run = fly_udp(vehicle, case, loss=0.1, speedup=speedup, speed_m_s=LOSSY_FIRST_LEG_M_S / speedup)
    check_case(run, case)
    assert run.answers == [{"ok": True, "op": "add", "id": "crane-1", "obstacles": 1, "version": 1}]
