"""What the mock autopilot says about itself: HEARTBEAT, MISSION_CURRENT, AUTOPILOT_VERSION, home.

Layer: testing (pure). Imports the pure ``mavlink.messages`` and the mock's engines' types.

* HEARTBEAT: the vehicle's MAV_TYPE (QUADROTOR, FIXED_WING, GROUND_ROVER) and
  MAV_AUTOPILOT_ARDUPILOTMEGA or _PX4, in standby, with MAV_MODE_FLAG_SAFETY_ARMED in
  ``base_mode`` while armed (which is what a companion reads to know whether it may touch the
  mission).
* MISSION_CURRENT as each firmware fills it: ArduPilot (``GCS_MAVLINK::send_mission_current``)
  ``total`` without home, ``mission_state`` (NO_MISSION with no item beyond home, NOT_STARTED
  or ACTIVE), ``mission_mode`` 0, no plan ids; PX4 (``MavlinkMissionManager::send_mission_current``)
  ``total`` (65535 for none) and the three plan ids, no ``mission_state``.
* AUTOPILOT_VERSION: the capability bits MAVSDK checks (MISSION_INT above all).
"""

from __future__ import annotations

from ..firmware import Vehicle
from ..mavlink.messages import (
    AutopilotVersion,
    Heartbeat,
    MavAutopilot,
    Message,
    MissionCurrent,
    OtherMessage,
)
from .autopilot_ardupilot import DEFAULT_HOME, ArduPilotEngine
from .autopilot_items import Flavour
from .autopilot_storage import MISSION, Engine

__all__ = [
    "CAPABILITIES",
    "MAV_MODE_FLAG_SAFETY_ARMED",
    "autopilot_version",
    "heartbeat",
    "home_position",
    "mission_current",
]

MAV_TYPE_QUADROTOR = 2
MAV_STATE_STANDBY = 3
MAV_STATE_ACTIVE = 4
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_SAFETY_ARMED = 128
CAPABILITIES = 4 | 8 | 8192 | 16384 | 32768  # MISSION_INT, COMMAND_INT, MAVLINK2, FENCE, RALLY
MISSION_STATE_UNKNOWN, MISSION_STATE_NO_MISSION, MISSION_STATE_NOT_STARTED, MISSION_STATE_ACTIVE = 0, 1, 2, 3
UINT16_MAX = 0xFFFF


def heartbeat(flavour: Flavour, *, armed: bool, vehicle: Vehicle | None = None, custom_mode: int = 0) -> Heartbeat:
    """The autopilot's HEARTBEAT (armed: SAFETY_ARMED set and MAV_STATE_ACTIVE; the flight mode
    in ``custom_mode``, ``firmware.modes``)."""
    autopilot = MavAutopilot.ARDUPILOTMEGA if flavour is Flavour.ARDUPILOT else MavAutopilot.PX4
    base_mode = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED
    return Heartbeat(
        type=MAV_TYPE_QUADROTOR if vehicle is None else vehicle.mav_type,
        autopilot=int(autopilot),
        base_mode=base_mode | (MAV_MODE_FLAG_SAFETY_ARMED if armed else 0),
        custom_mode=custom_mode,
        system_status=MAV_STATE_ACTIVE if armed else MAV_STATE_STANDBY,
    )


def mission_current(engine: Engine, flavour: Flavour) -> MissionCurrent:
    """MISSION_CURRENT as each firmware streams it."""
    count = engine.count(MISSION)
    if flavour is Flavour.ARDUPILOT:
        total = max(count - 1, 0)  # excludes home, which ArduPilot stores at seq 0
        ids = (0, 0, 0)
        running = isinstance(engine, ArduPilotEngine) and engine.mission_running
        if total == 0:
            state = MISSION_STATE_NO_MISSION  # !mission.present()
        else:
            state = MISSION_STATE_ACTIVE if running else MISSION_STATE_NOT_STARTED
    else:
        total = count if count else UINT16_MAX
        ids = (engine.opaque_id(0), engine.opaque_id(1), engine.opaque_id(2))
        state = MISSION_STATE_UNKNOWN  # PX4's send_mission_current fills no mission_state
    return MissionCurrent(
        seq=max(engine.current_seq, 0),
        total=total,
        mission_state=state,
        mission_id=ids[0],
        fence_id=ids[1],
        rally_points_id=ids[2],
    )


def autopilot_version(capabilities: int) -> AutopilotVersion:
    """AUTOPILOT_VERSION: ArduPilot 4.5.0 official, with ``capabilities``."""
    return AutopilotVersion(
        capabilities=capabilities,
        flight_sw_version=(4 << 24) | (5 << 16) | (0 << 8) | 255,
        vendor_id=0x1209,
        product_id=0x5740,
        uid=0x5155_4943_4B4E_4156,  # "QUICKNAV"
    )


def home_position(engine: Engine) -> Message:
    """HOME_POSITION: ArduPilot's vehicle home, or SITL's default."""
    home = engine.home or DEFAULT_HOME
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
