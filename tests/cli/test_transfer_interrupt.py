"""Ctrl-C and SIGTERM during ``upload`` and ``rewrite --connect``: the vehicle ends with the
original or the new mission, never a mix, and the command says which.

Every run is a real process pair over loopback UDP: ``mock-autopilot`` (ArduPilot or PX4,
slowed with ``--delay`` so that the transfer takes a few seconds) and the command under test
with ``-vv``, whose per-item progress lines show when the upload is under way; the signal is
sent when item 5 of the upload has been asked for. Afterwards the test reads the vehicle's list
itself and compares it with the original and the new mission.

Before this, one signal gave "interrupted", status 130 and a vehicle holding part of the new list.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quicknav_mav.formats import write_flight_plan
from quicknav_mav.mavlink.link import FakeClock
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.mission.model import FlightPlan, Mission
from quicknav_mav.testing.autopilot import DEFAULT_VEHICLES, MockAutopilot
from quicknav_mav.testing.reliability import make_mission

from ..mavlink.test_autopilot_cli import free_udp_port
from ..processes import vehicle_list

HOME = (-35.3632621, 149.1652374)  # the mock autopilot's home


def line_mission(count: int, *, offset: int) -> Mission:
    """``count`` waypoints in a line near the mock's home, distinct for each ``offset``."""
    moved = make_mission(count, offset=offset)
    dlat, dlon = HOME[0] - 47.3977420, HOME[1] - 8.5455940
    return moved.with_items(tuple(i.with_changes(x=i.x + dlat, y=i.y + dlon) for i in moved.items))


ORIGINAL = line_mission(30, offset=4)
NEW = line_mission(40, offset=3)
CLI = [sys.executable, "-m", "quicknav_mav"]
FAST = ["--timeout", "0.5", "--item-timeout", "0.2"]


def start_vehicle(procs: list[subprocess.Popen[str]], tmp_path: Path, flavour: str, mission: Mission) -> int:
    port = free_udp_port()
    preload = tmp_path / "on-vehicle.waypoints"
    write_flight_plan(preload, FlightPlan(mission=mission))
    procs.append(
        subprocess.Popen(
            [*CLI, "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}", "--flavour", flavour,
             "--mission", str(preload), "--delay", "0.015", "--vehicle", DEFAULT_VEHICLES[flavour].value],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, text=True,
        )
    )  # fmt: skip
    return port


def same(on_vehicle: Mission, sent: Mission, flavour: str) -> bool:
    """The vehicle holds ``sent`` as its firmware keeps it (the vehicle ``start_vehicle`` runs)."""
    kept = MockAutopilot([], FakeClock(), flavour=flavour).kept(sent)
    return not compare_missions(kept, on_vehicle, VerifyPolicy.for_flavour(Flavour(flavour)))


def run_interrupted(
    procs: list[subprocess.Popen[str]], argv: list[str], signals: list[signal.Signals]
) -> tuple[int, str]:
    """Run ``argv``; when its upload asks for item 5, send ``signals`` 0.2 s apart."""
    proc = subprocess.Popen(
        [*CLI, "-vv", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    procs.append(proc)
    assert proc.stderr is not None
    seen: list[str] = []
    for line in proc.stderr:
        seen.append(line)
        if "upload: 5/" in line:
            break
    else:
        raise AssertionError("the upload never got going:\n" + "".join(seen))
    for sig in signals:
        proc.send_signal(sig)
        time.sleep(0.2)
    rest = proc.stderr.read()
    status = proc.wait(60)
    return status, "".join(seen) + rest


def last_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("quicknav-mav:")]
    assert len(lines) == 1, err
    return lines[0]


CASES = [
    ("ardupilot", [signal.SIGINT]),
    ("ardupilot", [signal.SIGTERM]),
    ("ardupilot", [signal.SIGINT, signal.SIGINT]),
    ("ardupilot", [signal.SIGTERM, signal.SIGTERM]),
    ("px4", [signal.SIGTERM]),
    ("px4", [signal.SIGINT, signal.SIGINT]),
]


def case_id(case: tuple[str, list[signal.Signals]]) -> str:
    return f"{case[0]}-{'-'.join(s.name for s in case[1])}"


@pytest.mark.parametrize("case", CASES, ids=[case_id(c) for c in CASES])
def test_an_interrupted_upload_leaves_the_new_or_the_original_mission(
    case: tuple[str, list[signal.Signals]], procs: list[subprocess.Popen[str]], tmp_path: Path
) -> None:
    flavour, signals = case
    port = start_vehicle(procs, tmp_path, flavour, ORIGINAL)
    new_file = tmp_path / "new.waypoints"
    write_flight_plan(new_file, FlightPlan(mission=NEW))
    status, err = run_interrupted(
        procs, ["upload", "--connect", f"udpout:127.0.0.1:{port}", *FAST, str(new_file)], signals
    )
    assert status == 130, err
    line = last_line(err)
    on_vehicle = vehicle_list(port)
    assert "Traceback" not in err
    if len(signals) == 1:
        assert same(on_vehicle, NEW, flavour), line
        assert f"{new_file}: the vehicle holds the new MISSION list (40 items), verified" in line
    else:
        assert same(on_vehicle, ORIGINAL, flavour), line
        assert "the vehicle holds its original MISSION list (30 items)" in line
        assert "the original was put back, verified" in line


REWRITE_CASES = [
    ("ardupilot", [signal.SIGTERM, signal.SIGTERM]),
    ("ardupilot", [signal.SIGINT]),
    ("px4", [signal.SIGINT]),
    ("px4", [signal.SIGTERM, signal.SIGTERM]),
]


@pytest.mark.parametrize("case", REWRITE_CASES, ids=[case_id(c) for c in REWRITE_CASES])
def test_an_interrupted_rewrite_leaves_the_rewrite_or_the_original_mission(
    case: tuple[str, list[signal.Signals]], procs: list[subprocess.Popen[str]], tmp_path: Path
) -> None:
    flavour, signals = case
    port = start_vehicle(procs, tmp_path, flavour, ORIGINAL)
    first = ORIGINAL.items[0]
    obstacles = tmp_path / "obstacles.yaml"
    # A mast halfway along the first leg: the rewrite inserts points and uploads 30+ items.
    obstacles.write_text(
        f"safe_margin_m: 2\nobstacles:\n  - id: mast\n    lat: {first.x + 0.5e-4}\n    lon: {first.y}\n",
        encoding="utf-8",
    )
    report = tmp_path / "report.json"
    status, err = run_interrupted(
        procs,
        ["rewrite", "--connect", f"udpout:127.0.0.1:{port}", *FAST, "--obstacles", str(obstacles),
         "--report", str(report)],
        signals,
    )  # fmt: skip
    assert status == 130, err
    line = last_line(err)
    on_vehicle = vehicle_list(port)
    if len(signals) == 1:
        assert len(on_vehicle.items) > len(ORIGINAL.items), line  # the rewrite, whole
        assert "the vehicle holds the new MISSION list" in line and "verified" in line
    else:
        assert same(on_vehicle, ORIGINAL, flavour), line
        assert "the vehicle holds its original MISSION list (30 items)" in line
        assert '"interrupted"' in report.read_text(encoding="utf-8")


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_third_signal_stops_the_restore_and_says_check_the_mission(
    flavour: str, procs: list[subprocess.Popen[str]], tmp_path: Path
) -> None:
    # Two signals cut the upload; the third comes once the restore of the original is under way
    # (its own "upload: 5/" progress line): the command stops and says it cannot vouch.
    port = start_vehicle(procs, tmp_path, flavour, ORIGINAL)
    new_file = tmp_path / "new.waypoints"
    write_flight_plan(new_file, FlightPlan(mission=NEW))
    proc = subprocess.Popen(
        [*CLI, "-vv", "upload", "--connect", f"udpout:127.0.0.1:{port}", *FAST, str(new_file)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    procs.append(proc)
    assert proc.stderr is not None
    seen: list[str] = []
    signalled = 0
    for line in proc.stderr:
        seen.append(line)
        if signalled == 0 and "upload: 5/" in line:
            proc.send_signal(signal.SIGINT)
            time.sleep(0.2)  # two signals at once would arrive as one
            proc.send_signal(signal.SIGINT)
            signalled = 2
        elif signalled == 2 and "upload: 5/" in line:  # the restore, 5 items in
            proc.send_signal(signal.SIGINT)
            signalled = 3
    status = proc.wait(60)
    err = "".join(seen)
    assert signalled == 3, err
    assert status == 130 and "Traceback" not in err
    line = last_line(err)
    assert "CHECK THE MISSION" in line and "stopped by a third signal" in line, line
    assert "the upload was cut after" in line and "putting the original back (30 items)" in line
