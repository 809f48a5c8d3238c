"""The configured action when the new obstacles cannot be avoided (``in_flight_action``):
``loiter`` and ``rtl`` send MAV_CMD_DO_SET_MODE with each firmware's own mode numbers, once,
only when asked and only when there is a problem; ``warn`` sends nothing but the STATUSTEXT.

The numbers are each firmware's, written out here (not taken from ``firmware.modes``):
ArduCopter ``Mode::Number`` LOITER 5, RTL 6 (``ArduCopter/mode.h``); ArduPlane LOITER 12, RTL 11
(``ArduPlane/mode.h``); both as DO_SET_MODE param2 with param1 MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
(``GCS_MAVLINK::handle_command_do_set_mode``). PX4: main mode AUTO 4 in param2, sub mode
AUTO_LOITER 3 / AUTO_RTL 5 in param3 (``px4_custom_mode.h``, ``Commander::handle_command``).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from quicknav_mav.mavlink.messages import CommandLong
from quicknav_mav.testing.autopilot import MockAutopilot

from .rigs import fly_fake

CMD_DO_SET_MODE = 176
CMD_RETURN_TO_LAUNCH = 20
COMPANION = 191
MODE_PARAMS = {
    ("copter", "loiter"): (1.0, 5.0, 0.0),
    ("copter", "rtl"): (1.0, 6.0, 0.0),
    ("plane", "loiter"): (1.0, 12.0, 0.0),
    ("plane", "rtl"): (1.0, 11.0, 0.0),
    ("px4-mc", "loiter"): (1.0, 4.0, 3.0),
    ("px4-mc", "rtl"): (1.0, 4.0, 5.0),
}


@pytest.fixture
def commands(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[tuple[int, tuple[float, ...]]]]:
    """Every COMMAND_LONG the mock receives from the companion (the daemon): (command, params)."""
    seen: list[tuple[int, tuple[float, ...]]] = []
    original = MockAutopilot._command

    def recording(self: MockAutopilot, peer: object, cmd: CommandLong) -> None:
        if getattr(peer, "compid", None) == COMPANION:
            seen.append((cmd.command, tuple(cmd.params)))
        original(self, peer, cmd)  # type: ignore[arg-type]

    monkeypatch.setattr(MockAutopilot, "_command", recording)
    yield seen


def _modes_after(run: object, after_s: float) -> list[str]:
    flight = run.mock.flight  # type: ignore[attr-defined]
    return list(dict.fromkeys(s.mode for s in flight.track if s.t_s >= after_s))


@pytest.mark.parametrize("action", ["loiter", "rtl"])
@pytest.mark.parametrize("vehicle", ["copter", "plane", "px4-mc"])
def test_loiter_and_rtl_are_commanded_once_with_the_firmwares_mode_numbers(
    vehicle: str, action: str, commands: list[tuple[int, tuple[float, ...]]]
) -> None:
    run = fly_fake(vehicle, "around", in_flight_action=action)
    set_mode = [params for command, params in commands if command == CMD_DO_SET_MODE]
    assert [p[:3] for p in set_mode] == [MODE_PARAMS[(vehicle, action)]]
    assert run.fired_at is not None
    assert _modes_after(run, run.fired_at)[-1] == action  # the vehicle took the mode
    # The command's outcome, then the warning naming the obstacle, the item and the action.
    assert run.texts == [
        f"QuickNav: {action.upper()} sent",
        f"QuickNav: inside crane-1 at item 3; {action.upper()}",
    ]
    assert run.companion_uploads == 0  # and the mission stays as it was


@pytest.mark.parametrize("vehicle", ["copter", "plane", "px4-mc"])
def test_warn_sends_nothing_but_the_statustext(
    vehicle: str, commands: list[tuple[int, tuple[float, ...]]]
) -> None:
    run = fly_fake(vehicle, "around", in_flight_action="warn")
    assert run.fired_at is not None
    sent = {command for command, _ in commands}
    assert CMD_DO_SET_MODE not in sent and CMD_RETURN_TO_LAUNCH not in sent, commands
    assert "auto" in _modes_after(run, run.fired_at)
    assert set(_modes_after(run, run.fired_at)) <= {"auto", "rtl"}  # flies on; its own RTL item at the end
    assert run.texts == ["QuickNav: inside crane-1 at item 3; unchanged"]


@pytest.mark.parametrize("vehicle", ["copter", "px4-mc"])
def test_no_action_when_the_re_plan_succeeds(
    vehicle: str, commands: list[tuple[int, tuple[float, ...]]]
) -> None:
    run = fly_fake(vehicle, "ahead", in_flight_action="rtl")
    assert run.companion_uploads >= 1
    assert CMD_DO_SET_MODE not in {command for command, _ in commands}
    assert not any("RTL" in t for t in run.texts), run.texts
