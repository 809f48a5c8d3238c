"""``MockAutopilot``: the autopilot side of the mission protocol, over any number of ``Link``s.

Layer: testing. Uses the mavlink adapter (through ``autopilot_ports`` for the bytes, signing and
MAVLink version; ``wire_items`` for the mission numbering) and the pure engines in
``autopilot_ardupilot`` / ``autopilot_px4``. Time comes from the injected ``Clock`` (and wall
time, for signing timestamps only, from ``unix_time_s``); it never sleeps or opens a socket.

It behaves like a flight controller with one telemetry port per link:

* A vehicle (``vehicle``: Copter, Plane, Rover, PX4 multicopter or fixed wing) whose firmware
  model (``firmware``) decides what is stored, refused and read back, the HEARTBEAT type, and
  when MISSION_CURRENT is streamed.
* HEARTBEAT from sysid 1 / compid 1 every ``heartbeat_period_s`` on every link
  (``autopilot_status``); one extra HEARTBEAT as soon as a new peer speaks, so that a ground
  station finds the vehicle at once. ``arm()`` / ``disarm()`` set MAV_MODE_FLAG_SAFETY_ARMED in
  the HEARTBEATs that follow.
* MISSION_CURRENT per port at the firmware's default rate (none on Copter, 1 Hz on Plane, Rover
  and PX4), changed per port by MAV_CMD_SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM
  (``autopilot_streams``).
* AUTOPILOT_VERSION with MAV_PROTOCOL_CAPABILITY_MISSION_INT (and MAVLINK2, MISSION_FENCE,
  MISSION_RALLY, COMMAND_INT) in answer to MAV_CMD_REQUEST_MESSAGE(148) and
  MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, HOME_POSITION for MAV_CMD_GET_HOME_POSITION or
  REQUEST_MESSAGE(242), MAV_CMD_DO_SET_MISSION_CURRENT and MISSION_SET_CURRENT; a COMMAND_ACK for
  every COMMAND_LONG addressed to it (UNSUPPORTED for the rest).
* Every peer on every link is served; each answer goes to the link the request came on, so an
  upload's final ACK reaches only the uploading link, as on ArduPilot.
* Traffic between its ports is routed as ArduPilot routes it (``autopilot_routing``): a ground
  station on one port hears the companion's HEARTBEAT and STATUSTEXT from another. Messages
  addressed to the autopilot itself are not forwarded. ``routing=False`` turns this off.
* Optional MAVLink 2 signing per port, and MAVLink 1 only ports (``autopilot_ports``).
* With ``flight`` it flies (``autopilot_flight``): arming, modes, the mission as its firmware
  runs it (uploads in flight included), GLOBAL_POSITION_INT per port as the firmware streams
  it, MISSION_ITEM_REACHED, and the mode in HEARTBEAT.custom_mode.

Drive it with ``feed(link_index, data)`` for received bytes and ``tick()`` when the clock
reaches ``next_wakeup()``; ``autopilot_runner`` does both for real links and for the fake clock.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

from ..firmware import Target, Vehicle
from ..firmware import model as firmware
from ..mavlink.codec import ParseStats, mission_from_wire, mission_to_wire
from ..mavlink.link import Clock, Link
from ..mavlink.messages import (
    CommandAck,
    CommandLong,
    Message,
    MissionAck,
    MissionCount,
    MissionRequest,
    OtherMessage,
    StatusText,
    is_for,
)
from ..mavlink.signing import LinkSigning, SigningConfig
from ..mavlink.verify import stored_mission
from ..mission.model import Mission, MissionType
from .autopilot_ardupilot import DEFAULT_HOME, ArduPilotEngine
from .autopilot_failures import Failure, parse_failure
from .autopilot_flight import FlightSettings, MockFlight
from .autopilot_items import (
    AckOut,
    CountOut,
    Flavour,
    ItemOut,
    Outgoing,
    Peer,
    RequestOut,
    Result,
    TextOut,
    Timeouts,
    WireItem,
    event_of,
    float_to_uint,
    int_field,
    wire_item_of,
    wire_message_of,
)
from .autopilot_params import PARAM_MESSAGES, ParamServer
from .autopilot_ports import Ports
from .autopilot_px4 import Px4Engine
from .autopilot_routing import Router
from .autopilot_status import CAPABILITIES, autopilot_version, heartbeat, home_position, mission_current
from .autopilot_storage import MISSION, Engine
from .autopilot_streams import MissionCurrentStreams, PositionStreams

__all__ = ["CAPABILITIES", "DEFAULT_VEHICLES", "MockAutopilot", "wire_item_of", "wire_message_of"]

DEFAULT_VEHICLES: dict[str, Vehicle] = {
    flavour: Vehicle.default_for(flavour) for flavour in ("ardupilot", "px4")
}
"""The vehicle a mock plays when none is named: Copter, a PX4 multicopter. The test suite can
run against another (``pytest --mock-vehicle plane``, ``tests/conftest.py``)."""

log = logging.getLogger(__name__)

MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED, MAV_RESULT_UNSUPPORTED, MAV_RESULT_FAILED = 0, 2, 3, 4
CMD_REQUEST_MESSAGE = 512
CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
CMD_GET_HOME_POSITION = 410
CMD_DO_SET_MISSION_CURRENT = 224
CMD_SET_MESSAGE_INTERVAL = 511
MAV_RESULT_FAILED = 4
_NAV_LAST = 95  # MAV_CMD_NAV_LAST: AP_Mission::is_nav_cmd
_NAV_SET_YAW_SPEED = 213
MSG_AUTOPILOT_VERSION = 148
MSG_HOME_POSITION = 242
MSG_HEARTBEAT = 0
MSG_MISSION_CURRENT = 42
MSG_GLOBAL_POSITION_INT = 33
_KNOWN_MESSAGES = frozenset({MSG_HEARTBEAT, MSG_MISSION_CURRENT, MSG_AUTOPILOT_VERSION, MSG_HOME_POSITION})
"""The REQUEST_MESSAGE ids the mock can send; ArduPilot knows many more (``mavlink_id_to_ap_message_id``)."""
MAV_COMP_ID_MISSIONPLANNER = 190

_TYPE_NAMES = {0: "mission", 1: "fence", 2: "rally", 255: "all"}


class MockAutopilot:
    """An ArduPilot- or PX4-like autopilot serving the mission protocol on ``links``.

    Args:
        links: one ``Link`` per telemetry port.
        clock: where time comes from (``FakeClock`` in tests, ``RealClock`` on real sockets).
        flavour: which firmware to imitate (None: the vehicle's).
        mission: preloaded mission (its ``home`` becomes the ArduPilot vehicle home), stored as
            if it had been uploaded.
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
        armed: start armed (HEARTBEAT base_mode has MAV_MODE_FLAG_SAFETY_ARMED).
        home_set: the vehicle has a home (False: as before a GPS fix; HOME_POSITION is refused).
        signing: MAVLink 2 signing on every port; port i signs with ``link_id + i``.
        routing: forward traffic between ports as ArduPilot does (on by default).
        mavlink1: every port speaks MAVLink 1 only (FENCE and RALLY transfers are then refused
            with "Need mavlink2 for item transfer", as on ArduPilot).
        unix_time_s: wall-clock time, for signing timestamps only.
        vehicle: the vehicle build (None: Copter for ArduPilot, a multicopter for PX4).
        version: the firmware release (major, minor) the model applies; None: the current one.
        home: the vehicle's home (SITL's ``--home``): the seq-0 item ArduPilot reads back, and
            HOME_POSITION; a preloaded mission's home replaces it.
        parameters: NAME -> value over the vehicle's firmware defaults (``--param NAME=VALUE``),
            served as its firmware answers PARAM_REQUEST_* (``autopilot_params``).
        flight: fly (``autopilot_flight.FlightSettings``: speed, time acceleration, ``fly`` to
            take off at once); None: the vehicle never moves, as before.
    """

    def __init__(
        self,
        links: Sequence[Link],
        clock: Clock,
        *,
        flavour: Flavour | str | None = None,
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
        armed: bool = False,
        home_set: bool = True,
        signing: SigningConfig | None = None,
        routing: bool = True,
        mavlink1: bool = False,
        unix_time_s: Callable[[], float] = time.time,
        vehicle: Vehicle | str | None = None,
        version: tuple[int, int] | None = None,
        home: WireItem | None = None,
        parameters: Mapping[str, float] | None = None,
        flight: FlightSettings | None = None,
    ) -> None:
        if vehicle is None:
            self.flavour = Flavour(flavour or Flavour.ARDUPILOT)
            self.vehicle = DEFAULT_VEHICLES[self.flavour.value]
        else:
            self.vehicle = Vehicle(vehicle)
            self.flavour = Flavour(flavour or self.vehicle.firmware.value)
            if self.vehicle.firmware.value != self.flavour.value:
                raise ValueError(f"vehicle {self.vehicle.value} is not a {self.flavour.value} vehicle")
        self.capabilities = capabilities
        self.clock = clock
        self.system_id = system_id
        self.component_id = component_id
        self.heartbeat_period_s = heartbeat_period_s
        self._armed = armed
        self.home_set = home_set
        """False: no home yet (no GPS fix), so HOME_POSITION is not sent (see ``_command``)."""
        if isinstance(failure, str):
            failure = parse_failure(failure)
        caps = None if capacity is None else {MISSION: capacity}
        self.engine: Engine
        if self.flavour is Flavour.ARDUPILOT:
            self.engine = ArduPilotEngine(
                timeouts=timeouts, capacity=caps, failure=failure, vehicle=self.vehicle, version=version,
                home=home or DEFAULT_HOME,
            )  # fmt: skip
        else:
            self.engine = Px4Engine(
                timeouts=timeouts, capacity=caps, failure=failure, vehicle=self.vehicle, home=home
            )
        self.ports = Ports(
            links, system_id, component_id, signing=signing, unix_time_s=unix_time_s, mavlink1=mavlink1
        )
        self.router: Router | None = Router(system_id, component_id, len(self.ports)) if routing else None
        """How traffic between the ports is forwarded (None when routing is off)."""
        self._peers: set[Peer] = set()
        # PX4 also takes mission messages addressed to the mission planner component.
        self._components = (
            (component_id, MAV_COMP_ID_MISSIONPLANNER) if self.flavour is Flavour.PX4 else (component_id,)
        )
        # An autopilot the flight model does not know (GENERIC) has no parameters to serve.
        self.params = ParamServer(
            None if self.vehicle is Vehicle.GENERIC else self.vehicle, dict(parameters or {})
        )
        """The vehicle's parameters, answered as its firmware answers PARAM_REQUEST_*."""
        self._next_heartbeat = clock.monotonic()
        self.streams = MissionCurrentStreams(self.vehicle, len(self.ports), clock.monotonic())
        """MISSION_CURRENT's interval on each port (``intervals_ms``; 0 = not streamed)."""
        self._logged = 0
        for preload in (mission, fence, rally):
            if preload is not None:
                self.load(preload)
        self.positions = PositionStreams(self.vehicle, len(self.ports), clock.monotonic())
        """GLOBAL_POSITION_INT's interval on each port (sent only by a flying mock)."""
        self.flight: MockFlight | None = None
        """The flight (``autopilot_flight``), if this mock flies."""
        if flight is not None:
            self.flight = MockFlight(self.vehicle, self.flavour, self.engine, flight, clock.monotonic())
            self.flight.armed = self.flight.armed or armed

    # ---- state ------------------------------------------------------------------------------

    @property
    def links(self) -> list[Link]:
        """One link per telemetry port."""
        return self.ports.links

    @property
    def stats(self) -> list[ParseStats]:
        """What the frame scanner saw on each link (bad bytes are counted, never fatal)."""
        return self.ports.stats

    @property
    def signing(self) -> list[LinkSigning]:
        """Each port's signing state, port order (empty without signing): counters, timestamps."""
        return self.ports.signing

    @property
    def send_errors(self) -> int:
        """Sends the links refused (for example a UDP server port that has no peer yet)."""
        return self.ports.send_errors

    @property
    def peers(self) -> frozenset[Peer]:
        """Every system that has spoken to us, by link."""
        return frozenset(self._peers)

    @property
    def armed(self) -> bool:
        """True while armed (HEARTBEAT base_mode has MAV_MODE_FLAG_SAFETY_ARMED)."""
        return self.flight.armed if self.flight is not None else self._armed

    def arm(self, armed: bool = True) -> None:
        """Arm (or, with False, disarm); the next HEARTBEAT on every link says so."""
        if armed != self.armed:
            log.info("%s", "armed" if armed else "disarmed")
        self._armed = armed
        if self.flight is not None:
            self.flight.arm(armed)

    def disarm(self) -> None:
        """Disarm; the next HEARTBEAT on every link says so."""
        self.arm(False)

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

    @property
    def target(self) -> Target:
        """The firmware (vehicle and version) this autopilot imitates."""
        return self.engine.target

    def load(self, mission: Mission) -> None:
        """Store ``mission`` as if it had been uploaded (no messages), in the form the firmware
        keeps it.

        Raises:
            ValueError: the firmware would refuse an item (naming it, the field and the result).
        """
        wire = mission_to_wire(
            mission, self.flavour, target_system=self.system_id, target_component=self.component_id
        )
        items = [wire_item_of(message) for message in wire]
        sent = list(items)
        mission_type = int(mission.mission_type)
        home_slot = self.flavour is Flavour.ARDUPILOT and mission_type == MISSION
        if home_slot and mission.home is None:
            items[0] = self.engine.home or DEFAULT_HOME
        first = 1 if home_slot else 0
        for seq in range(first, len(items)):
            refused = firmware.refusal(items[seq], self.target, mission_type)
            if refused is not None:
                raise ValueError(
                    f"item {seq}: {self.target.describe()} refuses its {refused.field} "
                    f"(MAV_MISSION_{refused.result_name}: {refused.why})"
                )
            items[seq] = firmware.stored(items[seq], self.target, mission_type)
        self.engine.load(mission_type, items, sent)

    def kept(self, mission: Mission) -> Mission:
        """``mission`` as this autopilot stores it (what ``mission()`` returns after its upload)."""
        return stored_mission(mission, self.target, self.flavour)

    def set_home(self, home: WireItem) -> None:
        """Move the vehicle's home (ArduPilot reads it back at seq 0; HOME_POSITION reports it)."""
        self.engine.home = home

    def load_items(self, mission_type: int, items: Sequence[WireItem]) -> None:
        """Store raw wire items (seq 0 first) as if they had been uploaded."""
        self.engine.load(mission_type, items)

    # ---- driving ----------------------------------------------------------------------------

    def next_wakeup(self) -> float:
        """When ``tick()`` next has something to do (clock seconds)."""
        times = [self._next_heartbeat, self.engine.next_deadline(), self.streams.next_wakeup()]
        if self.flight is not None:
            times += [self.flight.next_wakeup(), self.positions.next_wakeup()]
        return min(t for t in times if t is not None)

    def tick(self) -> None:
        """Run the timers: streamed messages and the engine's retries and timeouts."""
        now = self.clock.monotonic()
        if now >= self._next_heartbeat:
            self._next_heartbeat = max(self._next_heartbeat + self.heartbeat_period_s, now)
            self.ports.tick()
            for index in range(len(self.ports)):
                self.ports.send_on(index, self._heartbeat())
        for index in self.streams.due(now):
            self.ports.send_on(index, mission_current(self.engine, self.flavour))
        self._emit(self.engine.poll(now))
        if self.flight is not None:
            self._fly(now)

    def _fly(self, now: float) -> None:
        flight = self.flight
        assert flight is not None
        flight.step(now)
        outbox, flight.outbox = flight.outbox, []
        for message in outbox:
            for index in range(len(self.ports)):
                self.ports.send_on(index, message)
        due = self.positions.due(now)
        if due:
            position = flight.position_message(int(now * 1000))
            for index in due:
                self.ports.send_on(index, position)

    def feed(self, link_index: int, data: bytes) -> None:
        """Handle bytes received on ``links[link_index]`` (any framing, bad bytes included)."""
        for message, frame in self.ports.receive(link_index, data):
            if (message.src_system, message.src_component) == (self.system_id, self.component_id):
                continue  # our own traffic echoed back by a router
            if self.router is not None:
                for port in self.router.forward_to(link_index, message):
                    self.ports.write(port, frame)
            self._dispatch(link_index, message)

    # ---- inbound ------------------------------------------------------------------------------

    def _dispatch(self, link: int, message: Message) -> None:
        peer = Peer(link, message.src_system, message.src_component)
        if self.ports.heard(peer, message.mavlink_version) and isinstance(self.engine, ArduPilotEngine):
            self.engine.mavlink1_peers = set(self.ports.mavlink1_peers)
        if peer not in self._peers:
            self._peers.add(peer)
            log.info("new peer %s", peer)
            self.ports.send(peer, self._heartbeat())
        for component in self._components:
            if is_for(message, self.system_id, component):
                break
        else:
            return
        if isinstance(message, CommandLong):
            self._command(peer, message)
            return
        if isinstance(message, OtherMessage) and message.name in PARAM_MESSAGES:
            for reply in self.params.answer(message):
                self.ports.send(peer, reply)
            return
        if isinstance(message, OtherMessage) and message.name == "MISSION_SET_CURRENT":
            self._mission_set_current(peer, int_field(message, "seq"))
            return
        if isinstance(message, OtherMessage) and message.name == "REQUEST_DATA_STREAM":
            for streams in (self.streams, self.positions):
                streams.request_data_stream(
                    peer.link, int_field(message, "req_stream_id"), int_field(message, "req_message_rate"),
                    int_field(message, "start_stop"), self.clock.monotonic(),
                )  # fmt: skip
            return
        if isinstance(message, OtherMessage) and message.name == "SET_MODE" and self.flight is not None:
            self.flight.set_mode(int_field(message, "custom_mode"))  # no answer but the next HEARTBEAT
            return
        event = event_of(peer, message)
        if event is not None:
            self._emit(self.engine.handle(event, self.clock.monotonic()))

    def _command(self, peer: Peer, cmd: CommandLong) -> None:
        """Answer a COMMAND_LONG as the firmware does (params cast as ``float_to_uint`` casts).

        * REQUEST_MESSAGE: ArduPilot (``GCS_MAVLINK::handle_command_request_message``) ACKs
          ACCEPTED for any message it knows and sends the message afterwards (deferred), or
          nothing at all for HOME_POSITION while home is not set (``send_home_position``);
          FAILED for an id it does not know. PX4
          (``MavlinkReceiver::handle_request_message_command``) sends the message first, then
          ACCEPTED, or DENIED when nothing was sent (no home, unknown id).
        * GET_HOME_POSITION: ArduPilot (``handle_command_get_home_position``) answers FAILED
          without a home, else sends HOME_POSITION, then ACCEPTED; PX4 treats it as
          REQUEST_MESSAGE(242).
        """
        result = MAV_RESULT_UNSUPPORTED
        before: list[Message] = []
        after: list[Message] = []
        param1 = cmd.params[0]
        flown = self.flight.command(cmd.command, cmd.params) if self.flight is not None else None
        if flown is not None:
            self.ports.send(
                peer,
                CommandAck(command=cmd.command, result=flown, target_system=peer.sysid, target_component=peer.compid),
            )
            return
        wanted = float_to_uint(param1)
        px4 = self.flavour is Flavour.PX4
        if cmd.command == CMD_GET_HOME_POSITION:
            cmd_wanted: int | None = MSG_HOME_POSITION
        elif cmd.command == CMD_REQUEST_MESSAGE:
            cmd_wanted = wanted & 0xFFFF if px4 else wanted
        else:
            cmd_wanted = None
        if cmd.command == CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            result, after = MAV_RESULT_ACCEPTED, [autopilot_version(self.capabilities)]
        elif cmd_wanted is not None:
            reply = self._requested(cmd_wanted)
            if px4:
                before = [] if reply is None else [reply]
                result = MAV_RESULT_ACCEPTED if reply is not None else MAV_RESULT_DENIED
            elif cmd.command == CMD_GET_HOME_POSITION:
                before = [] if reply is None else [reply]
                result = MAV_RESULT_ACCEPTED if reply is not None else MAV_RESULT_FAILED
            else:
                known = cmd_wanted in _KNOWN_MESSAGES
                after = [] if reply is None else [reply]
                result = MAV_RESULT_ACCEPTED if known else MAV_RESULT_FAILED
        elif cmd.command == CMD_DO_SET_MISSION_CURRENT:
            result = self._do_set_mission_current(peer, param1)
            if result == MAV_RESULT_ACCEPTED and self.flavour is Flavour.ARDUPILOT:
                # send_message(MSG_CURRENT_WAYPOINT): deferred, so after the COMMAND_ACK
                after.append(mission_current(self.engine, self.flavour))
        elif cmd.command == CMD_SET_MESSAGE_INTERVAL:
            streams = self.positions if wanted == MSG_GLOBAL_POSITION_INT else self.streams
            accepted = streams.set_message_interval(peer.link, wanted, cmd.params[1], self.clock.monotonic())
            result = MAV_RESULT_ACCEPTED if accepted else MAV_RESULT_FAILED
        for reply in before:
            self.ports.send(peer, reply)
        self.ports.send(
            peer,
            CommandAck(
                command=cmd.command, result=result, target_system=peer.sysid, target_component=peer.compid
            ),
        )
        for reply in after:
            self.ports.send(peer, reply)

    def _requested(self, message_id: int) -> Message | None:
        """The message MAV_CMD_REQUEST_MESSAGE asks for, or None (unknown, or no home yet)."""
        if message_id == MSG_AUTOPILOT_VERSION:
            return autopilot_version(self.capabilities)
        if message_id == MSG_HOME_POSITION:
            return home_position(self.engine) if self.home_set else None
        if message_id == MSG_HEARTBEAT:
            return self._heartbeat()
        if message_id == MSG_MISSION_CURRENT:
            return mission_current(self.engine, self.flavour)
        return None

    def _do_set_mission_current(self, peer: Peer, param1: float) -> int:
        """MAV_CMD_DO_SET_MISSION_CURRENT: each firmware's answer (a MAV_RESULT)."""
        if self.flavour is Flavour.PX4:
            seq = -1 if param1 == -1.0 else float_to_uint(param1, 16)  # -1: keep the current item
            return MAV_RESULT_ACCEPTED if self._px4_set_current(peer, seq) else MAV_RESULT_DENIED
        # GCS_MAVLINK::handle_command_do_set_mission_current: seq = (uint32_t)param1, cast as the
        # flight controller casts it (``float_to_uint``: -1 and NaN become 0; SITL on x86 makes
        # -1 65535 instead, which is_valid_index refuses with DENIED), then a uint16 index.
        seq = float_to_uint(param1, 16)
        if seq >= self.engine.count(MISSION):
            return MAV_RESULT_DENIED
        if not self._ardupilot_set_current(seq):
            return MAV_RESULT_FAILED
        return MAV_RESULT_ACCEPTED

    def _ardupilot_set_current(self, seq: int) -> bool:
        """AP_Mission::set_current_cmd while stopped: 0 means 1, then the next NAV command."""
        if self.flight is not None:
            return self.flight.set_current(seq)  # AP_Mission::set_current_cmd, running or not
        items = self.engine.items(MISSION)
        if len(items) <= 1:
            return False  # only home: "_cmd_total == 1"
        for index in range(max(seq, 1), len(items)):
            command = items[index].command
            if command <= _NAV_LAST or command == _NAV_SET_YAW_SPEED:
                self.engine.current_seq = index
                return True
        return False

    def _mission_set_current(self, peer: Peer, seq: int) -> None:
        """MISSION_SET_CURRENT: no ACK exists; success answers MISSION_CURRENT."""
        if self.flavour is Flavour.PX4:
            self._px4_set_current(peer, seq)
            return
        if self._ardupilot_set_current(seq):
            # handle_mission_set_current echoes the seq asked for, "even if ArduPilot never
            # actually holds that as a sequence number (e.g. packet.seq==0)".
            current = mission_current(self.engine, self.flavour)
            self.ports.send(peer, replace(current, seq=seq))

    def _px4_set_current(self, peer: Peer, seq: int) -> bool:
        count = self.engine.count(MISSION)
        if seq < 0:
            return True  # -1: keep the current item (MAV_CMD_DO_SET_MISSION_CURRENT)
        if seq >= count:
            self.ports.send(peer, StatusText(severity=4, text="Mission set current: not in list"))
            return False
        if self.flight is not None:
            self.flight.set_current(seq)  # the navigator retargets at once in Mission mode
        self.engine.current_seq = seq
        for index in range(len(self.ports)):
            self.ports.send_on(index, mission_current(self.engine, self.flavour))
        return True

    # ---- outbound -----------------------------------------------------------------------------

    def _heartbeat(self) -> Message:
        custom_mode = self.flight.custom_mode if self.flight is not None else 0
        return heartbeat(self.flavour, armed=self.armed, vehicle=self.vehicle, custom_mode=custom_mode)

    def _emit(self, events: list[Outgoing]) -> None:
        for event in events:
            if isinstance(event, TextOut):
                text = StatusText(severity=int(event.severity), text=event.text)
                if event.peer is None:
                    for index in range(len(self.ports)):
                        self.ports.send_on(index, text)
                else:
                    self.ports.send(event.peer, text)
            else:
                self.ports.send(event.peer, self._message_of(event))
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
            return wire_message_of(event.item, event.seq, event.mission_type, legacy=event.legacy, **target)
        return MissionAck(
            result=event.result, mission_type=event.mission_type, opaque_id=event.opaque_id, **target
        )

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
