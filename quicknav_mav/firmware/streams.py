"""When a firmware streams MISSION_CURRENT, and what asking for it with a command does.

Layer: core (firmware). Standard library and ``vehicle``; no I/O, no clock.

* ArduPilot streams MISSION_CURRENT in the EXTENDED_STATUS group, per telemetry port, at the
  port's ``SRn_EXT_STAT`` rate: 0 by default on Copter, Heli and Blimp, 1 Hz on Plane and Rover
  (``libraries/GCS_MAVLink/GCS_MAVLink_Parameters.cpp``, ``AP_MAV_DEFAULT_STREAM_RATE_EXT_STAT``,
  ``STREAM_EXTENDED_STATUS_msgs`` holds ``MSG_CURRENT_WAYPOINT``). A ground station usually asks
  for its own port's streams; a companion on another port gets nothing unless it asks too.
  ``MAV_CMD_SET_MESSAGE_INTERVAL`` (``GCS_MAVLINK::set_message_interval``) sets one message's
  interval on the port it came in on; ``REQUEST_DATA_STREAM`` (``handle_request_data_stream``)
  sets a whole group's rate there (no answer; MAV_DATA_STREAM_ALL sets every group).
* PX4 sends MISSION_CURRENT once a second on every link from its mission manager
  (``MavlinkMissionManager::send``, a 1 Hz ``_slow_rate_limiter``); it has no stream of that
  name, so SET_MESSAGE_INTERVAL for it fails (``MavlinkReceiver::set_message_interval`` finds no
  stream), and REQUEST_DATA_STREAM is ignored ("deprecated, please use SET_MESSAGE_INTERVAL").
* GLOBAL_POSITION_INT follows the same rules on ArduPilot in the POSITION group (``SRn_POSITION``:
  ``AP_MAV_DEFAULT_STREAM_RATE_POSITION`` 0 on Copter, 1 Hz on Plane and Rover). PX4 streams it
  at 5 Hz on a normal link (``Mavlink::configure_streams_to_default``, MAVLINK_MODE_NORMAL) and
  takes SET_MESSAGE_INTERVAL for it (a real stream).
"""

from __future__ import annotations

from .vehicle import Firmware, Vehicle

__all__ = [
    "GLOBAL_POSITION_INT_ID",
    "MAV_DATA_STREAM_ALL",
    "MAV_DATA_STREAM_EXTENDED_STATUS",
    "MAV_DATA_STREAM_POSITION",
    "MISSION_CURRENT_ID",
    "default_position_interval_ms",
    "default_mission_current_interval_ms",
    "interval_from_data_stream",
    "interval_from_set_message_interval",
    "position_interval_from_data_stream",
    "position_interval_from_set_message_interval",
]

MISSION_CURRENT_ID = 42
GLOBAL_POSITION_INT_ID = 33
MAV_DATA_STREAM_ALL = 0
MAV_DATA_STREAM_EXTENDED_STATUS = 2
MAV_DATA_STREAM_POSITION = 6
_MAX_INTERVAL_MS = 60000


def default_mission_current_interval_ms(vehicle: Vehicle) -> int:
    """MISSION_CURRENT's interval on a port nobody asked anything of; 0 means not sent."""
    if vehicle is Vehicle.COPTER:
        return 0  # AP_MAV_DEFAULT_STREAM_RATE_EXT_STAT 0 (Copter, Heli, Blimp)
    return 1000  # Plane and Rover: 1 Hz; PX4: its mission manager's 1 Hz


def interval_from_set_message_interval(vehicle: Vehicle, message_id: int, interval_us: float) -> int | None:
    """The new interval (ms, 0 = off) MAV_CMD_SET_MESSAGE_INTERVAL sets, or None if it fails.

    ArduPilot (``set_message_interval``): 0 restores the default, -1 stops, under 1 ms is 1 ms,
    above 60 s is 60 s. PX4 has no MISSION_CURRENT stream to configure: it fails.
    """
    if vehicle.firmware is Firmware.PX4 or message_id != MISSION_CURRENT_ID:
        return None
    requested = int(interval_us)
    if requested == 0:
        return default_mission_current_interval_ms(vehicle)
    if requested == -1:
        return 0
    if requested < 1000:
        return 1
    if requested > _MAX_INTERVAL_MS * 1000:
        return _MAX_INTERVAL_MS
    return requested // 1000


def interval_from_data_stream(vehicle: Vehicle, stream_id: int, rate_hz: int, start_stop: int) -> int | None:
    """MISSION_CURRENT's interval (ms, 0 = off) after REQUEST_DATA_STREAM, or None if unchanged.

    Only EXTENDED_STATUS and ALL hold MISSION_CURRENT; ``start_stop`` 0 stops the group, 1 sets
    ``rate_hz`` (``get_interval_for_stream``: 1000 / rate, capped at 60 s); anything else is
    ignored. PX4 ignores the message.
    """
    if vehicle.firmware is not Firmware.ARDUPILOT:
        return None
    if stream_id not in (MAV_DATA_STREAM_ALL, MAV_DATA_STREAM_EXTENDED_STATUS) or start_stop not in (0, 1):
        return None
    rate = rate_hz if start_stop == 1 else 0
    if rate <= 0:
        return 0
    return min(1000 // rate, _MAX_INTERVAL_MS)


def default_position_interval_ms(vehicle: Vehicle) -> int:
    """GLOBAL_POSITION_INT's interval on a port nobody asked anything of; 0 means not sent."""
    if vehicle.firmware is Firmware.PX4:
        return 200  # configure_stream_local("GLOBAL_POSITION_INT", 5.0f)
    return 0 if vehicle is Vehicle.COPTER else 1000


def position_interval_from_set_message_interval(vehicle: Vehicle, interval_us: float) -> int | None:
    """GLOBAL_POSITION_INT's new interval (ms, 0 = off) after MAV_CMD_SET_MESSAGE_INTERVAL.

    The same arithmetic as ``interval_from_set_message_interval`` (0 restores the default, -1
    stops), on both firmwares: PX4 has a stream of that name.
    """
    requested = int(interval_us)
    if requested == 0:
        return default_position_interval_ms(vehicle)
    if requested == -1:
        return 0
    if requested < 1000:
        return 1
    return min(requested // 1000, _MAX_INTERVAL_MS)


def position_interval_from_data_stream(vehicle: Vehicle, stream_id: int, rate_hz: int, start_stop: int) -> int | None:
    """GLOBAL_POSITION_INT's interval after REQUEST_DATA_STREAM (POSITION or ALL), or None."""
    if vehicle.firmware is not Firmware.ARDUPILOT:
        return None
    if stream_id not in (MAV_DATA_STREAM_ALL, MAV_DATA_STREAM_POSITION) or start_stop not in (0, 1):
        return None
    rate = rate_hz if start_stop == 1 else 0
    return 0 if rate <= 0 else min(1000 // rate, _MAX_INTERVAL_MS)
