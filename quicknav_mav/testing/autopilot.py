"""``MockAutopilot``: the autopilot side of the mission protocol, over any number of ``Link``s.

Layer: testing. Uses the mavlink adapter (``MavCodec`` for the bytes, ``wire_items`` for the
mission numbering) and the pure engines in ``autopilot_ardupilot`` / ``autopilot_px4``. Time
comes from the injected ``Clock``; this module never sleeps and never opens a socket.

It behaves like a flight controller with one telemetry port per link:

* HEARTBEAT from sysid 1 / compid 1 (MAV_TYPE_QUADROTOR; MAV_AUTOPILOT_ARDUPILOTMEGA or _PX4 by
  flavour) and MISSION_CURRENT (``total``, ``mission_state`` and, for PX4, the plan ids) every
  ``heartbeat_period_s`` on every link; one extra HEARTBEAT as soon as a new peer speaks, so that
  a ground station finds the vehicle at once.
* AUTOPILOT_VERSION with MAV_PROTOCOL_CAPABILITY_MISSION_INT (and MAVLINK2, MISSION_FENCE,
  MISSION_RALLY, COMMAND_INT) in answer to MAV_CMD_REQUEST_MESSAGE(148) and
  MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, HOME_POSITION for MAV_CMD_GET_HOME_POSITION or
  REQUEST_MESSAGE(242), MAV_CMD_DO_SET_MISSION_CURRENT and MISSION_SET_CURRENT; a COMMAND_ACK for
  every COMMAND_LONG addressed to it (UNSUPPORTED for the rest).
* Every peer on every link is served; each answer goes to the link the request came on, so an
  upload's final ACK reaches only the uploading link, as on ArduPilot.

Drive it with ``feed(link_index, data)`` for received bytes and ``tick()`` when the clock
reaches ``next_wakeup()``; ``autopilot_runner`` does both for real links and for the fake clock.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import replace

from ..errors import LinkError
from ..mavlink.codec import MavCodec, ParseStats, mission_from_wire, mission_to_wire
from ..mavlink.link import Clock, Link
from ..mavlink.messages import (
    AutopilotVersion,
    CommandAck,
    CommandLong,
    Heartbeat,
    MavAutopilot,
    Message,
    MissionAck,
    MissionClearAll,
    MissionCount,
    MissionCurrent,
    MissionItemInt,
    MissionRequest,
    MissionRequestList,
    OtherMessage,
    StatusText,
    is_for,
)
from ..mission.model import Mission, MissionType
from .autopilot_ardupilot import DEFAULT_HOME, ArduPilotEngine
from .autopilot_failures import Failure, parse_failure
from .autopilot_items import (
    Ack,
    AckOut,
    ClearAll,
    Count,
    CountOut,
    Flavour,
    Incoming,
    Item,
    ItemOut,
    Outgoing,
    Peer,
    Request,
    RequestList,
    RequestOut,
    Result,
    TextOut,
    Timeouts,
    WireItem,
    WritePartial,
)
from .autopilot_px4 import Px4Engine
from .autopilot_storage import MISSION, Engine

__all__ = ["MockAutopilot", "wire_item_of", "wire_message_of"]

log = logging.getLogger(__name__)

MAV_TYPE_QUADROTOR = 2
MAV_STATE_STANDBY = 3
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
CAPABILITIES = 4 | 8 | 8192 | 16384 | 32768  # MISSION_INT, COMMAND_INT, MAVLINK2, FENCE, RALLY
MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED, MAV_RESULT_UNSUPPORTED = 0, 2, 3
CMD_REQUEST_MESSAGE = 512
CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
CMD_GET_HOME_POSITION = 410
CMD_DO_SET_MISSION_CURRENT = 224
MSG_AUTOPILOT_VERSION = 148
MSG_HOME_POSITION = 242
MAV_COMP_ID_MISSIONPLANNER = 190
MISSION_STATE_NO_MISSION, MISSION_STATE_NOT_STARTED = 1, 2
UINT16_MAX = 0xFFFF

_TYPE_NAMES = {0: "mission", 1: "fence", 2: "rally", 255: "all"}


def wire_item_of(message: MissionItemInt) -> WireItem:
    """The stored form of a received MISSION_ITEM_INT."""
    return WireItem(
        frame=message.frame,
        command=message.command,
        current=message.current,
        autocontinue=message.autocontinue,
        param1=message.param1,
        param2=message.param2,
        param3=message.param3,
        param4=message.param4,
        x=message.x,
        y=message.y,
        z=message.z,
    )


def wire_message_of(
    item: WireItem, seq: int, mission_type: int, *, target_system: int = 0, target_component: int = 0
) -> MissionItemInt:
    """``item`` as the MISSION_ITEM_INT at ``seq``."""
    return MissionItemInt(
        target_system=target_system,
        target_component=target_component,
        seq=seq,
        frame=item.frame,
        command=item.command,
        current=item.current,
        autocontinue=item.autocontinue,
        param1=item.param1,
        param2=item.param2,
        param3=item.param3,
        param4=item.param4,
        x=item.x,
        y=item.y,
        z=item.z,
        mission_type=mission_type,
    )


def _int_field(message: OtherMessage, name: str) -> int:
    value = message.get(name, 0)
    return int(value) if isinstance(value, int | float) else 0


class MockAutopilot:
    """An ArduPilot- or PX4-like autopilot serving the mission protocol on ``links``.

    Args:
        links: one ``Link`` per telemetry port.
        clock: where time comes from (``FakeClock`` in tests, ``RealClock`` on real sockets).
        flavour: which firmware to imitate.
        mission: preloaded mission (its ``home`` becomes the ArduPilot vehicle home).
        fence: preloaded FENCE list.
        rally: preloaded RALLY list.
        capacity: MISSION capacity in wire items (ArduPilot counts home); None = firmware default.
        failure: a scripted failure (``Failure`` or its spec string, see ``autopilot_failures``).
        timeouts: the autopilot's own retry and give-up times; None = the firmware's.
        system_id: our MAVLink system id.
        component_id: our component id.
        heartbeat_period_s: period of HEARTBEAT and MISSION_CURRENT.
        capabilities: the MAV_PROTOCOL_CAPABILITY bits in AUTOPILOT_VERSION (MAVSDK refuses to
            download without MISSION_INT once it has seen an AUTOPILOT_VERSION).
    """

    def __init__(
        self,
        links: Sequence[Link],
        clock: Clock,
        *,
        flavour: Flavour | str = Flavour.ARDUPILOT,
        mission: Mission | None = None,
        fence: Mission | None = None,
        rally: Mission | None = None,
        capacity: int | None = None,
        failure: Failure | str | None = None,
        timeouts: Timeouts | None = None,
        system_id: int = 1,
        component_id: int = 1,
        heartbeat_period_s: float = 1.0,
        capabilities: int = CAPABILITIES,
    ) -> None:
        self.flavour = Flavour(flavour)
        self.capabilities = capabilities
        self.clock = clock
        self.links = list(links)
        self.system_id = system_id
        self.component_id = component_id
        self.heartbeat_period_s = heartbeat_period_s
        if isinstance(failure, str):
            failure = parse_failure(failure)
        caps = None if capacity is None else {MISSION: capacity}
        self.engine: Engine
        if self.flavour is Flavour.ARDUPILOT:
            self.engine = ArduPilotEngine(timeouts=timeouts, capacity=caps, failure=failure)
        else:
            self.engine = Px4Engine(timeouts=timeouts, capacity=caps, failure=failure)
        self._codecs = [MavCodec(system_id, component_id) for _ in self.links]
        self._codecs_v1 = [MavCodec(system_id, component_id, mavlink1=True) for _ in self.links]
        self._peers: set[Peer] = set()
        self._v1_peers: set[Peer] = set()
        self._next_heartbeat = clock.monotonic()
        self._logged = 0
        self.send_errors = 0
        """Sends the link refused (for example a UDP server link that has no peer yet)."""
        for preload in (mission, fence, rally):
            if preload is not None:
                self.load(preload)

    # ---- state ------------------------------------------------------------------------------

    @property
    def stats(self) -> list[ParseStats]:
        """What the frame scanner saw on each link (bad bytes are counted, never fatal)."""
        return [codec.stats for codec in self._codecs]

    @property
    def peers(self) -> frozenset[Peer]:
        """Every system that has spoken to us, by link."""
        return frozenset(self._peers)

    @property
    def completed(self) -> list[tuple[int, Peer, int]]:
        """Finished uploads and clears: (mission_type, peer, MAV_MISSION_RESULT), oldest first."""
        return self.engine.completed

    def busy(self) -> bool:
        """True while an upload is in progress."""
        return self.engine.busy()

    def items(self, mission_type: int = MISSION) -> tuple[WireItem, ...]:
        """What a download of ``mission_type`` returns now, seq 0 first."""
        return self.engine.items(mission_type)

    def stored(self, mission_type: int = MISSION) -> tuple[WireItem, ...]:
        """What is in storage, as written (ArduPilot's seq 0 as uploaded, not the home)."""
        return self.engine.storage.items(mission_type)

    def mission(self, mission_type: int = MISSION) -> Mission:
        """The stored list as a model ``Mission`` (numbered per flavour, as a download is)."""
        messages = [
            wire_message_of(item, seq, mission_type) for seq, item in enumerate(self.items(mission_type))
        ]
        return mission_from_wire(messages, self.flavour, MissionType(mission_type))

    def opaque_id(self, mission_type: int = MISSION) -> int:
        """The plan id (PX4: CRC32 of the plan; ArduPilot: always 0)."""
        return self.engine.opaque_id(mission_type)

    def load(self, mission: Mission) -> None:
        """Store ``mission`` as if it had been uploaded (no messages)."""
        wire = mission_to_wire(
            mission, self.flavour, target_system=self.system_id, target_component=self.component_id
        )
        items = [wire_item_of(message) for message in wire]
        if (
            self.flavour is Flavour.ARDUPILOT
            and mission.mission_type == MissionType.MISSION
            and mission.home is None
        ):
            items[0] = DEFAULT_HOME
        self.engine.load(int(mission.mission_type), items)

    def load_items(self, mission_type: int, items: Sequence[WireItem]) -> None:
        """Store raw wire items (seq 0 first) as if they had been uploaded."""
        self.engine.load(mission_type, items)

    # ---- driving ----------------------------------------------------------------------------

    def next_wakeup(self) -> float:
        """When ``tick()`` next has something to do (clock seconds)."""
        deadline = self.engine.next_deadline()
        return self._next_heartbeat if deadline is None else min(deadline, self._next_heartbeat)

    def tick(self) -> None:
        """Run the timers: streamed messages and the engine's retries and timeouts."""
        now = self.clock.monotonic()
        if now >= self._next_heartbeat:
            self._next_heartbeat = max(self._next_heartbeat + self.heartbeat_period_s, now)
            for index in range(len(self.links)):
                self._broadcast(index)
        self._emit(self.engine.poll(now))

    def feed(self, link_index: int, data: bytes) -> None:
        """Handle bytes received on ``links[link_index]`` (any framing, bad bytes included)."""
        for message in self._codecs[link_index].feed(data):
            self._dispatch(link_index, message)

    # ---- inbound ------------------------------------------------------------------------------

    def _dispatch(self, link: int, message: Message) -> None:
        if (message.src_system, message.src_component) == (self.system_id, self.component_id):
            return  # our own traffic echoed back by a router
        peer = Peer(link, message.src_system, message.src_component)
        if peer not in self._peers:
            self._peers.add(peer)
            log.info("new peer %s", peer)
            self._send(peer, self._heartbeat())
        if message.mavlink_version == 1:
            self._v1_peers.add(peer)
        else:
            self._v1_peers.discard(peer)
        if isinstance(self.engine, ArduPilotEngine):
            self.engine.mavlink1_peers = self._v1_peers
        components = (
            (self.component_id, MAV_COMP_ID_MISSIONPLANNER)
            if self.flavour is Flavour.PX4
            else (self.component_id,)
        )
        if not any(is_for(message, self.system_id, component) for component in components):
            return
        if isinstance(message, CommandLong):
            self._command(peer, message)
            return
        if isinstance(message, OtherMessage) and message.name == "MISSION_SET_CURRENT":
            self._set_current(peer, _int_field(message, "seq"))
            return
        event = self._event_of(peer, message)
        if event is not None:
            self._emit(self.engine.handle(event, self.clock.monotonic()))

    @staticmethod
    def _event_of(peer: Peer, m: Message) -> Incoming | None:
        if isinstance(m, MissionRequestList):
            return RequestList(peer, m.mission_type)
        if isinstance(m, MissionRequest):
            return Request(peer, m.mission_type, m.seq, m.legacy)
        if isinstance(m, MissionCount):
            return Count(peer, m.mission_type, m.count)
        if isinstance(m, MissionItemInt):
            return Item(peer, m.mission_type, m.seq, wire_item_of(m), m.legacy)
        if isinstance(m, MissionAck):
            return Ack(peer, m.mission_type, m.result)
        if isinstance(m, MissionClearAll):
            return ClearAll(peer, m.mission_type)
        if isinstance(m, OtherMessage) and m.name == "MISSION_WRITE_PARTIAL_LIST":
            return WritePartial(
                peer, _int_field(m, "mission_type"), _int_field(m, "start_index"), _int_field(m, "end_index")
            )
        return None

    def _command(self, peer: Peer, cmd: CommandLong) -> None:
        result = MAV_RESULT_UNSUPPORTED
        replies: list[Message] = []
        wanted = int(cmd.params[0])
        if cmd.command == CMD_REQUEST_AUTOPILOT_CAPABILITIES or (
            cmd.command == CMD_REQUEST_MESSAGE and wanted == MSG_AUTOPILOT_VERSION
        ):
            result, replies = MAV_RESULT_ACCEPTED, [self._version()]
        elif cmd.command == CMD_GET_HOME_POSITION or (
            cmd.command == CMD_REQUEST_MESSAGE and wanted == MSG_HOME_POSITION
        ):
            result, replies = MAV_RESULT_ACCEPTED, [self._home_position()]
        elif cmd.command == CMD_DO_SET_MISSION_CURRENT:
            result = MAV_RESULT_ACCEPTED if self._set_current(peer, wanted) else MAV_RESULT_DENIED
        self._send(
            peer,
            CommandAck(
                command=cmd.command, result=result, target_system=peer.sysid, target_component=peer.compid
            ),
        )
        for reply in replies:
            self._send(peer, reply)

    def _set_current(self, peer: Peer, seq: int) -> bool:
        count = self.engine.count(MISSION)
        if seq < 0:
            return True  # -1: keep the current item (MAV_CMD_DO_SET_MISSION_CURRENT)
        if seq >= count:
            self._send(peer, StatusText(severity=4, text="Mission set current: not in list"))
            return False
        self.engine.current_seq = seq
        for index in range(len(self.links)):
            self._send_on(index, self._mission_current())
        return True

    # ---- outbound -----------------------------------------------------------------------------

    def _emit(self, events: list[Outgoing]) -> None:
        for event in events:
            if isinstance(event, TextOut):
                text = StatusText(severity=int(event.severity), text=event.text)
                if event.peer is None:
                    for index in range(len(self.links)):
                        self._send_on(index, text)
                else:
                    self._send(event.peer, text)
            else:
                self._send(event.peer, self._message_of(event))
        self._log_completed()

    def _message_of(self, event: CountOut | RequestOut | ItemOut | AckOut) -> Message:
        target = {"target_system": event.peer.sysid, "target_component": event.peer.compid}
        if isinstance(event, CountOut):
            return MissionCount(
                count=event.count, mission_type=event.mission_type, opaque_id=event.opaque_id, **target
            )
        if isinstance(event, RequestOut):
            return MissionRequest(
                seq=event.seq, mission_type=event.mission_type, legacy=event.legacy, **target
            )
        if isinstance(event, ItemOut):
            message = wire_message_of(event.item, event.seq, event.mission_type, **target)
            return replace(message, legacy=event.legacy)
        return MissionAck(
            result=event.result, mission_type=event.mission_type, opaque_id=event.opaque_id, **target
        )

    def _send(self, peer: Peer, message: Message) -> None:
        if isinstance(message, MissionItemInt) and message.legacy:
            message = self._legacy_item(message)
        codec = self._codecs_v1[peer.link] if peer in self._v1_peers else self._codecs[peer.link]
        self._write(peer.link, codec.encode(message))

    def _send_on(self, link: int, message: Message) -> None:
        self._write(link, self._codecs[link].encode(message))

    def _write(self, link: int, data: bytes) -> None:
        try:
            self.links[link].send(data)
        except LinkError as exc:
            self.send_errors += 1
            log.debug("link %d refused a send: %s", link, exc)

    @staticmethod
    def _legacy_item(message: MissionItemInt) -> Message:
        """MISSION_ITEM (float x/y) for a peer that asked with the legacy MISSION_REQUEST."""
        global_frame = message.frame in (0, 3, 5, 6, 10, 11)
        scale = 1e-7 if global_frame else (1.0 if message.frame == 2 else 1e-4)
        fields = {
            "target_system": message.target_system,
            "target_component": message.target_component,
            "seq": message.seq,
            "frame": message.frame,
            "command": message.command,
            "current": message.current,
            "autocontinue": message.autocontinue,
            "param1": message.param1,
            "param2": message.param2,
            "param3": message.param3,
            "param4": message.param4,
            "x": message.x * scale,
            "y": message.y * scale,
            "z": message.z,
            "mission_type": message.mission_type,
        }
        return OtherMessage(name="MISSION_ITEM", fields=tuple(fields.items()))

    def _broadcast(self, link: int) -> None:
        self._send_on(link, self._heartbeat())
        self._send_on(link, self._mission_current())

    def _heartbeat(self) -> Heartbeat:
        autopilot = MavAutopilot.ARDUPILOTMEGA if self.flavour is Flavour.ARDUPILOT else MavAutopilot.PX4
        return Heartbeat(
            type=MAV_TYPE_QUADROTOR,
            autopilot=int(autopilot),
            base_mode=MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED,
            custom_mode=0,
            system_status=MAV_STATE_STANDBY,
        )

    def _mission_current(self) -> MissionCurrent:
        count = self.engine.count(MISSION)
        if self.flavour is Flavour.ARDUPILOT:
            total = max(count - 1, 0)  # excludes home, which ArduPilot stores at seq 0
            ids = (0, 0, 0)
        else:
            total = count if count else UINT16_MAX
            ids = (self.engine.opaque_id(0), self.engine.opaque_id(1), self.engine.opaque_id(2))
        state = MISSION_STATE_NOT_STARTED if (total and total != UINT16_MAX) else MISSION_STATE_NO_MISSION
        return MissionCurrent(
            seq=max(self.engine.current_seq, 0),
            total=total,
            mission_state=state,
            mission_id=ids[0],
            fence_id=ids[1],
            rally_points_id=ids[2],
        )

    def _version(self) -> AutopilotVersion:
        return AutopilotVersion(
            capabilities=self.capabilities,
            flight_sw_version=(4 << 24) | (5 << 16) | (0 << 8) | 255,  # 4.5.0 official
            vendor_id=0x1209,
            product_id=0x5740,
            uid=0x5155_4943_4B4E_4156,  # "QUICKNAV"
        )

    def _home_position(self) -> Message:
        home = self.engine.home if isinstance(self.engine, ArduPilotEngine) else DEFAULT_HOME
        fields = {
            "latitude": home.x,
            "longitude": home.y,
            "altitude": int(round(home.z * 1000)),
            "x": 0.0,
            "y": 0.0,
            "z": 0.0,
            "q": [1.0, 0.0, 0.0, 0.0],
            "approach_x": 0.0,
            "approach_y": 0.0,
            "approach_z": 0.0,
            "time_usec": 0,
        }
        return OtherMessage(name="HOME_POSITION", fields=tuple(fields.items()))

    def _log_completed(self) -> None:
        for mission_type, peer, result in self.engine.completed[self._logged :]:
            name = _TYPE_NAMES.get(mission_type, str(mission_type))
            outcome = Result(result).name if result in Result._value2member_map_ else str(result)
            count = self.engine.count(mission_type) if mission_type in (0, 1, 2) else 0
            with_home = (
                " (seq 0 is home)" if self.flavour is Flavour.ARDUPILOT and mission_type == MISSION else ""
            )
            log.info("%s upload from %s: %s, %d items stored%s", name, peer, outcome, count, with_home)
        self._logged = len(self.engine.completed)
