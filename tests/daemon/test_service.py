"""The daemon loop against the mock autopilot on a fake clock: detection, rewrite, safety."""

from __future__ import annotations

import pytest

from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.watcher import Reason

from .helpers import CLEAR, CROSSING, INSIDE, OTHER_CROSSING, fake_rig


def strip(mission):  # compare flown content only
    return [item.wire_fields() for item in mission.items]


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_once_rewrites_the_current_mission_and_exits(flavour: str) -> None:
    with fake_rig(flavour, mission=CROSSING) as rig:
        daemon = rig.daemon(once=True)
        assert daemon.run() == 0
        held = rig.mock.mission()
        assert len(held.items) > len(CROSSING.items)
        assert daemon.stats.count(Outcome.UPLOADED) == 1
        texts = [t.text for t in daemon.stats.texts]
        assert any(t.startswith("QuickNav: ") and "avoidance point" in t for t in texts)


def test_a_new_upload_is_noticed_by_polling_and_rewritten_and_never_loops() -> None:
    with fake_rig("ardupilot", mission=CLEAR) as rig:
        daemon = rig.daemon()
        rig.at_time(3.0, lambda: rig.mock.load(CROSSING))
        rig.at_time(12.0, lambda: rig.mock.load(OTHER_CROSSING))
        rig.at_time(25.0, rig.stop.request)
        assert daemon.run() == 0
        outcomes = [r.outcome for r in daemon.stats.outcomes]
        assert outcomes.count(Outcome.UPLOADED) == 2
        assert Outcome.CLEAR in outcomes
        held = rig.mock.mission()
        assert len(held.items) > len(OTHER_CROSSING.items)
        # Our own rewritten list is recognised: every later check finds it unchanged.
        last_upload = max(i for i, o in enumerate(outcomes) if o is Outcome.UPLOADED)
        assert set(outcomes[last_upload + 1 :]) <= {Outcome.UNCHANGED}
        uploads = [c for c in rig.mock.completed if c[1].compid == 191]
        assert len(uploads) == 2


def test_nothing_is_uploaded_when_nothing_would_change() -> None:
    with fake_rig("px4", mission=CLEAR) as rig:
        daemon = rig.daemon()
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
        assert rig.mock.completed == []
        assert daemon.stats.count(Outcome.CLEAR) == 1
        assert daemon.stats.count(Outcome.UPLOADED) == 0


def test_dry_run_reports_and_uploads_nothing() -> None:
    with fake_rig("ardupilot", mission=CROSSING) as rig:
        daemon = rig.daemon(once=True, dry_run=True)
        assert daemon.run() == 0
        assert rig.mock.completed == []
        assert strip(rig.mock.mission()) == strip(rig.mock.kept(CROSSING))
        assert daemon.stats.outcomes[-1].outcome is Outcome.DRY_RUN
        assert daemon.stats.outcomes[-1].inserted > 0
        assert any("dry run" in t.text for t in daemon.stats.texts)


def test_impossible_rewrite_leaves_the_mission_and_warns_naming_the_item() -> None:
    with fake_rig("ardupilot", mission=INSIDE) as rig:
        daemon = rig.daemon(once=True)
        assert daemon.run() == 2
        assert rig.mock.completed == []
        warnings = [t for t in daemon.stats.texts if t.severity == 4]
        assert warnings and "item 2" in warnings[0].text and "tower" in warnings[0].text
        assert len(warnings[0].text) <= 50


def test_impossible_rewrite_warns_once_not_at_every_poll() -> None:
    with fake_rig("ardupilot", mission=INSIDE) as rig:
        daemon = rig.daemon()
        rig.at_time(10.0, rig.stop.request)
        daemon.run()
        assert daemon.stats.checks >= 5
        assert sum(1 for t in daemon.stats.texts if t.severity == 4) == 1


def test_armed_vehicle_is_not_touched_until_disarmed() -> None:
    with fake_rig("ardupilot", mission=CLEAR, armed=True) as rig:
        daemon = rig.daemon()
        rig.at_time(3.0, lambda: rig.mock.load(CROSSING))
        seen_while_armed: list[int] = []
        rig.at_time(9.0, lambda: seen_while_armed.append(len(rig.mock.completed)))
        rig.at_time(9.5, rig.mock.disarm)
        rig.at_time(16.0, rig.stop.request)
        daemon.run()
        assert seen_while_armed == [0]
        assert len(rig.mock.completed) == 1
        assert any("armed" in t.text for t in daemon.stats.texts)


def test_allow_armed_means_in_flight_and_never_rewrites_an_armed_mission_whole() -> None:
    # It used to upload the whole rewrite (seq 0 flagged current) to the armed vehicle. Now it
    # is the in-flight re-planner's: a vehicle armed but not flying its mission (no position,
    # not in AUTO) is waited for, and nothing is uploaded.
    with fake_rig("ardupilot", mission=CROSSING, armed=True) as rig:
        daemon = rig.daemon(allow_armed=True)
        rig.at_time(5.0, rig.stop.request)
        assert daemon.run() == 0
        assert not rig.mock.completed
        assert Outcome.DEFERRED in {r.outcome for r in daemon.stats.outcomes}


@pytest.mark.parametrize("flavour", ["px4", "ardupilot"])
def test_an_upload_between_the_start_up_read_and_the_first_mission_current(flavour: str) -> None:
    # The daemon reads the vehicle at once (t=0); the autopilot's first MISSION_CURRENT it hears
    # comes at t=1. An upload at t=0.5 must not become the baseline: on PX4 the plan id of the
    # start-up download is the baseline, so MISSION_CURRENT's new id is noticed at t=1, long
    # before the poll (100 s). ArduPilot sends no plan id; only the poll would find it.
    with fake_rig(flavour, mission=CLEAR) as rig:
        daemon = rig.daemon(poll_interval=100.0)
        start = rig.clock.monotonic()
        rig.at_time(0.5, lambda: rig.mock.load(CROSSING))
        rig.at_time(5.0, rig.stop.request)
        daemon.run()
        first = daemon.stats.outcomes[0]
        assert first.outcome is Outcome.CLEAR and first.at < start + 0.5  # read before the upload
        if flavour == "px4":
            assert len(rig.mock.completed) == 1 and len(rig.mock.mission().items) > len(CROSSING.items)
            (uploaded,) = [r for r in daemon.stats.outcomes if r.outcome is Outcome.UPLOADED]
            assert uploaded.reasons == {Reason.MISSION_ID} and uploaded.at <= start + 1.5
        else:
            assert rig.mock.completed == []
