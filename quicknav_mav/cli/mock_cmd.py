"""``quicknav-mav mock-autopilot``: an ArduPilot- or PX4-like autopilot on real links (edge layer).

Opens every ``--listen`` link (any connection URL: ``udpin:``, ``udpout:``, ``tcpin:``, ``tcp:``,
``serial:``), preloads the files given, wraps the links in the seeded faults asked for, and
serves the mission protocol until SIGINT or SIGTERM, then exits 0 with a summary. Transfers are
logged at INFO (shown unless ``-q``).

Examples::

    quicknav-mav mock-autopilot --listen udpin:127.0.0.1:14550
    quicknav-mav mock-autopilot --listen udpin:127.0.0.1:14550 --vehicle plane --home -35.36,149.16,584,90
    quicknav-mav mock-autopilot --listen udpout:127.0.0.1:14550 --flavour px4 --mission site.plan
    quicknav-mav mock-autopilot --listen udpin:0.0.0.0:14550 --listen udpin:0.0.0.0:14551 \\
        --drop 0.2 --duplicate 0.05 --reorder 0.05 --seed 7 --fail write-request-error-ack:3:NO_SPACE
    quicknav-mav mock-autopilot --listen udpin:127.0.0.1:14550 --mission m.plan --fly --speed 8 \\
        --speedup 10 --track out/track.csv
"""

from __future__ import annotations

import argparse
import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Any

from ..errors import ConfigError, QuicknavError
from ..firmware import Vehicle, WireItem
from ..formats import read_fence, read_flight_plan
from ..mavlink.link import Link, RealClock
from ..mavlink.link_tap import TappedLink
from ..mavlink.link_url import open_link, parse_link_url
from ..mavlink.signing import SigningConfig
from ..mavlink.tlog import TlogWriter
from ..mission.model import Mission, MissionType
from ..testing.autopilot import MockAutopilot
from ..testing.autopilot_failures import FailureMode, parse_failure
from ..testing.autopilot_flight import FlightSettings
from ..testing.autopilot_items import Flavour, Timeouts
from ..testing.autopilot_params import parse_param_overrides
from ..testing.autopilot_runner import AutopilotThread
from ..testing.autopilot_track import write_track
from ..testing.faults import Faults, FaultyLink
from . import command_help
from .file_guard import Named, check_files, link_files
from .mavlink_options import add_signing_options, signing_config, stop_signals
from .shared_options import add_id_option

__all__ = ["register", "run"]

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add ``mock-autopilot``."""
    modes = ", ".join(m.value for m in FailureMode)
    parser = subparsers.add_parser(
        "mock-autopilot",
        help=command_help("mock-autopilot"),
        description="Serve the MAVLink mission protocol as ArduPilot or PX4 do, on one or more links, "
        "until interrupted. Point QGroundControl, MAVProxy, MAVSDK or quicknav-mav at it.",
    )
    parser.add_argument(
        "--listen", action="append", required=True, metavar="URL",
        help="a link, one per telemetry port (repeatable): udpin:HOST:PORT, udpout:HOST:PORT, tcpin:, tcp:, serial:",
    )  # fmt: skip
    parser.add_argument("--flavour", choices=[f.value for f in Flavour], default=None,
                        help="firmware: ardupilot (default) or px4; follows --vehicle when only that is given")
    parser.add_argument(
        "--vehicle", metavar="NAME",
        help="vehicle build whose storage rules apply: copter (default), plane, rover; with --flavour px4 "
        "copter or plane (px4-mc, px4-fw)",
    )
    parser.add_argument(
        "--home", metavar="LAT,LON,ALT[,HEADING]",
        help="the vehicle's home, as SITL's --home: degrees, metres AMSL, heading in degrees",
    )
    parser.add_argument(
        "--mission", metavar="FILE", help="preload a .plan or .waypoints file (its fence and rally too)"
    )
    parser.add_argument(
        "--fence", metavar="FILE", help="preload a fence file (.plan, .waypoints, lat lon list)"
    )
    parser.add_argument(
        "--capacity", type=int, metavar="N", help="mission capacity in items (default: the firmware's)"
    )
    parser.add_argument(
        "--fail", metavar="MODE", help=f"scripted failure MODE[:N][:RESULT][:once]; MODE one of {modes}"
    )
    faults = parser.add_argument_group("faults (seeded, on every link, both directions)")
    faults.add_argument("--drop", type=float, default=0.0, metavar="P", help="drop probability")
    faults.add_argument("--duplicate", type=float, default=0.0, metavar="P", help="duplicate probability")
    faults.add_argument("--reorder", type=float, default=0.0, metavar="P", help="reorder probability")
    faults.add_argument("--delay", type=float, default=0.0, metavar="S", help="added latency, seconds")
    faults.add_argument("--seed", type=int, default=0, metavar="N", help="fault seed (default 0)")
    timing = parser.add_argument_group("autopilot timers (default: the firmware's)")
    timing.add_argument(
        "--item-retry", type=float, metavar="S", help="re-request a missing item after S seconds"
    )
    timing.add_argument(
        "--upload-timeout", type=float, metavar="S", help="abandon a silent upload after S seconds"
    )
    timing.add_argument(
        "--heartbeat", type=float, default=1.0, metavar="S", help="HEARTBEAT period (default 1 s)"
    )
    add_id_option(parser, "source-system", dest="sysid", default=1, old=("--sysid",),
                  whose="the system id of the vehicle this mock plays")  # fmt: skip
    parser.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE",
        help="a parameter over the firmware's defaults, served by PARAM_REQUEST_READ (repeatable)",
    )  # fmt: skip
    parser.add_argument(
        "--armed", action="store_true", help="report the vehicle armed (HEARTBEAT MAV_MODE_FLAG_SAFETY_ARMED)"
    )
    parser.add_argument(
        "--no-home",
        dest="home_set",
        action="store_false",
        help="no home yet (as before a GPS fix): HOME_POSITION is not sent, as the firmware refuses it",
    )
    parser.add_argument(
        "--no-routing", dest="routing", action="store_false",
        help="do not forward traffic between the ports (ArduPilot routes it; default: route)",
    )  # fmt: skip
    parser.add_argument(
        "--mavlink1", action="store_true",
        help="every port speaks MAVLink 1 only (SERIALn_PROTOCOL 1): fence and rally transfers are refused",
    )  # fmt: skip
    parser.add_argument(
        "--tlog", metavar="FILE", help="record every frame on every port to a .tlog (one file for all ports)"
    )
    flying = parser.add_argument_group("flight (docs/inflight.md)")
    flying.add_argument(
        "--fly", action="store_true",
        help="arm, switch to the mission mode and fly the mission at once (without it the vehicle "
        "flies when armed and started: MAV_CMD_COMPONENT_ARM_DISARM, DO_SET_MODE, MISSION_START)",
    )  # fmt: skip
    flying.add_argument(
        "--speed", type=float, default=None, metavar="M_S", help="ground speed, m/s (default 10)"
    )
    flying.add_argument(
        "--speedup", type=float, default=None, metavar="N",
        help="simulated seconds per real second (default 1): the vehicle flies N times faster",
    )  # fmt: skip
    flying.add_argument(
        "--track", metavar="FILE", help="write the flown track at exit: FILE.csv (or any suffix) or FILE.tlog"
    )
    add_signing_options(
        parser, link_id_help="signing link id of the first port; port i uses N + i (default 0)"
    )
    parser.set_defaults(handler=run)


def _flight(args: argparse.Namespace) -> FlightSettings | None:
    """The flight settings, when any flight flag was given (a mock without them never moves)."""
    if not (args.fly or args.speed is not None or args.speedup is not None or args.track):
        return None
    for name, value in (("--speed", args.speed), ("--speedup", args.speedup)):
        if value is not None and not (math.isfinite(value) and 0 < value <= 1000):
            raise ConfigError(f"{name} must be a number above 0 and at most 1000, not {value}", field=name)
    return FlightSettings(
        fly=args.fly,
        speed_m_s=args.speed if args.speed is not None else 10.0,
        speedup=args.speedup if args.speedup is not None else 1.0,
    )


def _faults(args: argparse.Namespace) -> Faults:
    try:
        return Faults(drop=args.drop, duplicate=args.duplicate, reorder=args.reorder, delay_s=args.delay)
    except ValueError as exc:
        raise ConfigError(str(exc), field="--drop/--duplicate/--reorder/--delay") from None


def _timeouts(args: argparse.Namespace) -> Timeouts | None:
    if args.item_retry is None and args.upload_timeout is None:
        return None
    defaults = Timeouts.for_flavour(Flavour(_vehicle(args).firmware.value))
    try:
        return Timeouts(
            item_retry_s=args.item_retry if args.item_retry is not None else defaults.item_retry_s,
            upload_timeout_s=args.upload_timeout
            if args.upload_timeout is not None
            else defaults.upload_timeout_s,
        )
    except ValueError as exc:
        raise ConfigError(str(exc), field="--item-retry/--upload-timeout") from None


def _vehicle(args: argparse.Namespace) -> Vehicle:
    """The vehicle from --vehicle and --flavour (either may be missing)."""
    if args.vehicle is None:
        return Vehicle.default_for(args.flavour or "ardupilot")
    try:
        return Vehicle.parse(args.vehicle, args.flavour)
    except ValueError as exc:
        raise ConfigError(str(exc), field="--vehicle") from None


def _home(text: str | None) -> tuple[WireItem | None, float | None]:
    """``--home LAT,LON,ALT[,HEADING]`` as ArduPilot's home item (AMSL) and the heading."""
    if text is None:
        return None, None
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) not in (3, 4):
            raise ValueError
        numbers = [float(p) for p in parts]
    except ValueError:
        raise ConfigError(
            f"--home {text!r}: expected LAT,LON,ALT[,HEADING] (degrees, metres AMSL, degrees)", field="--home"
        ) from None
    lat, lon, alt = numbers[:3]
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and abs(alt) < 83000 and all(map(math.isfinite, numbers))):
        raise ConfigError(f"--home {text!r}: latitude, longitude or altitude out of range", field="--home")
    # AP::ahrs().get_home(): a Location, degE7 and centimetres; seq 0 reads back in frame 0.
    home = WireItem(frame=0, command=16, x=round(lat * 1e7), y=round(lon * 1e7), z=round(alt * 100) / 100)
    return home, numbers[3] if len(numbers) == 4 else None


def _file_home(mission: Mission) -> WireItem | None:
    """A file's home as the vehicle's home item, when it has a usable one."""
    home = mission.home
    if home is None or home.x is None or home.y is None or home.z is None:
        return None
    return WireItem(frame=0, command=16, x=round(home.x * 1e7), y=round(home.y * 1e7), z=float(home.z))


def _preloads(args: argparse.Namespace) -> list[Mission]:
    lists: list[Mission] = []
    if args.mission:
        plan = read_flight_plan(args.mission)
        # A file with only a home (a .waypoints with just row 0) is a home, not nothing.
        mission = plan.mission
        if mission.items or mission.home is not None:
            lists.append(mission)
        lists.extend(m for m in (plan.fence, plan.rally) if m.items)
    if args.fence:
        fence = read_fence(args.fence)
        lists = [m for m in lists if m.mission_type != fence.mission_type] + [fence]
    return lists


def _load(mock: MockAutopilot, preload: Mission, args: argparse.Namespace) -> None:
    """Store a preloaded list; a home-only mission moves the home (``--home`` wins)."""
    if preload.mission_type == MissionType.MISSION and not preload.items:
        home = _file_home(preload)
        if home is not None and args.home is None:
            mock.set_home(home)
        return
    try:
        mock.load(preload)
    except ValueError as exc:
        name = args.fence if preload.mission_type == MissionType.FENCE and args.fence else args.mission
        raise ConfigError(f"{exc}; the firmware would not store it", path=name) from None
    if args.home is not None and preload.mission_type == MissionType.MISSION:
        home, _ = _home(args.home)
        assert home is not None
        mock.set_home(home)


def _check(args: argparse.Namespace) -> None:
    for url in args.listen:
        parse_link_url(url, flag="--listen")  # ConfigError names the bad URL
    if args.capacity is not None and args.capacity < 1:
        raise ConfigError(f"--capacity must be at least 1, not {args.capacity}", field="--capacity")
    if args.heartbeat <= 0:
        raise ConfigError("--heartbeat must be positive", field="--heartbeat")
    if not 1 <= args.sysid <= 255:
        raise ConfigError(f"must be 1-255, not {args.sysid}", field="--source-system/--sysid")


def _stopper(stop: threading.Event) -> Callable[[str], None]:
    def handle(name: str) -> None:
        log.info("%s: stopping", name)
        stop.set()

    return handle


def run(args: argparse.Namespace) -> int:
    """Serve until SIGINT/SIGTERM; 0 on a clean stop, 2 for bad flags or files, 3 for links."""
    _check(args)
    link_inputs, link_outputs = link_files(args)  # no output (--signing-state) may name an input
    mission_files = [
        Named(flag, getattr(args, name))
        for flag, name in (("--mission", "mission"), ("--fence", "fence"))
        if getattr(args, name)
    ]
    track = [Named("--track", args.track)] if args.track else []
    check_files(inputs=[*mission_files, *link_inputs], outputs=[*link_outputs, *track])
    faults = _faults(args)
    timeouts = _timeouts(args)
    try:
        failure = parse_failure(args.fail) if args.fail else None
    except ValueError as exc:
        raise ConfigError(str(exc), field="--fail") from None
    try:
        parameters = parse_param_overrides(args.param)
    except ValueError as exc:
        raise ConfigError(str(exc), field="--param") from None
    preloads = _preloads(args)
    flight = _flight(args)
    vehicle = _vehicle(args)
    flavour = vehicle.firmware.value
    home, heading = _home(args.home)
    signing = signing_config(args)
    if signing is not None and signing.link_id + len(args.listen) - 1 > 255:
        raise ConfigError(
            f"--link-id {signing.link_id} with {len(args.listen)} ports passes 255", field="--link-id"
        )
    if not args.quiet:
        logging.getLogger("quicknav_mav.testing").setLevel(logging.INFO)
        log.setLevel(logging.INFO)
    clock = RealClock()
    opened: list[Link] = []
    tap = TlogWriter(args.tlog) if args.tlog else None
    try:
        for url in args.listen:
            link = open_link(url)
            opened.append(link if tap is None else TappedLink(link, tap))
        links: list[Link] = [
            link
            if faults.none
            else FaultyLink(link, clock, outbound=faults, inbound=faults, seed=args.seed + index)
            for index, link in enumerate(opened)
        ]
        mock = MockAutopilot(
            links, clock, flavour=flavour, capacity=args.capacity, failure=failure, timeouts=timeouts,
            system_id=args.sysid, heartbeat_period_s=args.heartbeat, armed=args.armed, signing=signing,
            routing=args.routing, mavlink1=args.mavlink1, home_set=args.home_set, vehicle=vehicle, home=home,
            parameters=parameters,
            flight=flight,
        )  # fmt: skip
        for preload in preloads:
            _load(mock, preload, args)
    except QuicknavError:
        for link in opened:
            link.close()
        if tap is not None:
            tap.close()
        raise
    stop = threading.Event()
    log.info(
        "mock %s autopilot (%s), system %d, on %s%s%s%s",
        flavour, vehicle.value, args.sysid, ", ".join(args.listen),
        "" if faults.none else f"; faults {faults} seed {args.seed}",
        f"; scripted failure {failure}" if failure else "",
        _describe_options(args, signing),
    )  # fmt: skip
    if heading is not None:
        log.info("home heading %g deg (SITL's initial yaw; ArduPilot's HOME_POSITION carries none)", heading)
    for preload in preloads:
        log.info("preloaded %s list: %d items", preload.mission_type.name.lower(), len(preload.items))
    runner = AutopilotThread(mock)
    with stop_signals(_stopper(stop)):
        runner.start()
        try:
            while not stop.wait(0.2):
                if runner.error is not None:
                    break
        finally:
            runner.stop()
        for state in mock.signing:
            state.close(time.time())
        if tap is not None:
            tap.close()
    if runner.error is not None:
        raise runner.error
    _summary(mock, links)
    if args.track and mock.flight is not None:
        write_track(args.track, mock.flight.track, system_id=args.sysid)
        log.info("track: %d samples written to %s", len(mock.flight.track), args.track)
    return 0


def _describe_options(args: argparse.Namespace, signing: SigningConfig | None) -> str:
    """The options worth a word in the start-up line (never the key itself)."""
    words = []
    if args.armed:
        words.append("armed")
    if args.fly:
        words.append(f"flying at {args.speed or 10.0:g} m/s x{args.speedup or 1.0:g}")
    if not args.home_set:
        words.append("no home")
    if not args.routing:
        words.append("no routing")
    if args.mavlink1:
        words.append("MAVLink 1 only")
    if signing is not None:
        required = ", required" if signing.require_signing else ""
        words.append(
            f"signing (link ids {signing.link_id}..{signing.link_id + len(args.listen) - 1}{required})"
        )
    return "".join(f"; {word}" for word in words)


def _summary(mock: MockAutopilot, links: list[Link]) -> None:
    log.info("served %d peers; %d transfers finished", len(mock.peers), len(mock.completed))
    for index, (link, stats) in enumerate(zip(links, mock.stats, strict=True)):
        extra = ""
        if isinstance(link, FaultyLink):
            extra = f"; faults out {link.outbound}, in {link.inbound}"
        if mock.signing:
            counters = mock.signing[index].counters
            extra += f"; signing: {counters.good} good, {counters.rejected} rejected"
        log.info(
            "link %d: %d messages, %d bad frames, %d bytes skipped%s",
            index, stats.messages, stats.bad_frames, stats.skipped_bytes, extra,
        )  # fmt: skip
    if mock.router is not None:
        log.info("routing: %d messages forwarded between ports", mock.router.forwarded)
