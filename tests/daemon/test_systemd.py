"""systemd's Type=notify: READY=1 once the daemon is up, STATUS as it works, WATCHDOG=1 at least
every half WatchdogSec from its loop (also during transfers and reconnection waits), STOPPING=1."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quicknav_mav.daemon.service import Daemon
from quicknav_mav.daemon.systemd import SystemdNotifier
from quicknav_mav.errors import LinkError
from quicknav_mav.formats import read_flight_plan
from quicknav_mav.mavlink.link import FakeClock, Link, RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

from .helpers import CLEAR, CROSSING, OBSTACLES, fake_rig, settings

ROOT = Path(__file__).resolve().parents[2]


class Recorder:
    """A ServiceNotifier that notes each call with the clock's time."""

    def __init__(self, clock: FakeClock) -> None:
        self.clock = clock
        self.calls: list[tuple[float, str, str]] = []

    def ready(self, status: str) -> None:
        self.calls.append((self.clock.monotonic(), "ready", status))

    def status(self, text: str) -> None:
        self.calls.append((self.clock.monotonic(), "status", text))

    def watchdog(self) -> None:
        self.calls.append((self.clock.monotonic(), "watchdog", ""))

    def stopping(self, status: str) -> None:
        self.calls.append((self.clock.monotonic(), "stopping", status))

    def gaps(self) -> list[float]:
        times = [t for t, kind, _ in self.calls if kind in ("ready", "watchdog")]
        return [b - a for a, b in zip(times, times[1:], strict=False)]


def test_the_loop_keeps_the_watchdog_fed_through_transfers_and_reconnections() -> None:
    with fake_rig("ardupilot", mission=CLEAR, companions=2) as rig:
        recorder = Recorder(rig.clock)
        opened = iter(rig.companion_links)
        failures = iter([True, True, True, True, False, False])  # the port is gone for a while

        def open_link() -> Link:
            if next(failures):
                raise LinkError("serial:/dev/ttyAMA0: cannot open the serial port")
            return next(opened)

        daemon = Daemon(
            settings(), OBSTACLES, open_link=open_link, clock=rig.clock, stop=rig.stop,
            wall_time=lambda: 1_750_000_000.0 + rig.clock.monotonic(), sleep=rig.clock.advance, notifier=recorder,
        )  # fmt: skip
        rig.at_time(12.0, lambda: rig.mock.load(CROSSING))  # a transfer to do once connected
        rig.at_time(30.0, rig.stop.request)
        daemon.run()
    kinds = [kind for _, kind, _ in recorder.calls]
    assert kinds[0] == "ready" and kinds[-1] == "stopping"
    assert daemon.stats.connections == 1 and len(rig.mock.mission().items) > len(CROSSING.items)
    # 7.5 s of back-off (0.5 + 1 + 2 + 4) and an upload, and never more than a second without a ping.
    assert max(recorder.gaps()) <= 1.0 + 1e-9
    statuses = [text for _, kind, text in recorder.calls if kind == "status"]
    assert any(text.startswith("link trouble, reconnecting") for text in statuses)
    assert "autopilot found: system 1, ardupilot numbering" in statuses
    assert any(text.startswith("last check: uploaded") for text in statuses)


def _receiver(tmp_path: Path) -> tuple[socket.socket, str]:
    path = str(tmp_path / "notify.sock")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.settimeout(0.0)
    return sock, path


def _drain(sock: socket.socket) -> list[str]:
    got = []
    while True:
        try:
            got.append(sock.recv(4096).decode())
        except BlockingIOError:
            return got


def test_pings_are_paced_at_half_the_watchdog_interval(tmp_path: Path) -> None:
    sock, path = _receiver(tmp_path)
    clock = FakeClock()
    notifier = SystemdNotifier.from_environment(
        {"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "4000000", "WATCHDOG_PID": "42"}, clock, pid=42
    )
    assert notifier is not None and notifier.watchdog_interval_s == 4.0
    notifier.ready("looking for the autopilot on serial:/dev/ttyAMA0:921600")
    for _ in range(100):  # called ten times a second for 10 s
        clock.advance(0.1)
        notifier.watchdog()
    notifier.stopping("stopped: SIGTERM received")
    got = _drain(sock)
    notifier.close()
    sock.close()
    assert got[0] == "READY=1\nSTATUS=looking for the autopilot on serial:/dev/ttyAMA0:921600"
    assert got[-1] == "STOPPING=1\nSTATUS=stopped: SIGTERM received"
    assert 5 <= got.count("WATCHDOG=1") <= 7  # one at READY, then one every 2 s


@pytest.mark.parametrize(
    ("environ", "expected"),
    [
        ({}, None),  # not started by systemd
        ({"NOTIFY_SOCKET": "relative/path"}, None),
        ({"NOTIFY_SOCKET": "/run/systemd/notify"}, ("/run/systemd/notify", None)),
        ({"NOTIFY_SOCKET": "@sd-notify", "WATCHDOG_USEC": "30000000"}, ("\0sd-notify", 30.0)),
        ({"NOTIFY_SOCKET": "/n", "WATCHDOG_USEC": "30000000", "WATCHDOG_PID": "7"}, ("/n", None)),  # not ours
        ({"NOTIFY_SOCKET": "/n", "WATCHDOG_USEC": "30000000", "WATCHDOG_PID": "42"}, ("/n", 30.0)),
        ({"NOTIFY_SOCKET": "/n", "WATCHDOG_USEC": "junk"}, ("/n", None)),
    ],
)
def test_the_environment_systemd_sets(environ: dict[str, str], expected) -> None:
    notifier = SystemdNotifier.from_environment(environ, RealClock(), pid=42)
    if expected is None:
        assert notifier is None
        return
    assert notifier is not None
    assert (notifier.address, notifier.watchdog_interval_s) == expected
    notifier.close()


def test_a_daemon_process_notifies_the_socket_systemd_gives_it(tmp_path: Path, procs) -> None:
    sock, path = _receiver(tmp_path)
    port = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot(
        [port], RealClock(), mission=read_flight_plan(ROOT / "missions" / "example.plan").mission
    )
    # WatchdogSec=1: a ping is due every 0.5 s, so each once-a-second beat pings. (At 2 s the
    # pings are due exactly one beat apart, and a beat a millisecond early waits for the next.)
    env = {**os.environ, "NOTIFY_SOCKET": path, "WATCHDOG_USEC": "1000000", "WATCHDOG_PID": ""}
    with AutopilotThread(mock):
        proc = subprocess.Popen(
            [sys.executable, "-m", "quicknav_mav", "daemon", "--connect", f"udpout:127.0.0.1:{port.local_address[1]}",
             "--obstacles", str(ROOT / "missions" / "example-obstacles.yaml"), "--poll-interval", "0.5"],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        procs.append(proc)
        got: list[str] = []
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not any(m.startswith("STATUS=last check") for m in got):
            time.sleep(0.2)
            got += _drain(sock)
        time.sleep(3.0)  # the daemon just watching for 3 s: it pings at every beat, once a second
        idle = _drain(sock)
        got += idle
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=20)
    got += _drain(sock)
    sock.close()
    assert proc.returncode == 0
    assert got[0].startswith("READY=1\nSTATUS=looking for the autopilot on udpout:127.0.0.1:")
    assert "STATUS=autopilot found: system 1, ardupilot numbering" in got
    assert idle.count("WATCHDOG=1") >= 2
    assert got[-1] == "STOPPING=1\nSTATUS=stopped: SIGTERM received"
