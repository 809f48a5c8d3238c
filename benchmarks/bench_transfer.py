"""Upload plus download of 1,000 mission items over loopback UDP: our client against MAVSDK.

Run: ``python -m benchmarks --only transfer`` (``--quick`` for one repetition and no 20 % level;
``--items N``, ``--loss 0,0.05,0.2``, ``--timeout S``, ``--flavour px4|ardupilot``).

One mock autopilot process (``quicknav-mav mock-autopilot``, PX4 flavour by default, MAVSDK's
home ground; a process of its own so that it never competes with our client for the GIL, as
MAVSDK's C++ threads do not either) serves two UDP ports: one for our ``MissionClient``, one for
MAVSDK (``mavsdk`` 4.x, its C++ core through ctypes). The vehicle is cleared (MISSION_CLEAR_ALL)
before every run. At a loss level the mock drops that fraction of the frames on every port in
each direction (seeded ``--drop``), so both clients meet the same fault process. Both clients then use the same timeout for every
step (``--timeout``, default 50 ms, the PX4 mock re-requests items at the same period) and
MAVSDK's 5 retries, so the comparison is of the protocol machinery, not of timer settings.
Without loss both run on their defaults (ours 1.5 s / 0.25 s, MAVSDK 0.5 s).

Measured, per client: wall time of upload + download of the same ``--items`` waypoints
(``time.perf_counter``), median of the successful repetitions. Ours is timed as
``upload(mission, verify=False)`` + ``download()``; its upload also reads the (empty) list on
the vehicle first, which it keeps to restore on failure. "ours, verified" adds the read-back
that our upload always does in the product; "ours, 10 retries" (lossy levels) is ours with twice
MAVSDK's fixed retry count. Target: ours at least as fast as MAVSDK.
"""

from __future__ import annotations

import argparse
import logging
import platform
import signal
import socket
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

from quicknav_mav.errors import QuicknavError
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mavlink.wire_items import Flavour, mission_to_wire
from quicknav_mav.testing.reliability import make_mission

PATIENT_RETRIES = 10
"""MAVSDK's 5 retries per step are fixed; ours are a setting. This row shows what 10 buy."""


@dataclass
class Result:
    client: str
    loss: float
    times_s: list[float] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)

    @property
    def median_s(self) -> float | None:
        return statistics.median(self.times_s) if self.times_s else None


def _timed(action: Callable[[], None], result: Result) -> None:
    start = time.perf_counter()
    try:
        action()
    except Exception as exc:  # noqa: BLE001 - MAVSDK raises its own error types; all are recorded
        result.failures.append(f"{type(exc).__name__}: {str(exc)[:80]}")
        return
    result.times_s.append(time.perf_counter() - start)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@contextmanager
def _mock_process(
    ports: Sequence[int], *, flavour: Flavour, items: int, loss: float, timeout_s: float
) -> Iterator[None]:
    """``quicknav-mav mock-autopilot`` in its own process, so it does not share our GIL."""
    command = [sys.executable, "-m", "quicknav_mav", "-q", "mock-autopilot", "--flavour", flavour.value]
    for port in ports:
        command += ["--listen", f"udpin:127.0.0.1:{port}"]
    command += ["--capacity", str(items + 10)]
    if loss:
        command += ["--drop", str(loss), "--seed", "1", "--item-retry", str(timeout_s)]
        command += ["--upload-timeout", str(20 * timeout_s)]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        yield
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()


def run_level(loss: float, *, items: int, repeat: int, timeout_s: float, flavour: Flavour) -> list[Result]:
    """Every client at one loss level, against one mock autopilot process."""
    from quicknav_mav.testing.mavsdk_peer import MavsdkGround, to_mavsdk

    clock = RealClock()
    ours_port, mavsdk_port = _free_udp_port(), _free_udp_port()
    mission = make_mission(items)
    wire = mission_to_wire(mission, flavour, target_system=1, target_component=1)
    config = TransferConfig(timeout_s=timeout_s, item_timeout_s=timeout_s) if loss else TransferConfig()
    ours, verified, theirs = Result("ours", loss), Result("ours, verified", loss), Result("MAVSDK", loss)
    patient = Result(f"ours, {PATIENT_RETRIES} retries", loss)
    with _mock_process(
        [ours_port, mavsdk_port], flavour=flavour, items=items, loss=loss, timeout_s=timeout_s
    ):
        link = UdpLink.connect("127.0.0.1", ours_port)
        try:
            mine = MissionClient(link, clock, config=config, heartbeat_timeout_s=15.0)
            more = TransferConfig(
                timeout_s=config.timeout_s, item_timeout_s=config.item_timeout_s, retries=PATIENT_RETRIES
            )
            patient_client = MissionClient(link, clock, flavour=flavour, config=more)
            if mine.flavour is not flavour:
                raise RuntimeError(f"the mock says it is {mine.flavour.value}, not {flavour.value}")
            mavsdk_timeout = timeout_s if loss else 0.5
            with MavsdkGround(
                f"udpout://127.0.0.1:{mavsdk_port}", timeout_s=mavsdk_timeout, discover_s=15.0
            ) as gcs:
                raw = to_mavsdk(wire)

                def with_mavsdk() -> None:
                    gcs.mission.upload_mission(raw)
                    gcs.mission.download_mission()

                def with_ours(client: MissionClient, verify: bool) -> Callable[[], None]:
                    def run() -> None:
                        client.upload(mission, verify=verify)
                        client.download()

                    return run

                runs = [
                    (with_mavsdk, theirs),
                    (with_ours(mine, False), ours),
                    (with_ours(mine, True), verified),
                ]
                if loss:
                    runs.append((with_ours(patient_client, False), patient))
                for _ in range(repeat):
                    for action, result in runs:
                        mine.clear()  # every run starts from an empty vehicle
                        _timed(action, result)
        finally:
            link.close()
    return [ours, verified, patient, theirs] if loss else [ours, verified, theirs]


def _fmt(seconds: float | None) -> str:
    return "failed" if seconds is None else f"{seconds:.3f}"


def report(results: Sequence[Result], *, items: int, repeat: int, timeout_s: float, flavour: Flavour) -> str:
    lines = [
        f"upload + download of {items} items over loopback UDP, mock {flavour.value} autopilot, "
        f"median of {repeat} run(s); lossy levels use a {timeout_s * 1000:.0f} ms timeout for both clients",
        "",
        "| loss each way | client | ok / runs | median s | ours / MAVSDK |",
        "|---|---|---|---|---|",
    ]
    by_level: dict[float, dict[str, Result]] = {}
    for r in results:
        by_level.setdefault(r.loss, {})[r.client] = r
    for loss, level in sorted(by_level.items()):
        base = level["MAVSDK"].median_s
        for name in ("ours", "ours, verified", f"ours, {PATIENT_RETRIES} retries", "MAVSDK"):
            if name not in level:
                continue
            r = level[name]
            ratio = (
                "" if name == "MAVSDK" or base is None or r.median_s is None else f"{r.median_s / base:.2f}"
            )
            runs = len(r.times_s) + len(r.failures)
            lines.append(
                f"| {loss:.0%} | {name} | {len(r.times_s)} / {runs} | {_fmt(r.median_s)} | {ratio} |"
            )
    failures = [f"- {r.client} at {r.loss:.0%}: {f}" for r in results for f in r.failures]
    if failures:
        lines += ["", "Failures (each client's own error once its retries ran out):", *failures]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only transfer")
    parser.add_argument("--items", type=int, default=1000)
    parser.add_argument("--loss", default=None, help="comma-separated loss levels (default 0,0.05,0.2)")
    parser.add_argument("--repeat", type=int, default=None, help="repetitions at 0 %% loss (default 3)")
    parser.add_argument("--timeout", type=float, default=0.05, help="step timeout at lossy levels, s")
    parser.add_argument("--flavour", choices=[f.value for f in Flavour], default="px4")
    parser.add_argument("--quick", action="store_true", help="one repetition, no 20 %% level")
    args, _ = parser.parse_known_args(argv)
    logging.getLogger("quicknav_mav").setLevel(logging.ERROR)  # retries are expected at loss
    levels = [float(x) for x in (args.loss or ("0,0.05" if args.quick else "0,0.05,0.2")).split(",")]
    flavour = Flavour(args.flavour)
    results: list[Result] = []
    print(f"command: python -m benchmarks --only transfer {' '.join(argv or [])}".rstrip())
    print(f"machine: {platform.node()}, {platform.machine()}, Python {platform.python_version()}")
    for loss in levels:
        repeat = args.repeat or (1 if args.quick else 3)
        if loss:
            repeat = 1
        try:
            results += run_level(
                loss, items=args.items, repeat=repeat, timeout_s=args.timeout, flavour=flavour
            )
        except (QuicknavError, ImportError, TimeoutError, RuntimeError) as exc:
            print(f"loss {loss:.0%}: could not run: {exc}")
            return 1
    repeat = args.repeat or (1 if args.quick else 3)
    print(report(results, items=args.items, repeat=repeat, timeout_s=args.timeout, flavour=flavour))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
