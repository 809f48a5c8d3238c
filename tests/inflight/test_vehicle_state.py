"""``VehicleState``: what the re-planner believes the vehicle flies to, from its own messages."""

from __future__ import annotations

from quicknav_mav.daemon.vehicle_state import VehicleState
from quicknav_mav.firmware import Vehicle
from quicknav_mav.mavlink.messages import MissionCurrent, MissionItemReached


def test_reaching_the_target_makes_it_unknown_until_the_next_mission_current() -> None:
    # ArduPlane over a lossy link: MISSION_CURRENT (2 Hz) still says 2 after the vehicle reached
    # item 2 and flies to 3; a re-plan then would think 3 still ahead, and the plane would fly
    # its copy of 3 in memory through the new zone.
    state = VehicleState(vehicle=Vehicle.PLANE, home_on_wire=True)
    state.observe(MissionCurrent(seq=2), 10.0)
    assert state.target_seq == 2
    changed = state.changed
    state.observe(MissionItemReached(seq=1), 10.1)  # an earlier item: nothing new
    assert state.target_seq == 2
    state.observe(MissionItemReached(seq=2), 10.2)
    assert state.target_seq is None and state.changed == changed + 1
    state.observe(MissionCurrent(seq=3), 10.7)
    assert state.target_seq == 3


def test_px4_numbering_is_shifted_by_one() -> None:
    state = VehicleState(vehicle=Vehicle.PX4_MC, home_on_wire=False)
    state.observe(MissionCurrent(seq=0), 1.0)
    assert state.target_seq == 1
    state.observe(MissionItemReached(seq=0), 2.0)
    assert state.target_seq is None
