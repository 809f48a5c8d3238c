"""The daemon rewrites and uploads on each vehicle, verified on the first attempt.

The mock stores what each firmware keeps (``firmware.model``); the daemon learns the vehicle from
its HEARTBEAT, writes the inserted waypoints in that vehicle's kept form and verifies the read
back exactly. One attempt means nothing had to be retried or explained away.
"""

from __future__ import annotations

import logging

import pytest

from quicknav_mav.daemon.cycle import Outcome

from .helpers import CROSSING, fake_rig

VEHICLES = [("copter", "ardupilot"), ("plane", "ardupilot"), ("rover", "ardupilot"), ("px4-mc", "px4")]


@pytest.mark.parametrize(("vehicle", "flavour"), VEHICLES)
def test_the_rewrite_uploads_verified_first_time(
    vehicle: str, flavour: str, caplog: pytest.LogCaptureFixture
) -> None:
    caplog.set_level(logging.INFO, logger="quicknav_mav")
    with fake_rig(flavour=flavour, vehicle=vehicle, mission=CROSSING) as rig:
        daemon = rig.daemon()
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
        outcomes = [r.outcome for r in daemon.stats.outcomes]
        assert Outcome.UPLOADED in outcomes, outcomes
        uploaded = [r for r in caplog.records if getattr(r, "event", None) == "uploaded"]
        assert [r.attempts for r in uploaded] == [1]  # type: ignore[attr-defined]
        held = rig.mock.mission()
        assert len(held.items) > len(CROSSING.items)
        assert len(rig.mock.completed) == 1
        # and nothing more to do: the next checks find the list already rewritten
        assert outcomes.count(Outcome.UPLOADED) == 1


def test_the_uploaded_record_splits_the_time_of_the_rewrite(caplog: pytest.LogCaptureFixture) -> None:
    """download, plan, upload and read-back, in seconds of the daemon's clock, within the total."""
    caplog.set_level(logging.INFO, logger="quicknav_mav")
    with fake_rig(flavour="ardupilot", vehicle="copter", mission=CROSSING) as rig:
        daemon = rig.daemon()
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
    (uploaded,) = [r for r in caplog.records if getattr(r, "event", None) == "uploaded"]
    split = {key: getattr(uploaded, key) for key in ("download_s", "plan_s", "upload_s", "read_back_s")}
    total = uploaded.total_s  # type: ignore[attr-defined]
    assert all(value >= 0.0 for value in split.values()), split
    # (the rig's memory link answers without the fake clock moving; the benchmark
    # ``python -m benchmarks --only onboard`` shows them in real time)
    assert sum(split.values()) <= total + 0.004, (split, total)  # each rounded to 1 ms
