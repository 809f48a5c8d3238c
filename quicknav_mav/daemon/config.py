"""The daemon's settings: defaults, a YAML file, then command-line flags (flags win).

Layer: edge (daemon). Reads the YAML file through ``formats`` (``read_text`` within
``MAX_CONFIG_BYTES``, ``documents.load_yaml``: PyYAML's safe loader without aliases, duplicate
keys, deep nesting or integers beyond a double); knows nothing of argparse: the CLI passes the
flags it was given as a mapping of the same keys.

Every key (a flag's long name with ``_`` for ``-``; ``-`` is accepted too):

======================  ==========  =====================================================
key                     default     meaning
======================  ==========  =====================================================
connect                 (required)  link URL: ``udpin:0.0.0.0:14550``, ``serial:/dev/ttyS1:921600``...
obstacles               []          obstacle file(s) of any format convert reads, or .qno: a string or a list
obstacles_from_fence    false       the vehicle's fence exclusion zones are obstacles too
block_class             PROHIBITED  geozone restriction class(es) that block: a name or a list (``all``)
planner                 quicknav    ``quicknav``, ``shortest`` or ``bruteforce``
altitude                (10)        avoidance waypoint altitude above home, m (or ``leg``); unset: 10, guarded
max_descent             10          unset ``altitude``: how far below its leg a detour may fly, m
clearance               0           extra growth of every safe zone, m
fence_policy            (error)     ``error``, ``warn`` or ``strict``: what a geofence breach does
fence_rule              (auto)      ``all`` (ArduPilot), ``any`` (PX4) or ``auto`` (by the autopilot)
flight_model            vehicle     ``vehicle``: plan for the path the vehicle flies, its parameters read from it; ``off``
params                  (none)      a parameter file (.param, .params) to use instead of the vehicle's own
flight_lever            auto        ``auto``, ``grow``, ``fields`` or ``none`` (docs/flight.md)
flight_policy           warn        ``warn`` or ``error``: a leg whose flown path stays closer than the clearance
blocked_policy          warn        ``warn``, ``error`` (a leg still crosses) or ``strict`` (or is unchecked): not uploaded
poll_interval           5           period of the fallback check, s (MISSION_COUNT; the list itself when it changed)
full_poll_interval      (3 polls)   period of the full fallback download-and-compare, s (vehicles without plan ids); 15 at the default poll
mission_current_rate    2           MISSION_CURRENT rate asked of the autopilot on our port, Hz (0: ask nothing)
idle                    0.5         quiet time on the mission protocol before reading, s
busy_retry              0.2         a read the autopilot refused (DENIED: another sender's upload is open) is tried again this soon, s
allow_armed             false       an older name of in_flight (kept; it no longer rewrites a flying vehicle's whole mission)
in_flight               false       re-plan what a flying vehicle has not flown yet (docs/inflight.md)
in_flight_action        warn        when in flight the new obstacles cannot be avoided: ``warn``, ``loiter`` or ``rtl``
obstacle_feed           (none)      the live obstacle feed's socket: ``udp:127.0.0.1:14600`` or ``unix:/run/quicknav/feed.sock``
flight_record           (none)      JSON-lines file of the flight (track, obstacles, every re-plan; docs/inflight.md)
position_rate           4           GLOBAL_POSITION_INT rate asked of the autopilot in flight mode, Hz
in_flight_risk          0.0001      share of in-flight uploads allowed to outlast their worst-case bound (docs/inflight.md)
once                    false       handle the current mission, then exit
dry_run                 false       say what would be uploaded; upload nothing
sysid                   1           our MAVLink system id (a companion shares the vehicle's)
compid                  191         our component id (MAV_COMP_ID_ONBOARD_COMPUTER)
target_system           (any)       the autopilot's system id; default: the first found
flavour                 (auto)      ``ardupilot`` or ``px4``; default: from HEARTBEAT.autopilot
timeout                 1.5         mission protocol timeout, s (devguide default)
item_timeout            0.25        item re-request timeout, s
retries                 5           retries per protocol step
busy_poll               0.0005      during a transfer, poll a UDP/TCP socket this long before sleeping, s (0: off)
reconnect_after         10          re-open the link after this long without a HEARTBEAT, s
once_timeout            60          ``once``: give up (status 3) when no outcome came within this, s
state_dir               (see below) where an upload under way is written down (survives a kill)
backoff_max             30          cap of the exponential back-off (DENIED, link errors), s
signing_key             (none)      key file: 32 raw bytes or 64 hex characters
signing_passphrase_file (none)      file whose first line is a passphrase (key = SHA-256)
require_signing         false       drop unsigned frames (RADIO_STATUS and RADIO excepted)
signing_state           (none)      file keeping the signing timestamp across restarts
link_id                 0           MAVLink 2 signing link id of our link
tlog                    (none)      record every frame on the link to this ``.tlog`` (it grows; debugging)
======================  ==========  =====================================================

The vehicle's FENCE list is read at every check and every rewrite is checked against it, with
the offline converter's policies and rules (``rewrite.FENCE_POLICIES``, ``FENCE_RULES``). Left
unset, ``fence_policy`` is ``error`` and a vehicle whose fence cannot be read is rewritten
without the check; set (to any value, or ``fence_rule`` set), the check is required and such a
vehicle's missions are left as they are.

Relative paths in a config file are relative to the file's directory. An unknown key, a value
of the wrong type or out of range (``RANGES``) is a ``ConfigError`` naming the file and the key.
``state_dir`` left unset is chosen by the CLI: systemd's ``$STATE_DIRECTORY``, else
``$XDG_STATE_HOME/quicknav-mav``, else ``~/.local/state/quicknav-mav``.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from ..errors import ConfigError, UserInputError
from ..formats.documents import brief, load_yaml
from ..formats.files import read_text
from ..formats.limits import MAX_CONFIG_BYTES
from ..mission.obstacles import block_classes

__all__ = [
    "BLOCKED_POLICIES",
    "FENCE_POLICIES",
    "FENCE_RULES",
    "IN_FLIGHT_ACTIONS",
    "FULL_POLL_EVERY",
    "DaemonSettings",
    "fence_required",
    "full_poll_interval_s",
    "load_settings",
    "read_config_file",
]

PLANNERS = ("quicknav", "shortest", "bruteforce")
"""``geo.PLANNERS`` (a test keeps them equal), here so that ``--help`` needs no planner stack."""
FLAVOURS = ("ardupilot", "px4")
FENCE_POLICIES = ("error", "warn", "strict")
"""``rewrite.FENCE_POLICIES`` (a test keeps them equal), here so that the CLI's ``--help`` does
not load the planner stack."""
FENCE_RULES = ("auto", "all", "any")
"""``rewrite.FENCE_RULES``; ``auto`` is ``all`` on ArduPilot and ``any`` on PX4."""
DEFAULT_FENCE_POLICY = "error"
FLIGHT_LEVERS = ("auto", "grow", "fields", "move", "none")
FLIGHT_POLICIES = ("warn", "error")
"""``rewriting.flyable``'s (a test keeps them equal), here for the same reason."""
BLOCKED_POLICIES = ("warn", "error", "strict")
"""``rewriting.blocked_guard``'s (a test keeps them equal), here for the same reason."""


@dataclass(frozen=True, slots=True, kw_only=True)
class DaemonSettings:
    """Everything the daemon needs to know (see the module docstring for each key)."""

    connect: str
    obstacles: tuple[str, ...] = ()
    obstacles_from_fence: bool = False
    block_class: tuple[str, ...] = ()
    """The geozone restriction classes that block (``formats.obstacle_sources.block_classes``);
    empty: PROHIBITED only, as ``convert``."""
    planner: str = "quicknav"
    altitude: float | str | None = None
    """None: 10 m above home, and a detour lower than its leg by more than ``max_descent`` (or off
    a terrain-following leg) is refused until the user chooses (``rewriting.altitude_choice``)."""
    max_descent: float = 10.0
    clearance: float = 0.0
    fence_policy: str | None = None
    """None: ``error``, and the check is skipped when the vehicle's fence cannot be read."""
    fence_rule: str | None = None
    """None: ``auto``."""
    flight_model: str = "vehicle"
    params: str | None = None
    flight_lever: str = "auto"
    flight_policy: str = "warn"
    blocked_policy: str = "warn"
    """``rewriting.blocked_guard``: a rewrite that leaves a leg crossing (``error``) or unchecked
    (``strict``) is not uploaded; the vehicle keeps its mission and the ground station is told."""
    poll_interval: float = 5.0
    full_poll_interval: float | None = None
    """Every this often the poll downloads the list whatever its MISSION_COUNT said, unless the
    autopilot gives a plan id (PX4): ArduPilot's count alone misses an upload of the same length.
    None: ``FULL_POLL_EVERY`` polls (``full_poll_interval_s``)."""
    mission_current_rate: float = 2.0
    """Hz asked with MAV_CMD_SET_MESSAGE_INTERVAL (or REQUEST_DATA_STREAM); 0 asks nothing."""
    idle: float = 0.5
    busy_retry: float = 0.2
    """A read ArduPilot answered DENIED (it is receiving someone else's upload:
    ``MissionItemProtocol::handle_mission_request_list``) is tried again this soon, without the
    back-off: the first read it accepts comes within this long of the upload's end."""
    allow_armed: bool = False
    """Accepted for older config files: means ``in_flight`` (``replans_in_flight``)."""
    in_flight: bool = False
    in_flight_action: str = "warn"
    obstacle_feed: str | None = None
    flight_record: str | None = None
    position_rate: float = 4.0
    in_flight_risk: float = 1e-4
    """The share of in-flight uploads allowed to take longer than the bound they are timed by."""
    once: bool = False
    dry_run: bool = False
    sysid: int = 1
    compid: int = 191
    target_system: int | None = None
    flavour: str | None = None
    timeout: float = 1.5
    item_timeout: float = 0.25
    retries: int = 5
    busy_poll: float = 0.0005
    reconnect_after: float = 10.0
    once_timeout: float = 60.0
    state_dir: str | None = None
    """None: the CLI's default (see the module docstring)."""
    backoff_max: float = 30.0
    signing_key: str | None = None
    signing_passphrase_file: str | None = None
    require_signing: bool = False
    signing_state: str | None = None
    link_id: int = 0
    tlog: str | None = None

    @property
    def replans_in_flight(self) -> bool:
        """True when a flying vehicle's mission is re-planned (``in_flight``, or ``allow_armed``)."""
        return self.in_flight or self.allow_armed


IN_FLIGHT_ACTIONS = ("warn", "loiter", "rtl")

_KEYS = tuple(f.name for f in fields(DaemonSettings))
_PATH_KEYS = {
    "signing_key",
    "signing_passphrase_file",
    "signing_state",
    "state_dir",
    "tlog",
    "params",
    "flight_record",
}
_BOOL_KEYS = {"obstacles_from_fence", "allow_armed", "in_flight", "once", "dry_run", "require_signing"}
_INT_RANGES = {
    "sysid": (1, 255),
    "compid": (1, 255),
    "target_system": (1, 255),
    "retries": (0, 100),
    "link_id": (0, 255),
}
RANGES = {
    "poll_interval": (0.1, 3600.0),
    "full_poll_interval": (0.1, 3600.0),
    "timeout": (0.05, 60.0),
    "item_timeout": (0.01, 60.0),
    "reconnect_after": (0.5, 3600.0),
    "once_timeout": (1.0, 3600.0),
    "backoff_max": (1.0, 3600.0),
    "clearance": (0.0, 1000.0),
    "max_descent": (0.0, 20000.0),
    "idle": (0.0, 60.0),
    "busy_retry": (0.05, 60.0),
    "busy_poll": (0.0, 0.1),
    "mission_current_rate": (0.0, 50.0),
    "position_rate": (0.1, 50.0),
    "in_flight_risk": (1e-9, 0.5),
}
"""Each number setting's allowed range (inclusive), in its unit (s or m). A protocol timeout of
1e-9 s or a poll interval of a microsecond would make the daemon spin or never finish a
transfer; an hour is more than any of them needs."""
ALTITUDE_RANGE_M = (-1000.0, 20000.0)
_EXPONENT = re.compile(r"^[-+]?[0-9]+(\.[0-9]*)?[eE][-+]?[0-9]+$")


def _error(message: str, key: str, source: str | None) -> ConfigError:
    return ConfigError(message, path=source, field=key)


def read_config_file(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The keys of a YAML config file, paths made absolute against the file's directory.

    Raises:
        ConfigError: unreadable file, bad YAML, not a mapping, an unknown key (named).
    """
    source = os.fspath(path)
    try:
        text = read_text(path, max_bytes=MAX_CONFIG_BYTES)
    except UserInputError as exc:
        raise ConfigError(f"cannot read the config file: {exc.message}", path=source, line=exc.line) from exc
    data = load_yaml(text, path=source, error=ConfigError)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("a config file is a mapping of keys to values", path=source)
    base = Path(source).resolve().parent
    values: dict[str, Any] = {}
    for raw_key, value in data.items():
        key = str(raw_key).replace("-", "_")
        if key not in _KEYS:
            raise _error(
                f"unknown key {brief(raw_key)}; known keys: {', '.join(_KEYS)}", str(raw_key)[:60], source
            )
        if key in _PATH_KEYS and isinstance(value, str):
            value = str(base / value)
        elif key == "obstacles":
            value = _obstacle_paths(value, base, source)
        values[key] = value
    return values


def _obstacle_paths(value: Any, base: Path, source: str) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list | tuple) or not all(isinstance(v, str) for v in items):
        raise _error("obstacles must be a file name or a list of file names", "obstacles", source)
    return tuple(str(base / v) for v in items)


def load_settings(
    flags: Mapping[str, Any], *, config_path: str | os.PathLike[str] | None = None
) -> DaemonSettings:
    """Defaults, overridden by the config file (if any), overridden by the flags given.

    Args:
        flags: the command-line values that were given (keys as in the table; None = not given).
        config_path: the YAML config file, if any.

    Raises:
        ConfigError: an unknown key, a bad value, or no ``connect`` anywhere.
    """
    merged: dict[str, Any] = {}
    file_source: dict[str, str] = {}
    if config_path is not None:
        for key, value in read_config_file(config_path).items():
            merged[key] = value
            file_source[key] = os.fspath(config_path)
    for key, value in flags.items():
        key = key.replace("-", "_")
        if key not in _KEYS:
            raise ConfigError(f"unknown setting {key!r}", field=key)
        if value is None:
            continue
        if key == "obstacles":
            value = tuple(value) if isinstance(value, list | tuple) else (value,)
        merged[key] = value
        file_source.pop(key, None)
    if "connect" not in merged:
        raise ConfigError(
            "no link to the autopilot; give --connect URL (or 'connect:' in the config file)",
            path=None if config_path is None else os.fspath(config_path),
            field="connect",
        )
    for key, value in merged.items():
        merged[key] = _checked(key, value, file_source.get(key))
    settings = DaemonSettings(**merged)
    if settings.signing_key and settings.signing_passphrase_file:
        raise ConfigError("give either signing_key or signing_passphrase_file, not both", field="signing_key")
    if settings.require_signing and not (settings.signing_key or settings.signing_passphrase_file):
        raise ConfigError(
            "require_signing needs a signing_key or signing_passphrase_file", field="require_signing"
        )
    if not settings.obstacles and not settings.obstacles_from_fence:
        raise ConfigError(
            "no obstacles; give --obstacles FILE and/or --obstacles-from-fence", field="obstacles"
        )
    return settings


def _is_number(value: Any) -> bool:
    """A finite int or float (an int too large for a float is not: ``isfinite`` would raise)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    if isinstance(value, int):
        return abs(value) < 2**53
    return math.isfinite(value)


def _checked(key: str, value: Any, source: str | None) -> Any:  # noqa: PLR0911, PLR0912
    name = f"{key} {brief(value)}"  # a huge number or string is shown cut short
    if key in _BOOL_KEYS:
        if not isinstance(value, bool):
            raise _error(f"{name} must be true or false", key, source)
        return value
    if key in _INT_RANGES:
        low, high = _INT_RANGES[key]
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise _error(f"{name} must be a whole number from {low} to {high}", key, source)
        return value
    if key in RANGES:
        if isinstance(value, str) and _EXPONENT.match(value):
            value = float(value)  # YAML 1.1 (PyYAML) reads ``1e-5`` as a string; YAML 1.2 a number
        if not _is_number(value):
            raise _error(f"{name} must be a number", key, source)
        low_f, high_f = RANGES[key]
        if not low_f <= value <= high_f:
            raise _error(f"{name} must be from {low_f:g} to {high_f:g}", key, source)
        return float(value)
    if key == "altitude":
        if value == "leg":
            return value
        if not _is_number(value):
            raise _error(f"{name} must be metres above home or 'leg'", key, source)
        lowest, highest = ALTITUDE_RANGE_M
        if not lowest <= value <= highest:
            raise _error(f"{name} must be from {lowest:g} to {highest:g} m above home, or 'leg'", key, source)
        return float(value)
    if key == "planner":
        if value not in PLANNERS:
            raise _error(f"{name}: choose one of {', '.join(PLANNERS)}", key, source)
        return value
    if key == "flight_model" and value is False:
        return "off"  # YAML 1.1 reads an unquoted off as false
    for choice_key, choices in (
        ("fence_policy", FENCE_POLICIES),
        ("fence_rule", FENCE_RULES),
        ("flight_model", ("vehicle", "off")),
        ("flight_lever", FLIGHT_LEVERS),
        ("flight_policy", FLIGHT_POLICIES),
        ("blocked_policy", BLOCKED_POLICIES),
    ):
        if key == choice_key and (isinstance(value, bool) or value not in choices):
            if isinstance(value, bool):  # YAML 1.1 reads an unquoted off/no/on/yes as a boolean
                name = f"{key} {str(value).lower()} (YAML reads off, no, on and yes as booleans)"
            raise _error(f"{name}: choose one of {', '.join(choices)}", key, source)
    if key == "in_flight_action":
        if value not in IN_FLIGHT_ACTIONS:
            raise _error(f"{name}: choose one of {', '.join(IN_FLIGHT_ACTIONS)}", key, source)
        return value
    if key == "obstacle_feed":
        from .feed_socket import parse_feed_url

        if not isinstance(value, str):
            raise _error(f"{key} must be udp:HOST:PORT or unix:PATH", key, source)
        try:
            parse_feed_url(value)
        except ConfigError as exc:
            raise _error(exc.message, key, source) from None
        return value
    if key == "flavour":
        if value not in FLAVOURS:
            raise _error(f"{name}: choose one of {', '.join(FLAVOURS)}", key, source)
        return value
    if key == "obstacles":
        return tuple(str(v) for v in value)
    if key == "block_class":
        names = [value] if isinstance(value, str) else value
        if not isinstance(names, list | tuple) or not all(isinstance(v, str) for v in names):
            raise _error(f"{name} must be a restriction class or a list of them", key, source)
        try:
            block_classes(names)
        except ValueError as exc:
            raise _error(f"{key}: {exc}", key, source) from None
        return tuple(names)
    if key in ("connect", *_PATH_KEYS):
        if not isinstance(value, str) or not value:
            raise _error(f"{key} must be a non-empty string", key, source)
        return value
    return value


def fence_required(settings: DaemonSettings) -> bool:
    """True when the fence check was asked for (a fence setting given, or fence obstacles):
    then a vehicle whose fence cannot be read is not rewritten."""
    return (
        settings.fence_policy is not None or settings.fence_rule is not None or settings.obstacles_from_fence
    )


def with_changes(settings: DaemonSettings, **changes: Any) -> DaemonSettings:
    """A copy with some settings replaced (tests and tools)."""
    return replace(settings, **changes)


FULL_POLL_EVERY = 3
"""Unset ``full_poll_interval``: every third poll is full (15 s at the default 5 s poll), so a
faster poll also finds a same-length upload on ArduPilot sooner."""


def full_poll_interval_s(settings: DaemonSettings) -> float:
    """The period of the full poll: ``full_poll_interval``, or ``FULL_POLL_EVERY`` polls."""
    if settings.full_poll_interval is not None:
        return settings.full_poll_interval
    return FULL_POLL_EVERY * settings.poll_interval
