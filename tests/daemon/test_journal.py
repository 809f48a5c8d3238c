"""The upload journal: an upload cut by a kill is completed (or undone) by the next run.

Regression: a daemon killed mid-upload left 169 of 321 items on ArduPilot, and after the
restart called that mission "clear" and uploaded nothing. These tests put the vehicle in each
state a kill can leave (on the fake clock, both flavours); ``test_daemon_kill.py`` kills a real
daemon process.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from quicknav_mav.daemon.journal import JOURNAL_NAME, PendingUpload, UploadJournal, VehicleHolds, classify
from quicknav_mav.daemon.service import Daemon
from quicknav_mav.errors import ConfigError
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.mission.model import Mission, MissionItem
from quicknav_mav.rewrite import rewrite_mission

from .helpers import CROSSING, OBSTACLES, OTHER_CROSSING, daemon_rewrite, fake_rig, line_mission

CRITICAL, WARNING = 2, 4
POLICY = VerifyPolicy.for_flavour(Flavour.ARDUPILOT)
ORIGINAL = line_mission((0, 0), (200, 0), (200, 50), (0, 50), (0, 150), (50, 150))
REWRITE = rewrite_mission(ORIGINAL, OBSTACLES, clearance_m=0.0).mission


def test_the_rewrite_really_differs() -> None:
    assert len(REWRITE.items) > len(ORIGINAL.items)


def cut(new: Mission, old: Mission, k: int) -> Mission:
    """What ArduPilot holds when an upload of ``new`` over ``old`` is cut after k items."""
    items = list(old.items[: len(new.items)])
    for index in range(k):
        if index < len(items):
            items[index] = new.items[index]
        else:
            items.append(new.items[index])
    return Mission(items=tuple(items), home=old.home)


def compare(a: Mission, b: Mission) -> list[str]:
    return compare_missions(a, b, POLICY)


def test_classify_tells_every_state_a_kill_leaves() -> None:
    pending = PendingUpload(1, ORIGINAL, REWRITE)
    assert classify(REWRITE, pending, POLICY) is VehicleHolds.NEW
    assert classify(ORIGINAL, pending, POLICY) is VehicleHolds.ORIGINAL
    for k in range(len(REWRITE.items)):
        vehicle = cut(REWRITE, ORIGINAL, k)
        expected = VehicleHolds.ORIGINAL if not compare(ORIGINAL, vehicle) else VehicleHolds.CUT
        if not compare(REWRITE, vehicle):
            expected = VehicleHolds.NEW
        assert classify(vehicle, pending, POLICY) is expected, k
    assert classify(cut(REWRITE, ORIGINAL, 5), pending, POLICY) is VehicleHolds.CUT
    assert classify(OTHER_CROSSING, pending, POLICY) is VehicleHolds.OTHER
    assert classify(CROSSING, pending, POLICY) is VehicleHolds.CUT  # ORIGINAL truncated to 2 items
    shorter = PendingUpload(1, REWRITE, ORIGINAL)  # a shorter list over a longer one: truncated
    assert classify(Mission(items=REWRITE.items[:3]), shorter, POLICY) is VehicleHolds.CUT


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(st.lists(st.tuples(finite, finite, finite, st.one_of(st.none(), finite)), min_size=0, max_size=6))
def test_the_journal_keeps_every_field_exactly(values: list[tuple[float, float, float, float | None]]) -> None:
    import tempfile

    items = tuple(
        MissionItem(command=16 + i, frame=3, x=x, y=y, z=z, param1=p, current=int(i == 0)) for i, (x, y, z, p) in enumerate(values)
    )
    mission = Mission(items=items, home=MissionItem(command=16, frame=0, x=1.5, y=-2.25, z=584.0))
    with tempfile.TemporaryDirectory() as directory:
        journal = UploadJournal(directory)
        journal.begin(PendingUpload(7, mission, Mission(items=items[:1])))
        got = journal.pending()
        assert got == PendingUpload(7, mission, Mission(items=items[:1]))
        journal.finish()
        assert journal.pending() is None and not (Path(directory) / JOURNAL_NAME).exists()


def test_an_unreadable_journal_is_logged_and_removed(tmp_path: Path, caplog) -> None:
    (tmp_path / JOURNAL_NAME).write_text("{not json", encoding="utf-8")
    assert UploadJournal(tmp_path).pending() is None
    assert not (tmp_path / JOURNAL_NAME).exists()
    assert any("CHECK THE MISSION" in r.getMessage() for r in caplog.records)


def test_a_state_directory_that_cannot_be_made_is_a_config_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        UploadJournal(blocker / "state")
    assert info.value.field == "state_dir" and str(blocker) in str(info.value)
    assert not math.isnan(0.0)


def daemon_in(rig, state: Path) -> Daemon:  # type: ignore[no-untyped-def]
    return rig.daemon(once=True, state_dir=str(state))


def left_by_a_kill(state: Path, vehicle: Mission) -> None:
    """The journal a daemon killed during its upload of REWRITE over ORIGINAL left behind."""
    UploadJournal(state).begin(PendingUpload(1, vehicle_home(vehicle, ORIGINAL), vehicle_home(vehicle, REWRITE)))


def vehicle_home(vehicle: Mission, mission: Mission) -> Mission:
    return Mission(items=mission.items, home=vehicle.home)


@pytest.mark.parametrize("k", [3, 5, 8])
def test_a_cut_ardupilot_upload_is_completed_and_the_ground_station_told(k: int, tmp_path: Path) -> None:
    assert compare(ORIGINAL, cut(REWRITE, ORIGINAL, k)) and compare(REWRITE, cut(REWRITE, ORIGINAL, k))
    with fake_rig("ardupilot", cut(REWRITE, ORIGINAL, k)) as rig:
        left_by_a_kill(tmp_path, rig.mock.mission())
        daemon = daemon_in(rig, tmp_path)
        assert daemon.run() == 0
        on_vehicle = rig.mock.mission()
        texts = [(t.severity, t.text) for t in daemon.stats.texts]
    # The original is planned again, for the path the vehicle flies (the mock's Copter defaults).
    planned = rig.mock.kept(daemon_rewrite(ORIGINAL, "ardupilot", clearance_m=0.0))
    assert [i.wire_fields() for i in on_vehicle.items] == [i.wire_fields() for i in planned.items]
    assert (CRITICAL, "QuickNav: half-uploaded mission; fixing") in texts
    assert UploadJournal(tmp_path).pending() is None


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_an_upload_that_had_completed_is_left_alone(flavour: str, tmp_path: Path) -> None:
    with fake_rig(flavour, REWRITE) as rig:
        left_by_a_kill(tmp_path, rig.mock.mission())
        daemon = daemon_in(rig, tmp_path)
        assert daemon.run() == 0
        assert rig.mock.completed == []  # nothing uploaded
        assert (WARNING, "QuickNav: upload before restart complete") in [
            (t.severity, t.text) for t in daemon.stats.texts
        ]
    assert UploadJournal(tmp_path).pending() is None


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_vehicle_that_kept_its_original_gets_the_rewrite(flavour: str, tmp_path: Path) -> None:
    # PX4 replaces its list only when an upload completes: a kill leaves the original.
    with fake_rig(flavour, ORIGINAL) as rig:
        left_by_a_kill(tmp_path, rig.mock.mission())
        daemon = daemon_in(rig, tmp_path)
        assert daemon.run() == 0
        assert len(rig.mock.mission().items) == len(REWRITE.items)
    assert UploadJournal(tmp_path).pending() is None


def test_a_newer_list_from_the_ground_station_is_not_overwritten_with_the_old_rewrite(tmp_path: Path) -> None:
    # (CROSSING would not do: it is ORIGINAL's first two items, which is what a cut upload of a
    # two-item list over ORIGINAL leaves; OTHER_CROSSING is no such prefix.)
    with fake_rig("ardupilot", OTHER_CROSSING) as rig:
        left_by_a_kill(tmp_path, rig.mock.mission())
        daemon = daemon_in(rig, tmp_path)
        assert daemon.run() == 0
        on_vehicle = rig.mock.mission()
    assert classify(OTHER_CROSSING, PendingUpload(1, ORIGINAL, REWRITE), POLICY) is VehicleHolds.OTHER
    # It was rewritten as any new mission: its own waypoints, plus a detour round the mast.
    assert len(on_vehicle.items) > len(OTHER_CROSSING.items)
    assert on_vehicle.items[-1].wire_fields() == OTHER_CROSSING.items[-1].wire_fields()


def test_every_upload_is_journalled_before_it_starts_and_cleared_after(tmp_path: Path) -> None:
    seen: list[bool] = []
    with fake_rig("ardupilot", ORIGINAL) as rig:
        daemon = daemon_in(rig, tmp_path)
        journal_file = tmp_path / JOURNAL_NAME
        original_count = rig.mock.engine.handle

        def spy(event, now):  # type: ignore[no-untyped-def]
            if type(event).__name__ == "Count":
                seen.append(journal_file.exists())
            return original_count(event, now)

        rig.mock.engine.handle = spy  # type: ignore[method-assign]
        assert daemon.run() == 0
    assert seen == [True]  # on disk when the vehicle got MISSION_COUNT
    assert not journal_file.exists()
