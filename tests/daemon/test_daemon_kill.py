"""A daemon process killed (SIGKILL) in the middle of its upload, then started again.

Real processes over loopback UDP: ``mock-autopilot`` (slowed with ``--delay``) and ``daemon``
with ``-vv --log-json``, killed when its upload has sent a few items; then ``daemon --once``
with the same ``--state-dir``. The test reads the vehicle's list itself: it is the whole
rewrite, never a mix, and the second run's log says what it found and did.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from quicknav_mav.daemon.journal import JOURNAL_NAME
from quicknav_mav.formats import write_flight_plan
from quicknav_mav.mavlink.link import FakeClock
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions
from quicknav_mav.mavlink.wire_items import Flavour
from quicknav_mav.mission.model import FlightPlan
from quicknav_mav.testing.autopilot import MockAutopilot

from ..mavlink.test_autopilot_cli import free_udp_port
from ..processes import vehicle_list
from .helpers import OBSTACLES, at, daemon_rewrite, line_mission

CLI = [sys.executable, "-m", "quicknav_mav"]
ORIGINAL = line_mission((0, 0), (200, 0), (200, 50), (0, 50), (0, 150), (50, 150))
OBSTACLE_YAML = "safe_margin_m: 2.0\nobstacles:\n" + "".join(
    f"  - id: {spec.id}\n    lat: {lat}\n    lon: {lon}\n    half_size_m: 10.0\n"
    for spec, (lat, lon) in zip(OBSTACLES.obstacles, (at(100, 0), at(0, 100)), strict=True)
)


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_a_daemon_killed_mid_upload_is_completed_by_the_next_run(
    flavour: str, procs: list[subprocess.Popen[str]], tmp_path: Path
) -> None:
    port = free_udp_port()
    preload = tmp_path / "mission.waypoints"
    write_flight_plan(preload, FlightPlan(mission=ORIGINAL))
    obstacles = tmp_path / "obstacles.yaml"
    obstacles.write_text(OBSTACLE_YAML, encoding="utf-8")
    state = tmp_path / "state"
    procs.append(
        subprocess.Popen(
            [*CLI, "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}", "--flavour", flavour,
             "--mission", str(preload), "--delay", "0.04"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, text=True,
        )
    )  # fmt: skip
    daemon_argv = [*CLI, "-vv", "--log-json", "daemon", "--connect", f"udpout:127.0.0.1:{port}",
                   "--obstacles", str(obstacles), "--state-dir", str(state), "--poll-interval", "60"]  # fmt: skip
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    first = subprocess.Popen(daemon_argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    procs.append(first)
    assert first.stderr is not None
    seen = []
    for line in first.stderr:
        seen.append(line)
        if '"upload: 4/' in line:
            break
    else:
        raise AssertionError("the daemon's upload never got going:\n" + "".join(seen))
    first.send_signal(signal.SIGKILL)
    first.wait(10)
    assert (state / JOURNAL_NAME).exists()  # what it was replacing, written down before it started

    second = subprocess.run([*daemon_argv, "--once"], capture_output=True, text=True, env=env, timeout=90)
    assert second.returncode == 0, second.stderr[-3000:]
    events = [json.loads(line) for line in second.stderr.splitlines() if line.startswith("{")]
    journal = [e for e in events if e.get("event") == "journal"]
    assert journal, second.stderr[-3000:]
    # The next run plans the original again, for the path the vehicle flies (the mock's defaults).
    expected = MockAutopilot([], FakeClock(), flavour=flavour).kept(daemon_rewrite(ORIGINAL, flavour))
    on_vehicle = vehicle_list(port)
    assert not compare_missions(expected, on_vehicle, VerifyPolicy.for_flavour(Flavour(flavour)))
    assert not (state / JOURNAL_NAME).exists()
    texts = [e.get("msg", "") for e in events if e.get("event") == "statustext"]
    if flavour == "ardupilot":
        # ArduPilot held the first items of the rewrite and the original's after them.
        assert journal[0]["holds"] == "cut"
        assert any("half-uploaded mission; fixing" in t for t in texts), texts
    else:
        assert journal[0]["holds"] == "original"  # PX4 replaces its list only once complete
    assert any("avoidance points" in t for t in texts), texts
