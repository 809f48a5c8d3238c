"""The README is true from a fresh clone: its tour runs line by line and its Python runs.

The repository is cloned (``git clone``, so only what is committed counts) into a temporary
directory; every command then runs there through this environment's ``quicknav-mav`` entry
point, with the clone's package first on ``PYTHONPATH``, and without ``make``. The tour's
``sh`` block is read as the small shell it is written in: ``quicknav-mav ...`` (a line ending
in ``&`` runs in the background, as a shell job), ``mkdir -p``, ``sleep`` and ``kill %N``. A
line of anything else fails the test, so the README cannot drift into commands nobody ran.
The UDP ports 14550 and 14551 become free ports (other tests and programs may hold those).
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quicknav_mav.formats import read_flight_plan

ROOT = Path(__file__).resolve().parents[1]
COMMAND = Path(sys.executable).parent / "quicknav-mav"


def _blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.S | re.M)


def _tour(text: str) -> str:
    section = text[text.index("## A short tour") : text.index("## Command reference")]
    return _blocks(section, "sh")[0]


def _lines(block: str) -> list[str]:
    """Shell lines: continuations joined, comments and blank lines dropped."""
    joined = block.replace("\\\n", " ")
    lines = []
    for raw in joined.splitlines():
        words = shlex.split(raw, comments=True)
        background = bool(words) and words[-1] == "&"
        if background:
            words = words[:-1]
        if words:
            lines.append(shlex.join(words) + (" &" if background else ""))
    return lines


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture(scope="module")
def clone(tmp_path_factory: pytest.TempPathFactory) -> Path:
    where = tmp_path_factory.mktemp("fresh") / "quicknav-mav"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(where)], check=True, timeout=120)
    return where


def _environment(clone: Path) -> dict[str, str]:
    path = f"{COMMAND.parent}:{os.environ.get('PATH', '/usr/bin:/bin')}"
    return {**os.environ, "PYTHONPATH": str(clone), "PATH": path}


class Jobs:
    """The tour's background jobs (``&``), numbered as a shell numbers them."""

    def __init__(self, clone: Path, env: dict[str, str]) -> None:
        self.clone = clone
        self.env = env
        self.procs: list[subprocess.Popen[bytes]] = []

    def start(self, argv: list[str]) -> None:
        number = len(self.procs) + 1
        log = self.clone / f"job{number}.log"
        with log.open("wb") as sink:  # the child keeps its own copy of the descriptor
            proc = subprocess.Popen(argv, cwd=self.clone, env=self.env, stdout=sink, stderr=subprocess.STDOUT)
        self.procs.append(proc)
        deadline = time.monotonic() + 30
        while not log.read_bytes().strip():  # started: it has said its first line (an INFO log)
            assert proc.poll() is None, log.read_text()
            assert time.monotonic() < deadline, f"job {number} said nothing: {argv}"
            time.sleep(0.05)

    def kill(self, number: int) -> None:
        proc = self.procs[number - 1]
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(30) == 0, (self.clone / f"job{number}.log").read_text()

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(5)


def test_the_tour_runs_from_a_fresh_clone(clone: Path) -> None:
    ports = {"14550": str(_free_port()), "14551": str(_free_port())}
    env = _environment(clone)
    jobs = Jobs(clone, env)
    ran: list[str] = []
    try:
        for line in _lines(_tour((clone / "README.md").read_text())):
            line = re.sub(r"\b1455[01]\b", lambda m: ports[m.group(0)], line)
            background = line.endswith(" &")
            argv = shlex.split(line.removesuffix(" &"))
            if argv[0] == "quicknav-mav" and background:
                jobs.start([str(COMMAND), *argv[1:]])
            elif argv[0] == "quicknav-mav":
                run = subprocess.run([str(COMMAND), *argv[1:]], cwd=clone, env=env, capture_output=True,
                                     text=True, timeout=120, check=False)  # fmt: skip
                assert run.returncode == 0, f"{line}\n{run.stdout}\n{run.stderr}"
                assert "Traceback" not in run.stderr
            elif argv[:2] == ["mkdir", "-p"]:
                for name in argv[2:]:
                    (clone / name).mkdir(parents=True, exist_ok=True)
            elif argv[0] == "sleep":
                time.sleep(float(argv[1]))
            elif argv[0] == "kill":
                for job in argv[1:]:
                    jobs.kill(int(job.removeprefix("%")))
            else:
                raise AssertionError(f"the tour has a line this test cannot run: {line}")
            ran.append(next(w for w in argv[1:] if not w.startswith("-")) if argv[0] == "quicknav-mav" else argv[0])
    finally:
        jobs.close()
    assert {"plan", "convert", "mock-autopilot", "upload", "rewrite", "download", "daemon", "replay"} <= set(ran)
    out = clone / "out"
    for name in ("figure4.png", "example.plan", "report.json", "example.png", "example.geojson",
                 "example.waypoints", "on-vehicle.plan"):  # fmt: skip
        assert (out / name).stat().st_size > 0, name
    original = len(read_flight_plan(clone / "missions" / "example.plan").mission.items)
    assert len(read_flight_plan(out / "on-vehicle.plan").mission.items) > original  # rewrite --connect
    assert len(read_flight_plan(out / "rewritten-by-daemon.plan").mission.items) > original  # the daemon


def test_the_readmes_python_runs_from_a_fresh_clone(clone: Path) -> None:
    blocks = _blocks((clone / "README.md").read_text(), "python")
    assert blocks, "the README shows the Python API"
    for block in blocks:
        run = subprocess.run([sys.executable, "-c", block], cwd=clone, env=_environment(clone),
                             capture_output=True, text=True, timeout=120, check=False)  # fmt: skip
        assert run.returncode == 0, run.stderr
        for written in re.findall(r'write_flight_plan\("([^"]+)"', block):
            assert read_flight_plan(clone / written).mission.items
        assert "around mast-1" in run.stdout or "write_flight_plan" not in block


def test_the_obstacle_examples_run_from_a_fresh_clone(clone: Path) -> None:
    text = (clone / "README.md").read_text()
    section = text[text.index("Obstacles also come from") : text.index("## Command reference")]
    (clone / "out").mkdir(exist_ok=True)
    lines = _lines(_blocks(section, "sh")[0])
    assert len(lines) == 2
    for line in lines:
        argv = shlex.split(line)
        assert argv[0] == "quicknav-mav"
        run = subprocess.run([str(COMMAND), *argv[1:]], cwd=clone, env=_environment(clone),
                             capture_output=True, text=True, timeout=180, check=False)  # fmt: skip
        assert run.returncode == 0, f"{line}\n{run.stderr}"
        assert " rewritten" in run.stdout and "0 waypoints inserted" not in run.stdout
