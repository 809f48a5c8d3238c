"""Shared MAVLink test rigs: a ground link and a vehicle link, in memory or over loopback UDP.

``link_pair`` is parametrized over ``["memory", "udp"]``, so a test that takes it runs twice:
once over ``memory_link_pair`` on a ``FakeClock`` (deterministic, no sleeps, no threads) and once
over real ``UdpLink`` sockets on 127.0.0.1 with ephemeral ports and a ``RealClock``. A test gets:

* ``rig.ground``: the ground station's / companion's ``Link`` (give it to ``MissionClient``);
* ``rig.clock``: the clock both ends use;
* ``rig.autopilot(**kwargs)``: a running ``MockAutopilot`` on the vehicle end (``kwargs`` go to
  ``MockAutopilot``); it is stopped and every link closed after the test;
* ``rig.add_port()``: another vehicle port (telemetry link) and the ground link plugged into it,
  for tests with a ground station and a companion on different links;
* ``rig.timeouts(...)``: protocol timeouts to use for this kind of link: on a fake clock the
  protocol's own values cost nothing; over UDP short ones keep the suite fast.

The UDP vehicle end is a ``udpin`` listener, so it answers a ground link only after that link
has sent something; every client speaks first (HEARTBEAT or a request), as real ones do.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest

from quicknav_mav.mavlink.link import Clock, FakeClock, Link, RealClock
from quicknav_mav.mavlink.link_memory import MemoryLink, memory_link_pair
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread, FakeClockDriver, drive_on_fake_clock


@dataclass
class LinkRig:
    """A ground link and a vehicle link of one kind, and the mock autopilot behind them."""

    kind: str
    clock: Clock
    ground: Link
    vehicle_links: list[Link]
    _running: list[Any] = field(default_factory=list)
    _extra: list[Link] = field(default_factory=list)
    mock: MockAutopilot | None = None

    @property
    def fake(self) -> bool:
        return isinstance(self.clock, FakeClock)

    def add_port(self) -> Link:
        """A new vehicle port; returns the ground link connected to it."""
        if self.mock is not None:
            raise RuntimeError("add ports before starting the autopilot")
        ground, vehicle = _pair(self.kind, self.clock)
        self.vehicle_links.append(vehicle)
        self._extra.append(ground)
        return ground

    def autopilot(self, **kwargs: Any) -> MockAutopilot:
        """Start a ``MockAutopilot`` on the vehicle link(s)."""
        if self.mock is not None:
            raise RuntimeError("one autopilot per rig")
        self.mock = MockAutopilot(self.vehicle_links, self.clock, **kwargs)
        if isinstance(self.clock, FakeClock):
            self._running.append(drive_on_fake_clock(self.mock, self.clock))
        else:
            self._running.append(AutopilotThread(self.mock).start())
        return self.mock

    def timeouts(self, *, fake: float, udp: float) -> float:
        """Pick a timeout for this rig: ``fake`` on the fake clock, ``udp`` on real sockets."""
        return fake if self.fake else udp

    def close(self) -> None:
        for runner in self._running:
            if isinstance(runner, FakeClockDriver):
                runner.stop()
            else:
                runner.stop()
                if runner.error is not None:
                    raise runner.error
        for link in [self.ground, *self._extra, *self.vehicle_links]:
            link.close()


def _pair(kind: str, clock: Clock) -> tuple[Link, Link]:
    if kind == "memory":
        return memory_link_pair(clock, names=("ground", "vehicle"))
    listener = UdpLink.listen("127.0.0.1", 0)
    return UdpLink.connect(*listener.local_address), listener


def make_rig(kind: str) -> LinkRig:
    """A rig of ``kind`` ``"memory"`` (fake clock) or ``"udp"`` (loopback, real clock)."""
    if kind not in ("memory", "udp"):
        raise ValueError(kind)
    clock: Clock = FakeClock() if kind == "memory" else RealClock()
    ground, vehicle = _pair(kind, clock)
    return LinkRig(kind, clock, ground, [vehicle])


@pytest.fixture(params=["memory", "udp"])
def link_pair(request: pytest.FixtureRequest) -> Iterator[LinkRig]:
    """A ``LinkRig`` over memory (fake clock) and over loopback UDP (real clock)."""
    rig = make_rig(request.param)
    yield rig
    rig.close()


@pytest.fixture
def memory_rig() -> Iterator[LinkRig]:
    """A ``LinkRig`` over memory links on a fake clock only."""
    rig = make_rig("memory")
    yield rig
    rig.close()


__all__ = ["LinkRig", "MemoryLink", "make_rig"]
