"""Paths to and from missions, fences and obstacles.

Layer: adapters (formats). Imports the standard library, ``errors``, ``mission`` and the
other ``formats`` modules. With ``reading.py`` and ``atomic.py`` (its read and write halves,
re-exported here) the only modules under ``formats/`` that open files.

* Reading (``reading.py``): files are read whole as UTF-8 (a BOM is allowed), up to a size
  limit per kind (``formats.limits``). Only regular files are read: a FIFO, a device
  (``/dev/zero``) or a socket is refused before a byte is read, so nothing blocks or reads
  forever. A missing file, a directory, an unreadable or too large file or bytes that are not
  UTF-8 raise ``UserInputError`` naming the path. A failed read changes nothing.
* Writing (``atomic.py``, re-exported here): ``write_bytes_atomic`` (and ``write_text_atomic``,
  UTF-8) writes a temporary file in the target's directory, fsyncs it and ``os.replace``\\ s it
  over the target, so the target is either the old file or the complete new one, never a
  partial file; ``commit_files`` does that for several files together, all or nothing. A
  missing directory is an error (nothing is created).
* Formats follow the suffix: ``.plan`` is a QGroundControl plan; ``.waypoints``, ``.txt`` and
  ``.mission`` are QGC WPL 110 (or a fence/rally file, see ``read_flight_plan``).

Converting a ``.plan`` to WPL: a WPL file holds one item list, so ``dump_flight_plan`` (and
``write_flight_plan``) writes the mission (or, when the plan has no mission items and only a
fence or only rally points, that list). ``write_flight_plan`` returns warnings naming what the
file cannot hold: fence, rally points, ComplexItem structure, plan settings and item extras. It
does not refuse; ``conversion_losses`` gives the same warnings before writing, so a CLI can
warn, or refuse when asked to be strict. A CLI that must render every output before writing
any calls ``dump_flight_plan`` first and ``write_text_atomic`` later.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from ..errors import InvalidMissionError, UserInputError
from ..mission.model import FlightPlan, Mission, MissionType
from ..mission.obstacles import ObstacleSet
from ..mission.validate import FENCE_COMMANDS, RALLY_COMMANDS, validate_mission
from .atomic import atomic_target, check_output_target, commit_files, write_bytes_atomic, write_text_atomic
from .fence import parse_fence_text
from .limits import MAX_OBSTACLE_BYTES
from .obstacles import parse_obstacles
from .plan import dump_plan, parse_plan
from .plan_fence import fence_plan_losses
from .reading import decode_text, file_fingerprint, iter_lines, read_bytes, read_head, read_text
from .waypoints import HEADER, dump_waypoints, parse_waypoints

__all__ = [
    "LineLog",
    "PLAN_SUFFIXES",
    "WAYPOINTS_SUFFIXES",
    "atomic_target",
    "check_output_target",
    "commit_files",
    "conversion_losses",
    "decode_text",
    "dump_flight_plan",
    "read_fence",
    "read_flight_plan",
    "file_fingerprint",
    "iter_lines",
    "read_bytes",
    "read_head",
    "read_obstacles",
    "read_text",
    "write_bytes_atomic",
    "write_flight_plan",
    "write_text_atomic",
]

PLAN_SUFFIXES = frozenset({".plan"})
WAYPOINTS_SUFFIXES = frozenset({".waypoints", ".txt", ".mission"})

StrPath = str | PathLike[str]


def _suffix(path: StrPath) -> str:
    suffix = Path(path).suffix.lower()
    if suffix in PLAN_SUFFIXES or suffix in WAYPOINTS_SUFFIXES:
        return suffix
    known = ", ".join(sorted(PLAN_SUFFIXES | WAYPOINTS_SUFFIXES))
    raise UserInputError(f"unknown file type {suffix or '(no suffix)'!r}; use one of {known}", path=path)


def _first_line(text: str) -> str:
    for line in text.splitlines():
        stripped = line.strip().lstrip("\ufeff")
        if stripped and not stripped.startswith("#"):
            return stripped
    return ""


def read_flight_plan(path: StrPath, *, allow_unsupported: bool = False, validate: bool = True) -> FlightPlan:
    """Read a mission file by its suffix, and check it.

    ``.plan`` gives the whole plan. A WPL suffix gives a plan with one list: the mission; or,
    when every item is a fence command (5000-5005) or a rally point (5100), or the file is a
    legacy ``lat lon`` fence or MAVProxy ``RALLY`` file, the fence or rally list (with an empty
    mission).

    Args:
        path: the file.
        allow_unsupported: keep unexpandable ``.plan`` ComplexItems as opaque blocks.
        validate: run ``validate_mission`` on every list (jump targets, lat/lon ranges...).

    Raises:
        UserInputError: the path is unusable (see ``read_text``) or the suffix unknown.
        PlanFormatError, WaypointsFormatError, FenceFormatError, UnsupportedItemError: the content.
        InvalidMissionError: the content parses but breaks a mission invariant; ``path`` is set.
    """
    plan = _read_flight_plan(path, allow_unsupported)
    if validate:
        _validate(plan, path)
    return plan


def _validate(plan: FlightPlan, path: StrPath) -> None:
    for items in (plan.mission, plan.fence, plan.rally):
        try:
            validate_mission(items)
        except InvalidMissionError as exc:
            raise InvalidMissionError(
                f"{items.mission_type.name.lower()} list: {exc.message}",
                path=path,
                item=exc.item,
                field=exc.field,
            ) from exc


def _read_flight_plan(path: StrPath, allow_unsupported: bool) -> FlightPlan:
    text = read_text(path)
    suffix = _suffix(path)
    if suffix in PLAN_SUFFIXES:
        return parse_plan(text, path=path, allow_unsupported=allow_unsupported)
    first = _first_line(text)
    if first.split() != HEADER.split() and (first.upper().startswith("RALLY") or len(first.split()) == 2):
        return _single_list(parse_fence_text(text, path=path))
    mission = parse_waypoints(text, path=path)
    commands = {item.command for item in mission.items}
    if commands and (commands <= FENCE_COMMANDS or commands <= RALLY_COMMANDS):
        return _single_list(parse_fence_text(text, path=path))
    return FlightPlan(mission=mission)


def _single_list(items: Mission) -> FlightPlan:
    if items.mission_type == MissionType.FENCE:
        return FlightPlan(fence=items)
    return FlightPlan(rally=items)


def read_fence(path: StrPath) -> Mission:
    """A fence or rally file (any suffix; a ``.plan``'s geoFence too) as a FENCE or RALLY list."""
    text = read_text(path)
    if Path(path).suffix.lower() in PLAN_SUFFIXES:
        return parse_plan(text, path=path, allow_unsupported=True).fence
    return parse_fence_text(text, path=path)


def read_obstacles(path: StrPath) -> ObstacleSet:
    """An obstacle YAML file (``formats.obstacles`` has the schema)."""
    return parse_obstacles(read_text(path, max_bytes=MAX_OBSTACLE_BYTES), path=path)


def _wpl_list(plan: FlightPlan) -> Mission:
    """The one list a WPL file of ``plan`` holds: the mission, or its only fence or rally list."""
    mission = plan.mission
    if not mission.items:
        if plan.fence.items and not plan.rally.items:
            return plan.fence
        if plan.rally.items and not plan.fence.items:
            return plan.rally
    return mission


def conversion_losses(plan: FlightPlan, path: StrPath) -> tuple[str, ...]:
    """What writing ``plan`` to ``path`` (by its suffix) cannot keep, one sentence each."""
    suffix = _suffix(path)
    losses: list[str] = []
    if suffix in PLAN_SUFFIXES:
        losses.extend(fence_plan_losses(plan.fence, plan.rally))
        mission = plan.mission
        if any(item.current for item in mission.items):
            losses.append("the 'current' flag of mission items (a .plan has none)")
        home = mission.home
        if home is not None and (
            home.params != (0.0, 0.0, 0.0, 0.0) or home.frame != 0 or home.current or home.command != 16
        ):
            losses.append("home row params, frame and flags (a .plan keeps only its lat, lon, alt)")
        return tuple(losses)
    written = _wpl_list(plan)
    if written is not plan.mission and plan.mission.home is not None:
        losses.append("the planned home position: a WPL fence or rally file has no home row")
    if written is plan.mission:
        if plan.fence.items:
            losses.append(
                f"the geofence ({len(plan.fence.items)} fence items): QGC WPL holds one list; write the fence to its own file"
            )
        if plan.rally.items:
            losses.append(
                f"{len(plan.rally.items)} rally points: QGC WPL holds one list; write them to their own file"
            )
    if written.blocks:
        kinds = ", ".join(sorted({b.kind for b in written.blocks}))
        losses.append(f"ComplexItem structure ({kinds}): their items are written as plain items")
    settings = plan.settings
    if (
        settings.cruise_speed_m_s is not None
        or settings.hover_speed_m_s is not None
        or settings.firmware_type is not None
        or settings.vehicle_type is not None
        or settings.extras
    ):
        losses.append("plan settings (firmware and vehicle type, cruise/hover speed, unknown plan keys)")
    if any(item.extras for item in written.items):
        losses.append("per-item .plan keys (AltitudeMode, Altitude...): QGC WPL has no place for them")
    return tuple(losses)


def write_flight_plan(path: StrPath, plan: FlightPlan, *, validate: bool = True) -> tuple[str, ...]:
    """Check ``plan``, then write it to ``path`` in the format its suffix names, atomically.

    Args:
        path: the target; its suffix picks the format.
        plan: the plan to write.
        validate: run ``validate_mission`` on every list first, so that no file is written that
            ``read_flight_plan`` would refuse.

    Returns:
        The ``conversion_losses`` warnings (empty when nothing was dropped).

    Raises:
        UserInputError: the suffix is unknown, the directory does not exist or is not writable.
        InvalidMissionError: the plan breaks a mission invariant (nothing is written).
        UnsupportedItemError: the plan cannot be written in that format (nothing is written).
    """
    _suffix(path)
    if validate:
        _validate(plan, path)
    losses = conversion_losses(plan, path)
    write_text_atomic(path, dump_flight_plan(plan, path))
    return losses


def dump_flight_plan(plan: FlightPlan, path: StrPath) -> str:
    """``plan`` as the text of the format ``path``'s suffix names (nothing is read or written).

    ``.plan``: the whole plan. A WPL suffix: the mission, or the plan's only fence or rally
    list when it has no mission items (``conversion_losses`` says what is left out).

    Raises:
        UserInputError: the suffix is unknown (names the path).
        UnsupportedItemError: the plan cannot be written in that format.
    """
    if _suffix(path) in PLAN_SUFFIXES:
        return dump_plan(plan)
    return dump_waypoints(_wpl_list(plan))


class LineLog:
    """An append-only file of text lines, each written whole and flushed (the daemon's flight
    record): a crash leaves complete lines and at most a partial last one, which readers skip.
    The one file the product writes in place, as a log is; everything else is atomic.

    Raises:
        UserInputError: the file cannot be opened or written (names it).
    """

    def __init__(self, path: StrPath) -> None:
        self.path = path
        try:
            self._handle = open(path, "a", encoding="utf-8")  # noqa: SIM115 - closed by close()
        except OSError as exc:
            raise UserInputError(f"cannot open for writing: {exc.strerror or exc}", path=path) from exc

    def write_line(self, line: str) -> None:
        try:
            self._handle.write(line.rstrip("\n") + "\n")
            self._handle.flush()
        except (OSError, ValueError) as exc:
            raise UserInputError(f"cannot write: {exc}", path=self.path) from exc

    def close(self) -> None:
        self._handle.close()
