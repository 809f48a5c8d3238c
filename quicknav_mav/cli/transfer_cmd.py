"""``download``, ``upload`` and ``rewrite --connect``: talk to a vehicle (edge layer).

Each command opens the link named by ``--connect``, runs ``MissionClient`` on the real clock and
reads or writes files through ``quicknav_mav.formats``. Errors follow the CLI's conventions: a
bad flag, URL or file is one line and status 2; a link or vehicle failure (no heartbeat,
timeout, NACK, verify mismatch) is one line and status 3.

Examples::

    quicknav-mav download --connect udpin:0.0.0.0:14550 -o mission.plan
    quicknav-mav upload --connect tcp:127.0.0.1:5760 mission.waypoints
    quicknav-mav rewrite --connect udpout:127.0.0.1:14550 --obstacles site.yaml --report r.json
    quicknav-mav rewrite --connect udpin:0.0.0.0:14550 --obstacles site.yaml --fence-policy strict

``rewrite`` reads the vehicle's FENCE list too and checks the rewrite against it
(``daemon.fence``): a rewrite the fence policy refuses is not uploaded (status 2, one line); a
vehicle without a fence is rewritten as before; one whose fence cannot be read is rewritten
without the check (said once), unless ``--fence-policy``, ``--fence-rule`` or
``--obstacles-from-fence`` was given (then status 3, nothing uploaded).
    quicknav-mav upload --connect udpin:0.0.0.0:14550 --signing-key fleet.key --link-id 2 m.plan
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from functools import partial
from typing import Any

from ..daemon.config import DEFAULT_FENCE_POLICY
from ..daemon.fence import VehicleFence, fence_rule_for
from ..daemon.lifecycle import GuardLink, StopRequest
from ..errors import (
    BlockedLegError,
    ConfigError,
    FenceBreachError,
    LinkTimeout,
    MissionResultError,
    ProtocolError,
    QuicknavError,
    UserInputError,
)
from ..formats import fence_obstacles, read_flight_plan, write_flight_plan, write_text_atomic
from ..formats.obstacle_sources import ObstacleSources
from ..mavlink.client import MissionClient, UploadReport
from ..mavlink.codec import Flavour
from ..mavlink.home import request_home
from ..mavlink.link import RealClock
from ..mavlink.link_url import open_link, parse_link_url
from ..mavlink.messages import MavAutopilot, MissionResult
from ..mavlink.protocol import TransferConfig
from ..mavlink.tlog import TlogWriter
from ..mission.model import FlightPlan, Mission, MissionType, PlanSettings
from ..mission.nearby import Area
from ..mission.obstacles import ObstacleSet, block_classes
from . import command_help
from .file_guard import Named, check_files, link_files
from .flight_options import add_flight_options, flight_report
from .interrupt import Interrupted, guarded_upload, interrupt_signals
from .mavlink_options import (
    add_fence_options,
    add_signing_options,
    link_signing,
    signing_config,
)
from .shared_options import (
    add_altitude_options,
    add_block_class_option,
    add_blocked_policy_option,
    add_id_option,
    add_planner_option,
    altitude_choice,
)

log = logging.getLogger(__name__)

_TYPES = {"mission": MissionType.MISSION, "fence": MissionType.FENCE, "rally": MissionType.RALLY}
_DEFAULTS = TransferConfig()
_ID_FLAGS = {
    "sysid": "--target-system/--sysid",
    "compid": "--target-component/--compid",
    "our_sysid": "--source-system/--our-sysid",
    "our_compid": "--source-component/--our-compid",
}
MAV_MODE_FLAG_SAFETY_ARMED = 128
_FIRMWARE = {Flavour.ARDUPILOT: int(MavAutopilot.ARDUPILOTMEGA), Flavour.PX4: int(MavAutopilot.PX4)}


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add ``download``, ``upload`` and ``rewrite``."""
    download = subparsers.add_parser(
        "download", help=command_help("download")
    )
    _link_options(download)
    download.add_argument(
        "-o", "--output", required=True, metavar="FILE", help=".plan or .waypoints file to write"
    )
    download.add_argument(
        "--type", choices=sorted(_TYPES), default="mission", help="which list (default: mission)"
    )
    download.set_defaults(handler=run_download)

    upload = subparsers.add_parser("upload", help=command_help("upload"))
    _link_options(upload)
    upload.add_argument("file", metavar="FILE", help=".plan or .waypoints file")
    upload.add_argument(
        "--type", choices=[*sorted(_TYPES), "all"], default="all",
        help="which list of the file to upload (default: every list the file has items for)",
    )  # fmt: skip
    upload.add_argument("--no-verify", action="store_true", help="skip the read-back (not recommended)")
    upload.set_defaults(handler=run_upload)

    rewrite = subparsers.add_parser(
        "rewrite", help=command_help("rewrite")
    )
    _link_options(rewrite)
    rewrite.add_argument(
        "--obstacles", action="append", default=[], metavar="FILE",
        help="an obstacle file of any format convert reads, or a .qno index (repeatable)",
    )  # fmt: skip
    rewrite.add_argument(
        "--obstacles-from-fence", action="store_true", help="also avoid the vehicle's fence exclusion zones"
    )
    add_block_class_option(rewrite)
    add_planner_option(rewrite, default="quicknav")
    add_altitude_options(rewrite)
    rewrite.add_argument(
        "--clearance", type=float, default=0.0, metavar="M", help="extra clearance around zones, m"
    )
    add_fence_options(rewrite)
    add_blocked_policy_option(rewrite, default="warn")
    add_flight_options(rewrite)
    rewrite.add_argument(
        "--flight-model", choices=["vehicle", "off"], default="vehicle",
        help="vehicle (default): plan for the path the vehicle flies, with the parameters read from it "
        "(PARAM_REQUEST_READ; --params FILE instead); off: straight legs only",
    )  # fmt: skip
    rewrite.add_argument("--report", metavar="FILE", help="write a JSON report of what was done")
    rewrite.add_argument("--dry-run", action="store_true", help="download and rewrite, but do not upload")
    rewrite.add_argument(
        "--allow-armed", action="store_true",
        help="also upload to an armed PX4 (it goes on to the item it flew to); an armed ArduPilot is refused: "
        "re-plan in flight with daemon --in-flight",
    )  # fmt: skip
    rewrite.set_defaults(handler=run_rewrite)


def _link_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("vehicle link")
    group.add_argument(
        "--connect",
        required=True,
        metavar="URL",
        help="udpin:HOST:PORT, udpout:, tcp:, tcpin:, serial:DEV[:BAUD]",
    )
    group.add_argument("--flavour", choices=["auto", "ardupilot", "px4"], default="auto",
                       help="mission numbering; auto reads HEARTBEAT.autopilot (default)")  # fmt: skip
    group.add_argument(
        "--timeout", type=float, default=1.5, metavar="S", help="protocol timeout, s (default 1.5)"
    )
    group.add_argument(
        "--item-timeout", type=float, default=0.25, metavar="S", help="item re-request, s (default 0.25)"
    )
    group.add_argument("--retries", type=int, default=5, help="retries per step (default 5)")
    group.add_argument(
        "--busy-poll", type=float, default=_DEFAULTS.busy_poll_s, metavar="S",
        help="during a transfer, poll a UDP or TCP socket this long before sleeping, while the "
        f"vehicle answers that fast, s (default {_DEFAULTS.busy_poll_s:g}; 0: off)",
    )  # fmt: skip
    group.add_argument(
        "--attempts", type=int, default=3, help="whole-upload attempts before restoring (default 3)"
    )
    group.add_argument(
        "--heartbeat-timeout", type=float, default=5.0, metavar="S",
        help="how long to wait for the vehicle's HEARTBEAT before anything else, s (default 5)",
    )  # fmt: skip
    add_id_option(group, "target-system", dest="sysid", default=1, old=("--sysid",),
                  whose="the vehicle's (autopilot's) system id")  # fmt: skip
    add_id_option(group, "target-component", dest="compid", default=1, old=("--compid",),
                  whose="the vehicle's (autopilot's) component id")  # fmt: skip
    add_id_option(group, "source-system", dest="our_sysid", default=255, old=("--our-sysid",),
                  whose="our own system id, as a ground station")  # fmt: skip
    add_id_option(group, "source-component", dest="our_compid", default=190, old=("--our-compid",),
                  whose="our own component id (190: MAV_COMP_ID_MISSIONPLANNER)")  # fmt: skip
    versions = group.add_mutually_exclusive_group()
    versions.add_argument(
        "--mavlink1", dest="mavlink", action="store_const", const=1,
        help="force MAVLink 1 (missions only; default: answer in the version the autopilot speaks)",
    )  # fmt: skip
    versions.add_argument("--mavlink2", dest="mavlink", action="store_const", const=2, help="force MAVLink 2")
    group.add_argument("--tlog", metavar="FILE", help="record the session's traffic to a .tlog")
    add_signing_options(parser)


@dataclass(frozen=True)
class _Options:
    config: TransferConfig
    flavour: Flavour | None


def _check(args: argparse.Namespace) -> _Options:
    """Flag values that argparse cannot check, as one-line ConfigErrors (status 2)."""
    parse_link_url(args.connect)
    for name, flags in _ID_FLAGS.items():
        value = getattr(args, name)
        if not 0 < value < 256:
            raise ConfigError(f"must be 1..255, got {value}", field=flags)
    if not 1 <= args.attempts <= 20:
        raise ConfigError(f"must be 1..20, got {args.attempts}", field="--attempts")
    if not 0.1 <= args.heartbeat_timeout <= 300:  # NaN fails too
        raise ConfigError(f"must be 0.1..300 s, got {args.heartbeat_timeout:g}", field="--heartbeat-timeout")
    try:
        config = TransferConfig(
            timeout_s=args.timeout,
            item_timeout_s=args.item_timeout,
            retries=args.retries,
            busy_poll_s=args.busy_poll,
        )
    except ValueError as exc:
        raise ConfigError(
            f"{exc}: --timeout {args.timeout:g}, --item-timeout {args.item_timeout:g}, "
            f"--retries {args.retries}, --busy-poll {args.busy_poll:g}"
        ) from exc
    for flag, value, low, high in (
        ("--timeout", args.timeout, 0.01, 60.0),
        ("--item-timeout", args.item_timeout, 0.01, 60.0),
        ("--busy-poll", args.busy_poll, 0.0, 0.1),
    ):
        if not low <= value <= high:  # NaN fails too
            raise ConfigError(f"must be {low:g}..{high:g} s, got {value:g}", field=flag)
    if not 0 <= args.retries <= 100:
        raise ConfigError(f"must be 0..100, got {args.retries}", field="--retries")
    flavour = None if args.flavour == "auto" else Flavour(args.flavour)
    return _Options(config=config, flavour=flavour)


def _check_names(args: argparse.Namespace, inputs: list[Named | None], outputs: list[Named | None]) -> None:
    """No output names an input or another output, and each can be written (before the link opens)."""
    link_inputs, link_outputs = link_files(args)
    check_files(inputs=inputs + link_inputs, outputs=outputs + link_outputs)


class _Progress:
    """Logs transfer progress and remembers how far the last upload got (for interruptions)."""

    def __init__(self) -> None:
        self.upload = (0, 0)

    def __call__(self, phase: str, done: int, total: int) -> None:
        if phase == "upload":
            self.upload = (done, total)
        if done == total:
            log.info("%s: %d items", phase, total)
        else:
            log.debug("%s: %d/%d", phase, done, total)


@contextmanager
def _client(args: argparse.Namespace, stop: StopRequest | None = None) -> Iterator[MissionClient]:
    """The client on the link ``--connect`` names, once the vehicle's HEARTBEAT has arrived.

    With ``stop``, the link is guarded: a forced stop (a second signal) cuts the transfer under
    way (``LinkClosed``), as in the daemon.

    Raises:
        LinkTimeout: no HEARTBEAT within ``--heartbeat-timeout`` (one line; nothing was sent
            but our own HEARTBEATs).
    """
    options = _check(args)
    signing = link_signing(signing_config(args))  # a bad key file fails before the link opens
    mavlink1 = None if args.mavlink is None else args.mavlink == 1
    tap = TlogWriter(args.tlog) if args.tlog else None
    clock = RealClock()
    link = open_link(args.connect)
    guarded = link if stop is None else GuardLink(link, clock, lambda: None, stop)
    try:
        client = MissionClient(
            guarded, clock, flavour=options.flavour, target_system=args.sysid, target_component=args.compid,
            source_system=args.our_sysid, source_component=args.our_compid, config=options.config,
            attempts=args.attempts, mavlink1=mavlink1, tap=tap, progress=_Progress(), signing=signing,
            heartbeat_timeout_s=args.heartbeat_timeout,
        )  # fmt: skip
        # Before anything else: no vehicle is one line after the wait, not a string of
        # transfer timeouts (with --flavour given nothing else would wait for it).
        if client.heartbeat is None:
            try:
                client.wait_heartbeat()
            except LinkTimeout as exc:  # say what the URL was read as: listen or send, where
                exc.message += f" (--connect {args.connect}: {parse_link_url(args.connect).describe()})"
                raise
        yield client
    finally:
        link.close()
        if tap is not None:
            tap.close()
        if signing is not None:
            signing.close(time.time())


def _warn_losses(losses: tuple[str, ...]) -> None:
    for loss in losses:
        log.warning("%s", loss)


def run_download(args: argparse.Namespace) -> int:
    mission_type = _TYPES[args.type]
    _check_names(args, [], [Named("-o", args.output)])
    with _client(args) as client:
        listed = client.download(mission_type)
        flavour = client.flavour
    # ``current`` is the vehicle's state (which item it flies now), not part of the plan: keep it
    # out of the file, so that formats without the flag do not warn about losing it.
    listed = listed.with_items(tuple(item.with_changes(current=0) for item in listed.items))
    settings = (
        PlanSettings(firmware_type=_FIRMWARE[flavour])
        if str(args.output).endswith(".plan")
        else PlanSettings()
    )
    _warn_losses(write_flight_plan(args.output, _plan_with(FlightPlan(settings=settings), listed)))
    print(f"downloaded {len(listed)} {mission_type.name} items ({flavour.value}) to {args.output}")
    return 0


def _plan_with(plan: FlightPlan, listed: Mission) -> FlightPlan:
    if listed.mission_type == MissionType.FENCE:
        return replace(plan, fence=listed)
    if listed.mission_type == MissionType.RALLY:
        return replace(plan, rally=listed)
    return replace(plan, mission=listed)


def _lists_to_upload(plan: FlightPlan, choice: str, path: str) -> list[Mission]:
    lists = {"mission": plan.mission, "fence": plan.fence, "rally": plan.rally}
    if choice != "all":
        return [lists[choice]]
    chosen = [listed for listed in lists.values() if listed.items]
    if not chosen:
        raise ConfigError(
            f"{path} holds no items; to clear the vehicle's mission, upload it with --type mission"
        )
    return chosen


def run_upload(args: argparse.Namespace) -> int:
    _check_names(args, [Named("FILE", args.file)], [])
    plan = read_flight_plan(args.file)
    lists = _lists_to_upload(plan, args.type, args.file)
    try:
        with interrupt_signals("upload") as stop, _client(args, stop) as client:
            for listed in lists:
                done = guarded_upload(client, listed, stop, verify=not args.no_verify)
                if isinstance(done, Interrupted):
                    return done.report(args.file)
                print(_upload_line(done, listed))
                if stop.requested:  # the upload under way was finished; start no other list
                    return Interrupted.after_upload(done, listed).report(args.file)
    except QuicknavError as exc:
        if exc.path is None:
            exc.path = args.file  # which file's upload failed, whatever failed
        raise
    return 0


def _upload_line(report: UploadReport, listed: Mission) -> str:
    checked = "verified" if report.verified else "NOT verified"
    tries = "" if report.attempts == 1 else f" after {report.attempts} attempts"
    return (
        f"uploaded {len(listed)} {listed.mission_type.name} items ({report.flavour.value}), {checked}{tries}"
    )


def _obstacle_sources(args: argparse.Namespace) -> ObstacleSources | None:
    """Every ``--obstacles`` file, of any format convert and the daemon read (``.qno`` too), read
    and checked now, before the link opens: a bad or empty file is said first."""
    if not args.obstacles:
        return None
    sources = ObstacleSources(args.obstacles, block_classes=block_classes(args.block_class or ()), at=datetime.now(UTC))
    for source in dict.fromkeys(sources.fetch(Area(())).empty_sources):
        log.warning("%s holds no obstacles; nothing from it is avoided (an empty or wrong file?)", source)
    return sources


def _rewrite_near(
    original: Mission,
    sources: ObstacleSources | None,
    own: ObstacleSet,
    margin_m: float,
    *,
    rewrite: Callable[..., Any] | None = None,
    **options: Any,
) -> tuple[Any, ObstacleSet]:
    """(result, obstacles used): the obstacles near the route, as convert and the daemon load
    them, with the vehicle fence's exclusion zones (``own``) added; planned with ``rewrite``
    (``rewrite_mission``, or the flight model's ``rewrite_flyable``)."""
    from ..rewrite import rewrite_mission
    from ..rewriting.near import NEAR_MARGIN_M, rewrite_near

    rewrite = rewrite or rewrite_mission
    if sources is None:
        return rewrite(original, own, **options), own

    def fetch(area: Area, duration_s: float) -> ObstacleSet:
        found = sources.fetch(area, duration_s)
        return found.merged_with(own) if own.obstacles else found

    near = rewrite_near(original, fetch, margin_m=margin_m + NEAR_MARGIN_M, rewrite=rewrite, **options)
    return near.result, near.obstacles


def run_rewrite(args: argparse.Namespace) -> int:
    if not args.obstacles and not args.obstacles_from_fence:
        raise ConfigError("give --obstacles FILE and/or --obstacles-from-fence", field="--obstacles")
    if args.clearance < 0:
        raise ConfigError(f"must be >= 0, got {args.clearance:g}", field="--clearance")
    _check_names(
        args,
        [Named("--obstacles", name) for name in args.obstacles],
        [None if args.report is None else Named("--report", args.report)],
    )
    from ..daemon.notify import unchecked_from_home  # the planner stack, only when needed
    from ..report import format_report
    from ..rewriting.blocked_guard import refuse_blocked
    from ..rewriting.current_item import resume_at
    from ..rewriting.flyable import rewrite_flyable
    from .flight_options import vehicle_flight

    sources = _obstacle_sources(args)  # bad files fail before the link opens
    required = args.fence_policy is not None or args.fence_rule is not None or args.obstacles_from_fence
    policy = args.fence_policy or DEFAULT_FENCE_POLICY
    with interrupt_signals("rewrite") as stop, _client(args, stop) as client:
        _refuse_armed(client, args)
        original = client.download(MissionType.MISSION)
        # One try: a fence download that fails here is not retried (the daemon retries).
        fence = VehicleFence(client, required=required, give_up_after=1).read()
        if fence is None and required:
            raise MissionResultError(
                "the vehicle's fence cannot be read and the fence check was asked for (--fence-policy, "
                "--fence-rule or --obstacles-from-fence); nothing uploaded",
                result=MissionResult.UNSUPPORTED,
            )
        own = (
            fence_obstacles(fence, source="vehicle fence")
            if fence is not None and args.obstacles_from_fence
            else ObstacleSet()  # also --obstacles-from-fence on a vehicle without a fence
        )
        rule = fence_rule_for(args.fence_rule, client.flavour)
        checked = fence if fence is not None and fence.items else None
        home = request_home(client) if original.home_position is None else None
        flight = None if args.flight_model == "off" else vehicle_flight(args, client)
        rewrite = None if flight is None else partial(rewrite_flyable, flight=flight)
        try:
            result, obstacles = _rewrite_near(
                original, sources, own, args.clearance, rewrite=rewrite, planner=args.planner,
                **altitude_choice(args.altitude, args.max_descent), clearance_m=args.clearance, fence=checked, fence_policy=policy, fence_rule=rule,
                vehicle_home=home, target=client.target, autopilot=3 if client.flavour is Flavour.ARDUPILOT else None,
            )  # fmt: skip
        except FenceBreachError as exc:
            _write_report(args, {"connect": args.connect, "flavour": client.flavour.value, "upload": None,
                                 "fence_breach": {"item": exc.item, "message": exc.message}})  # fmt: skip
            exc.message = f"nothing uploaded, the vehicle keeps its mission: {exc.message}"
            raise
        report: dict[str, Any] = _rewrite_report(args, client.flavour, result)
        report["vehicle_home"] = None if home is None else {
            "lat_deg": home.lat_deg, "lon_deg": home.lon_deg, "alt_amsl_m": home.alt_m,
        }  # fmt: skip
        if home is None and original.home_position is None:
            gaps, rtls = unchecked_from_home(result)
            if gaps or rtls:
                log.warning(
                    "home unknown (the mission has none and the vehicle sent no HOME_POSITION): the legs "
                    "into item(s) %s and the RTL leg(s) of item(s) %s are NOT checked against obstacles",
                    ", ".join(map(str, gaps)) or "none", ", ".join(map(str, rtls)) or "none",
                )  # fmt: skip
        report["fence"] = {
            "items": None if fence is None else len(fence.items), "policy": policy, "rule": rule,
            "checked": checked is not None,
        }  # fmt: skip
        for warning in result.warnings:
            if "fence" in warning.code or warning.code == "flown-clearance":  # shown, as convert shows them
                log.warning("%s", warning.message)
        # The report convert prints for a file, for the vehicle's mission: every leg, every warning.
        sys.stdout.write(
            format_report(
                result, source=f"the vehicle on {args.connect}", attributions=obstacles.attributions
            )
        )
        try:
            refuse_blocked(result, args.blocked_policy)
        except BlockedLegError as exc:
            _write_report(args, {**report, "upload": None, "blocked_refused": exc.message})
            exc.message = f"nothing uploaded, the vehicle keeps its mission: {exc.message}"
            raise
        if not result.changed or args.dry_run:
            report["upload"] = None
            _write_report(args, report)
            why = "dry run" if args.dry_run and result.changed else "no leg crosses an obstacle"
            print(f"{_rewrite_line(result)}; nothing uploaded ({why})")
            return 0
        _refuse_armed(client, args)
        # The report is written once before the vehicle is touched: a --report path that cannot be
        # written (directory gone, disk full) stops here, with the vehicle's mission unchanged.
        _write_report(args, {**report, "upload": {"pending": True}})
        try:
            # A flying PX4 (--allow-armed) goes on where it was, not back to seq 0 (resume_at).
            uploaded = guarded_upload(client, resume_at(result), stop, original=original)
        except ProtocolError as exc:
            report["upload"] = {"error": str(exc), "error_type": type(exc).__name__}
            _write_report(args, report)
            raise
        if isinstance(uploaded, Interrupted):
            report["upload"] = {"interrupted": uploaded.holds}
            _write_report(args, report)
            return uploaded.report(None)
    if stop.requested:
        print(f"{_rewrite_line(result)}; {_upload_line(uploaded, result.mission)}")
        return Interrupted.after_upload(uploaded, result.mission).report(None)
    report["upload"] = {
        "attempts": uploaded.attempts,
        "verified": uploaded.verified,
        "opaque_id": uploaded.opaque_id,
        "firmware": uploaded.target,
        "firmware_changes": list(uploaded.warnings),  # what the firmware keeps differently
    }
    print(f"{_rewrite_line(result)}; {_upload_line(uploaded, result.mission)}")
    try:
        _write_report(args, report)
    except UserInputError as exc:  # the vehicle has the new mission: say so; the file stays whole
        log.error(
            "the vehicle has the new mission; the report %s still says the upload is pending: %s",
            args.report, exc,
        )  # fmt: skip
        return 2
    return 0


def _refuse_armed(client: MissionClient, args: argparse.Namespace) -> None:
    """The daemon's rule: an armed vehicle's mission is not rewritten whole, except a PX4's with
    ``--allow-armed``.

    PX4 flies to the item flagged current (``rewriting.current_item.resume_at`` flags the one it
    flies to, ``MissionClient._current_seq`` sends it), so a whole rewrite leaves it on its way.
    ArduPilot keeps its index whatever was uploaded (``AP_Mission``), so a detour inserted before
    the item it flies to makes it fly to another item at that index (and Copter restarts it,
    ``AP_Mission_ChangeDetector``): there only the daemon's in-flight re-plan (``daemon
    --in-flight``, docs/inflight.md) changes a flying vehicle's mission, from where it is, and
    ``--allow-armed`` gets a line saying so.

    Raises:
        ConfigError: the vehicle's last HEARTBEAT says armed (status 2, nothing uploaded).
    """
    heartbeat = client.heartbeat
    if args.dry_run:
        return  # a dry run uploads nothing, as the daemon's dry run goes on while armed
    if heartbeat is None or not heartbeat.base_mode & MAV_MODE_FLAG_SAFETY_ARMED:
        return
    if args.allow_armed and client.flavour is Flavour.PX4:
        return
    if args.allow_armed:
        raise ConfigError(
            "the vehicle is armed: nothing uploaded, its mission is unchanged; ArduPilot keeps its item index in "
            "flight, so a whole rewrite would move the item it flies to: a flying vehicle's mission is re-planned "
            "from where it is by the daemon (quicknav-mav daemon --in-flight, docs/inflight.md)",
            field="--allow-armed",
        )
    raise ConfigError(
        "the vehicle is armed: nothing uploaded, its mission is unchanged (the daemon refuses too); "
        "disarm it, pass --allow-armed (PX4), or re-plan in flight with quicknav-mav daemon --in-flight",
        field="--allow-armed",
    )


def _rewrite_line(result: Any) -> str:
    rewritten = sum(1 for leg in result.legs if leg.status.value == "rewritten")
    return f"rewrote {rewritten} of {len(result.legs)} legs ({result.inserted_count} avoidance waypoints)"


def _rewrite_report(args: argparse.Namespace, flavour: Flavour, result: Any) -> dict[str, Any]:
    return {
        "connect": args.connect,
        "flavour": flavour.value,
        "vehicle": getattr(result.settings, "vehicle", None),
        "planner": args.planner,
        "clearance_m": args.clearance,
        "original_items": len(result.original.items),
        "rewritten_items": len(result.mission.items),
        "inserted": result.inserted_count,
        "changed": result.changed,
        "legs": [
            {
                "from_seq": leg.from_seq, "to_seq": leg.to_seq, "status": leg.status.value,
                "detected": list(leg.detected), "straight_length_m": round(leg.straight_length_m, 3),
                "length_m": round(leg.length_m, 3),
                "inserted": [{"seq": p.seq, "lat_deg": p.lat_deg, "lon_deg": p.lon_deg, "alt_m": p.alt_m}
                             for p in leg.inserted],
            }
            for leg in result.legs
        ],
        "warnings": [{"code": w.code, "message": w.message, "seq": w.seq} for w in result.warnings],
        "flight": flight_report(result),
    }  # fmt: skip


def _write_report(args: argparse.Namespace, report: dict[str, Any]) -> None:
    if args.report:
        write_text_atomic(args.report, json.dumps(report, indent=2) + "\n")
