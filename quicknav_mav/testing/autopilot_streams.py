"""When the mock autopilot sends MISSION_CURRENT on each port: the firmware's stream rules.

Layer: testing (pure). Imports the firmware model's ``streams`` facts; time comes in as ``now``.

Every port starts at the vehicle's default interval (``firmware.streams``: nothing on Copter,
1 Hz on Plane, Rover and PX4) and keeps its own: MAV_CMD_SET_MESSAGE_INTERVAL and
REQUEST_DATA_STREAM change only the port they came in on, as ArduPilot's per-channel stream
rates do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..firmware import Vehicle, streams

__all__ = ["MissionCurrentStreams", "PositionStreams"]


@dataclass(slots=True)
class MissionCurrentStreams:
    """MISSION_CURRENT's interval and next due time per port.

    Args:
        vehicle: decides the default interval and how requests are answered.
        ports: how many telemetry ports.
        now: the clock reading at start.
    """

    vehicle: Vehicle
    ports: int
    now: float
    intervals_ms: list[int] = field(init=False)
    _due: list[float] = field(init=False)

    def __post_init__(self) -> None:
        default = self._default_ms()
        self.intervals_ms = [default] * self.ports
        self._due = [self.now] * self.ports

    def _default_ms(self) -> int:
        return streams.default_mission_current_interval_ms(self.vehicle)

    def _from_interval(self, message_id: int, interval_us: float) -> int | None:
        return streams.interval_from_set_message_interval(self.vehicle, message_id, interval_us)

    def _from_data_stream(self, stream_id: int, rate_hz: int, start_stop: int) -> int | None:
        return streams.interval_from_data_stream(self.vehicle, stream_id, rate_hz, start_stop)

    def set_interval(self, port: int, interval_ms: int, now: float) -> None:
        """Send every ``interval_ms`` from now on (0: stop)."""
        self.intervals_ms[port] = interval_ms
        self._due[port] = now + interval_ms / 1000.0

    def due(self, now: float) -> list[int]:
        """The ports whose MISSION_CURRENT is due now (their next one is scheduled)."""
        out: list[int] = []
        for port, interval_ms in enumerate(self.intervals_ms):
            if interval_ms > 0 and now >= self._due[port]:
                self._due[port] = max(self._due[port] + interval_ms / 1000.0, now)
                out.append(port)
        return out

    def next_wakeup(self) -> float | None:
        """When ``due`` next returns a port (None: nothing streams)."""
        times = [due for due, ms in zip(self._due, self.intervals_ms, strict=True) if ms > 0]
        return min(times, default=None)

    def set_message_interval(self, port: int, message_id: int, interval_us: float, now: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL on ``port``: True if the firmware accepts it."""
        interval_ms = self._from_interval(message_id, interval_us)
        if interval_ms is None:
            return False
        self.set_interval(port, interval_ms, now)
        return True

    def request_data_stream(self, port: int, stream_id: int, rate_hz: int, start_stop: int, now: float) -> None:
        """REQUEST_DATA_STREAM on ``port`` (no answer, as on the firmware)."""
        interval_ms = self._from_data_stream(stream_id, rate_hz, start_stop)
        if interval_ms is not None:
            self.set_interval(port, interval_ms, now)


@dataclass(slots=True)
class PositionStreams(MissionCurrentStreams):
    """GLOBAL_POSITION_INT's interval and next due time per port (the flying mock's position)."""

    def _default_ms(self) -> int:
        return streams.default_position_interval_ms(self.vehicle)

    def _from_interval(self, message_id: int, interval_us: float) -> int | None:
        if message_id != streams.GLOBAL_POSITION_INT_ID:
            return None
        return streams.position_interval_from_set_message_interval(self.vehicle, interval_us)

    def _from_data_stream(self, stream_id: int, rate_hz: int, start_stop: int) -> int | None:
        return streams.position_interval_from_data_stream(self.vehicle, stream_id, rate_hz, start_stop)
