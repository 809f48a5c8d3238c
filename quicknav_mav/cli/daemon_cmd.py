"""``quicknav-mav daemon``: the companion-computer service (edge layer).

Parses the flags, merges them over the YAML config file (``daemon.config``), reads the
obstacles and the signing key, installs the SIGTERM/SIGINT handlers (the only place that does)
and runs the ``Daemon`` on the real clock and a real link.

Signals: the first SIGTERM or SIGINT lets the transfer under way finish (or fail and be
restored), then exits 0; a second one cuts the transfer, puts the mission read before it back,
and exits.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
from collections.abc import Callable, Iterator
from dataclasses import replace
from datetime import UTC, datetime
from typing import Any

from ..daemon.config import (
    FLAVOURS,
    FLIGHT_LEVERS,
    FLIGHT_POLICIES,
    IN_FLIGHT_ACTIONS,
    DaemonSettings,
    load_settings,
)
from ..daemon.feed_socket import FeedSocket
from ..daemon.journal import JOURNAL_NAME
from ..daemon.lifecycle import StopRequest
from ..daemon.service import Daemon
from ..daemon.systemd import ServiceNotifier, SystemdNotifier
from ..formats import read_obstacles
from ..formats.files import LineLog
from ..formats.flight_record import dump_record_line
from ..formats.obstacle_sources import ObstacleSources
from ..mavlink.connection import PacketTap
from ..mavlink.link import Link, RealClock
from ..mavlink.link_tap import TappedLink
from ..mavlink.link_url import open_link, parse_link_url
from ..mavlink.signing import SigningConfig, load_signing_config
from ..mavlink.tlog import TlogWriter
from ..mission.nearby import Area
from ..mission.obstacles import ObstacleSet, block_classes
from . import command_help
from .file_guard import Named, check_files
from .mavlink_options import add_fence_options, add_signing_options, stop_signals
from .shared_options import (
    add_altitude_options,
    add_block_class_option,
    add_blocked_policy_option,
    add_id_option,
    add_planner_option,
)

__all__ = ["build_daemon", "register", "run"]

log = logging.getLogger(__name__)

# argparse dest -> settings key, for the flags that may also come from the config file.
_FLAG_KEYS = (
    "connect", "obstacles", "obstacles_from_fence", "planner", "altitude", "max_descent", "clearance", "fence_policy",
    "fence_rule", "poll_interval", "full_poll_interval", "flight_model", "params", "flight_lever", "flight_policy",
    "blocked_policy",
    "allow_armed", "once", "dry_run", "sysid", "compid", "target_system", "flavour", "signing_key",
    "signing_passphrase_file", "require_signing", "signing_state", "link_id", "once_timeout", "state_dir",
    "tlog", "block_class",
    "in_flight", "in_flight_action", "obstacle_feed", "flight_record", "position_rate",
    "in_flight_risk",
)  # fmt: skip


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Add ``daemon``."""
    p = subparsers.add_parser(
        "daemon",
        help=command_help("daemon"),
        description=(
            "Watch the autopilot on --connect; rewrite every new mission around the obstacles, upload "
            "it back (verified) and report with STATUSTEXT. Every flag can also be set in --config FILE "
            "(YAML; keys are the flag names with underscores; flags win). See docs/daemon.md."
        ),
    )
    p.add_argument(
        "--connect",
        metavar="URL",
        help="link to the autopilot, e.g. udpin:0.0.0.0:14550, serial:/dev/ttyAMA0:921600",
    )
    p.add_argument(
        "--obstacles",
        metavar="FILE",
        action="append",
        help="an obstacle file of any format convert takes, or a .qno index (repeatable); re-read when it changes",
    )
    p.add_argument(
        "--obstacles-from-fence",
        action="store_true",
        default=None,
        help="the vehicle's fence exclusion zones are obstacles too",
    )
    add_block_class_option(p)
    add_planner_option(p, default=None)
    add_altitude_options(p, max_descent_default=None)
    p.add_argument(
        "--clearance", type=float, metavar="M", help="extra margin around every obstacle, metres (default 0)"
    )
    add_fence_options(p)
    add_blocked_policy_option(p, default=None)
    flight = p.add_argument_group("the path the vehicle flies (docs/flight.md)")
    flight.add_argument(
        "--flight-model", choices=["vehicle", "off"], default=None,
        help="vehicle (default): plan for the path it flies, its parameters read from it; off: straight legs",
    )  # fmt: skip
    flight.add_argument("--params", metavar="FILE", help="a .param/.params file instead of the vehicle's own")
    flight.add_argument(
        "--flight-lever", choices=FLIGHT_LEVERS, default=None, help="auto (default), grow, fields, move, none"
    )
    flight.add_argument(
        "--flight-policy", choices=FLIGHT_POLICIES, default=None, help="warn (default) or error"
    )
    p.add_argument(
        "--poll-interval",
        type=float,
        metavar="S",
        help="fallback check period, seconds (default 5): MISSION_COUNT, the list when it changed",
    )
    p.add_argument(
        "--full-poll-interval",
        type=float,
        metavar="S",
        help="full download-and-compare period where the vehicle gives no plan id (ArduPilot), seconds (default: every third poll, 15)",
    )
    p.add_argument("--config", metavar="FILE", help="YAML config file (see deploy/daemon.yaml)")
    p.add_argument(
        "--allow-armed", action="store_true", default=None,
        help="the older name of --in-flight (a flying vehicle's mission is re-planned from where it is, never "
        "rewritten whole)",
    )  # fmt: skip
    flight = p.add_argument_group("in flight (docs/inflight.md)")
    flight.add_argument(
        "--in-flight", action="store_true", default=None,
        help="re-plan what a flying vehicle has not flown yet when obstacles change or a mission arrives in flight",
    )  # fmt: skip
    flight.add_argument(
        "--in-flight-action", choices=IN_FLIGHT_ACTIONS, default=None,
        help="when the new obstacles cannot be avoided in flight: warn (default: STATUSTEXT only), loiter, rtl",
    )  # fmt: skip
    flight.add_argument(
        "--obstacle-feed", metavar="URL",
        help="live obstacle feed: udp:127.0.0.1:14600 or unix:/run/quicknav/feed.sock (JSON add/move/remove)",
    )  # fmt: skip
    flight.add_argument(
        "--flight-record", metavar="FILE", help="append the flight (track, obstacles, re-plans) as JSON lines"
    )
    flight.add_argument(
        "--position-rate",
        type=float,
        metavar="HZ",
        help="GLOBAL_POSITION_INT rate asked in flight (default 4)",
    )
    flight.add_argument(
        "--in-flight-risk",
        type=float,
        metavar="P",
        help="share of in-flight uploads allowed to outlast the bound they are timed by (default 0.0001)",
    )
    p.add_argument("--once", action="store_true", default=None, help="handle the current mission, then exit")
    p.add_argument(
        "--once-timeout", type=float, metavar="S",
        help="with --once: give up with status 3 if no outcome within S seconds (default 60)",
    )  # fmt: skip
    p.add_argument(
        "--state-dir", metavar="DIR",
        help="where an upload under way is written down, to be finished after a crash (default: "
        "$STATE_DIRECTORY, else $XDG_STATE_HOME/quicknav-mav, else ~/.local/state/quicknav-mav)",
    )  # fmt: skip
    p.add_argument(
        "--dry-run", action="store_true", default=None, help="report what would be uploaded; upload nothing"
    )
    add_id_option(p, "source-system", dest="sysid", default=None, old=("--sysid",),
                  whose="our own system id (default 1: a companion shares the vehicle's)")  # fmt: skip
    add_id_option(p, "source-component", dest="compid", default=None, old=("--compid",),
                  whose="our own component id (default 191: MAV_COMP_ID_ONBOARD_COMPUTER)")  # fmt: skip
    add_id_option(p, "target-system", dest="target_system", default=None,
                  whose="the vehicle's (autopilot's) system id (default: the first autopilot heard)")  # fmt: skip
    p.add_argument(
        "--flavour",
        choices=FLAVOURS,
        default=None,
        help="force the mission numbering (default: from HEARTBEAT)",
    )
    p.add_argument(
        "--tlog", metavar="FILE",
        help="record every frame on the link to a .tlog (it grows as long as the daemon runs)",
    )  # fmt: skip
    add_signing_options(p, defaults_unset=True)
    p.set_defaults(handler=run)


def settings_from_args(args: argparse.Namespace) -> DaemonSettings:
    """The settings: defaults, then ``--config``, then the flags given.

    Raises:
        ConfigError: an unknown key, a bad value, a missing ``connect`` or obstacles.
    """
    flags = {key: getattr(args, key, None) for key in _FLAG_KEYS}
    settings = load_settings(flags, config_path=getattr(args, "config", None))
    if settings.state_dir is None:
        settings = replace(settings, state_dir=default_state_dir())
    return settings


def default_state_dir() -> str:
    """systemd's ``$STATE_DIRECTORY`` (``StateDirectory=``), else the XDG state directory."""
    systemd = os.environ.get("STATE_DIRECTORY")
    if systemd:
        return systemd.split(":")[0]
    xdg = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return os.path.join(xdg, "quicknav-mav")


def read_all_obstacles(paths: tuple[str, ...]) -> ObstacleSet:
    """Every obstacle file, merged (ids must be unique across files).

    Raises:
        ObstacleFileError: a file is malformed (names the file and the obstacle).
    """
    merged: ObstacleSet | None = None
    for path in paths:
        loaded = read_obstacles(path)
        merged = loaded if merged is None else merged.merged_with(loaded)
    return merged if merged is not None else ObstacleSet()


def signing_from_settings(settings: DaemonSettings) -> SigningConfig | None:
    """The signing configuration the settings name, or None."""
    return load_signing_config(
        key_file=settings.signing_key,
        passphrase_file=settings.signing_passphrase_file,
        require_signing=settings.require_signing,
        state_path=settings.signing_state,
        link_id=settings.link_id,
    )


def build_daemon(
    settings: DaemonSettings,
    stop: StopRequest,
    *,
    tap: PacketTap | None = None,
    notifier: ServiceNotifier | None = None,
) -> Daemon:
    """A ``Daemon`` on the real clock and the link ``settings.connect`` names (every frame on it
    recorded by ``tap``, if given).

    Raises:
        ConfigError, ObstacleFileError, SigningError: the user's settings or files are wrong.
    """
    parse_link_url(settings.connect)  # a bad URL is a user error now, not a reconnect loop later
    sources = ObstacleSources(
        settings.obstacles, block_classes=block_classes(settings.block_class), at=datetime.now(UTC)
    )
    # Every file read (and checked) once now: a user error stops here; an empty one is told to
    # the ground station once the autopilot is found (``Daemon``).
    obstacles = ObstacleSet(empty_sources=sources.fetch(Area(())).empty_sources)
    signing = signing_from_settings(settings)
    if signing is not None and settings.signing_state is None:
        log.warning(
            "signing without --signing-state: the timestamp restarts from the clock after a reboot",
            extra={"event": "signing_state_missing"},
        )
    if settings.allow_armed and not settings.in_flight:
        log.warning(
            "allow_armed now means in_flight: a flying vehicle's mission is re-planned from where it is (only "
            "what it has not flown), never rewritten whole; see docs/inflight.md",
            extra={"event": "allow_armed_is_in_flight"},
        )
    feed = FeedSocket(settings.obstacle_feed) if settings.obstacle_feed else None
    record = None
    if settings.flight_record:
        lines = LineLog(settings.flight_record)

        def record(event: dict[str, object]) -> None:
            lines.write_line(dump_record_line(event))

    return Daemon(
        settings,
        obstacles,
        open_link=lambda: _tapped(open_link(settings.connect), tap),
        clock=RealClock(),
        signing=signing,
        stop=stop,
        sources=sources,
        notifier=notifier,
        feed=feed,
        record=record,
    )


def _tapped(link: Link, tap: PacketTap | None) -> Link:
    return link if tap is None else TappedLink(link, tap)


def _on_signal(stop: StopRequest) -> Callable[[str], None]:
    """The first SIGTERM/SIGINT stops after the transfer; a second cuts it and restores."""

    def handle(name: str) -> None:
        stop.request(f"{name} received")
        log.warning(
            "%s: %s",
            name,
            "cutting the transfer and restoring" if stop.forced else "stopping after the transfer",
            extra={"event": "signal", "signal": name, "forced": stop.forced},
        )

    return handle


def run(args: argparse.Namespace) -> int:
    """The ``daemon`` handler: returns the exit status."""
    settings = settings_from_args(args)
    check_files(  # the signing state and the journal are written as the daemon runs: not inputs
        inputs=[
            *(Named("--obstacles", name) for name in settings.obstacles),
            None if getattr(args, "config", None) is None else Named("--config", args.config),
            None if settings.signing_key is None else Named("--signing-key", settings.signing_key),
            None
            if settings.signing_passphrase_file is None
            else Named("--signing-passphrase-file", settings.signing_passphrase_file),
        ],
        outputs=[
            None if settings.signing_state is None else Named("--signing-state", settings.signing_state),
            None  # the upload journal (its directory is created by the daemon)
            if settings.state_dir is None
            else Named("--state-dir", os.path.join(settings.state_dir, JOURNAL_NAME), probe=False),
        ],
    )
    stop = StopRequest()
    with contextlib.ExitStack() as cleanup:
        tap = None if settings.tlog is None else cleanup.enter_context(TlogWriter(settings.tlog))
        # Under systemd (Type=notify): readiness, status and the watchdog (daemon.systemd).
        notifier = SystemdNotifier.from_environment(os.environ, RealClock(), os.getpid())
        if notifier is not None:
            cleanup.callback(notifier.close)
        daemon = build_daemon(settings, stop, tap=tap, notifier=notifier)
        with stop_signals(_on_signal(stop)), _reload_on_sighup(daemon.sources):
            return daemon.run()


@contextlib.contextmanager
def _reload_on_sighup(sources: ObstacleSources | None) -> Iterator[None]:
    """SIGHUP: read the obstacle files again at the next check (the handler only sets a flag)."""
    if sources is None or not hasattr(signal, "SIGHUP"):
        yield
        return

    def handle(signum: int, frame: object) -> None:
        sources.reload_requested = True
        log.info("SIGHUP: the obstacle files are read again at the next check", extra={"event": "sighup"})

    previous = signal.signal(signal.SIGHUP, handle)
    try:
        yield
    finally:
        signal.signal(signal.SIGHUP, previous)
