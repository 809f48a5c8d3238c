"""Upload plus download of 1,000 mission items over loopback UDP: our client against MAVSDK.

Settings for a busy companion computer (docs/performance.md): ``--load N`` keeps N CPU-bound
processes running meanwhile (started and stopped by the benchmark), and ``taskset -c 0 python
-m benchmarks --only transfer ...`` gives both clients and the vehicle one CPU.

Run: ``python -m benchmarks --only transfer``: PX4 and ArduPilot, 7 rounds without loss and 1 at
5 % loss, about 2-3 minutes on a 2-core machine. ``--full``: the complete sweep, 0, 5 and 20 %
loss, 7 rounds without loss and 3 per loss level, about 15 minutes. ``--quick``: PX4 only, 3
rounds without loss and 1 at 5 %, under a minute. Any of them can be narrowed or widened with
``--items N``, ``--loss 0,0.05,0.2``, ``--repeat N``, ``--lossy-repeat N``, ``--timeout S`` and
``--flavour px4,ardupilot``.

One vehicle: a ``MockAutopilot`` in a spawned process of its own (so that it never competes
with our client for the GIL, as MAVSDK's C++ threads do not either), with three UDP ports: one
for our ``MissionClient``, one for MAVSDK (``mavsdk`` 4.x, its C++ core through ctypes), and a
clean one for setting the vehicle up between runs. Before every run the vehicle is given the
same old 1,000-item mission (untimed), so every run replaces a mission of the same size. At a
loss level the vehicle drops that fraction of the frames on the two measured ports, in each
direction (seeded ``FaultyLink``), so both clients meet the same fault process; both then use
the same step timeout (``--timeout``, default 50 ms; the vehicle re-requests upload items at the
same period) and, unless said otherwise, MAVSDK's fixed 5 retries. "Retries" are per item on
download; on upload our client waits at least 3 of the firmware's own re-request periods for
the vehicle (``link_peer.upload_config``), which at a 50 ms timeout is more than 5 timeouts,
while MAVSDK gives up after 5 timeouts or 5 re-requests of one item. Without loss both run on
their defaults.

What is timed (``time.perf_counter``), per run:

* **MAVSDK**: ``upload_mission`` + ``download_mission``: two transfers.
* **ours** (the same work): ``MissionClient.upload(mission, verify=False, original=old)``
  (MISSION_COUNT, items on request, ACK: told what the vehicle holds, it reads nothing first,
  and reads nothing back) + ``download()``, one attempt each (``attempts=1``,
  ``download_attempts=1``), like MAVSDK. Target: at least as fast as MAVSDK.
* **ours, verified upload**: ``MissionClient.upload(mission)`` as the product does it: read
  the old list (kept for a restore), upload, read back and compare: three transfers.

Each successful run's download is compared with what was sent (``compare_missions``); a run
that returns a different list counts as a failure. Reported: successes, the median and range
of the successful runs, the ratio of medians to MAVSDK's, and the vehicle process's CPU time
per run (how much of each run is the mock's own work: it serves both clients alike).

Our client runs on its defaults except for the timeouts and retries above: in particular the
download window is the client's own choice per flavour (``link_peer.download_config``: 5 requests
outstanding for ArduPilot, which answers each on its own, as MAVProxy keeps; 1 for PX4), and it
busy-polls its socket during a transfer (``TransferConfig.busy_poll_s``, 0.5 ms: a recv looks
for the vehicle's answer that long before it sleeps). Without loss the table has that client
with polling off too ("ours, no busy polling"), and every row gives the CPU time this process
spent per run ("client CPU": our client's, or MAVSDK's C++ threads'): polling buys its time
with CPU.
"""

from __future__ import annotations

import argparse
import logging
import math
import multiprocessing
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from multiprocessing.connection import Connection
from typing import Any

from benchmarks.footprint import busy_load
from quicknav_mav.errors import LinkTimeout, QuicknavError
from quicknav_mav.firmware import Target
from quicknav_mav.firmware import Vehicle as Build
from quicknav_mav.mavlink.client import MissionClient
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_peer import DOWNLOAD_WINDOW
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.mavlink.protocol import TransferConfig
from quicknav_mav.mavlink.verify import VerifyPolicy, compare_missions, expected_read_back
from quicknav_mav.mavlink.wire_items import Flavour, mission_from_wire, mission_to_wire
from quicknav_mav.mission.model import Mission, MissionType
from quicknav_mav.testing.reliability import make_mission

DEFAULT_RETRIES = TransferConfig().retries  # the devguide's 5, MAVSDK's fixed count


def needed_retries(loss: float, items: int, *, success: float = 0.99) -> int:
    """Retries per item for ``success`` probability of an upload plus download of ``items``.

    Each try of an item is a request and its answer, both lost with probability ``loss``: it
    fails with q = 1 - (1 - loss)^2. With r retries an item is lost for good with q^(r + 1),
    so 2 * items of them all get through with (1 - q^(r + 1))^(2 * items).
    """
    q = 1 - (1 - loss) ** 2
    if q <= 0:
        return 0
    per_item = 1 - success ** (1 / (2 * items))
    return max(0, math.ceil(math.log(per_item) / math.log(q)) - 1)


@dataclass
class Result:
    client: str
    loss: float
    times_s: list[float] = field(default_factory=list)
    mock_cpu_s: list[float] = field(default_factory=list)
    client_cpu_s: list[float] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)

    @property
    def median_s(self) -> float | None:
        return statistics.median(self.times_s) if self.times_s else None


# -- the vehicle, in a process of its own -----------------------------------------------------


def _vehicle(
    conn: Connection, flavour: str, capacity: int, loss: float, timeout_s: float, cpus: set[int] | None = None
) -> None:
    """Child process: serve the mock autopilot on three ports until told to stop."""
    if cpus:
        os.sched_setaffinity(0, cpus)
    from quicknav_mav.testing.autopilot import MockAutopilot
    from quicknav_mav.testing.autopilot_items import Timeouts
    from quicknav_mav.testing.autopilot_runner import AutopilotThread
    from quicknav_mav.testing.faults import Faults, FaultyLink

    logging.getLogger("quicknav_mav").setLevel(logging.ERROR)
    clock = RealClock()
    ports = [UdpLink.listen("127.0.0.1", 0) for _ in range(3)]
    links: list[Any] = list(ports)
    timeouts = None
    if loss:
        faults = Faults(drop=loss)
        links[:2] = [
            FaultyLink(p, clock, outbound=faults, inbound=faults, seed=1 + i) for i, p in enumerate(ports[:2])
        ]
        timeouts = Timeouts(item_retry_s=timeout_s, upload_timeout_s=20 * timeout_s)
    mock = MockAutopilot(links, clock, flavour=flavour, capacity=capacity, timeouts=timeouts)
    with AutopilotThread(mock):
        conn.send([p.local_address[1] for p in ports])
        while (command := conn.recv()) != "stop":
            times = os.times()
            conn.send(times.user + times.system if command == "cpu" else None)


class Vehicle:
    """The vehicle process: its ports (ours, MAVSDK's, setup) and its CPU time so far."""

    def __init__(
        self, flavour: Flavour, capacity: int, loss: float, timeout_s: float, cpus: set[int] | None = None
    ) -> None:
        context = multiprocessing.get_context("spawn")
        self._conn, child = context.Pipe()
        self._process = context.Process(
            target=_vehicle, args=(child, flavour.value, capacity, loss, timeout_s, cpus), daemon=True
        )
        self._process.start()
        if not self._conn.poll(30):
            raise RuntimeError("the mock autopilot process did not start")
        self.ours, self.mavsdk, self.setup = self._conn.recv()

    def cpu_s(self) -> float:
        self._conn.send("cpu")
        return float(self._conn.recv())

    def close(self) -> None:
        self._conn.send("stop")
        self._process.join(10)
        if self._process.is_alive():  # pragma: no cover - a stuck child
            self._process.kill()


# -- one loss level ---------------------------------------------------------------------------


def _client(link: UdpLink, config: TransferConfig, **options: Any) -> MissionClient:
    return MissionClient(link, RealClock(), config=config, heartbeat_timeout_s=15.0, **options)


def _drain(link: UdpLink) -> None:
    """Drop what arrived between runs (heartbeats, a failed run's leftovers)."""
    while True:
        try:
            link.recv(0.0)
        except LinkTimeout:
            return


def _upload_only(client: MissionClient, mission: Mission, old: Mission) -> None:
    """MISSION_COUNT, items on request, ACK: ``upload`` told what the vehicle holds, unverified."""
    client.upload(mission, verify=False, original=old)


def _load(client: MissionClient, old: Mission) -> None:
    """Give the vehicle the old mission over the clean port (untimed; retried if busy)."""
    for attempt in range(5):
        try:
            _upload_only(client, old, old)
            return
        except QuicknavError:
            if attempt == 4:
                raise
            time.sleep(1.5)  # let a transfer a failed run left behind time out on the vehicle


def run_level(
    flavour: Flavour,
    loss: float,
    *,
    items: int,
    repeat: int,
    timeout_s: float,
    vehicle_cpus: set[int] | None = None,
) -> list[Result]:
    """Every client at one loss level, against one vehicle process, ``repeat`` rounds.

    ``vehicle_cpus``: the CPUs the vehicle process may run on (``--pin``); None = any.
    """
    from quicknav_mav.testing.mavsdk_peer import MavsdkGround, from_mavsdk, to_mavsdk

    new, old = make_mission(items), make_mission(items, offset=7)
    wire_new = mission_to_wire(new, flavour, target_system=1, target_component=1)
    # What the vehicle keeps of it (the mock stores as its firmware does, e.g. ArduCopter drops
    # a waypoint's param2): every client's download is compared with that.
    target = Target(Build.default_for(flavour.value))
    kept = expected_read_back(wire_new, target, flavour, MissionType.MISSION)
    policy = VerifyPolicy.for_target(target, flavour, MissionType.MISSION)
    base = TransferConfig(timeout_s=timeout_s, item_timeout_s=timeout_s) if loss else TransferConfig()
    assert base.download_window is None  # the client picks the flavour's window itself
    patient = max(needed_retries(loss, items), DEFAULT_RETRIES)

    def check(got: Mission) -> None:
        differences = compare_missions(kept, got, policy)
        if differences:
            raise RuntimeError(f"the list read back differs: {differences[0]}")

    vehicle = Vehicle(flavour, items + 10, loss, timeout_s, vehicle_cpus)
    try:
        setup_link = UdpLink.connect("127.0.0.1", vehicle.setup)
        ours_link = UdpLink.connect("127.0.0.1", vehicle.ours)  # one socket: the vehicle answers it
        setup = _client(setup_link, TransferConfig(), flavour=flavour)
        once = {"attempts": 1, "download_attempts": 1}  # one upload and one download, as MAVSDK
        same = _client(ours_link, base, flavour=flavour, **once)
        more = _client(ours_link, replace(base, retries=patient), flavour=flavour, **once)
        product = _client(
            ours_link, replace(base, retries=patient if loss else DEFAULT_RETRIES), flavour=flavour
        )
        for client in (setup, same):
            client.wait_heartbeat()
        with MavsdkGround(
            f"udpout://127.0.0.1:{vehicle.mavsdk}", timeout_s=timeout_s if loss else 0.5, discover_s=15.0
        ) as gcs:
            raw = to_mavsdk(wire_new)

            def with_mavsdk() -> None:
                gcs.mission.upload_mission(raw)
                check(
                    mission_from_wire(
                        from_mavsdk(gcs.mission.download_mission()), flavour, MissionType.MISSION
                    )
                )

            def same_work(client: MissionClient) -> Callable[[], None]:
                def run() -> None:
                    _upload_only(client, new, old)
                    check(client.download())

                return run

            def verified() -> None:
                report = product.upload(new)
                assert report.verified and report.read_back is not None
                check(report.read_back)

            retries = f"{patient} retries" if loss else ""
            runs: list[tuple[Callable[[], None], Result]] = [
                (with_mavsdk, Result("MAVSDK" + (f", {DEFAULT_RETRIES} retries" if loss else ""), loss)),
                (same_work(same), Result("ours" + (f", {DEFAULT_RETRIES} retries" if loss else ""), loss)),
            ]
            if loss and patient > DEFAULT_RETRIES:
                runs.append((same_work(more), Result(f"ours, {retries}", loss)))
            if not loss:
                sleeping = _client(ours_link, replace(base, busy_poll_s=0.0), flavour=flavour, **once)
                runs.append((same_work(sleeping), Result("ours, no busy polling", loss)))
            runs.append((verified, Result("ours, verified upload" + (f", {retries}" if loss else ""), loss)))
            for round_ in range(repeat):
                order = runs[round_ % len(runs) :] + runs[: round_ % len(runs)]  # no client always first
                for action, result in order:
                    _load(setup, old)
                    _drain(ours_link)
                    _timed(action, result, vehicle, settle_s=25 * timeout_s if loss else 0.5)
        setup_link.close()
        ours_link.close()
    finally:
        vehicle.close()
    return [result for _, result in runs]


def _timed(action: Callable[[], None], result: Result, vehicle: Vehicle, *, settle_s: float) -> None:
    cpu = vehicle.cpu_s()
    client_cpu = time.process_time()  # this process: our client, or MAVSDK's C++ threads
    start = time.perf_counter()
    try:
        action()
    except Exception as exc:  # noqa: BLE001 - MAVSDK raises its own error types; all are recorded
        elapsed = time.perf_counter() - start
        result.failures.append(f"after {elapsed:.1f} s, {type(exc).__name__}: {str(exc)[:100]}")
        time.sleep(settle_s)  # let the vehicle drop what the failed run left behind
        return
    result.times_s.append(time.perf_counter() - start)
    result.client_cpu_s.append(time.process_time() - client_cpu)
    result.mock_cpu_s.append(vehicle.cpu_s() - cpu)


# -- the report -------------------------------------------------------------------------------


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            model = next(
                (line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), model
            )
    except OSError:
        pass
    return f"{platform.node()}: {os.cpu_count()} CPUs, {model}, {platform.system()}, Python {platform.python_version()}"


def load() -> str:
    try:
        return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "load average unknown"


def _fmt(seconds: float | None) -> str:
    return "failed" if seconds is None else f"{seconds:.3f}"


def table(results: Sequence[Result]) -> list[str]:
    lines = [
        "| loss each way | client | ok / runs | median s | range s | ours / MAVSDK | client CPU s per run | mock CPU s per run (share) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    mavsdk = {r.loss: r.median_s for r in results if r.client.startswith("MAVSDK")}
    for r in results:
        base = mavsdk.get(r.loss)
        runs = len(r.times_s) + len(r.failures)
        ratio = (
            ""
            if r.client.startswith("MAVSDK") or base is None or r.median_s is None
            else f"{r.median_s / base:.2f}"
        )
        spread = f"{min(r.times_s):.3f}-{max(r.times_s):.3f}" if r.times_s else ""
        mock = client = ""
        if r.mock_cpu_s and r.median_s:
            cpu = statistics.median(r.mock_cpu_s)
            mock = f"{cpu:.3f} ({cpu / r.median_s:.0%})"
            client = f"{statistics.median(r.client_cpu_s):.3f}"
        lines.append(
            f"| {r.loss:.0%} | {r.client} | {len(r.times_s)} / {runs} | {_fmt(r.median_s)} | {spread} | {ratio} "
            f"| {client} | {mock} |"
        )
    return lines


def _pin() -> set[int] | None:
    """``--pin``: this process (both clients) off the last CPU; that CPU for the vehicle."""
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        print("--pin: only one CPU available, nothing pinned")
        return None
    os.sched_setaffinity(0, set(cpus[:-1]))
    print(f"--pin: vehicle on CPU {cpus[-1]}, clients on {cpus[:-1]}")
    return {cpus[-1]}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks --only transfer")
    parser.add_argument("--items", type=int, default=1000)
    parser.add_argument("--loss", default=None, help="comma-separated loss levels (default 0,0.05,0.2)")
    parser.add_argument("--repeat", type=int, default=None, help="rounds at 0 %% loss (default 7)")
    parser.add_argument("--lossy-repeat", type=int, default=None, help="rounds at a loss level (default 3)")
    parser.add_argument("--timeout", type=float, default=0.05, help="step timeout at lossy levels, s")
    parser.add_argument("--flavour", default=None, help="px4, ardupilot or both (default px4,ardupilot)")
    parser.add_argument("--quick", action="store_true", help="3 rounds, 0 and 5 %% loss, PX4 only")
    parser.add_argument("--full", action="store_true", help="0, 5 and 20 %% loss, 3 rounds per loss level")
    parser.add_argument(
        "--pin",
        action="store_true",
        help="run the vehicle on the last CPU and both clients on the others, as on separate boards",
    )
    parser.add_argument(
        "--load",
        type=int,
        default=0,
        metavar="N",
        help="keep N CPU-bound processes running meanwhile (started and stopped by the benchmark)",
    )
    args, _ = parser.parse_known_args(argv)
    with busy_load(args.load):
        if args.load:
            print(f"--load {args.load}: {args.load} CPU-bound background processes")
        return _run(args, argv)


def _run(args: argparse.Namespace, argv: Sequence[str] | None) -> int:
    vehicle_cpus = _pin() if args.pin else None
    logging.getLogger("quicknav_mav").setLevel(logging.ERROR)  # retries are expected at loss
    levels = [float(x) for x in (args.loss or ("0,0.05,0.2" if args.full else "0,0.05")).split(",")]
    flavours = [Flavour(f) for f in (args.flavour or ("px4" if args.quick else "px4,ardupilot")).split(",")]
    repeat = args.repeat or (3 if args.quick else 7)
    lossy_repeat = args.lossy_repeat or (3 if args.full else 1)
    print(f"command: python -m benchmarks --only transfer {' '.join(argv or [])}".rstrip())
    print(f"machine: {machine()}")
    print(
        f"upload + download of {args.items} items over loopback UDP; {repeat} rounds without loss, "
        f"{lossy_repeat} per loss level; lossy levels: a {args.timeout * 1000:.0f} ms step timeout for "
        "both clients and the vehicle's re-requests"
    )
    for flavour in flavours:
        results: list[Result] = []
        for loss in levels:
            before = load()
            try:
                results += run_level(
                    flavour,
                    loss,
                    items=args.items,
                    repeat=lossy_repeat if loss else repeat,
                    timeout_s=args.timeout,
                    vehicle_cpus=vehicle_cpus,
                )
            except (QuicknavError, ImportError, TimeoutError, RuntimeError) as exc:
                print(f"{flavour.value} at {loss:.0%} loss: could not run: {exc}")
                return 1
            print(f"{flavour.value}, {loss:.0%} loss: {before} before, {load()} after", flush=True)
        window = DOWNLOAD_WINDOW[flavour]
        print(f"\n{flavour.value} mock autopilot (ours on its defaults: a download window of {window})")
        print("\n".join(table(results)))
        failures = [f"- {r.client} at {r.loss:.0%}: {f}" for r in results for f in r.failures]
        if failures:
            print("\nFailures (each client's own error once its retries ran out):", *failures, sep="\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
