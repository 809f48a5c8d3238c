"""100 seeded upload-then-download runs of 100 items at 20 % loss, 5 % duplicates, 5 % reordering.

Each run: the mock autopilot (ArduPilot for even seeds, PX4 for odd ones) holds an old mission;
``MissionClient`` behind a ``FaultyLink`` (the faults in both directions) uploads a new one and
downloads it. The promises checked for every run (see ``testing.reliability``):

* success only with the new mission really on the vehicle and a matching download;
* otherwise a typed ``QuicknavError``, never another exception and never a hang;
* the vehicle ends with the old or the new mission (PX4 replaces atomically; on ArduPilot the
  client finishes the upload or restores the original).

Memory runs use the firmwares' own timers on a fake clock (free). UDP runs are real loopback
sockets in real time with timers 15 times shorter (``UDP_TIMING``: 30 ms item timeouts), 24 at
a time in four processes (one interpreter lock would make the trials miss their timers), so the
whole file takes about a minute.
"""

from __future__ import annotations

import collections

import pytest

from quicknav_mav.errors import MissionStateUnknown
from quicknav_mav.testing.autopilot_items import Flavour
from quicknav_mav.testing.reliability import FIRMWARE_TIMING, UDP_TIMING, TrialOutcome, run_trial, run_trials

RUNS = 100
ITEMS = 100


def summary(outcomes: list[TrialOutcome]) -> str:
    counts = collections.Counter(
        (o.flavour.value, "ok" if o.ok else type(o.error or o.unexpected).__name__, o.vehicle)
        for o in outcomes
    )
    return ", ".join(f"{f}/{what}/vehicle {v}: {n}" for (f, what, v), n in sorted(counts.items()))


def check(
    outcomes: list[TrialOutcome], budget_s: float, *, allow_unknown: bool, min_ok_share: float, slack: float = 1.0
) -> None:
    """Every promise kept in every run; no run past its budget; not everything given up.

    Args:
        min_ok_share: the share of runs per flavour that must succeed: a guard against a mock or
            client that gives up on everything (which would keep the other promises).
        slack: how many times the protocol's own budget a run may take: 1 on the fake clock; over
            real sockets the machine's load stretches every timer, so the budget only guards
            against a hang there, and the share of successes against giving up.
    """
    assert len(outcomes) == RUNS
    broken = []
    for o in outcomes:
        honest_unknown = allow_unknown and o.error_name == MissionStateUnknown.__name__
        if not (o.promise_kept or honest_unknown):
            broken.append(str(o))
        assert o.elapsed_s <= budget_s * slack, f"{o}: took {o.elapsed_s:.1f} s, budget {budget_s * slack:.0f} s"
    assert not broken, "\n".join(broken) + "\n" + summary(outcomes)
    for flavour in Flavour:
        mine = [o for o in outcomes if o.flavour is flavour]
        assert sum(o.ok for o in mine) >= min_ok_share * len(mine), summary(outcomes)


def test_lossy_memory_link_keeps_every_promise() -> None:
    outcomes = run_trials("memory", range(RUNS), items=ITEMS)
    # On the fake clock load cannot matter: measured 49-50 of 50 per flavour.
    check(outcomes, FIRMWARE_TIMING.budget_s(ITEMS), allow_unknown=False, min_ok_share=0.6)


@pytest.mark.timeout(300)
def test_lossy_udp_link_keeps_every_promise() -> None:
    outcomes = run_trials("udp", range(RUNS), items=ITEMS, parallel=6, processes=4)
    # Real time on a shared machine: a restore that runs out of retries is reported as
    # MissionStateUnknown ("check it before flying"), which is honest, if not what we want.
    # Its 30 ms timers make the success rate depend on the machine's load (45-48 of 50 on a quiet
    # 2-core machine, 0-12 of 24 at a load of 15-25), so this test asserts the promises, which no
    # load excuses, and leaves the rate to the fake-clock test above: one success per flavour
    # shows the client did not give up on everything.
    check(outcomes, UDP_TIMING.budget_s(ITEMS), allow_unknown=True, min_ok_share=1 / RUNS, slack=3.0)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_memory_run_is_exactly_repeatable(flavour: str) -> None:
    """Same seed, same faults, same fake clock: the same messages, the same outcome, to the tick."""
    first, again = (run_trial("memory", flavour, 11, items=40) for _ in range(2))
    assert (first.ok, str(first.error), first.elapsed_s, first.attempts, first.vehicle) == (
        again.ok,
        str(again.error),
        again.elapsed_s,
        again.attempts,
        again.vehicle,
    )
    assert first.elapsed_s > 0
