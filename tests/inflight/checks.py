"""What every in-flight case must show (the issue's "Must show"), for fake-clock and UDP runs."""

from __future__ import annotations

from .flying import WAYPOINTS, do_items_in_place, entered_zone, reached_waypoints
from .rigs import FlightRun

SEVERITY_WARNING = 4


def check_case(run: FlightRun, case: str) -> None:
    """(a) ahead and (b) current leg: the track never enters the new zone, every remaining
    original waypoint is reached once and in order (nothing is flown twice), the DO item keeps
    its place; (c) flown: nothing is uploaded; (d) around the vehicle: the mission is unchanged
    and a WARNING names the obstacle and the item."""
    assert run.fired_at is not None, "the obstacle never appeared (the vehicle missed the trigger)"
    reached = reached_waypoints(run.mock)
    final = run.mock.mission()
    if case in ("ahead", "current"):
        assert run.centre is not None
        assert entered_zone(run.mock, run.centre, after_s=run.fired_at) == []
        assert reached == WAYPOINTS, reached
        assert do_items_in_place(final)
        assert run.companion_uploads >= 1
        assert any(t.startswith("QuickNav: re-planned") for t in run.texts), run.texts
        assert len(final.items) > 7
    elif case == "flown":
        assert run.companion_uploads == 0
        assert reached == WAYPOINTS, reached
        assert not run.texts, run.texts
    else:
        assert run.companion_uploads == 0
        assert len(final.items) == 7
        warnings = [t for t in run.daemon.stats.texts if t.severity <= SEVERITY_WARNING]
        assert [t.text for t in warnings] == ["QuickNav: inside crane-1 at item 3; unchanged"], run.texts
