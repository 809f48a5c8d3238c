"""``quicknav-mav download | upload | rewrite --connect`` end to end, against the mock autopilot
over real loopback UDP."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from quicknav_mav.cli import main
from quicknav_mav.errors import LinkTimeout
from quicknav_mav.formats import read_flight_plan, write_flight_plan
from quicknav_mav.mavlink.codec import quantize_item
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.tlog import iter_tlog
from quicknav_mav.mission.model import Command, FlightPlan, Frame, Mission, MissionItem, MissionType
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

FAST = ["--timeout", "0.3", "--item-timeout", "0.08"]
HOME = (-35.3632621, 149.1652374)


def leg_mission() -> Mission:
    """Takeoff, then a leg due east straight through the mast in ``OBSTACLES``."""
    lat, lon = HOME
    items = (
        MissionItem(command=Command.NAV_TAKEOFF, frame=Frame.GLOBAL_RELATIVE_ALT, x=lat, y=lon, z=10.0),
        MissionItem(
            command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL_RELATIVE_ALT, x=lat, y=lon + 0.0005, z=10.0
        ),
        MissionItem(
            command=Command.NAV_WAYPOINT, frame=Frame.GLOBAL_RELATIVE_ALT, x=lat, y=lon + 0.0015, z=10.0
        ),
    )
    return Mission(items=items)


OBSTACLES = f"""
safe_margin_m: 5.0
obstacles:
  - id: mast
    lat: {HOME[0]}
    lon: {HOME[1] + 0.001}
"""


def fields(m: Mission) -> list[tuple]:
    return [quantize_item(i).wire_fields() for i in m.items]


@pytest.fixture(params=["ardupilot", "px4"])
def vehicle(request) -> Iterator[tuple[str, MockAutopilot]]:
    link = UdpLink.listen("127.0.0.1", 0)
    autopilot = MockAutopilot([link], RealClock(), flavour=request.param, mission=leg_mission())
    with AutopilotThread(autopilot):
        yield f"udpout:127.0.0.1:{link.local_address[1]}", autopilot


def test_download_writes_the_vehicles_mission(vehicle, tmp_path: Path, capsys) -> None:
    url, autopilot = vehicle
    out = tmp_path / "got.plan"
    assert main(["download", "--connect", url, "-o", str(out), *FAST]) == 0
    assert fields(read_flight_plan(out).mission) == fields(autopilot.kept(leg_mission()))
    captured = capsys.readouterr()
    assert "downloaded 3 MISSION items" in captured.out
    assert captured.err == ""  # the vehicle's 'current' flag is state, not a loss worth a warning


@pytest.mark.parametrize("busy_poll", [[], ["--busy-poll", "0"], ["--busy-poll", "0.002"]])
def test_upload_a_file_then_download_it_back(vehicle, tmp_path: Path, capsys, busy_poll) -> None:
    url, autopilot = vehicle
    new = Mission(items=leg_mission().items[:2])
    source = tmp_path / "new.waypoints"
    write_flight_plan(source, FlightPlan(mission=new))
    assert main(["upload", "--connect", url, str(source), *FAST, *busy_poll]) == 0
    out = capsys.readouterr().out
    assert "uploaded 2 MISSION items" in out and "verified" in out
    assert fields(autopilot.mission()) == fields(autopilot.kept(read_flight_plan(source).mission))


def test_rewrite_detours_uploads_verifies_and_reports(vehicle, tmp_path: Path, capsys) -> None:
    url, autopilot = vehicle
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    report = tmp_path / "report.json"
    tlog = tmp_path / "session.tlog"
    status = main(["rewrite", "--connect", url, "--obstacles", str(obstacles), "--report", str(report),
                   "--tlog", str(tlog), *FAST])  # fmt: skip
    assert status == 0
    out = capsys.readouterr().out
    assert "rewrote 1 of" in out and "verified" in out
    data = json.loads(report.read_text())
    assert data["changed"] and data["inserted"] >= 1 and data["upload"]["verified"]
    stored = autopilot.mission()
    assert len(stored.items) == 3 + data["inserted"]
    assert any(record for record in iter_tlog(tlog))


def test_rewrite_dry_run_uploads_nothing(vehicle, tmp_path: Path, capsys) -> None:
    url, autopilot = vehicle
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    assert main(["rewrite", "--connect", url, "--obstacles", str(obstacles), "--dry-run", *FAST]) == 0
    assert "nothing uploaded (dry run)" in capsys.readouterr().out
    assert fields(autopilot.mission()) == fields(autopilot.kept(leg_mission()))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["download", "--connect", "udp:nowhere", "-o", "x.plan"],
            "bad connection URL 'udp:nowhere': no port",
        ),
        (
            ["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.plan", "--sysid", "0"],
            "--sysid: must be 1..255",
        ),
        (
            ["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.plan", "--timeout", "0"],
            "timeouts must be positive",
        ),
        (
            ["download", "--connect", "udpout:127.0.0.1:9", "-o", "x.plan", "--busy-poll", "-0.001"],
            "the busy-poll window must be zero or more: --timeout 1.5, --item-timeout 0.25, "
            "--retries 5, --busy-poll -0.001",
        ),
        (["upload", "--connect", "udpout:127.0.0.1:9", "missing.plan"], "missing.plan"),
        (
            ["rewrite", "--connect", "udpout:127.0.0.1:9"],
            "give --obstacles FILE and/or --obstacles-from-fence",
        ),
    ],
)
def test_user_errors_are_one_line_and_status_2(argv, message, tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.plan").exists()


@pytest.mark.parametrize("command", ["download", "upload", "rewrite"])
def test_no_vehicle_fails_after_the_heartbeat_wait_and_sends_nothing_else(
    command: str, tmp_path: Path, capsys
) -> None:
    """One line after --heartbeat-timeout, and the only frames sent are our HEARTBEATs: no
    transfer is tried (it used to be 52 s of upload attempts under a message that said 9 s)."""
    silent = UdpLink.listen("127.0.0.1", 0)  # bound, but nobody answers
    mission_file = tmp_path / "m.waypoints"
    write_flight_plan(mission_file, FlightPlan(mission=leg_mission()))
    obstacles = tmp_path / "o.yaml"
    obstacles.write_text(OBSTACLES, encoding="utf-8")
    out = tmp_path / "never.plan"
    extra = {
        "download": ["-o", str(out)],
        "upload": [str(mission_file)],
        "rewrite": ["--obstacles", str(obstacles)],
    }[command]
    argv = [command, "--connect", f"udpout:127.0.0.1:{silent.local_address[1]}", "--flavour", "px4",
            "--heartbeat-timeout", "1.5", *extra]  # fmt: skip
    try:
        assert main(argv) == 3
        received = []
        while True:
            try:
                received.append(silent.recv(0.05))
            except LinkTimeout:
                break
    finally:
        silent.close()
    err = capsys.readouterr().err.strip()
    assert "no HEARTBEAT from system 1 component 1 in 1.5 s" in err and len(err.splitlines()) == 1
    if command == "upload":
        assert err.startswith(f"quicknav-mav: error: {mission_file}: ")
    msgids = [frame[7] | frame[8] << 8 | frame[9] << 16 for frame in received]  # MAVLink 2 msgid
    assert msgids and set(msgids) == {0}, msgids  # HEARTBEATs only, about one a second
    assert len(msgids) <= 3
    assert not out.exists()


def test_upload_errors_name_the_file(vehicle, tmp_path: Path, capsys) -> None:
    url, autopilot = vehicle
    mission_file = tmp_path / "big.waypoints"
    write_flight_plan(mission_file, FlightPlan(mission=leg_mission()))
    autopilot.engine.storage.lists[0].capacity = 2  # the vehicle refuses it: NO_SPACE
    assert main(["upload", "--connect", url, *FAST, str(mission_file)]) == 3
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"quicknav-mav: error: {mission_file}: ") and "NO_SPACE" in err


def test_rewrite_refuses_an_armed_ardupilot_even_with_allow_armed(tmp_path: Path, capsys) -> None:
    link = UdpLink.listen("127.0.0.1", 0)
    autopilot = MockAutopilot([link], RealClock(), flavour="ardupilot", mission=leg_mission(), armed=True)
    obstacles = tmp_path / "o.yaml"
    obstacles.write_text(OBSTACLES, encoding="utf-8")
    url = f"udpout:127.0.0.1:{link.local_address[1]}"
    with AutopilotThread(autopilot):
        before = autopilot.stored()
        assert main(["rewrite", "--connect", url, *FAST, "--obstacles", str(obstacles)]) == 2
        err = capsys.readouterr().err.strip()
        assert "the vehicle is armed: nothing uploaded" in err and "--allow-armed" in err
        assert len(err.splitlines()) == 1
        assert autopilot.stored() == before and not autopilot.completed
        assert main(["rewrite", "--connect", url, *FAST, "--obstacles", str(obstacles), "--dry-run"]) == 0
        assert not autopilot.completed  # a dry run reports, as the daemon's does while armed
        # --allow-armed is accepted, but a whole rewrite never goes to an armed ArduPilot (it keeps
        # its index): the line says where a flying vehicle's mission is re-planned instead.
        assert main(["rewrite", "--connect", url, *FAST, "--obstacles", str(obstacles), "--allow-armed"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "daemon --in-flight" in err and "--allow-armed" in err
        assert autopilot.stored() == before and not autopilot.completed
        autopilot.disarm()
        assert main(["rewrite", "--connect", url, *FAST, "--obstacles", str(obstacles), "--allow-armed"]) == 0
        assert len(autopilot.mission().items) > len(leg_mission().items)


def test_download_fence_to_waypoints(tmp_path: Path) -> None:
    link = UdpLink.listen("127.0.0.1", 0)
    fence_items = tuple(
        MissionItem(command=5004, frame=Frame.GLOBAL, param1=25.0, x=-35.36 - k / 1000, y=149.16, z=0.0,
                    mission_type=MissionType.FENCE)
        for k in range(2)
    )  # fmt: skip
    fence = Mission(items=fence_items, mission_type=MissionType.FENCE)
    autopilot = MockAutopilot([link], RealClock(), flavour="ardupilot", fence=fence)
    out = tmp_path / "fence.waypoints"
    with AutopilotThread(autopilot):
        url = f"udpout:127.0.0.1:{link.local_address[1]}"
        assert main(["download", "--connect", url, "--type", "fence", "-o", str(out), *FAST]) == 0
    assert fields(read_flight_plan(out).fence) == fields(fence)


# ---- the vehicle's geofence: rewrite --connect checks the rewrite against it -------------------


def inclusion(south: float, north: float, west: float, east: float) -> Mission:
    """An inclusion polygon, in degrees relative to HOME."""
    corners = [(south, west), (south, east), (north, east), (north, west)]
    items = tuple(
        MissionItem(command=5001, frame=Frame.GLOBAL, param1=4.0, x=HOME[0] + dn, y=HOME[1] + de,
                    mission_type=MissionType.FENCE)
        for dn, de in corners
    )  # fmt: skip
    return Mission(items=items, mission_type=MissionType.FENCE)


CORRIDOR = inclusion(-0.00002, 0.00002, -0.0002, 0.0017)
"""About 4 m wide along leg_mission's eastward legs: the detour round the mast (5 m) leaves it."""
ROOMY = inclusion(-0.001, 0.001, -0.001, 0.003)


@pytest.fixture(params=["ardupilot", "px4"])
def fenced(request) -> Iterator[tuple[str, MockAutopilot, Callable[..., list[str]]]]:
    """A vehicle holding leg_mission and, as the test asks, a fence; and the rewrite command line."""
    made: list[AutopilotThread] = []

    def start(fence: Mission | None, **kwargs: Any) -> tuple[str, MockAutopilot]:
        link = UdpLink.listen("127.0.0.1", 0)
        autopilot = MockAutopilot([link], RealClock(), flavour=request.param, mission=leg_mission(),
                                  fence=fence, **kwargs)  # fmt: skip
        runner = AutopilotThread(autopilot)
        runner.__enter__()
        made.append(runner)
        return f"udpout:127.0.0.1:{link.local_address[1]}", autopilot

    try:
        yield start  # type: ignore[misc]
    finally:
        for runner in made:
            runner.__exit__(None, None, None)


def rewrite_argv(url: str, tmp_path: Path, *extra: str) -> list[str]:
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    return ["rewrite", "--connect", url, "--obstacles", str(obstacles), *FAST, *extra]


def test_rewrite_refuses_a_detour_out_of_the_vehicles_fence(fenced, tmp_path: Path, capsys) -> None:
    url, autopilot = fenced(CORRIDOR)
    report = tmp_path / "r.json"
    assert main(rewrite_argv(url, tmp_path, "--report", str(report))) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "nothing uploaded, the vehicle keeps its mission: leg " in err[0]
    assert "leaves the geofence" in err[0] and "inclusion polygon inclusion-poly-1" in err[0]
    assert fields(autopilot.mission()) == fields(autopilot.kept(leg_mission())) and autopilot.completed == []
    assert json.loads(report.read_text())["fence_breach"]["item"] is not None


def test_rewrite_uploads_a_detour_inside_the_fence(fenced, tmp_path: Path, capsys) -> None:
    url, autopilot = fenced(ROOMY)
    report = tmp_path / "r.json"
    assert main(rewrite_argv(url, tmp_path, "--report", str(report))) == 0
    assert len(autopilot.mission().items) > 3
    data = json.loads(report.read_text())
    flavour = autopilot.flavour.value
    assert data["fence"] == {"items": 4, "policy": "error", "rule": "any" if flavour == "px4" else "all",
                             "checked": True}  # fmt: skip


def test_rewrite_without_a_fence_on_the_vehicle_works_as_before(fenced, tmp_path: Path, capsys) -> None:
    url, autopilot = fenced(None)
    assert main(rewrite_argv(url, tmp_path)) == 0
    assert len(autopilot.mission().items) > 3
    assert "verified" in capsys.readouterr().out


def test_rewrite_fence_policy_warn_uploads_and_warns(fenced, tmp_path: Path, capsys) -> None:
    url, autopilot = fenced(CORRIDOR)
    assert main(rewrite_argv(url, tmp_path, "--fence-policy", "warn")) == 0
    assert len(autopilot.mission().items) > 3
    assert "the detour around obstacle(s) mast leaves the geofence" in capsys.readouterr().err


def test_rewrite_fence_policy_strict_refuses_the_missions_own_leg_outside(
    fenced, tmp_path: Path, capsys
) -> None:
    short = inclusion(-0.001, 0.001, -0.001, 0.001)  # leg_mission's last waypoint is outside
    url, autopilot = fenced(short)
    assert main(rewrite_argv(url, tmp_path)) == 0  # error: the operator's own leg is a warning
    assert len(autopilot.completed) == 1
    assert "straight leg left it too" in capsys.readouterr().err
    url, autopilot = fenced(short)
    assert main(rewrite_argv(url, tmp_path, "--fence-policy", "strict")) == 2
    assert autopilot.completed == [] and "leaves the geofence" in capsys.readouterr().err


def test_rewrite_over_mavlink1_goes_on_without_the_fence_unless_asked_for(tmp_path: Path, capsys) -> None:
    # ArduPilot refuses FENCE transfers on a MAVLink 1 link.
    link = UdpLink.listen("127.0.0.1", 0)
    autopilot = MockAutopilot([link], RealClock(), flavour="ardupilot", mission=leg_mission(), fence=CORRIDOR,
                              mavlink1=True)  # fmt: skip
    with AutopilotThread(autopilot):
        url = f"udpout:127.0.0.1:{link.local_address[1]}"
        assert main(rewrite_argv(url, tmp_path, "--fence-policy", "error")) == 3
        err = capsys.readouterr().err.strip().splitlines()
        assert autopilot.completed == []
        assert err[-1].endswith("the fence check was asked for (--fence-policy, --fence-rule or "
                                "--obstacles-from-fence); nothing uploaded")  # fmt: skip
        assert main(rewrite_argv(url, tmp_path)) == 0
        assert "rewriting without the fence check" in capsys.readouterr().err
        assert len(autopilot.completed) == 1


# ---- MAVLink 2 signing: the CLI client against the mock-autopilot process ----------------------

SECRET = bytes(range(100, 132))


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture
def signed_vehicle(tmp_path: Path) -> Iterator[tuple[str, Path, subprocess.Popen[str]]]:
    """``quicknav-mav mock-autopilot`` as a process that signs and requires signing."""
    key = tmp_path / "fleet.key"
    key.write_bytes(SECRET)
    port = free_udp_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "quicknav_mav", "-v", "mock-autopilot", "--listen", f"udpin:127.0.0.1:{port}",
         "--flavour", "px4", "--signing-key", str(key), "--require-signing", "--link-id", "3"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        yield f"udpout:127.0.0.1:{port}", key, proc
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            proc.communicate(timeout=10)


def _stop(proc: subprocess.Popen[str]) -> str:
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=10)
    assert proc.returncode == 0, stderr
    return stderr


def _plan(tmp_path: Path) -> Path:
    source = tmp_path / "new.waypoints"
    write_flight_plan(source, FlightPlan(mission=Mission(items=leg_mission().items[:2])))
    return source


def _secret_forms(path: Path) -> list[str]:
    return [SECRET.hex(), SECRET.hex().upper(), repr(SECRET), path.read_bytes().decode("latin-1")]


def test_a_signed_upload_to_a_signed_mock_autopilot_works(signed_vehicle, tmp_path: Path, capsys) -> None:
    url, key, proc = signed_vehicle
    source = _plan(tmp_path)
    state = tmp_path / "signing.state"
    argv = ["-vv", "upload", "--connect", url, str(source), "--signing-key", str(key),
            "--link-id", "7", "--signing-state", str(state), *FAST]  # fmt: skip
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "uploaded 2 MISSION items (px4), verified" in captured.out
    assert state.read_text().strip().isdigit()  # the timestamp survives this run
    log = _stop(proc)
    assert "mission upload from 255/190 on link 0: ACCEPTED, 2 items stored" in log
    assert "signing (link ids 3..3, required)" in log
    for secret in _secret_forms(key):
        assert secret not in captured.out + captured.err + log


def test_an_unsigned_upload_is_rejected_with_one_line_and_status_3(
    signed_vehicle, tmp_path: Path, capsys
) -> None:
    url, key, proc = signed_vehicle
    argv = ["upload", "--connect", url, str(_plan(tmp_path)), "--timeout", "0.2", "--retries", "1"]
    assert main(argv) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "the vehicle signs its frames (MAVLink 2 signing) and ours are unsigned" in err
    assert "--signing-key" in err
    log = _stop(proc)
    assert "ACCEPTED" not in log  # nothing reached the vehicle


def test_a_wrong_key_is_rejected(signed_vehicle, tmp_path: Path, capsys) -> None:
    url, key, proc = signed_vehicle
    wrong = tmp_path / "wrong.pass"
    wrong.write_text("another fleet\n")
    argv = ["upload", "--connect", url, str(_plan(tmp_path)), "--signing-passphrase-file", str(wrong),
            "--flavour", "px4", "--timeout", "0.2", "--retries", "1"]  # fmt: skip
    assert main(argv) == 3
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "failed the signature check: the signing key is not the vehicle's" in err
    assert "another fleet" not in err
    log = _stop(proc)
    assert "ACCEPTED" not in log
    assert "signing: 0 good" in log and " rejected" in log  # the mock refused every frame of ours


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--require-signing"], "--require-signing needs --signing-key FILE"),
        (["--signing-key", "/nonexistent.key"], "nonexistent.key"),
        (["--signing-key", "KEY", "--link-id", "300"], "link_id 300 must be 0-255"),
    ],
)
def test_signing_flag_errors_are_one_line_and_status_2(flags, message, tmp_path: Path, capsys) -> None:
    key = tmp_path / "k"
    key.write_bytes(SECRET)
    flags = [str(key) if flag == "KEY" else flag for flag in flags]
    argv = ["download", "--connect", "udpout:127.0.0.1:9", "-o", str(tmp_path / "x.plan"), *flags]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert SECRET.hex() not in err


def _failing_writes(monkeypatch, fail: Callable[[int], bool]) -> list[str]:
    """Make the rewrite's report writes fail on the calls ``fail`` picks (disk full)."""
    from quicknav_mav.cli import transfer_cmd
    from quicknav_mav.errors import UserInputError

    real = transfer_cmd.write_text_atomic
    written: list[str] = []

    def write(path: Any, text: str) -> None:
        if fail(len(written)):
            written.append("failed")
            raise UserInputError(f"{path}: cannot write: No space left on device")
        written.append(text)
        real(path, text)

    monkeypatch.setattr(transfer_cmd, "write_text_atomic", write)
    return written


def test_a_report_that_cannot_be_written_stops_before_the_vehicle_is_touched(
    vehicle, tmp_path: Path, capsys, monkeypatch
) -> None:
    url, autopilot = vehicle
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    _failing_writes(monkeypatch, lambda n: True)
    argv = ["rewrite", "--connect", url, "--obstacles", str(obstacles), "--report", str(tmp_path / "r.json")]
    assert main([*argv, *FAST]) == 2
    assert "No space left" in capsys.readouterr().err
    assert fields(autopilot.mission()) == fields(autopilot.kept(leg_mission()))  # nothing uploaded


def test_a_report_failing_after_the_upload_says_the_vehicle_has_the_new_mission(
    vehicle, tmp_path: Path, capsys, monkeypatch
) -> None:
    url, autopilot = vehicle
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    report = tmp_path / "r.json"
    _failing_writes(monkeypatch, lambda n: n >= 1)  # the pending report is written, the final one fails
    assert main(["rewrite", "--connect", url, "--obstacles", str(obstacles), "--report", str(report), *FAST]) == 2
    captured = capsys.readouterr()
    assert "verified" in captured.out and "the vehicle has the new mission" in captured.err
    assert json.loads(report.read_text())["upload"] == {"pending": True}  # whole, and says what it knows
    assert len(autopilot.mission().items) > len(leg_mission().items)


def test_rewrite_blocks_the_geozone_classes_asked_for(vehicle, tmp_path: Path, capsys) -> None:
    url, autopilot = vehicle
    lat, lon = HOME
    zone = [[lon + 0.0009, lat - 0.0002], [lon + 0.0011, lat - 0.0002], [lon + 0.0011, lat + 0.0002],
            [lon + 0.0009, lat + 0.0002], [lon + 0.0009, lat - 0.0002]]  # fmt: skip
    geozones = tmp_path / "zones.geojson"
    geozones.write_text(json.dumps({"type": "FeatureCollection", "features": [{
        "type": "Feature", "id": "permit-zone", "geometry": {"type": "Polygon", "coordinates": [zone]},
        "properties": {"restriction": "REQ_AUTHORISATION"},
    }]}))  # fmt: skip
    argv = ["rewrite", "--connect", url, "--obstacles", str(geozones), *FAST]
    assert main(argv) == 0
    assert "nothing uploaded (no leg crosses an obstacle)" in capsys.readouterr().out  # PROHIBITED only
    assert main([*argv, "--block-class", "REQ_AUTHORIZATION"]) == 0
    assert "rewrote 1 of" in capsys.readouterr().out
    assert len(autopilot.mission().items) > len(leg_mission().items)


def test_the_report_names_what_the_firmware_keeps_differently(vehicle, tmp_path: Path, capsys) -> None:
    url, autopilot = vehicle
    obstacles = tmp_path / "site.yaml"
    obstacles.write_text(OBSTACLES)
    report = tmp_path / "r.json"
    assert main(["rewrite", "--connect", url, "--obstacles", str(obstacles), "--report", str(report), *FAST]) == 0
    upload = json.loads(report.read_text())["upload"]
    assert set(upload) == {"attempts", "verified", "opaque_id", "firmware", "firmware_changes"}
    assert upload["verified"] and upload["attempts"] == 1
    # The vehicle's own list is in its firmware's form already, and the inserted points are written
    # in it (``firmware.waypoint_form``): nothing is kept differently.
    assert upload["firmware_changes"] == []
    assert upload["firmware"] == autopilot.target.describe()  # the vehicle the client took it for
