"""``MissionClient``: download, verified upload and clear of missions, fences and rally points.

Layer: adapters (mavlink). Drives the pure machines of ``protocol`` over a ``Link`` with a
``Clock``; imports no pymavlink directly (``connection``/``codec`` do) and opens nothing.

What an upload does, in order (``upload``):

1. Encode the whole list (``mission_to_wire``): an item the wire cannot carry fails here, before
   anything is sent.
2. Learn the flavour from the autopilot's HEARTBEAT, unless it was given, and the firmware and
   vehicle (``autopilot`` and ``type``; ``vehicle=`` forces one). Ask the firmware model
   (``verify.preflight``): an item that firmware refuses raises ``InvalidMissionError`` naming
   it and the field, before anything is sent; the fields it will drop or change become the
   report's ``warnings`` (logged once).
3. Download the list that is on the vehicle now and keep it: the original (skipped when the
   caller passes ``original=``, having just downloaded it).
4. Upload: MISSION_COUNT, then items as the vehicle requests them. Never MISSION_CLEAR_ALL.
5. Verify: download again and compare with what the firmware model says that firmware stores
   for what was sent (``verify.expected_read_back``, ``compare_missions``), exactly. Success
   needs both an ACCEPTED MISSION_ACK and a matching read-back.
6. On failure retry from 4, up to ``attempts`` times, except for results that a retry cannot
   change (NO_SPACE, UNSUPPORTED, INVALID..., ERROR, DENIED).
7. If it still fails: read the vehicle's list. Unchanged: say so. Changed (ArduPilot truncates
   on MISSION_COUNT and writes in place; PX4 replaces atomically, so it is usually unchanged):
   upload the original again, verified, and say it was restored. If that fails too:
   ``MissionStateUnknown``. The error raised keeps the type of the last failure
   (``UploadRejected`` with its ``.result``, ``TransferTimeout``, ``VerifyMismatch``...) and its
   message ends with what became of the vehicle's list.

DENIED at MISSION_COUNT is raised at once ("nothing was changed"), so that a daemon can back
off and retry. A DENIED after items were sent (ArduPilot may have truncated and half-written its
list by then) goes through step 7 like any other final failure.

Incoming messages count only if they come from ``target_system``/``target_component`` and are
addressed to us (or broadcast): other vehicles, other components and other ground stations'
traffic is ignored (``link_peer.AutopilotLink``, which also picks the MAVLink version to speak
and the upload's patience for the flavour).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from functools import cache

from ..errors import (
    LinkTimeout,
    MissionResultError,
    MissionStateUnknown,
    ProtocolError,
    RemoteProtocolError,
    TransferTimeout,
    UploadStopped,
    VerifyMismatch,
)
from ..firmware import Target, Vehicle
from ..mission.model import Mission, MissionItem, MissionType
from .codec import ParseStats
from .connection import MavConnection, PacketTap, Reaction
from .frames import FramePeek
from .link import BusyPolling, Clock, Link
from .link_peer import AutopilotLink, download_config, upload_config
from .messages import Heartbeat, Message, MissionAck, MissionItemInt, MissionResult
from .outcome import FINAL_RESULTS, UploadReport, is_transient, with_note
from .probe import CountMachine, ListMark
from .protocol import TIMEOUT, ClearMachine, DownloadMachine, Machine, Step, TransferConfig, UploadMachine
from .signing import LinkSigning
from .verify import VerifyPolicy, compare_missions, expected_read_back, preflight
from .wire_items import Flavour, item_to_wire, mission_from_wire, mission_to_wire

__all__ = ["MissionClient", "ProgressCallback", "UploadReport"]

log = logging.getLogger(__name__)

_SAFETY_ARMED = 128  # HEARTBEAT.base_mode MAV_MODE_FLAG_SAFETY_ARMED
ARDUPILOT_UPLOAD_TIMEOUT_S = 8.0
"""ArduPilot ends an upload 8 s after the last item it accepted (``MissionItemProtocol.h``:
``upload_timeout_ms = 8000``)."""

ProgressCallback = Callable[[str, int, int], None]
"""Called as ``progress(phase, done, total)``; phase is "download", "upload" or "verify"."""


class MissionClient:
    """The ground side of the MAVLink mission protocol.

    Args:
        link: the transport to the autopilot.
        clock: the clock ``link`` times its ``recv`` with.
        flavour: the autopilot's numbering; None learns it from HEARTBEAT.autopilot.
        target_system: the autopilot's system id.
        target_component: the autopilot's component id.
        source_system: our system id (255, a ground station, by default).
        source_component: our component id (190, MAV_COMP_ID_MISSIONPLANNER).
        config: timeouts and retries per step (MAVLink devguide defaults).
        attempts: upload attempts before giving up and restoring.
        download_attempts: download attempts (a download is cheap to start again, and PX4 ends
            one with ERROR whenever a duplicated request arrives out of order).
        heartbeat_timeout_s: how long to wait for the autopilot's HEARTBEAT.
        busy_wait_s: how long to wait before retrying when the vehicle refuses to start an
            upload with ERROR (PX4 while its previous transfer runs; PX4 gives up on a dead
            transfer after 5 s).
        verify_policy: tolerated read-back differences; None picks the flavour's.
        mavlink1: True forces MAVLink 1, False MAVLink 2; None (the default) sends MAVLink 2
            until the autopilot's HEARTBEAT arrives as MAVLink 1, then answers in MAVLink 1.
            FENCE and RALLY transfers need MAVLink 2 and are refused over MAVLink 1.
        tap: records every frame both ways (a ``TlogWriter``).
        progress: called as ``progress(phase, done, total)``.
        signing: MAVLink 2 signing state of the link (shared with anything else on it).
        vehicle: the vehicle build whose storage rules apply (None: learnt from the HEARTBEAT's
            ``autopilot`` and ``type``).
        firmware_version: the firmware release (major, minor) the model applies; None: current.
    """

    def __init__(
        self,
        link: Link,
        clock: Clock,
        *,
        flavour: Flavour | None = None,
        target_system: int = 1,
        target_component: int = 1,
        source_system: int = 255,
        source_component: int = 190,
        config: TransferConfig | None = None,
        attempts: int = 3,
        download_attempts: int = 5,
        heartbeat_timeout_s: float = 5.0,
        busy_wait_s: float = 5.0,
        verify_policy: VerifyPolicy | None = None,
        mavlink1: bool | None = None,
        tap: PacketTap | None = None,
        progress: ProgressCallback | None = None,
        signing: LinkSigning | None = None,
        vehicle: Vehicle | None = None,
        firmware_version: tuple[int, int] | None = None,
    ) -> None:
        if attempts < 1 or download_attempts < 1:
            raise ValueError("attempts must be at least 1")
        self.connection = MavConnection(
            link,
            clock,
            source_system=source_system,
            source_component=source_component,
            tap=tap,
            signing=signing,
        )
        self.autopilot = AutopilotLink(
            self.connection,
            target_system=target_system,
            target_component=target_component,
            mavlink1=mavlink1,
            heartbeat_timeout_s=heartbeat_timeout_s,
        )
        """The autopilot on the link: its last HEARTBEAT, the MAVLink version spoken to it."""
        self.clock = clock
        self.target_system = target_system
        self.target_component = target_component
        self.source_system = source_system
        self.source_component = source_component
        self.config = config or TransferConfig()
        self.attempts = attempts
        self.download_attempts = download_attempts
        self.busy_wait_s = busy_wait_s
        self.observe: Callable[[Message], None] | None = None
        """Given every message from the autopilot that a transfer reads and is not one of its
        peeked frames (a HEARTBEAT, a position, a COMMAND_ACK): a daemon keeps its vehicle state
        and its stream requests going while it transfers (None: such messages are dropped)."""
        self.progress = progress
        self._flavour = flavour
        self._vehicle = vehicle
        self._firmware_version = firmware_version
        self._verify_policy = verify_policy
        self.retries = 0
        self.last_download_opaque_id = 0
        self.last_download_count = 0
        """Items on the wire in the last successful download (ArduPilot's home included)."""
        self.phase_s: dict[str, float] = {}
        """Seconds of the clock spent in transfers so far, by phase ("download", "upload",
        "verify": the read-back, "clear"): the daemon logs the split of each rewrite from it."""
        """The plan id in the MISSION_COUNT of the last successful download (PX4's CRC32 of the
        plan, ``MISSION_CURRENT.mission_id``'s value; 0 when the autopilot sends none)."""
        self.early_answers = 0
        """Answers sent before decoding the message they answer (see ``_run``)."""
        self.early_unconfirmed = 0
        """Answers sent before decoding (``Machine.early_reply``) that ``handle`` then did not
        send: always 0 unless a machine's prediction is wrong (the tests check it)."""

    # -- connection state ----------------------------------------------------------------

    @property
    def stats(self) -> ParseStats:
        """Decoded messages, bad frames and skipped bytes on the link so far."""
        return self.connection.stats

    @property
    def heartbeat(self) -> Heartbeat | None:
        """The autopilot's last HEARTBEAT, once one arrived."""
        return self.autopilot.heartbeat

    @property
    def ignored(self) -> int:
        """Messages dropped: from another system or component, or addressed to someone else."""
        return self.autopilot.ignored

    @property
    def flavour(self) -> Flavour:
        """The autopilot's numbering, learnt from its HEARTBEAT on first use.

        Raises:
            LinkTimeout: no HEARTBEAT from the target within ``heartbeat_timeout_s``.
        """
        if self._flavour is None:
            heartbeat = self.heartbeat or self.wait_heartbeat()
            self._flavour = Flavour.from_autopilot(heartbeat.autopilot)
            log.info("HEARTBEAT.autopilot %d: %s numbering", heartbeat.autopilot, self._flavour.value)
        return self._flavour

    @property
    def target(self) -> Target:
        """The firmware whose storage rules verification predicts, from HEARTBEAT on first use.

        Raises:
            LinkTimeout: no HEARTBEAT from the target within ``heartbeat_timeout_s``.
        """
        if self._vehicle is None:
            heartbeat = self.heartbeat
            if heartbeat is None and self._flavour is not None:
                # A forced flavour and no HEARTBEAT yet: its usual vehicle, without waiting (not
                # kept: the vehicle's own HEARTBEAT, once heard, says which it is).
                return Target(Vehicle.default_for(self._flavour.value), self._firmware_version)
            heartbeat = heartbeat or self.wait_heartbeat()
            self._vehicle = Vehicle.from_heartbeat(heartbeat.autopilot, heartbeat.type)
            log.info(
                "HEARTBEAT autopilot %d type %d: %s", heartbeat.autopilot, heartbeat.type, self._vehicle.value
            )
        return Target(self._vehicle, self._firmware_version)

    def send_heartbeat(self) -> None:
        """Send our HEARTBEAT (a ground station), which also tells a udpin peer where we are."""
        self.autopilot.send_heartbeat()

    def wait_heartbeat(self) -> Heartbeat:
        """Wait for a HEARTBEAT from the target, sending ours every second meanwhile.

        Raises:
            LinkTimeout: none arrived within ``heartbeat_timeout_s``.
        """
        return self.autopilot.wait_heartbeat()

    # -- running a machine ---------------------------------------------------------------

    def _apply(self, step: Step, phase: str, sent: Message | None = None) -> Step:
        """Send what ``step`` says (except ``sent``, already sent early) and report progress."""
        for message in step.send:
            if message is sent:
                sent = None
                continue
            self.connection.send(message)
        if step.progress is not None and self.progress is not None:
            self.progress(phase, *step.progress)
        return step

    def _run(self, machine: Machine, start: Step, phase: str) -> None:
        autopilot = self.autopilot
        early: list[Message] = []
        trusted: list[FramePeek] = []

        def react(peek: FramePeek) -> Message | None:
            # The item or request the vehicle just sent is answered before it is decoded: the
            # vehicle waits for nothing but us, and the decoding and bookkeeping below then
            # overlap with its handling of the answer.
            if not autopilot.peek_accepts(peek):
                return None
            trusted.append(peek)  # its message is accepted already (``accept`` would agree)
            reply = machine.early_reply(peek.kind, peek.seq, peek.mission_type)
            if reply is not None:
                early.append(reply)
                self.early_answers += 1
            return reply

        link = self.connection.link
        poll = link.busy_poll if isinstance(link, BusyPolling) else None
        idle_window_s = 0.0
        if poll is not None:
            idle_window_s, poll.window_s = poll.window_s, self.config.busy_poll_s
        began = self.clock.monotonic()
        try:
            step = self._drive(machine, start, phase, react, early, trusted)
        finally:
            if poll is not None:
                poll.window_s = idle_window_s  # heartbeat and idle waits sleep as before
            spent = self.clock.monotonic() - began
            self.phase_s[phase] = self.phase_s.get(phase, 0.0) + spent
        self.retries += machine.total_retries
        if step.error is not None:
            hint = self.autopilot.signing_hint() if isinstance(step.error, TransferTimeout) else ""
            raise with_note(step.error, hint) if hint else step.error

    def _drive(
        self,
        machine: Machine,
        start: Step,
        phase: str,
        react: Reaction,
        early: list[Message],
        trusted: list[FramePeek],
    ) -> Step:
        """Feed ``machine`` what arrives until its step is done; the last step.

        ``early``: the answer ``react`` sent before decoding, if any; ``trusted``: the peek
        ``react`` accepted, if any (a peeked datagram is one message: accepted already).
        """
        autopilot = self.autopilot
        step = self._apply(start, phase)
        while not step.done:
            # Encode the answer to the message we most likely get next while the vehicle works.
            self.connection.prepare(machine.likely_reply())
            assert step.deadline is not None
            remaining = step.deadline - self.clock.monotonic()
            if remaining <= 0:
                step = self._apply(machine.handle(TIMEOUT, self.clock.monotonic()), phase)
                continue
            try:
                batch = self.connection.recv(remaining, react)
            except LinkTimeout:
                continue  # the deadline check above fires the timeout
            sent = early.pop() if early else None
            accepted = bool(trusted)
            trusted.clear()
            observe = None if accepted else self.observe
            for message in batch:
                if accepted or autopilot.accept(message):
                    if observe is not None:
                        observe(message)
                    step = machine.handle(message, self.clock.monotonic())
                    if sent is not None and not (step.send and step.send[0] is sent):
                        self._unconfirmed(sent)
                    step = self._apply(step, phase, sent)
                    sent = None
                    if step.done:
                        break
            if sent is not None:
                self._unconfirmed(sent)
        return step

    def _unconfirmed(self, sent: Message) -> None:
        self.early_unconfirmed += 1
        log.warning("sent %s before decoding, but the transfer did not confirm it", type(sent).__name__)

    def _targets(self) -> dict[str, int]:
        return {"target_system": self.target_system, "target_component": self.target_component}

    # -- public operations ---------------------------------------------------------------

    def download(
        self, mission_type: MissionType = MissionType.MISSION, *, phase: str = "download"
    ) -> Mission:
        """The list stored on the vehicle, in the model's numbering (home at seq 0).

        A download that fails for a reason another try can fix (a timeout, a count that
        changed, PX4 aborting on a reordered request with ERROR) is started again, up to
        ``download_attempts`` times in all; DENIED and the other results are raised at once.

        Raises:
            TransferTimeout, MissionResultError, RemoteProtocolError, LinkError.
        """
        flavour = self.flavour
        self.autopilot.require_mavlink2(mission_type, "download")
        config = download_config(self.config, flavour)
        for attempt in range(1, self.download_attempts + 1):
            machine = DownloadMachine(int(mission_type), config=config, **self._targets())
            try:
                self._run(machine, machine.start(self.clock.monotonic()), phase)
            except RemoteProtocolError as exc:
                if attempt == self.download_attempts or not is_transient(exc):
                    raise
                log.info("%s attempt %d of %d: %s", phase, attempt, self.download_attempts, exc)
                self.autopilot.settle(self.config.timeout_s)
                continue
            self.last_download_opaque_id = machine.opaque_id
            self.last_download_count = len(machine.items)
            return mission_from_wire(machine.items, flavour, mission_type)
        raise AssertionError("unreachable")  # pragma: no cover

    def count(self, mission_type: MissionType = MissionType.MISSION) -> ListMark:
        """How long the list on the vehicle is and its plan id, without reading its items.

        MISSION_REQUEST_LIST and its MISSION_COUNT; the download is then closed with a
        MISSION_ACK (``mavlink.probe``). Compared with ``last_download_count`` and
        ``last_download_opaque_id`` it tells a poll whether the list may have changed.

        Raises:
            TransferTimeout, MissionResultError, LinkError.
        """
        machine = CountMachine(int(mission_type), config=self.config, **self._targets())
        self._run_short(machine, mission_type, "download", machine.start, "count")
        assert machine.mark is not None
        return machine.mark

    def clear(self, mission_type: MissionType = MissionType.MISSION) -> None:
        """Delete the list on the vehicle with MISSION_CLEAR_ALL (never part of an upload).

        Raises:
            TransferTimeout, MissionResultError, LinkError.
        """
        machine = ClearMachine(int(mission_type), config=self.config, **self._targets())
        self._run_short(machine, mission_type, "clear", machine.start, "clear")

    def _run_short(
        self, machine: Machine, mission_type: MissionType, what: str, start: Callable[[float], Step], phase: str
    ) -> None:
        """Run a one-exchange machine (count, clear) once the autopilot is known."""
        _ = self.flavour  # the HEARTBEAT also says which MAVLink version to speak
        self.autopilot.require_mavlink2(mission_type, what)
        self._run(machine, start(self.clock.monotonic()), phase)

    def _current_seq(self, mission: Mission, flying: bool | None = None) -> int | None:
        """The wire seq to flag ``current``: 0 (as ground stations do), except to a PX4 vehicle
        that is armed (flying, ``--allow-armed``): PX4 flies to the flagged item
        (``mavlink_mission.cpp``, ``handle_mission_item_both``), so never seq 0 there, but the
        item ``mission`` flags (``rewriting.current_item.resume_at``: the item it flew to when
        downloaded, or the first avoidance point before it; the in-flight re-planner's target,
        ``daemon.inflight``), else none, and PX4 keeps its index
        (``MissionBase::updateMavlinkMission``). ArduPilot ignores the flag. The one place the
        flag is decided: an upload and its restore both ask here."""
        heartbeat = self.heartbeat
        armed = heartbeat is not None and bool(heartbeat.base_mode & _SAFETY_ARMED)
        if flying is not None:
            armed = flying  # the caller knows better than the last HEARTBEAT (one may be lost)
        if self.flavour is not Flavour.PX4 or not armed or mission.mission_type != MissionType.MISSION:
            return 0
        return next((index for index, item in enumerate(mission.items) if item.current), None)

    def upload(
        self,
        mission: Mission,
        *,
        verify: bool = True,
        original: Mission | None = None,
        after_accept: Callable[[], None] | None = None,
        flying: bool | None = None,
        guard: Callable[[int], bool] | None = None,
    ) -> UploadReport:
        """Upload ``mission``, verify it by reading it back, and restore the original on failure.

        Args:
            mission: the list to upload (its ``mission_type`` says which).
            verify: read the list back after the ACK and compare (always, in the product).
            original: the list the vehicle holds now, when the caller has just downloaded it
                (the daemon has): the read before uploading is skipped, and this is the list
                kept for a restore. None reads it from the vehicle first.
            after_accept: called as soon as the vehicle accepted an upload (and a restore),
                before the read-back (the in-flight re-planner sends DO_SET_MISSION_CURRENT there).
            flying: the vehicle is known to fly (True) or not; None: its last HEARTBEAT says
                (armed or not). Decides the ``current`` flag (``_current_seq``).
            guard: asked "may I write item k?" (wire seq) before each item is first sent
                (``UploadMachine``); a no stops the upload there, never retried, and the
                vehicle's list is checked (and restored if need be) as after any failure.

        Raises:
            InvalidMissionError: an item the wire cannot carry (nothing was sent).
            UploadStopped: the guard said no (the message says what the vehicle holds).
            UploadRejected: the autopilot refused (``.result``); DENIED comes at once; FENCE or
                RALLY over MAVLink 1 (UNSUPPORTED, nothing sent).
            TransferTimeout, VerifyMismatch, RemoteProtocolError: the retries ran out; the message
                says whether the vehicle's list is unchanged or was restored.
            MissionStateUnknown: restoring the original failed too.
            LinkError: the transport failed.
            ValueError: ``original`` is of another mission type.
        """
        mission_type = mission.mission_type
        if original is not None and original.mission_type != mission_type:
            raise ValueError(
                f"original is a {original.mission_type.name} list, the upload a {mission_type.name} list"
            )
        flavour = self.flavour
        self.autopilot.require_mavlink2(mission_type, "upload")
        wire = mission_to_wire(
            mission, flavour, target_system=self.target_system, target_component=self.target_component,
            current_seq=self._current_seq(mission, flying),
        )  # refuse bad items before any transfer  # fmt: skip
        target = self.target
        warnings = preflight(wire, target, flavour, mission_type)  # refuses what the firmware would
        for line in warnings:
            log.warning("%s keeps this differently: %s", target.describe(), line)
        if original is None:
            original = self.download(mission_type, phase="download")
        home = self._home_for(mission, original, flavour)
        if home is not None and mission.home is None:
            # ArduPilot's seq 0: the vehicle's own home instead of the placeholder encoded above
            # (``mission_to_wire(..., home=home)``, which would encode every item again).
            seq0 = item_to_wire(
                home.with_changes(mission_type=MissionType.MISSION),
                0,
                target_system=self.target_system,
                target_component=self.target_component,
                current=1,
            )
            wire = (seq0, *wire[1:])
        # What the read-back must be: worked out only when something is read back (``verify``,
        # or ArduPilot's lost final ACK), as it costs about as much as the upload itself.
        expected = _lazy(lambda: expected_read_back(wire, target, flavour, mission_type))
        try:
            attempts, opaque_id, read_back = self._upload_verified(
                wire, expected, mission_type, flavour, verify=verify, after_accept=after_accept, guard=guard
            )
        except MissionResultError as exc:
            if exc.result == MissionResult.DENIED and exc.item is None:
                # Refused at MISSION_COUNT: no autopilot changes anything before it takes a COUNT.
                raise with_note(exc, "nothing was changed; retry when the other transfer is over") from exc
            raise self._recover(original, exc, flavour, after_accept, flying) from exc
        except RemoteProtocolError as exc:
            raise self._recover(original, exc, flavour, after_accept, flying) from exc
        return UploadReport(
            mission_type=mission_type, items=len(mission.items), attempts=attempts,
            verified=read_back is not None,
            opaque_id=opaque_id, original=original, read_back=read_back, flavour=flavour,
            warnings=warnings, target=target.describe(),
        )  # fmt: skip

    # -- upload helpers ------------------------------------------------------------------

    @staticmethod
    def _home_for(mission: Mission, original: Mission, flavour: Flavour) -> MissionItem | None:
        """The seq-0 item to send ArduPilot: the vehicle's own home (it keeps it anyway)."""
        if mission.mission_type != MissionType.MISSION or not flavour.home_on_wire:
            return None
        return original.home or mission.home

    def _upload_verified(
        self,
        wire: tuple[MissionItemInt, ...],
        expected: Callable[[], Mission],
        mission_type: MissionType,
        flavour: Flavour,
        *,
        verify: bool,
        after_accept: Callable[[], None] | None = None,
        guard: Callable[[int], bool] | None = None,
    ) -> tuple[int, int, Mission | None]:
        """Upload (and read back) until it works: (attempts used, opaque id, read-back).

        The read-back is None with ``verify=False``, unless ArduPilot's final ACK was lost and
        the read-back is what showed the upload complete. Raises the last attempt's error;
        DENIED and results a retry cannot change at once.
        """
        acked_again = False
        for attempt in range(1, self.attempts + 1):
            try:
                machine = UploadMachine(
                    wire,
                    int(mission_type),
                    config=upload_config(self.config, flavour),
                    guard=guard,
                    **self._targets(),
                )
                try:
                    self._upload_once(machine)
                except TransferTimeout as exc:
                    read_back = self._read_back_after_lost_ack(machine, exc, expected, flavour)
                    if read_back is None:
                        raise
                    if after_accept is not None:
                        after_accept()
                    return attempt, 0, read_back
                if after_accept is not None:
                    after_accept()
                read_back = self._verify(expected(), flavour) if verify else None
                return attempt, machine.opaque_id, read_back
            except MissionResultError as exc:
                log.info("upload attempt %d of %d: %s", attempt, self.attempts, exc)
                # ERROR before the first item was asked for is PX4's "busy" (its previous
                # transfer, maybe our own dead one, has not timed out yet): wait, then retry.
                busy = exc.result == MissionResult.ERROR and exc.item is None
                # ArduPilot answers an item with ERROR when no upload is open any more
                # (GCS_MAVLINK::handle_mission_item, "!prot->receiving"): our upload ended on
                # its side (a NACK we took for noise, its timeout), so a new one can succeed.
                # The other ERRORs it sends mid-upload (a bad DO_JUMP target) the mission
                # model and the client's own checks refuse before anything is sent.
                not_receiving = (
                    flavour is Flavour.ARDUPILOT
                    and exc.result == MissionResult.ERROR
                    and exc.item is not None
                )
                if attempt == self.attempts or exc.result == MissionResult.DENIED:
                    raise
                if exc.result in FINAL_RESULTS and not (busy or not_receiving):
                    raise
                if busy and not acked_again:
                    # PX4 stays in its download state until the downloader's final MISSION_ACK
                    # (or 5 s): when ours was lost, our own download is what keeps it busy.
                    # Say it again (anyone else's ACK is ignored) and retry soon.
                    acked_again = True
                    self.connection.send(self._download_ack(mission_type))
                    self.autopilot.settle(self.config.timeout_s)
                    continue
                self.autopilot.settle(self.busy_wait_s if busy else self.config.timeout_s)
            except RemoteProtocolError as exc:
                log.info("upload attempt %d of %d: %s", attempt, self.attempts, exc)
                if attempt == self.attempts or isinstance(exc, UploadStopped):
                    raise  # a guard's no is not the link's fault: trying again would not help
                self.autopilot.settle(self.config.timeout_s)
        raise AssertionError("unreachable")  # pragma: no cover

    def _download_ack(self, mission_type: MissionType) -> MissionAck:
        return MissionAck(result=MissionResult.ACCEPTED, mission_type=int(mission_type), **self._targets())

    def _upload_once(self, machine: UploadMachine) -> None:
        self._run(machine, machine.start(self.clock.monotonic()), "upload")

    def _read_back_after_lost_ack(
        self, machine: UploadMachine, error: TransferTimeout, expected: Callable[[], Mission], flavour: Flavour
    ) -> Mission | None:
        """After ArduPilot's final ACK was lost: the read-back, if it shows the upload complete.

        ArduPilot sends the final MISSION_ACK once and cannot be asked for it again (a repeated
        item after the upload gets ERROR), but it wrote every item in place as it accepted it:
        when every item was sent and the list reads back as uploaded, the upload is done, and
        this read-back is the verification. None (try again) otherwise.
        """
        if flavour is not Flavour.ARDUPILOT or not machine.all_sent:
            return None
        log.info("%s; reading the list back to see whether the upload completed", error)
        try:
            return self._verify(expected(), flavour)
        except RemoteProtocolError as exc:
            log.info("the upload did not complete: %s", exc)
            return None

    def _policy(self, flavour: Flavour, mission_type: MissionType) -> VerifyPolicy:
        return self._verify_policy or VerifyPolicy.for_target(self.target, flavour, mission_type)

    def _verify(self, expected: Mission, flavour: Flavour) -> Mission:
        """Download and compare with ``expected`` (what the firmware stores for what was sent)."""
        read_back = self.download(expected.mission_type, phase="verify")
        differences = compare_missions(expected, read_back, self._policy(flavour, expected.mission_type))
        if differences:
            shown = "; ".join(differences[:3])
            more = f" (and {len(differences) - 3} more)" if len(differences) > 3 else ""
            raise VerifyMismatch(
                f"the {expected.mission_type.name} list read back differs from what "
                f"{self.target.describe()} stores for what was sent: {shown}{more}"
            )
        return read_back

    def _recover(
        self,
        original: Mission,
        error: ProtocolError,
        flavour: Flavour,
        after_accept: Callable[[], None] | None = None,
        flying: bool | None = None,
    ) -> ProtocolError:
        """After the last failed attempt: find out what the vehicle has, restore the original."""
        kind = original.mission_type.name
        count = len(original.items)
        if isinstance(error, UploadStopped) and flavour is Flavour.ARDUPILOT:
            # ArduPilot ignores a ground station's MISSION_ACK and has no other cancel: the
            # upload we left ends by its own timeout (MissionItemProtocol::update,
            # upload_timeout_ms, then MISSION_ACK(OPERATION_CANCELLED)), and until then it
            # refuses downloads (DENIED). Wait that out, then read what it holds.
            self.autopilot.settle(ARDUPILOT_UPLOAD_TIMEOUT_S + self.config.timeout_s)
        try:
            current = self.download(original.mission_type, phase="verify")
            if not compare_missions(original, current, self._policy(flavour, original.mission_type)):
                return with_note(error, f"the vehicle still has its original {kind} list ({count} items)")
        except ProtocolError as exc:
            log.info("cannot read the %s list after the failed upload: %s", kind, exc)
        wire = mission_to_wire(
            original, flavour, target_system=self.target_system, target_component=self.target_component,
            current_seq=self._current_seq(original, flying),
        )  # fmt: skip
        target = self.target
        expected = _lazy(lambda: expected_read_back(wire, target, flavour, original.mission_type))
        try:
            self._upload_verified(wire, expected, original.mission_type, flavour, verify=True, after_accept=after_accept)
            return with_note(
                error, f"the original {kind} list ({count} items) was uploaded again and verified"
            )
        except RemoteProtocolError as exc:
            restore_error = exc
        return MissionStateUnknown(
            f"{error}; restoring the original {kind} list failed too ({restore_error}); the vehicle's "
            f"{kind} list is in an unknown state: check it before flying"
        )


def _lazy(make: Callable[[], Mission]) -> Callable[[], Mission]:
    """``make``, called at most once, on first use."""
    return cache(make)
