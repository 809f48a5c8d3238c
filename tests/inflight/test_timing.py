"""``daemon.inflight_timing``: an in-flight upload starts only when its worst case ends before
the vehicle could read a half-written part (its target, Copter's restart target) or fly into
the new zone; the boundaries, one by one, and the guarantee as a property."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.daemon.inflight_timing import UPLOAD_MARGIN, Decision, decide, upload_estimate_s


def _decide(**changes: object) -> Decision:
    args: dict[str, object] = {
        "estimate_s": 1.0, "speed_m_s": 10.0, "to_target_m": 100.0, "to_new_target_m": None,
        "to_zone_m": None, "current_leg_changes": False, "restarts_from_storage": False,
    }  # fmt: skip
    args.update(changes)
    return decide(**args).decision  # type: ignore[arg-type]


def test_the_estimate_is_three_times_the_measured_time_for_every_item_and_both_exchanges() -> None:
    assert UPLOAD_MARGIN == 3.0
    assert upload_estimate_s(10, 0.05) == pytest.approx(3 * 0.05 * 12)
    assert upload_estimate_s(10, 0.05, fixed_s=0.25) == pytest.approx(3 * 0.05 * 12 + 0.25)
    assert upload_estimate_s(0, 0.1) == pytest.approx(0.6)  # an empty list still has its exchanges


@pytest.mark.parametrize(
    ("estimate_s", "expected"),
    [(9.999, Decision.GO), (10.0, Decision.WAIT), (10.001, Decision.WAIT)],
)
def test_an_upload_ending_exactly_when_the_vehicle_reaches_its_target_does_not_start(
    estimate_s: float, expected: Decision
) -> None:
    # 100 m at 10 m/s: 10 s. Ending *at* the target is too late: the vehicle would read the next
    # item from storage as the upload writes it.
    assert _decide(estimate_s=estimate_s) is expected


def test_the_acceptance_radius_brings_the_deadline_forward() -> None:
    # The item counts as reached 2 m before it: 98 m at 10 m/s, 9.8 s.
    assert _decide(estimate_s=9.79, reach_m=2.0) is Decision.GO
    assert _decide(estimate_s=9.8, reach_m=2.0) is Decision.WAIT
    # Already inside the radius: no upload is short enough.
    assert _decide(estimate_s=0.001, to_target_m=1.0, reach_m=2.0) is Decision.WAIT


def test_a_copter_restarting_from_storage_must_not_reach_the_first_new_point_first() -> None:
    near_new = {"to_target_m": 100.0, "to_new_target_m": 30.0, "current_leg_changes": True}
    assert _decide(estimate_s=2.9, restarts_from_storage=True, **near_new) is Decision.GO
    assert _decide(estimate_s=3.0, restarts_from_storage=True, **near_new) is Decision.WAIT
    # Plane and PX4 fly on from memory: the new point is no deadline for them.
    assert _decide(estimate_s=3.0, restarts_from_storage=False, **near_new) is Decision.GO
    # A change after the target leaves the item flown to as it was: no restart deadline either.
    later = {**near_new, "current_leg_changes": False}
    assert _decide(estimate_s=3.0, restarts_from_storage=True, **later) is Decision.GO


def test_the_vehicle_must_not_reach_the_new_zone_on_the_leg_it_flies() -> None:
    on_leg = {"to_target_m": 200.0, "to_zone_m": 50.0, "current_leg_changes": True}
    assert _decide(estimate_s=4.99, **on_leg) is Decision.GO
    # The zone is the deadline and it cannot be met: too late, not a wait (waiting flies into it).
    assert _decide(estimate_s=5.0, **on_leg) is Decision.TOO_LATE
    assert _decide(estimate_s=60.0, **on_leg) is Decision.TOO_LATE
    # A zone further on than the target: the target is the deadline, and passing it gives the
    # change a leg to be made in.
    far = {"to_target_m": 40.0, "to_zone_m": 80.0, "current_leg_changes": True}
    assert _decide(estimate_s=4.0, **far) is Decision.WAIT
    assert _decide(estimate_s=8.0, **far) is Decision.TOO_LATE


def test_a_zone_on_a_later_leg_is_no_deadline_of_the_current_one() -> None:
    assert _decide(estimate_s=5.0, to_zone_m=10.0, current_leg_changes=False) is Decision.GO


def test_no_positioned_target_means_nothing_can_be_half_read() -> None:
    timing = decide(
        estimate_s=100.0, speed_m_s=1.0, to_target_m=None, to_new_target_m=None, to_zone_m=None,
        current_leg_changes=True, restarts_from_storage=True,
    )  # fmt: skip
    assert timing.decision is Decision.GO
    assert timing.deadline_s is None


def test_the_decision_names_its_deadline_and_why() -> None:
    timing = decide(
        estimate_s=1.0, speed_m_s=10.0, to_target_m=100.0, to_new_target_m=30.0, to_zone_m=50.0,
        current_leg_changes=True, restarts_from_storage=True,
    )  # fmt: skip
    assert timing.decision is Decision.GO
    assert timing.deadline_s == pytest.approx(3.0)
    assert "first new point" in timing.why


distance = st.one_of(st.none(), st.floats(min_value=0.0, max_value=5_000.0))


@given(
    estimate_s=st.floats(min_value=0.0, max_value=600.0),
    speed_m_s=st.floats(min_value=0.1, max_value=60.0),
    to_target_m=distance,
    to_new_target_m=distance,
    to_zone_m=distance,
    current_leg_changes=st.booleans(),
    restarts_from_storage=st.booleans(),
    reach_m=st.floats(min_value=0.0, max_value=10.0),
)
def test_an_upload_that_starts_always_ends_before_the_vehicle_gets_anywhere_that_changes(
    estimate_s: float,
    speed_m_s: float,
    to_target_m: float | None,
    to_new_target_m: float | None,
    to_zone_m: float | None,
    current_leg_changes: bool,
    restarts_from_storage: bool,
    reach_m: float,
) -> None:
    timing = decide(
        estimate_s=estimate_s, speed_m_s=speed_m_s, to_target_m=to_target_m, to_new_target_m=to_new_target_m,
        to_zone_m=to_zone_m, current_leg_changes=current_leg_changes,
        restarts_from_storage=restarts_from_storage, reach_m=reach_m,
    )  # fmt: skip
    # The upload's worst case ends before the vehicle gets to any of them.
    zone_counts = current_leg_changes and to_zone_m is not None
    if timing.decision is Decision.GO:
        if to_target_m is not None:
            assert estimate_s < max(to_target_m - reach_m, 0.0) / speed_m_s
        if current_leg_changes and restarts_from_storage and to_new_target_m is not None:
            assert estimate_s < max(to_new_target_m - reach_m, 0.0) / speed_m_s
        if zone_counts:
            assert to_zone_m is not None
            assert estimate_s < to_zone_m / speed_m_s
    elif timing.decision is Decision.TOO_LATE:
        # Too late only when the vehicle flies into the zone before any upload could end.
        assert zone_counts
        assert to_zone_m is not None
        assert to_zone_m / speed_m_s <= estimate_s
    else:
        assert timing.deadline_s is not None
        assert estimate_s >= timing.deadline_s
    # A longer upload is never allowed where a shorter one was not.
    if timing.decision is not Decision.GO:
        longer = decide(
            estimate_s=estimate_s * 2 + 1, speed_m_s=speed_m_s, to_target_m=to_target_m,
            to_new_target_m=to_new_target_m, to_zone_m=to_zone_m, current_leg_changes=current_leg_changes,
            restarts_from_storage=restarts_from_storage, reach_m=reach_m,
        )  # fmt: skip
        assert longer.decision is not Decision.GO
