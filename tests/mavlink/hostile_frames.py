"""A seeded generator of hostile MAVLink datagrams, for the mock autopilot and the daemon.

Each datagram is one of (chosen by the seed):

* random bytes, or random bytes behind a MAVLink start marker;
* a valid frame of a message the mock or the daemon handles, with extreme field values (NaN,
  +-inf, -0.0, the largest floats and integers, zero), wrong or broadcast target ids, from a
  random system and component, packed as MAVLink 1 or MAVLink 2;
* such a frame mutated: a flipped bit (bad CRC), truncated, doubled, a wrong length byte.

``hostile_datagrams(seed, count)`` is deterministic for a seed. Frames are packed by pymavlink
itself (tests may import it; the package keeps it under ``mavlink/``).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Iterator

from pymavlink.dialects.v20 import ardupilotmega as mav

__all__ = ["KINDS", "hostile_datagrams"]

_FLOATS = (math.nan, math.inf, -math.inf, -0.0, 0.0, 1.0, -1.0, 3.4e38, -3.4e38, 1e-45, 242.0, 148.0, 65535.0)
_U8 = (0, 1, 254, 255)
_U16 = (0, 1, 2, 65534, 65535)
_I32 = (0, 1, -1, 2**31 - 1, -(2**31))
_U32 = (0, 1, 2**32 - 1)
_COMMANDS = (512, 520, 410, 224, 400, 176, 0, 65535)  # REQUEST_MESSAGE, CAPABILITIES, GET_HOME...
_MISSION_TYPES = (0, 1, 2, 3, 7, 255)

Builder = Callable[[random.Random], "mav.MAVLink_message"]


def _f(r: random.Random) -> float:
    return r.choice(_FLOATS) if r.random() < 0.8 else r.uniform(-1e6, 1e6)


def _target(r: random.Random) -> tuple[int, int]:
    return r.choice((1, 0, 2, 255)), r.choice((1, 0, 190, 191, 255))


def _command_long(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    params = [_f(r) for _ in range(7)]
    return mav.MAVLink_command_long_message(ts, tc, r.choice(_COMMANDS), r.choice(_U8), *params)


def _item_int(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_item_int_message(
        ts, tc, r.choice(_U16), r.choice((0, 3, 6, 10, 255)), r.choice((16, 177, 20, 22, 5000, 65535)),
        r.choice((0, 1, 2)), r.choice((0, 1, 255)), _f(r), _f(r), _f(r), _f(r), r.choice(_I32), r.choice(_I32),
        _f(r), r.choice(_MISSION_TYPES),
    )  # fmt: skip


def _item_float(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_item_message(
        ts, tc, r.choice(_U16), 3, r.choice((16, 177)), 0, 1, _f(r), _f(r), _f(r), _f(r), _f(r), _f(r), _f(r),
        r.choice(_MISSION_TYPES),
    )  # fmt: skip


def _count(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_count_message(ts, tc, r.choice(_U16), r.choice(_MISSION_TYPES))


def _request(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    if r.random() < 0.5:
        return mav.MAVLink_mission_request_int_message(ts, tc, r.choice(_U16), r.choice(_MISSION_TYPES))
    return mav.MAVLink_mission_request_message(ts, tc, r.choice(_U16), r.choice(_MISSION_TYPES))


def _request_list(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_request_list_message(ts, tc, r.choice(_MISSION_TYPES))


def _ack(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_ack_message(ts, tc, r.choice((0, 1, 5, 13, 15, 255)), r.choice(_MISSION_TYPES))


def _clear(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_clear_all_message(ts, tc, r.choice(_MISSION_TYPES))


def _set_current(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_set_current_message(ts, tc, r.choice(_U16))


def _partial(r: random.Random) -> mav.MAVLink_message:
    ts, tc = _target(r)
    return mav.MAVLink_mission_write_partial_list_message(
        ts, tc, r.choice((-1, 0, 5, 32767, -32768)), r.choice((-1, 0, 5, 32767, -32768)), r.choice(_MISSION_TYPES)
    )


def _heartbeat(r: random.Random) -> mav.MAVLink_message:
    return mav.MAVLink_heartbeat_message(
        r.choice((2, 6, 18, 255)), r.choice((0, 3, 8, 12, 255)), r.choice((0, 128, 255)), r.choice(_U32), r.choice(_U8), 3
    )


def _mission_current(r: random.Random) -> mav.MAVLink_message:
    return mav.MAVLink_mission_current_message(
        r.choice(_U16), r.choice(_U16), r.choice(_U8), r.choice(_U8)
    )


def _statustext(r: random.Random) -> mav.MAVLink_message:
    return mav.MAVLink_statustext_message(r.choice(_U8), bytes(r.randrange(256) for _ in range(50)), 0, 0)


def _home(r: random.Random) -> mav.MAVLink_message:
    return mav.MAVLink_home_position_message(
        r.choice(_I32), r.choice(_I32), r.choice(_I32), _f(r), _f(r), _f(r), [_f(r)] * 4, _f(r), _f(r), _f(r), 0
    )


def _command_ack(r: random.Random) -> mav.MAVLink_message:
    return mav.MAVLink_command_ack_message(r.choice(_COMMANDS), r.choice((0, 2, 3, 4, 255)), 0, 0, *_target(r))


MESSAGES: tuple[Builder, ...] = (
    _command_long, _item_int, _item_float, _count, _request, _request_list, _ack, _clear, _set_current,
    _partial, _heartbeat, _mission_current, _statustext, _home, _command_ack,
)  # fmt: skip
KINDS = ("random", "marker", "valid", "bad_crc", "truncated", "doubled", "bad_length")


def _pack(r: random.Random, message: mav.MAVLink_message) -> bytes:
    packer = mav.MAVLink(None, srcSystem=r.choice((1, 255, 2, 0)), srcComponent=r.choice((1, 190, 0, 255)))
    packer.seq = r.randrange(256)
    return bytes(message.pack(packer, force_mavlink1=r.random() < 0.3))


def hostile_datagrams(seed: int, count: int) -> Iterator[tuple[str, bytes]]:
    """``count`` hostile datagrams, as (kind, bytes); the same for the same seed."""
    r = random.Random(seed)
    for _ in range(count):
        kind = r.choice(KINDS)
        if kind == "random":
            yield kind, bytes(r.randrange(256) for _ in range(r.randrange(1, 300)))
            continue
        if kind == "marker":
            yield kind, bytes([r.choice((0xFD, 0xFE))]) + bytes(r.randrange(256) for _ in range(r.randrange(0, 280)))
            continue
        frame = bytearray(_pack(r, r.choice(MESSAGES)(r)))  # a copy: pack() keeps a view of its buffer
        if kind == "bad_crc":
            at = r.randrange(1, len(frame))
            frame[at] ^= 1 << r.randrange(8)
        elif kind == "truncated":
            del frame[r.randrange(1, len(frame)) :]
        elif kind == "doubled":
            frame = frame + bytes(frame)
        elif kind == "bad_length":
            frame[1] = r.randrange(256)
        yield kind, bytes(frame)
