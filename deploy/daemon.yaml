# quicknav-mav daemon: example configuration (docs/daemon.md lists every key).
# Install as /etc/quicknav-mav/daemon.yaml; relative paths are relative to this file.
# Every key is also a flag (--poll-interval for poll_interval); flags win over this file.

# The autopilot's companion port. A Raspberry Pi on TELEM2 of a Pixhawk:
connect: serial:/dev/ttyAMA0:921600
# Behind mavlink-router instead (then the daemon also sees the ground station's uploads):
# connect: udpin:127.0.0.1:14551

# Known obstacles (one or more YAML files), and/or the vehicle's own fence exclusion zones.
obstacles:
  - obstacles.yaml
obstacles_from_fence: false

planner: quicknav        # quicknav (the paper's algorithm) or shortest
# altitude: 10           # avoidance waypoints, metres above home, or "leg" to follow each leg.
                         # Unset: 10 m, but a detour more than max_descent below its leg (a plane
                         # at 100 m) or off a terrain-following leg is left alone and reported.
max_descent: 10          # with altitude unset: how far below its leg a detour may fly, metres
clearance: 2             # metres added around every obstacle (>= the waypoint radius)

# Geofence: the vehicle's FENCE list is read at every check, and a rewrite that would leave it is
# never uploaded. Unset: policy error, rule all on ArduPilot and any on PX4, and a vehicle that
# cannot send its fence (a MAVLink 1 link) is rewritten without the check. Set either key (quote
# it: YAML reads a bare off/no as false) to make the check required.
# fence_policy: error    # error | warn | strict (as quicknav-mav convert --fence-policy)
# fence_rule: auto       # auto | all (ArduPilot) | any (PX4; ArduPilot with FENCE_OPTIONS union)

poll_interval: 5         # fallback check (MISSION_COUNT; the list when it changed), seconds
# full_poll_interval: 15 # full download-and-compare where there is no plan id (ArduPilot), seconds; unset: every third poll
idle: 0.5                # quiet time on the mission protocol before reading, seconds
busy_retry: 0.2          # a read refused with DENIED (a ground station uploading) is tried again this soon, s
allow_armed: false       # never touch the mission of an armed vehicle
# once_timeout: 60       # with --once: give up (status 3) after this many seconds
# state_dir: /var/lib/quicknav-mav   # the upload journal; default: systemd's StateDirectory
dry_run: false           # true: only report what would be uploaded

sysid: 1                 # a companion computer shares the vehicle's system id
compid: 191              # MAV_COMP_ID_ONBOARD_COMPUTER

# MAVLink 2 signing (the same key as the autopilot's; keep the file mode 0600):
# signing_key: /etc/quicknav-mav/signing.key
# require_signing: true
# signing_state: /var/lib/quicknav-mav/signing-timestamp
# link_id: 0
