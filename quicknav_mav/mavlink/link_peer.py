"""``AutopilotLink``: the autopilot at the other end of a link, as the transfer client sees it.

Layer: adapters (mavlink). Imports ``errors``, ``connection``, ``messages`` and the mission model's
``MissionType``; no pymavlink (``connection`` has the codec), no sockets, no clock of its own.

It knows who the autopilot is (``target_system``/``target_component``) and who we are, and keeps
what its HEARTBEAT says:

* **which messages count**: only those from the autopilot and addressed to us (or broadcast);
  everything else (other vehicles, other components, another ground station's traffic forwarded
  by a router) is counted in ``ignored`` and dropped;
* **where the autopilot is**: on a link that says where each datagram came from (UDP's
  ``last_sender``), the address of its first HEARTBEAT is pinned (``address``), and frames that
  claim the autopilot's ids from any other address are dropped and counted in ``spoofed``: an
  unsigned HEARTBEAT from a third machine cannot say "disarmed" or "PX4" for the vehicle. A
  serial or TCP link cannot tell; there only MAVLink 2 signing (``--require-signing``) can;
* **which MAVLink version to speak**: MAVLink 2 until the autopilot's HEARTBEAT arrives as
  MAVLink 1 (an old firmware, or a port set to MAVLink 1, which ArduPilot never switches), then
  MAVLink 1, unless the caller forced a version. FENCE and RALLY transfers need MAVLink 2 (the
  ``mission_type`` field is a MAVLink 2 extension): over MAVLink 1 they are refused before
  anything is sent, with the reason ArduPilot gives ("Need mavlink2 for item transfer");
* **how patient an upload must be** (``upload_config``): the firmware's own re-request period
  and quirks decide the upload's retries and what counts as noise;
* **how many download requests may be outstanding** (``download_config``): 5 for ArduPilot,
  which answers each request on its own, 1 for PX4, which ends a download on a request out of
  order.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

from ..errors import LinkTimeout, MissionResultError, UploadRejected
from ..mission.model import MissionType
from .connection import MavConnection
from .frames import FramePeek
from .messages import Heartbeat, MavAutopilot, Message, MissionResult, is_for
from .protocol import TransferConfig
from .wire_items import Flavour

__all__ = [
    "DOWNLOAD_WINDOW",
    "UPLOAD_PATIENCE_REREQUESTS",
    "VEHICLE_REREQUEST_S",
    "AutopilotLink",
    "download_config",
    "upload_config",
]

log = logging.getLogger(__name__)

MAV_TYPE_GCS = 6
MAV_STATE_ACTIVE = 4
HEARTBEAT_PERIOD_S = 1.0
VEHICLE_REREQUEST_S = {Flavour.ARDUPILOT: 1.0, Flavour.PX4: 0.25}
"""How long each firmware waits before asking again for an upload item it did not get
(ArduPilot ``MissionItemProtocol``: 1 s plus stream slowdown; PX4 ``MavlinkMissionManager``)."""
UPLOAD_PATIENCE_REREQUESTS = 3
"""How many of the vehicle's re-requests an upload waits for before the vehicle counts as silent."""


DOWNLOAD_WINDOW = {Flavour.ARDUPILOT: 5, Flavour.PX4: 1}
"""Download requests outstanding at once when ``TransferConfig.download_window`` is None.

ArduPilot answers every MISSION_REQUEST_INT on its own, whatever its seq
(``MissionItemProtocol::handle_mission_request_int``), so several can be in flight; 5 is what
MAVProxy keeps. PX4 takes only the next seq or the last one again and ends the download with
ERROR on anything else (``MavlinkMissionManager::handle_mission_request_both``), which a lost
or reordered request in a window would be: one at a time."""


def download_config(config: TransferConfig, flavour: Flavour) -> TransferConfig:
    """The download's settings for ``flavour``: the request window, unless the caller chose one."""
    if config.download_window is not None:
        return config
    return replace(config, download_window=DOWNLOAD_WINDOW[flavour])


def upload_config(config: TransferConfig, flavour: Flavour) -> TransferConfig:
    """The upload's timing and tolerances for ``flavour``, from the caller's ``config``.

    An upload is driven by the vehicle: when our item or its request is lost, only the vehicle's
    re-request moves the upload on (ArduPilot after 1 s, PX4 after 0.25 s). Short client
    timeouts (a daemon's, a test's) must not declare "the autopilot stopped requesting items"
    before it has had ``UPLOAD_PATIENCE_REREQUESTS`` chances, so the retries are raised until
    the silence allowed, ``timeout_s * (retries + 1)``, covers them; long timeouts (the 1.5 s
    default with 5 retries) already allow far more and are kept.

    For ArduPilot its noise is not an error (INVALID_SEQUENCE for a duplicated item, DENIED for
    a stale download request once our upload holds its lock), and an item it did not ask for is
    answered with DENIED, so the last item is never sent again to get the final ACK.
    """
    patience_s = (UPLOAD_PATIENCE_REREQUESTS + 0.5) * VEHICLE_REREQUEST_S[flavour]
    needed = math.ceil(patience_s / config.timeout_s) - 1
    if config.retries < needed:
        config = replace(config, retries=needed)
    if flavour is Flavour.ARDUPILOT:
        config = replace(
            config, ignore_invalid_sequence=True, ask_ack_again=False, ignore_denied_once_started=True
        )
    return config


class AutopilotLink:
    """One autopilot over one ``MavConnection``.

    Args:
        connection: the link to it (our ids are its source ids).
        target_system: the autopilot's system id.
        target_component: the autopilot's component id.
        mavlink1: True forces MAVLink 1, False MAVLink 2, None follows the autopilot's HEARTBEAT.
        heartbeat_timeout_s: how long ``wait_heartbeat`` waits.
    """

    def __init__(
        self,
        connection: MavConnection,
        *,
        target_system: int,
        target_component: int,
        mavlink1: bool | None,
        heartbeat_timeout_s: float,
    ) -> None:
        self.connection = connection
        self.clock = connection.clock
        self.target_system = target_system
        self.target_component = target_component
        self.source_system = connection.codec.source_system
        self.source_component = connection.codec.source_component
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.mavlink1_forced = mavlink1 is not None
        connection.mavlink1 = bool(mavlink1)
        self.heartbeat: Heartbeat | None = None
        """The autopilot's last HEARTBEAT, once one arrived."""
        self.ignored = 0
        """Messages dropped because they came from someone else or were addressed to someone else."""
        self.address: object = None
        """The autopilot's address (pinned by its first HEARTBEAT on a link that tells; None: any)."""
        self.spoofed = 0
        """Messages with the autopilot's ids from another address (dropped)."""

    def send_heartbeat(self) -> None:
        """Send our HEARTBEAT (a ground station), which also tells a udpin peer where we are."""
        self.connection.send(
            Heartbeat(type=MAV_TYPE_GCS, autopilot=MavAutopilot.INVALID, system_status=MAV_STATE_ACTIVE)
        )

    def wait_heartbeat(self) -> Heartbeat:
        """Wait for a HEARTBEAT from the autopilot, sending ours every second meanwhile.

        Raises:
            LinkTimeout: none arrived within ``heartbeat_timeout_s``.
        """
        deadline = self.clock.monotonic() + self.heartbeat_timeout_s
        next_beat = self.clock.monotonic()
        while True:
            now = self.clock.monotonic()
            if now >= deadline:
                raise LinkTimeout(
                    f"no HEARTBEAT from system {self.target_system} component {self.target_component} "
                    f"in {self.heartbeat_timeout_s:g} s; "
                    + (self.signing_hint() or "check --connect and --target-system/--target-component, or give --flavour")
                )
            if now >= next_beat:
                self.send_heartbeat()
                next_beat = now + HEARTBEAT_PERIOD_S
            try:
                batch = self.connection.recv(min(deadline, next_beat) - now)
            except LinkTimeout:
                continue
            for message in batch:
                if isinstance(message, Heartbeat) and self._from_target(message) and self._from_vehicle():
                    self._heard(message)
                    return message

    def accept(self, message: Message) -> bool:
        """True if ``message`` is from the autopilot and for us; keeps its HEARTBEATs."""
        from_target = self._from_target(message) and self._from_vehicle()
        if from_target and isinstance(message, Heartbeat):
            self._heard(message)
        if from_target and is_for(message, self.source_system, self.source_component):
            return True
        self.ignored += 1
        return False

    def peek_accepts(self, peek: FramePeek) -> bool:
        """``accept``'s answer for the message a peeked frame will decode to."""
        return (
            peek.src_system == self.target_system
            and peek.src_component == self.target_component
            and peek.target_system in (0, self.source_system)
            and peek.target_component in (0, self.source_component)
            and (
                self.address is None
                or getattr(self.connection.link, "last_sender", None) in (None, self.address)
            )
        )

    def settle(self, seconds: float) -> None:
        """Let the vehicle finish or time out a dead transfer: read and drop traffic for a while."""
        deadline = self.clock.monotonic() + seconds
        while (remaining := deadline - self.clock.monotonic()) > 0:
            try:
                for message in self.connection.recv(remaining):
                    self.accept(message)
            except LinkTimeout:
                pass

    def signing_hint(self) -> str:
        """Why signing may be what stops the vehicle answering, or "" (never shows a key).

        A vehicle that requires signing drops our unsigned frames without a word, and frames
        signed with another key fail our check: both look like a dead link otherwise.
        """
        signing = self.connection.signing
        if signing is None:
            if self.connection.signed_received:
                return (
                    "the vehicle signs its frames (MAVLink 2 signing) and ours are unsigned: if it "
                    "requires signing it drops them; give --signing-key FILE or --signing-passphrase-file FILE"
                )
            return ""
        counters = signing.counters
        if counters.bad and not counters.good:
            return (
                f"all {counters.bad} signed frames from the vehicle failed the signature check: "
                "the signing key is not the vehicle's"
            )
        return ""

    def require_mavlink2(self, mission_type: MissionType, operation: str) -> None:
        """Refuse a FENCE or RALLY transfer over MAVLink 1, before anything is sent.

        Raises:
            MissionResultError (``UploadRejected`` for an upload): result UNSUPPORTED, which is
                what ArduPilot answers, with the reason and what to change.
        """
        if mission_type == MissionType.MISSION or not self.connection.mavlink1:
            return
        why = (
            "MAVLink 1 was asked for (--mavlink1)"
            if self.mavlink1_forced
            else "the autopilot speaks MAVLink 1 on this link"
        )
        error = UploadRejected if operation == "upload" else MissionResultError
        raise error(
            f"{operation} of the {mission_type.name} list refused before sending anything: {why}, "
            f'and {mission_type.name} transfers need MAVLink 2 (ArduPilot answers "Need mavlink2 for '
            'item transfer"); set the telemetry port to MAVLink 2 (ArduPilot: SERIALn_PROTOCOL = 2)',
            result=MissionResult.UNSUPPORTED,
        )

    def _from_target(self, message: Message) -> bool:
        return message.src_system == self.target_system and message.src_component == self.target_component

    def _from_vehicle(self) -> bool:
        """False when the datagram just read came from another address than the autopilot's."""
        if self.address is None:
            return True
        sender = getattr(self.connection.link, "last_sender", None)
        if sender is None or sender == self.address:
            return True
        self.spoofed += 1
        if self.spoofed == 1:
            log.warning(
                "frames with the autopilot's ids (system %d component %d) from %s, not from the "
                "vehicle at %s: dropped (use MAVLink 2 signing where others can reach the link)",
                self.target_system, self.target_component, sender, self.address,
            )  # fmt: skip
        return False

    def _heard(self, heartbeat: Heartbeat) -> None:
        if self.address is None:
            self.address = getattr(self.connection.link, "last_sender", None)
        self.heartbeat = heartbeat
        if self.mavlink1_forced:
            return
        speaks_v1 = heartbeat.mavlink_version == 1
        if speaks_v1 != self.connection.mavlink1:
            log.info("the autopilot speaks MAVLink %d: answering in it", 1 if speaks_v1 else 2)
            self.connection.mavlink1 = speaks_v1
