"""Every exception quicknav-mav raises, in one tree.

Layer: shared by all layers; imports only the standard library.

::

    QuicknavError                      root; ``exit_status`` is what the CLI exits with
    ├── UserInputError (2)             the user's files, flags or mission are wrong
    │   ├── ScenarioError              planner scenario JSON
    │   ├── PlanFormatError            QGroundControl .plan
    │   ├── WaypointsFormatError       QGC WPL 110 .waypoints / .txt
    │   ├── FenceFormatError           ArduPilot fence and rally files
    │   ├── ObstacleFileError          obstacle YAML
    │   ├── ParamFileError             vehicle parameter files (.param, .parm, .params)
    │   ├── TlogError                  a .tlog file that cannot be opened or written
    │   ├── ConfigError                daemon config, CLI flag combinations
    │   ├── UnsupportedItemError       content we refuse rather than drop silently
    │   ├── InvalidMissionError        a mission that breaks an invariant (seq, jumps, frames)
    │   ├── WaypointInObstacleError    a mission waypoint lies inside a safe zone
    │   ├── ProjectionError            a position the local frame cannot represent faithfully
    │   ├── AltitudeChoiceError        a detour the default altitude would fly too low: choose one
    │   └── PlannerLimitError          input too large for the chosen planner (bruteforce)
    ├── PlanningError (2)
    │   ├── NoPathError                no safe path exists for a leg
    │   ├── FenceBreachError           a rewritten leg would leave the geofence (--fence-policy)
    │   └── FlightClearanceError       the flown path comes closer than the clearance (--flight-policy)
    ├── LinkError (3)                  transport failures
    │   ├── LinkClosed
    │   └── LinkTimeout
    └── ProtocolError (3)              MAVLink mission protocol failures
        ├── LocalProtocolError         we broke the protocol (a bug, or misuse of the API)
        ├── RemoteProtocolError        the peer broke it or gave up
        │   ├── TransferTimeout        retries exhausted
        │   ├── MissionResultError     a MISSION_ACK with a non-ACCEPTED MAV_MISSION_RESULT
        │   │   └── UploadRejected     ... in answer to our upload
        │   ├── VerifyMismatch         the read-back differs from what we uploaded
        │   ├── UploadStopped          we stopped our upload before the item a guard refused
        │   └── MissionStateUnknown    an upload failed and restoring the original failed too
        └── SigningError               MAVLink 2 signing misconfigured

Messages say what failed, where, and what to do. The structured attributes ``path``,
``line``, ``item`` and ``field`` carry the location as well, so callers need not parse text.
"""

from __future__ import annotations

from os import PathLike

__all__ = [
    "AltitudeChoiceError",
    "BlockedLegError",
    "ConfigError",
    "FenceBreachError",
    "FenceFormatError",
    "FlightClearanceError",
    "InvalidMissionError",
    "LinkClosed",
    "LinkError",
    "LinkTimeout",
    "LocalProtocolError",
    "MissionResultError",
    "MissionStateUnknown",
    "NoPathError",
    "ObstacleFileError",
    "ParamFileError",
    "PlanFormatError",
    "PlannerLimitError",
    "PlanningError",
    "ProjectionError",
    "ProtocolError",
    "QuicknavError",
    "RemoteProtocolError",
    "ScenarioError",
    "SigningError",
    "TlogError",
    "TransferTimeout",
    "UnsupportedItemError",
    "UploadStopped",
    "UploadRejected",
    "UserInputError",
    "VerifyMismatch",
    "WaypointInObstacleError",
    "WaypointsFormatError",
    "EXIT_INTERNAL",
    "EXIT_USER",
    "EXIT_LINK",
]

EXIT_INTERNAL = 1
EXIT_USER = 2
EXIT_LINK = 3


class QuicknavError(Exception):
    """Root of every error quicknav-mav raises on purpose.

    Args:
        message: what went wrong and what to do about it.
        path: the file involved, if any.
        line: 1-based line number in ``path``.
        item: index or seq of the mission item, obstacle or scenario entry involved.
        field: the field (column, JSON key, message field) that is wrong.

    The string form puts the location first: ``"mission.txt line 7, field frame: ..."``.
    """

    exit_status: int = EXIT_INTERNAL

    def __init__(
        self,
        message: str,
        *,
        path: str | PathLike[str] | None = None,
        line: int | None = None,
        item: int | str | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.item = item
        self.field = field
        super().__init__(self.__str__())

    def location(self) -> str:
        """The "where" part of the message, or "" when nothing is known."""
        parts: list[str] = []
        head = self.path or ""
        if self.line is not None:
            head = f"{head} line {self.line}" if head else f"line {self.line}"
        if head:
            parts.append(head)
        if self.item is not None and not self.message.startswith(f"item {self.item} "):
            parts.append(f"item {self.item}")  # (not twice when the message starts with it)
        if self.field is not None:
            parts.append(f"field {self.field}")
        return ", ".join(parts)

    def __str__(self) -> str:
        where = self.location()
        return f"{where}: {self.message}" if where else self.message


class UserInputError(QuicknavError):
    """The user's input is wrong; the CLI prints one line and exits with status 2."""

    exit_status = EXIT_USER


class ScenarioError(UserInputError):
    """A planner scenario file is unreadable or inconsistent."""


class PlanFormatError(UserInputError):
    """A QGroundControl ``.plan`` file is malformed or of an unsupported version."""


class WaypointsFormatError(UserInputError):
    """A ``QGC WPL 110`` file is malformed."""


class FenceFormatError(UserInputError):
    """A fence or rally file is malformed."""


class ObstacleFileError(UserInputError):
    """An obstacle YAML file is malformed."""


class ParamFileError(UserInputError):
    """A vehicle parameter file (ArduPilot ``.param``, QGroundControl ``.params``) is malformed."""


class TlogError(UserInputError):
    """A ``.tlog`` file cannot be opened, read or written (corrupt records are skipped, not this)."""


class ConfigError(UserInputError):
    """A configuration file or a combination of flags is invalid."""


class UnsupportedItemError(UserInputError):
    """Content the product cannot handle faithfully; refused rather than dropped."""


class InvalidMissionError(UserInputError):
    """A mission breaks an invariant: seq gaps, a jump to a missing item, NaN positions..."""


class WaypointInObstacleError(UserInputError):
    """A waypoint lies inside the open interior of one or more safe zones.

    Attributes:
        obstacle_ids: the obstacles whose safe zone contains the waypoint.
    """

    def __init__(self, message: str, *, obstacle_ids: tuple[str, ...] = (), **where: object) -> None:
        self.obstacle_ids = obstacle_ids
        super().__init__(message, **where)  # type: ignore[arg-type]


class ProjectionError(UserInputError):
    """A position cannot be projected into the local frame without distortion or error."""


class AltitudeChoiceError(UserInputError):
    """A detour at the default avoidance altitude would descend far below its leg, or leave a
    terrain-following leg for home-relative altitude: ``--altitude`` must be chosen."""


class PlannerLimitError(UserInputError):
    """The input is larger than a planner accepts (bruteforce's size bound, the 1,000 km extent)."""


class PlanningError(QuicknavError):
    """Planning failed for a reason in the input geometry."""

    exit_status = EXIT_USER


class BlockedLegError(PlanningError):
    """A leg still crosses an obstacle (or was not checked) after the rewrite, and
    ``--blocked-policy`` refuses that (``rewriting.blocked_guard``).

    Attributes:
        obstacle_ids: the obstacles the first blocked leg crosses (none: only unchecked legs).
    """

    def __init__(self, message: str, *, obstacle_ids: tuple[str, ...] = (), **where: object) -> None:
        self.obstacle_ids = obstacle_ids
        super().__init__(message, **where)  # type: ignore[arg-type]


class NoPathError(PlanningError):
    """No path from a leg's start to its goal avoids every safe zone."""


class FenceBreachError(PlanningError):
    """A leg of the rewritten mission leaves the geofence, and the fence policy refuses it."""


class FlightClearanceError(PlanningError):
    """The path the vehicle flies (its corners, per its firmware) comes closer to a safe zone
    than the requested clearance, and ``--flight-policy error`` refuses it."""


class LinkError(QuicknavError):
    """The transport to the vehicle failed."""

    exit_status = EXIT_LINK


class LinkClosed(LinkError):
    """The link was closed, by us or by the operating system."""


class LinkTimeout(LinkError):
    """Nothing arrived on the link within the time allowed."""


class ProtocolError(QuicknavError):
    """The MAVLink mission protocol failed."""

    exit_status = EXIT_LINK


class LocalProtocolError(ProtocolError):
    """We were asked to do something the protocol does not allow (a bug or API misuse)."""


class RemoteProtocolError(ProtocolError):
    """The peer broke the protocol, refused, or stopped answering."""


class TransferTimeout(RemoteProtocolError):
    """A transfer step was retried as often as allowed without an answer."""


class MissionResultError(RemoteProtocolError):
    """The peer answered with a MISSION_ACK whose MAV_MISSION_RESULT is not ACCEPTED.

    Attributes:
        result: the MAV_MISSION_RESULT value.
    """

    def __init__(self, message: str, *, result: int, **where: object) -> None:
        self.result = result
        super().__init__(message, **where)  # type: ignore[arg-type]


class UploadRejected(MissionResultError):
    """The autopilot refused our upload; ``result`` says why."""


class VerifyMismatch(RemoteProtocolError):
    """After an accepted upload, the mission read back differs from the one sent."""


class UploadStopped(RemoteProtocolError):
    """We stopped an upload before writing the item its guard refused (``item``): nothing from
    there on was sent. The caller finds out what the vehicle holds (``MissionClient._recover``)."""


class MissionStateUnknown(RemoteProtocolError):
    """An upload failed, and so did re-uploading the original: the vehicle's list is unknown."""


class SigningError(ProtocolError):
    """MAVLink 2 signing is misconfigured (bad key file, bad passphrase)."""

    exit_status = EXIT_USER
