"""``quicknav-mav daemon`` as a user runs it: a subprocess against the mock autopilot on UDP."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats import read_flight_plan
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

ROOT = Path(__file__).resolve().parents[2]
PLAN = ROOT / "missions" / "example.plan"
PLAN_PX4 = ROOT / "missions" / "example-px4.plan"  # DO_LAND_START in frame 2, as PX4 takes it
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"
FAST = ["--poll-interval", "0.3"]


@contextmanager
def mock_autopilot(flavour: str = "ardupilot") -> Iterator[tuple[MockAutopilot, int]]:
    port = UdpLink.listen("127.0.0.1", 0)
    mission = read_flight_plan(PLAN_PX4 if flavour == "px4" else PLAN).mission
    mock = MockAutopilot([port], RealClock(), flavour=flavour, mission=mission)
    with AutopilotThread(mock):
        yield mock, port.local_address[1]


def daemon(*args: str, timeout: float = 30.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "quicknav_mav", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def json_lines(stderr: str) -> list[dict]:
    return [json.loads(line) for line in stderr.splitlines() if line.startswith("{")]


def test_once_rewrites_the_vehicle_mission_and_logs_json_lines() -> None:
    with mock_autopilot() as (mock, port):
        before = len(mock.mission().items)
        result = daemon(
            "-v", "--log-json", "daemon", "--connect", f"udpout:127.0.0.1:{port}", "--obstacles", str(OBSTACLES),
            "--clearance", "2", "--once", *FAST,
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        assert len(mock.mission().items) > before
    events = {entry.get("event"): entry for entry in json_lines(result.stderr)}
    assert events["uploaded"]["inserted"] > 0 and events["uploaded"]["items_before"] == before
    assert events["statustext"]["msg"].startswith("STATUSTEXT QuickNav: ")
    assert {"start", "autopilot", "new_mission", "stop"} <= set(events)


def test_dry_run_uploads_nothing() -> None:
    with mock_autopilot("px4") as (mock, port):
        result = daemon("daemon", "--connect", f"udpout:127.0.0.1:{port}", "--obstacles", str(OBSTACLES),
                        "--once", "--dry-run", *FAST)  # fmt: skip
        assert result.returncode == 0, result.stderr
        assert mock.completed == []


def test_config_file_replaces_the_flags_and_flags_win(tmp_path: Path) -> None:
    with mock_autopilot() as (mock, port):
        config = tmp_path / "daemon.yaml"
        config.write_text(
            f"connect: udpout:127.0.0.1:{port}\nobstacles: {OBSTACLES}\nonce: true\npoll_interval: 0.3\n"
            "dry_run: true\n"
        )
        result = daemon("daemon", "--config", str(config))
        assert result.returncode == 0, result.stderr
        assert mock.completed == []  # the file's dry_run
        config.write_text(config.read_text().replace("dry_run: true", "dry_run: false"))
        result = daemon("daemon", "--config", str(config), "--dry-run")
        assert result.returncode == 0 and mock.completed == []  # the flag wins


def test_sigterm_stops_the_daemon_cleanly(tmp_path: Path) -> None:
    with mock_autopilot() as (mock, port):
        proc = subprocess.Popen(
            [sys.executable, "-m", "quicknav_mav", "-v", "--log-json", "daemon", "--connect",
             f"udpout:127.0.0.1:{port}", "--obstacles", str(OBSTACLES), *FAST],
            stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 20
            while not mock.completed and time.monotonic() < deadline:
                time.sleep(0.05)
            assert mock.completed, "the daemon never uploaded"
            proc.send_signal(signal.SIGTERM)
            _, stderr = proc.communicate(timeout=10)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == 0
        stop = [e for e in json_lines(stderr) if e.get("event") == "stop"]
        assert stop and stop[0]["reason"] == "SIGTERM received"


def test_the_signing_key_never_appears_in_the_logs(tmp_path: Path) -> None:
    key = tmp_path / "fleet.key"
    secret = os.urandom(32)
    key.write_bytes(secret)
    with mock_autopilot() as (_, port):
        # The mock does not sign: the daemon signs what it sends and accepts the unsigned replies.
        result = daemon("-vv", "--log-json", "daemon", "--connect", f"udpout:127.0.0.1:{port}", "--obstacles",
                        str(OBSTACLES), "--once", "--dry-run", "--signing-key", str(key), *FAST)  # fmt: skip
    assert result.returncode == 0, result.stderr
    for form in (secret.hex(), secret.hex().upper(), repr(secret)):
        assert form not in result.stderr and form not in result.stdout
    assert '"signing": true' in result.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--obstacles", str(OBSTACLES)], "--connect"),
        (["--connect", "udpin:0.0.0.0:14550"], "obstacles"),
        (["--connect", "bogus:1", "--obstacles", str(OBSTACLES)], "bad connection URL"),
        (["--connect", "udpin:127.0.0.1:0", "--obstacles", "/nonexistent.yaml"], "nonexistent.yaml"),
        (["--connect", "udpin:127.0.0.1:0", "--obstacles", str(OBSTACLES), "--require-signing"], "signing"),
        (
            [
                "--connect",
                "udpin:127.0.0.1:0",
                "--obstacles",
                str(OBSTACLES),
                "--signing-key",
                "/nonexistent.key",
            ],
            "nonexistent.key",
        ),
    ],
)
def test_user_errors_are_one_line_with_status_2(args: list[str], needle: str, capsys) -> None:
    assert main(["daemon", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "Traceback" not in err[0]


def test_unknown_config_key_names_it(tmp_path: Path, capsys) -> None:
    config = tmp_path / "d.yaml"
    config.write_text("connect: udpin:0.0.0.0:14550\nobstacles: o.yaml\npoll_interal: 2\n")
    assert main(["daemon", "--config", str(config)]) == 2
    assert "poll_interal" in capsys.readouterr().err


def test_once_without_an_autopilot_is_a_link_failure(capsys) -> None:
    silent = UdpLink.listen("127.0.0.1", 0)
    try:
        port = silent.local_address[1]
        config_args = [
            "daemon",
            "--connect",
            f"udpout:127.0.0.1:{port}",
            "--obstacles",
            str(OBSTACLES),
            "--once",
        ]
        result = daemon(*config_args, "--config", str(_reconnect_config(port)))
    finally:
        silent.close()
    assert result.returncode == 3


def _reconnect_config(port: int) -> Path:
    import tempfile

    path = Path(tempfile.mkdtemp()) / "d.yaml"
    path.write_text("reconnect_after: 0.5\n")
    return path


# ---- the vehicle's geofence ---------------------------------------------------------------------


@contextmanager
def fenced_autopilot(flavour: str, fence: object) -> Iterator[tuple[MockAutopilot, int]]:
    from tests.daemon.helpers import CROSSING

    port = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([port], RealClock(), flavour=flavour, mission=CROSSING, fence=fence)  # type: ignore[arg-type]
    with AutopilotThread(mock):
        yield mock, port.local_address[1]


def tower_file(tmp_path: Path) -> Path:
    from tests.daemon.helpers import at

    lat, lon = at(100, 0)
    path = tmp_path / "tower.yaml"
    path.write_text(
        f"safe_margin_m: 2\nobstacles:\n  - id: tower\n    lat: {lat}\n    lon: {lon}\n    half_size_m: 10\n"
    )
    return path


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_once_refuses_a_rewrite_out_of_the_fence_over_udp(flavour: str, tmp_path: Path) -> None:
    from tests.daemon.helpers import CORRIDOR, CROSSING

    with fenced_autopilot(flavour, CORRIDOR) as (mock, port):
        result = daemon("-v", "--log-json", "daemon", "--connect", f"udpout:127.0.0.1:{port}",
                        "--obstacles", str(tower_file(tmp_path)), "--once", *FAST)  # fmt: skip
        assert result.returncode == 2, result.stderr
        assert mock.completed == []
        assert [i.wire_fields() for i in mock.mission().items] == [i.wire_fields() for i in mock.kept(CROSSING).items]
    (breach,) = [e for e in json_lines(result.stderr) if e.get("event") == "fence_breach"]
    assert breach["item"] == 2 and breach["fence_zones"] == "inclusion-poly-1"
    assert breach["obstacles"] == "tower" and isinstance(breach["lat"], float) and breach["policy"] == "error"
    assert "outside inclusion polygon inclusion-poly-1" in breach["msg"]
    texts = [e["msg"] for e in json_lines(result.stderr) if e.get("event") == "statustext"]
    assert texts == ["STATUSTEXT QuickNav: item 2 detour leaves fence; unchanged"]


def test_fence_policy_warn_uploads_over_udp(tmp_path: Path) -> None:
    from tests.daemon.helpers import CORRIDOR, CROSSING

    with fenced_autopilot("px4", CORRIDOR) as (mock, port):
        result = daemon("--log-json", "daemon", "--connect", f"udpout:127.0.0.1:{port}", "--obstacles",
                        str(tower_file(tmp_path)), "--once", "--fence-policy", "warn", *FAST)  # fmt: skip
        assert result.returncode == 0, result.stderr
        assert len(mock.mission().items) > len(CROSSING.items)
    codes = {e.get("code") for e in json_lines(result.stderr) if e.get("event") == "rewrite_warning"}
    assert "detour-leaves-fence" in codes
