"""Helpers for the onboard-footprint benchmarks (``startup``, ``idle``, ``onboard``, ``transfer
--load``): bounded background load, the product's CLI as a child process, and what the kernel
counts for a process (CPU time, resident memory, context switches).

Nothing here is timed by itself; every number the benchmarks print comes with the load average.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

# A CPU-bound loop that ends by itself after argv[1] seconds, so that no busy process outlives
# a benchmark that was killed before it could stop them.
_BUSY = "import sys, time\nend = time.monotonic() + float(sys.argv[1])\nwhile time.monotonic() < end:\n    pass\n"


@contextlib.contextmanager
def busy_load(processes: int, *, limit_s: float = 900.0) -> Iterator[list[subprocess.Popen[bytes]]]:
    """``processes`` CPU-bound Python processes while the block runs (each ends after ``limit_s``
    on its own in any case); stopped, and waited for, on the way out."""
    started = [
        subprocess.Popen([sys.executable, "-c", _BUSY, str(limit_s)], stdin=subprocess.DEVNULL)
        for _ in range(processes)
    ]
    try:
        yield started
    finally:
        stop(*started)


def stop(*processes: subprocess.Popen[bytes]) -> None:
    """Terminate child processes and wait for them (killed if one hangs for 10 s)."""
    for process in processes:
        process.terminate()
    for process in processes:
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:  # pragma: no cover - a stuck child
            process.kill()
            process.wait()


def cli() -> list[str]:
    """The installed ``quicknav-mav`` script beside this interpreter, else ``python -m``."""
    script = Path(sys.executable).with_name("quicknav-mav")
    return [str(script)] if script.exists() else [sys.executable, "-m", "quicknav_mav"]


_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True, slots=True)
class ProcessSample:
    """What the kernel has counted for one process (all its threads) so far."""

    cpu_s: float
    rss_kb: int
    peak_rss_kb: int
    voluntary_switches: int
    involuntary_switches: int


def sample(pid: int) -> ProcessSample:
    """``/proc/PID``: user + system time, VmRSS and VmHWM, and each thread's context switches
    (a voluntary switch is a sleep that ended in a wake-up)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    cpu_s = (int(fields[11]) + int(fields[12])) * _TICK_S  # utime, stime (fields 14, 15)
    status = dict(
        line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines() if ":" in line
    )
    voluntary = involuntary = 0
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            text = (task / "status").read_text()
        except OSError:  # a thread that ended meanwhile
            continue
        for line in text.splitlines():
            if line.startswith("voluntary_ctxt_switches"):
                voluntary += int(line.split()[1])
            elif line.startswith("nonvoluntary_ctxt_switches"):
                involuntary += int(line.split()[1])
    return ProcessSample(
        cpu_s=cpu_s,
        rss_kb=int(status["VmRSS"].split()[0]),
        peak_rss_kb=int(status["VmHWM"].split()[0]),
        voluntary_switches=voluntary,
        involuntary_switches=involuntary,
    )


def load() -> str:
    """The load average now, as every benchmark prints it next to a wall time."""
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
