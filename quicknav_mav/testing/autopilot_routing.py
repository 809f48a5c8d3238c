"""Routing between the mock autopilot's ports, as ArduPilot's ``MAVLink_routing.cpp`` does it.

Layer: testing (pure). Imports the pure ``mavlink.messages`` only: no I/O, no clock.

A flight controller with a ground station on one telemetry port and a companion computer on
another forwards traffic between them. ArduPilot's rules (``MAVLink_routing::check_and_forward``,
``learn_route``, ``handle_heartbeat``), which ``Router`` follows:

* **Learn** which (sysid, compid) speaks on which port, from every message received (never our
  own ids, never sysid 0). One pair may be heard on several ports.
* **Never back**: nothing is forwarded to the port it came from, nor twice to one port.
* **RADIO and RADIO_STATUS** are never forwarded (the radio on that port injected them).
* **HEARTBEAT** goes to every other port except those where that sender is known to live.
* **Targeted at us only** (target_system = ours and target_component = ours): processed here,
  not forwarded. So a ground station's MISSION_COUNT, items and requests addressed to the
  autopilot never reach the companion, and the autopilot's own answers go only to the link the
  request came on (``MockAutopilot`` sends them there).
* **Targeted at someone else**: forwarded to every port with a route to that system and
  component; a message to a component of *our* system that we are not (the companion, 1/191)
  goes only to ports where that component was heard.
* **Broadcast** (target_system 0, or a message without targets such as STATUSTEXT): forwarded
  to every port with any known route, and processed here too. A target_component of 0 for
  our system is a broadcast to our components: it goes to every port where one of them lives.

Not imitated: private channels (``MAV_OPT_PRIVATE``), the route table's size limit (64), and
the per-port transmit-space check.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..mavlink.messages import Heartbeat, Message, OtherMessage

__all__ = ["Router", "targets_of"]

MSG_RADIO_STATUS = "RADIO_STATUS"
MSG_RADIO = "RADIO"
_NOT_FORWARDED = frozenset({MSG_RADIO_STATUS, MSG_RADIO})


def targets_of(message: Message) -> tuple[int, int] | None:
    """(target_system, target_component), or None for a message that carries no target.

    A message with only a target_system (a few do) has target_component 0.
    """
    if isinstance(message, OtherMessage):
        system, component = message.get("target_system"), message.get("target_component")
    else:
        system = getattr(message, "target_system", None)
        component = getattr(message, "target_component", None)
    if not isinstance(system, int):
        return None
    return system, component if isinstance(component, int) else 0


@dataclass(slots=True)
class Router:
    """Decides where a received message is forwarded, from the routes learnt so far.

    Args:
        system_id: the autopilot's system id.
        component_id: the autopilot's component id.
        ports: how many ports there are.
    """

    system_id: int
    component_id: int
    ports: int
    routes: set[tuple[int, int, int]] = field(default_factory=set)
    """Learnt routes: (port, sysid, compid)."""
    forwarded: int = 0
    """Messages forwarded so far (counted once per port they were sent to)."""

    def learn(self, port: int, message: Message) -> None:
        """Remember that ``message``'s sender lives behind ``port``."""
        sender = (message.src_system, message.src_component)
        if message.src_system == 0 or sender == (self.system_id, self.component_id):
            return
        self.routes.add((port, *sender))

    def forward_to(self, port: int, message: Message) -> list[int]:
        """The ports ``message`` (received on ``port``) is forwarded to, in port order."""
        if (message.src_system, message.src_component) == (self.system_id, self.component_id):
            return []  # our own traffic looped back by a misconfigured radio
        self.learn(port, message)
        if isinstance(message, OtherMessage) and message.name in _NOT_FORWARDED:
            return []
        if isinstance(message, Heartbeat):
            sender_ports = {
                p for p, s, c in self.routes if (s, c) == (message.src_system, message.src_component)
            }
            return self._count([p for p in range(self.ports) if p != port and p not in sender_ports])
        targets = targets_of(message)
        system, component = (0, 0) if targets is None else targets
        broadcast_system = system == 0
        broadcast_component = component == 0
        ours = system == self.system_id
        if ours and component == self.component_id:
            return []  # for us alone
        chosen: set[int] = set()
        for route_port, route_system, route_component in self.routes:
            if route_port == port:
                continue
            if broadcast_system or (
                system == route_system and (broadcast_component or component == route_component or not ours)
            ):
                chosen.add(route_port)
        return self._count(sorted(chosen))

    def _count(self, ports: list[int]) -> list[int]:
        self.forwarded += len(ports)
        return ports
