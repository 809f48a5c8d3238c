"""Flags mean one thing everywhere: help on every option, ``-v`` after the command, the same
``--planner`` choices, MAVLink ids named for whose they are, and ``--tlog`` on every command
that talks MAVLink."""

from __future__ import annotations

import argparse
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quicknav_mav import cli
from quicknav_mav.cli import build_parser, main
from quicknav_mav.cli.daemon_cmd import settings_from_args
from quicknav_mav.daemon.config import PLANNERS as CONFIG_PLANNERS
from quicknav_mav.geo import PLANNERS
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.messages import Heartbeat, MissionCount, MissionItemInt
from quicknav_mav.mavlink.tlog import iter_tlog
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

ROOT = Path(__file__).resolve().parents[2]
PLAN = ROOT / "missions" / "example.plan"
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"
SCENARIO = ROOT / "missions" / "scenarios" / "figure4.json"
MAVLINK_COMMANDS = ("download", "upload", "rewrite", "daemon", "mock-autopilot")


def every_parser() -> list[argparse.ArgumentParser]:
    return [build_parser(), *cli._sub_parsers(build_parser())]


def command(name: str) -> argparse.ArgumentParser:
    for parser in every_parser():
        if parser.prog == f"quicknav-mav {name}":
            return parser
    raise AssertionError(name)


def option(parser: argparse.ArgumentParser, flag: str) -> argparse.Action:
    for action in parser._actions:
        if flag in action.option_strings:
            return action
    raise AssertionError(f"{parser.prog} has no {flag}")


def test_every_option_of_every_command_has_help() -> None:
    missing = [
        f"{parser.prog} {'/'.join(action.option_strings) or action.dest}"
        for parser in every_parser()
        for action in parser._actions
        if not isinstance(action, argparse._HelpAction | argparse._SubParsersAction | argparse._VersionAction)
        and (not action.help or action.help == argparse.SUPPRESS)
    ]
    assert missing == []
    assert len(every_parser()) >= 12  # every command and the four obstacles actions were walked


@pytest.mark.parametrize(
    ("argv", "verbose", "quiet", "json_lines"),
    [
        (["plan", str(SCENARIO), "-v"], 1, False, False),
        (["plan", str(SCENARIO), "-vv"], 2, False, False),
        (["-v", "plan", str(SCENARIO), "-v"], 2, False, False),  # before and after add up
        (["plan", "-q", str(SCENARIO)], 0, True, False),
        (["plan", str(SCENARIO), "--log-json"], 0, False, True),
        (["obstacles", "info", str(OBSTACLES), "-v"], 1, False, False),  # a nested command too
    ],
)
def test_logging_options_work_after_the_command(argv, verbose, quiet, json_lines, monkeypatch) -> None:
    seen: dict[str, object] = {}
    monkeypatch.setattr(cli, "configure_logging", lambda **kwargs: seen.update(kwargs))
    assert main(argv) == 0
    assert seen == {"verbose": verbose, "quiet": quiet, "json_lines": json_lines}


def test_every_rewriting_command_offers_the_same_planners_with_the_same_words() -> None:
    assert CONFIG_PLANNERS == PLANNERS  # the daemon's config and --help avoid importing geo
    actions = [
        option(command(name), "--planner") for name in ("plan", "convert", "rewrite", "daemon", "replay")
    ]
    assert {tuple(action.choices or ()) for action in actions} == {PLANNERS}
    assert len({action.help for action in actions}) == 1


def test_bruteforce_is_a_planner_of_convert_as_of_plan(tmp_path: Path, capsys) -> None:
    mission = ROOT / "missions" / "example.plan"
    assert main(["convert", str(mission), "--obstacles", str(OBSTACLES), "--planner", "bruteforce"]) == 0
    assert "planner bruteforce" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("name", "flag", "whose"),
    [
        *((name, "--target-system", "the vehicle's") for name in ("download", "upload", "rewrite", "daemon")),
        *((name, "--target-component", "the vehicle's") for name in ("download", "upload", "rewrite")),
        *((name, "--source-system", "our own") for name in ("download", "upload", "rewrite", "daemon")),
        *((name, "--source-component", "our own") for name in ("download", "upload", "rewrite", "daemon")),
        ("mock-autopilot", "--source-system", "the vehicle this mock plays"),
    ],
)
def test_id_flags_say_whose_id_they_are(name: str, flag: str, whose: str) -> None:
    assert whose in (option(command(name), flag).help or "")


@pytest.mark.parametrize(
    ("name", "old", "new", "dest"),
    [
        # The old names keep their old meaning in their command: the vehicle's in the
        # transfer commands, ours in the daemon and the mock.
        ("download", "--sysid", "--target-system", "sysid"),
        ("download", "--compid", "--target-component", "compid"),
        ("upload", "--our-sysid", "--source-system", "our_sysid"),
        ("rewrite", "--our-compid", "--source-component", "our_compid"),
        ("daemon", "--sysid", "--source-system", "sysid"),
        ("daemon", "--compid", "--source-component", "compid"),
        ("mock-autopilot", "--sysid", "--source-system", "sysid"),
    ],
)
def test_old_id_flags_are_aliases_of_the_new_ones(name: str, old: str, new: str, dest: str) -> None:
    action = option(command(name), new)
    assert old in action.option_strings and action.dest == dest
    assert "older name" in (action.help or "")


def test_the_daemons_old_and_new_id_flags_give_the_same_settings() -> None:
    base = ["daemon", "--connect", "udpin:127.0.0.1:14550", "--obstacles", str(OBSTACLES)]
    old = settings_from_args(build_parser().parse_args([*base, "--sysid", "7", "--compid", "42"]))
    new = settings_from_args(
        build_parser().parse_args([*base, "--source-system", "7", "--source-component", "42"])
    )
    assert (old.sysid, old.compid) == (new.sysid, new.compid) == (7, 42)


@pytest.mark.parametrize("flags", [["--target-system", "7"], ["--sysid", "7"]])
def test_download_talks_to_the_vehicle_the_target_flags_name(flags, tmp_path: Path, capsys) -> None:
    port = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([port], RealClock(), flavour="ardupilot", system_id=7)
    out = tmp_path / "got.plan"
    with AutopilotThread(mock):
        url = f"udpout:127.0.0.1:{port.local_address[1]}"
        assert main(["download", "--connect", url, "-o", str(out), "--source-system", "200", *flags]) == 0
    assert out.exists()
    assert main(["download", "--connect", url, "-o", str(out), "--heartbeat-timeout", "0.5"]) == 3
    assert "check --connect and --target-system/--target-component" in capsys.readouterr().err


def test_an_id_out_of_range_names_the_flag_and_its_old_name(capsys) -> None:
    assert main(["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.plan", "--target-system", "0"]) == 2
    assert "field --target-system/--sysid: must be 1..255" in capsys.readouterr().err


def test_every_mavlink_command_takes_tlog() -> None:
    for name in MAVLINK_COMMANDS:
        assert option(command(name), "--tlog").metavar == "FILE"


def _frames_in(path: Path) -> list[type]:
    return [type(message) for _, message in iter_tlog(path)]


def test_daemon_tlog_records_the_session(tmp_path: Path) -> None:
    port = UdpLink.listen("127.0.0.1", 0)
    from quicknav_mav.formats import read_flight_plan

    mock = MockAutopilot([port], RealClock(), flavour="ardupilot", mission=read_flight_plan(PLAN).mission)
    tlog = tmp_path / "daemon.tlog"
    with AutopilotThread(mock):
        status = main(["daemon", "--connect", f"udpout:127.0.0.1:{port.local_address[1]}", "--obstacles",
                       str(OBSTACLES), "--once", "--poll-interval", "0.3", "--tlog", str(tlog)])  # fmt: skip
    assert status == 0
    kinds = _frames_in(tlog)
    assert Heartbeat in kinds and MissionCount in kinds and MissionItemInt in kinds


def test_mock_autopilot_tlog_records_every_port(tmp_path: Path, procs) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    tlog = tmp_path / "mock.tlog"
    proc = subprocess.Popen(
        [sys.executable, "-m", "quicknav_mav", "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}",
         "--tlog", str(tlog)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    procs.append(proc)
    time.sleep(0.3)
    out = tmp_path / "m.plan"
    upload = subprocess.run(
        [sys.executable, "-m", "quicknav_mav", "upload", "--connect", f"udpout:127.0.0.1:{port}", str(PLAN),
         "--heartbeat-timeout", "10"],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert upload.returncode == 0, upload.stderr
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=10)
    assert proc.returncode == 0
    kinds = _frames_in(tlog)
    assert kinds.count(MissionCount) >= 2 and MissionItemInt in kinds  # the upload and its read-back
    assert not out.exists()


def test_the_daemon_config_loads_light_and_keeps_the_flight_choices_of_the_rewriter() -> None:
    import subprocess
    import sys

    from quicknav_mav.daemon import config
    from quicknav_mav.rewriting import flyable

    assert (config.FLIGHT_LEVERS, config.FLIGHT_POLICIES) == (flyable.FLIGHT_LEVERS, flyable.FLIGHT_POLICIES)
    # The settings alone bring in neither the daemon's loop nor the planner stack.
    code = "import sys, quicknav_mav.daemon.config; print(sorted(m for m in sys.modules if m in {'pyproj', 'quicknav_mav.daemon.service', 'quicknav_mav.rewriting.engine'}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_help_does_not_load_pyproj() -> None:
    # pyproj is the package's largest import (70-110 ms); geo.frame loads it when a frame is made.
    import subprocess
    import sys

    code = "import sys, quicknav_mav.cli as c; c.build_parser(); print('pyproj' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


HEAVY = ("quicknav_mav.cli.", "quicknav_mav.daemon", "quicknav_mav.mavlink", "quicknav_mav.rewriting",
         "quicknav_mav.formats", "quicknav_mav.geo", "quicknav_mav.testing", "pymavlink", "pyproj", "yaml",
         "matplotlib")  # fmt: skip


def loaded_by(argv: list[str]) -> list[str]:
    """The heavy modules a fresh interpreter has loaded after ``main(argv)``."""
    code = (
        "import sys\nfrom quicknav_mav.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
        f"print(sorted(m for m in sys.modules if m.startswith({HEAVY!r}) and m != 'quicknav_mav.cli.logs'))"
    )
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True)
    return eval(done.stdout.strip().splitlines()[-1])  # a list of module names, printed by repr


def test_help_imports_no_command_module() -> None:
    """``quicknav-mav --help`` lists every command from ``cli.COMMANDS`` and imports none of
    their modules (it took 0.5-0.7 s when it built every parser; docs/performance.md)."""
    assert loaded_by(["--help"]) == []
    assert loaded_by(["no-such-command"]) == []


def test_a_command_loads_its_own_module_only() -> None:
    loaded = loaded_by(["plan", "--help"])
    assert "quicknav_mav.cli.plan_cmd" in loaded
    assert not [m for m in loaded if m.startswith("quicknav_mav.cli.") and m.endswith("_cmd") and "plan" not in m]


def test_the_light_parser_says_what_the_full_one_says(capsys: pytest.CaptureFixture[str]) -> None:
    full = build_parser()
    assert build_parser("nothing", full=False).format_help() == full.format_help()
    for name in cli.COMMANDS:
        light = build_parser(name, full=False)
        assert command_help_of(light, name) == command_help_of(full, name)
    with pytest.raises(SystemExit):
        main(["daemn"])
    assert "invalid choice: 'daemn'" in capsys.readouterr().err


def command_help_of(parser: argparse.ArgumentParser, name: str) -> str:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[name].format_help()
    raise AssertionError(name)
