"""After a check that rewrote, the daemon frees what the rewrite left (``daemon.memory``)."""

from __future__ import annotations

import gc
import weakref

import pytest

from quicknav_mav.daemon import service
from quicknav_mav.daemon.cycle import Outcome
from quicknav_mav.daemon.memory import release_memory

from .helpers import CROSSING, fake_rig


class Node:
    def __init__(self) -> None:
        self.other: Node | None = None


def test_release_memory_frees_garbage_cycles_at_once() -> None:
    gc.disable()
    try:
        a, b = Node(), Node()
        a.other, b.other = b, a
        alive = weakref.ref(a)
        del a, b
        assert alive() is not None  # a cycle: reference counting alone never frees it
        release_memory()
        assert alive() is None
    finally:
        gc.enable()


def test_the_daemon_releases_memory_after_a_rewrite_and_not_after_an_unchanged_poll(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[int] = []
    monkeypatch.setattr(service, "release_memory", lambda: calls.append(1))
    with fake_rig("ardupilot", mission=CROSSING) as rig:
        daemon = rig.daemon()
        rig.at_time(8.0, rig.stop.request)
        daemon.run()
    outcomes = [r.outcome for r in daemon.stats.outcomes]
    assert Outcome.UPLOADED in outcomes and outcomes.count(Outcome.UNCHANGED) >= 3
    assert len(calls) == sum(1 for o in outcomes if o not in (Outcome.UNCHANGED, Outcome.RETRY))
