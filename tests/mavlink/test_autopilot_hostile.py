"""The mock autopilot against hostile frames: it answers as the firmware does and keeps serving.

Regressions: one COMMAND_LONG with param1 = NaN or +-inf stopped the mock (Python's ``int()``
raises where the flight controller's float-to-integer cast does not), and so did a DO_JUMP with
param1 = +-inf on ArduPilot. Then a seeded stream of hostile datagrams (``hostile_frames``):
after it, a normal upload and download still work and the mission is the one uploaded.
"""

from __future__ import annotations

import math

import pytest

from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.connection import MavConnection
from quicknav_mav.mavlink.link import FakeClock
from quicknav_mav.mavlink.link_memory import memory_link_pair
from quicknav_mav.mavlink.messages import (
    CommandAck,
    CommandLong,
    Heartbeat,
    Message,
    MissionAck,
    MissionCount,
    MissionCurrent,
    MissionItemInt,
    MissionResult,
    OtherMessage,
)
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_items import Flavour, float_to_uint
from quicknav_mav.testing.autopilot_runner import drive_on_fake_clock
from quicknav_mav.testing.reliability import make_mission

from .hostile_frames import hostile_datagrams

FLAVOURS = ["ardupilot", "px4"]
NON_FINITE = [math.nan, math.inf, -math.inf]
REQUEST_MESSAGE, GET_HOME_POSITION, CAPABILITIES, SET_CURRENT = 512, 410, 520, 224
ACCEPTED, DENIED, UNSUPPORTED, FAILED = 0, 2, 3, 4


class Rig:
    def __init__(self, flavour: str, **kwargs: object) -> None:
        self.clock = FakeClock()
        self.ground, vehicle = memory_link_pair(self.clock, names=("ground", "vehicle"))
        self.mock = MockAutopilot([vehicle], self.clock, flavour=flavour, mission=make_mission(5), **kwargs)
        self.driver = drive_on_fake_clock(self.mock, self.clock)
        self.gcs = MavConnection(self.ground, self.clock)

    def command(self, command: int, param1: float) -> list[Message]:
        """Send one COMMAND_LONG; everything that comes back within 0.5 s, in order."""
        self.gcs.send(
            CommandLong(target_system=1, target_component=1, command=command, params=(param1,) + (0.0,) * 6)
        )
        return self.drain(0.5)

    def drain(self, seconds: float) -> list[Message]:
        got: list[Message] = []
        until = self.clock.monotonic() + seconds
        while self.clock.monotonic() < until:
            try:
                got.extend(self.gcs.recv(until - self.clock.monotonic()))
            except Exception:  # LinkTimeout: nothing more
                break
        return [m for m in got if not isinstance(m, Heartbeat | MissionCurrent)]

    def close(self) -> None:
        self.driver.stop()


def names(messages: list[Message]) -> list[str]:
    return [
        f"ACK {m.result}" if isinstance(m, CommandAck) else m.name if isinstance(m, OtherMessage) else type(m).__name__
        for m in messages
    ]


def test_float_to_uint_is_the_arm_cast() -> None:
    assert [float_to_uint(v) for v in (math.nan, math.inf, -math.inf, -1.0, 0.9, 242.7)] == [
        0, 0xFFFFFFFF, 0, 0, 0, 242,
    ]  # fmt: skip
    assert float_to_uint(math.inf, 16) == 0xFFFF and float_to_uint(70000.0, 16) == 70000 & 0xFFFF


@pytest.mark.parametrize("flavour", FLAVOURS)
@pytest.mark.parametrize("value", NON_FINITE, ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("command", [REQUEST_MESSAGE, GET_HOME_POSITION, CAPABILITIES, SET_CURRENT, 400])
def test_a_non_finite_param1_is_answered_and_the_mock_keeps_serving(flavour: str, value: float, command: int) -> None:
    rig = Rig(flavour)
    try:
        answers = rig.command(command, value)
        acks = [m for m in answers if isinstance(m, CommandAck)]
        assert len(acks) == 1 and acks[0].command == command
        if command == REQUEST_MESSAGE:
            # NaN and -inf cast to message id 0 (HEARTBEAT, which both firmwares send); +inf
            # to an id neither knows: ArduPilot FAILED, PX4 DENIED.
            expected = ACCEPTED if value != math.inf else (DENIED if flavour == "px4" else FAILED)
            assert acks[0].result == expected
        elif command == SET_CURRENT:
            assert acks[0].result == (DENIED if value == math.inf else ACCEPTED)
        elif command == 400:
            assert acks[0].result == UNSUPPORTED
        client = MissionClient(rig.ground, rig.clock)
        assert len(client.download()) == 5  # still serving
    finally:
        rig.close()


@pytest.mark.parametrize("value", NON_FINITE, ids=["nan", "inf", "-inf"])
def test_a_do_jump_with_a_non_finite_target_is_refused_like_ardupilot(value: float) -> None:
    # AP_Mission::sanity_check_params runs first: DO_JUMP lets no param be NaN and none may be
    # infinite, so the item is answered with MAV_MISSION_INVALID_PARAM1 before the target is
    # cast (docs/firmware.md, ``ap-nan``).
    rig = Rig("ardupilot")
    try:
        home = MissionItemInt(target_system=1, target_component=1, seq=0, frame=0, command=16)
        jump = MissionItemInt(target_system=1, target_component=1, seq=1, frame=2, command=177, param1=value, param2=1.0)
        rig.gcs.send(MissionCount(target_system=1, target_component=1, count=2))
        answers: list[Message] = []
        for item in (home, jump):
            answers += rig.drain(0.3)
            rig.gcs.send(item)
        answers += rig.drain(0.3)
        acks = [m for m in answers if isinstance(m, MissionAck)]
        assert [a.result for a in acks] == [MissionResult.INVALID_PARAM1]
        client = MissionClient(rig.ground, rig.clock)
        rig.clock.advance(10.0)
        assert len(client.download()) <= 5  # still serving
    finally:
        rig.close()


def test_ardupilot_home_position_comes_after_the_ack_of_request_message() -> None:
    rig = Rig("ardupilot")
    try:
        assert names(rig.command(REQUEST_MESSAGE, 242.0)) == ["ACK 0", "HOME_POSITION"]
        assert names(rig.command(GET_HOME_POSITION, 0.0)) == ["HOME_POSITION", "ACK 0"]
    finally:
        rig.close()


def test_px4_sends_home_position_before_its_ack() -> None:
    rig = Rig("px4")
    try:
        assert names(rig.command(REQUEST_MESSAGE, 242.0)) == ["HOME_POSITION", "ACK 0"]
        assert names(rig.command(GET_HOME_POSITION, 0.0)) == ["HOME_POSITION", "ACK 0"]
    finally:
        rig.close()


@pytest.mark.parametrize(
    ("flavour", "request_result", "get_result"),
    [("ardupilot", ACCEPTED, FAILED), ("px4", DENIED, DENIED)],
)
def test_without_a_home_no_home_position_is_sent(flavour: str, request_result: int, get_result: int) -> None:
    rig = Rig(flavour, home_set=False)
    try:
        first = rig.command(REQUEST_MESSAGE, 242.0)
        second = rig.command(GET_HOME_POSITION, 0.0)
        assert [m for m in first + second if isinstance(m, OtherMessage) and m.name == "HOME_POSITION"] == []
        assert [m.result for m in first if isinstance(m, CommandAck)] == [request_result]
        assert [m.result for m in second if isinstance(m, CommandAck)] == [get_result]
    finally:
        rig.close()


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_hostile_datagrams_do_not_stop_the_mock(flavour: str) -> None:
    rig = Rig(flavour)
    try:
        kinds: set[str] = set()
        for kind, data in hostile_datagrams(seed=13 if flavour == "px4" else 14, count=1500):
            kinds.add(kind)
            rig.ground.send(data)
            rig.clock.advance(0.002)
        assert len(kinds) == 7
        rig.clock.advance(10.0)  # let any transfer a hostile frame opened time out, as the firmware's do
        rig.drain(1.0)  # the answers to frames that claimed to come from us
        client = MissionClient(rig.ground, rig.clock)
        new = make_mission(7, offset=30)
        report = client.upload(new)
        assert report.verified
        kept = rig.mock.kept(new)  # what this firmware keeps of it (Copter: no acceptance radius)
        assert not compare_missions(kept, client.download(), VerifyPolicy.for_flavour(Flavour(flavour)))
    finally:
        rig.close()
