"""``daemon.inflight_bound``: an in-flight upload's worst case at a stated risk, from the link's
loss and the firmware's own retry timers.

The quantile against the binomial identity; the bound's parts one by one (the loss-free link
gives the old rule); and the bound against real uploads: ``MissionClient`` uploads to the mock
ArduPilot and PX4 on the fake clock (the firmwares' own timers) behind a ``FaultyLink`` losing
frames i.i.d. at a fixed rate, over fixed seeds (deterministic, not a timing test), and the
simulated durations exceed the bound no more often than the risk allows. The old estimate (3
times the measured time per item) does not hold there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quicknav_mav.daemon.inflight_bound import (
    ARDUPILOT_REREQUEST_S,
    DEFAULT_RISK,
    PX4_REREQUEST_S,
    RetryTimers,
    command_attempts,
    exchange_failure,
    failures_quantile,
    upload_bound,
)
from quicknav_mav.daemon.inflight_timing import upload_estimate_s
from quicknav_mav.firmware import Firmware
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.commands import send_command
from quicknav_mav.mavlink.link import FakeClock
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_items import Flavour, Timeouts
from quicknav_mav.testing.autopilot_runner import drive_on_fake_clock
from quicknav_mav.testing.faults import Faults, FaultyLink
from quicknav_mav.testing.reliability import make_mission

CLIENT = TransferConfig(timeout_s=1.5, item_timeout_s=0.25, retries=5)
"""The daemon's defaults (``timeout`` 1.5 s, ``item_timeout`` 0.25 s, 5 retries)."""


def _binomial_at_least(trials: int, chance: float, least: int) -> float:
    return sum(math.comb(trials, j) * chance**j * (1 - chance) ** (trials - j) for j in range(least, trials + 1))


@given(
    exchanges=st.integers(min_value=1, max_value=60),
    q=st.floats(min_value=0.001, max_value=0.6),
    risk=st.sampled_from([1e-1, 1e-2, 1e-4, 1e-6]),
)
def test_the_quantile_is_the_least_count_whose_tail_is_within_the_risk(exchanges: int, q: float, risk: float) -> None:
    k = failures_quantile(exchanges, q, risk)

    # P(F <= k) = P(at least E successes in E + k attempts): the negative binomial by its identity.
    def tail_above(m: int) -> float:
        return 1.0 - _binomial_at_least(exchanges + m, 1.0 - q, exchanges)

    assert tail_above(k) <= risk * (1 + 1e-9) + 1e-12
    if k > 0:
        assert tail_above(k - 1) > risk * (1 - 1e-9)


def test_no_loss_no_failures_and_the_loss_free_rule_is_kept() -> None:
    timers = RetryTimers.for_firmware(Firmware.ARDUPILOT, client_timeout_s=1.5, client_item_s=0.25)
    bound = upload_bound(items=12, per_item_s=0.05, loss_rate=0.0, timers=timers, risk=DEFAULT_RISK, fixed_s=0.25)
    assert bound.failures == 0
    assert bound.bound_s == pytest.approx(upload_estimate_s(12, 0.05, fixed_s=0.25))
    # ... also when the vehicle must get the command after the ACK: no ACK is lost on it.
    after = upload_bound(items=12, per_item_s=0.05, loss_rate=0.0, timers=timers, risk=DEFAULT_RISK, after_ack=True)
    assert after.failures == 0 and not after.read_back


def test_the_plan_time_and_the_position_age_are_counted() -> None:
    timers = RetryTimers.for_firmware(Firmware.PX4, client_timeout_s=0.25, client_item_s=0.05)
    base = upload_bound(items=12, per_item_s=0.05, loss_rate=0.1, timers=timers, risk=DEFAULT_RISK)
    later = upload_bound(
        items=12, per_item_s=0.05, loss_rate=0.1, timers=timers, risk=DEFAULT_RISK, planning_s=0.4, position_age_s=0.25
    )
    assert later.bound_s == pytest.approx(base.bound_s + 0.65)
    assert later.fields()["position_age_s"] == 0.25


def test_each_firmware_recovers_a_lost_exchange_by_its_own_timer() -> None:
    assert ARDUPILOT_REREQUEST_S == 1.0 and PX4_REREQUEST_S == 0.25
    ardupilot = RetryTimers.for_firmware(Firmware.ARDUPILOT, client_timeout_s=0.25, client_item_s=0.05)
    px4 = RetryTimers.for_firmware(Firmware.PX4, client_timeout_s=0.25, client_item_s=0.05)
    assert ardupilot.per_failure_s == 1.0
    assert px4.per_failure_s == 0.25
    # Our own timeout is the cost when it is the longer wait (a lost MISSION_COUNT, a command).
    assert RetryTimers.for_firmware(Firmware.PX4, client_timeout_s=1.5, client_item_s=0.25).per_failure_s == 1.5
    # ArduPilot's stream slowdown stretches its re-request.
    assert RetryTimers(1.0, 0.25, 0.05, stream_slowdown_s=0.3).per_failure_s == pytest.approx(1.3)


def test_a_lost_final_ack_on_ardupilot_counts_the_timeout_and_the_read_back() -> None:
    timers = RetryTimers.for_firmware(Firmware.ARDUPILOT, client_timeout_s=0.25, client_item_s=0.05)
    list_only = upload_bound(items=10, per_item_s=0.02, loss_rate=0.1, timers=timers, risk=DEFAULT_RISK)
    turned = upload_bound(items=10, per_item_s=0.02, loss_rate=0.1, timers=timers, risk=DEFAULT_RISK, after_ack=True)
    assert turned.read_back and turned.exchanges == 10 + 1 + 1 + 11
    assert turned.bound_s > list_only.bound_s + 0.25
    px4 = upload_bound(
        items=10, per_item_s=0.02, loss_rate=0.1, timers=timers, risk=DEFAULT_RISK, after_ack=True, ack_sent_once=False
    )
    assert not px4.read_back


def test_more_loss_more_items_or_less_risk_never_shorten_the_bound() -> None:
    timers = RetryTimers.for_firmware(Firmware.ARDUPILOT, client_timeout_s=1.5, client_item_s=0.25)

    def bound(items: int, loss: float, risk: float) -> float:
        return upload_bound(items=items, per_item_s=0.05, loss_rate=loss, timers=timers, risk=risk).bound_s

    assert bound(100, 0.1, 1e-4) < bound(100, 0.2, 1e-4)
    assert bound(100, 0.1, 1e-4) < bound(700, 0.1, 1e-4)
    assert bound(100, 0.1, 1e-3) <= bound(100, 0.1, 1e-4)
    assert exchange_failure(0.1) == pytest.approx(0.19)
    with pytest.raises(ValueError, match="risk"):
        bound(10, 0.1, 0.0)


# -- the bound against real uploads -------------------------------------------------------


@dataclass(frozen=True)
class Upload:
    written_s: float | None
    """Until the vehicle had the whole list stored (its final ACK sent); None: never."""
    turned_s: float | None
    """Until DO_SET_MISSION_CURRENT after the accepted upload was acknowledged; None: never."""


def simulate(flavour: Flavour, items: int, loss: float, seed: int) -> Upload:
    """One upload of ``items`` items (a different list than the stored one) behind i.i.d. loss on
    the fake clock, then DO_SET_MISSION_CURRENT as the in-flight re-planner sends it."""
    clock = FakeClock()
    ground, vehicle_link = memory_link_pair(clock, names=("ground", "vehicle"))
    old = make_mission(items, offset=1000 + seed)
    mock = MockAutopilot(
        [vehicle_link], clock, flavour=flavour, mission=old, timeouts=Timeouts.for_flavour(flavour)
    )
    driver = drive_on_fake_clock(mock, clock)
    drop = Faults(drop=loss)
    faulty = FaultyLink(ground, clock, outbound=drop, inbound=drop, seed=seed)
    client = MissionClient(faulty, clock, flavour=flavour, config=CLIENT, attempts=1, vehicle=mock.vehicle)
    done: list[float] = []
    written: list[float] = []
    accepted_before = len(mock.completed)

    def seen() -> None:
        if not written and len(mock.completed) > accepted_before:
            written.append(clock.monotonic())

    def watch() -> None:
        # Every millisecond of fake time while the client waits (a lost final ACK), and at once
        # when the client hears the ACK (the fake links deliver in no time).
        seen()
        if not written:
            clock.call_later(0.001, watch)

    def after_accept() -> None:
        seen()
        result = send_command(client, 224, (1.0, 0.0), attempts=8)
        if result is not None:
            done.append(clock.monotonic())

    start = clock.monotonic()
    clock.call_later(0.001, watch)
    try:
        client.upload(make_mission(items, offset=seed), verify=False, original=old, after_accept=after_accept)
    except Exception:  # noqa: BLE001 - a failed upload is an exceedance, never a pass
        return Upload(None, None)
    finally:
        driver.stop()
        ground.close()
        vehicle_link.close()
    return Upload(written[0] - start if written else None, done[0] - start if done else None)


SEEDS = range(40)


def _allowed(trials: int, risk: float) -> int:
    """Exceedances a rule holding at ``risk`` shows in ``trials`` runs, with a wide margin (the
    binomial's mean plus four standard deviations, plus one)."""
    mean = trials * risk
    return int(mean + 4 * math.sqrt(mean * (1 - risk)) + 1)


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    flavour=st.sampled_from([Flavour.ARDUPILOT, Flavour.PX4]),
    items=st.integers(min_value=3, max_value=25),
    loss=st.sampled_from([0.05, 0.1, 0.2]),
    risk=st.sampled_from([0.05, DEFAULT_RISK]),
)
def test_real_uploads_outlast_the_bound_no_more_often_than_the_risk(
    flavour: Flavour, items: int, loss: float, risk: float
) -> None:
    firmware = Firmware.ARDUPILOT if flavour is Flavour.ARDUPILOT else Firmware.PX4
    timers = RetryTimers.for_firmware(firmware, client_timeout_s=CLIENT.timeout_s, client_item_s=CLIENT.item_timeout_s)
    wire = items + (1 if flavour is Flavour.ARDUPILOT else 0)
    common = {"items": wire, "per_item_s": 0.0, "loss_rate": loss, "timers": timers, "risk": risk,
              "ack_sent_once": flavour is Flavour.ARDUPILOT}  # fmt: skip
    # The memory link and the mock answer at once on the fake clock: the pace is 0 and the bound
    # is its loss term alone, which is what is checked here.
    written_by = upload_bound(**common).bound_s  # type: ignore[arg-type]
    turned_by = upload_bound(**common, after_ack=True).bound_s  # type: ignore[arg-type]
    runs = [simulate(flavour, items, loss, seed) for seed in SEEDS]
    late_written = sum(1 for r in runs if r.written_s is None or r.written_s > written_by)
    late_turned = sum(1 for r in runs if r.turned_s is None or r.turned_s > turned_by)
    allowed = _allowed(len(runs), risk)
    assert late_written <= allowed, (late_written, written_by, sorted(r.written_s or -1 for r in runs)[-5:])
    assert late_turned <= allowed, (late_turned, turned_by, sorted(r.turned_s or -1 for r in runs)[-5:])


def test_the_old_estimate_is_no_bound_on_a_lossy_link() -> None:
    # What the daemon timed uploads by before: 3 times the measured mean time per item, even
    # measured on these very uploads (their losses included), is exceeded in some 5 % of them:
    # hundreds of times the risk the new bound states, which none of them exceeds.
    runs = [simulate(Flavour.ARDUPILOT, 10, 0.1, seed) for seed in range(200)]
    times = [r.written_s for r in runs if r.written_s is not None]
    mean_per_item = sum(times) / len(times) / (11 + 2)
    old = upload_estimate_s(11, mean_per_item, fixed_s=CLIENT.item_timeout_s)
    assert sum(1 for t in times if t > old) > 3 * _allowed(len(runs), DEFAULT_RISK)
    timers = RetryTimers.for_firmware(Firmware.ARDUPILOT, client_timeout_s=1.5, client_item_s=0.25)
    new = upload_bound(items=11, per_item_s=0.0, loss_rate=0.1, timers=timers, risk=DEFAULT_RISK).bound_s
    assert all(t <= new for t in times)


def test_the_turning_command_is_sent_until_losing_every_copy_is_within_the_risk() -> None:
    assert command_attempts(0.0, DEFAULT_RISK) == 3  # as before on a clean link
    attempts = command_attempts(0.1, DEFAULT_RISK)
    assert exchange_failure(0.1) ** attempts <= DEFAULT_RISK < exchange_failure(0.1) ** (attempts - 1)
