"""Record the flying mock's track to a file: CSV or a ``.tlog`` of GLOBAL_POSITION_INT.

Layer: testing. Writes through the formats adapter (``formats.track``, the atomic writer) and
the tlog writer (``mavlink.tlog``); nothing else opens files.

* ``.csv``: ``formats.track`` rows (time, position, the item flown to, mode, armed).
* ``.tlog``: per sample a GLOBAL_POSITION_INT and, when it changed, a MISSION_CURRENT, from the
  vehicle's ids, with the sample's clock time (on a real clock: Unix microseconds), so that
  ``replay`` and any tlog viewer read it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from ..formats.files import write_text_atomic
from ..formats.track import TrackPoint, dump_track_csv
from ..mavlink.codec import MavCodec
from ..mavlink.messages import MissionCurrent, OtherMessage
from ..mavlink.tlog import TlogWriter
from .autopilot_flight import TrackSample

__all__ = ["track_points", "write_track"]


def track_points(samples: Sequence[TrackSample]) -> tuple[TrackPoint, ...]:
    """The samples as ``formats.track`` points."""
    return tuple(TrackPoint(s.t_s, s.lat_deg, s.lon_deg, s.alt_m, s.seq, s.mode, s.armed) for s in samples)


def write_track(path: str | os.PathLike[str], samples: Sequence[TrackSample], *, system_id: int = 1) -> None:
    """Write ``samples`` to ``path`` (``.tlog`` or, for any other suffix, CSV).

    Raises:
        UserInputError, TlogError: the file cannot be written.
    """
    if os.fspath(path).endswith(".tlog"):
        codec = MavCodec(system_id, 1)
        last_seq: int | None = None
        with TlogWriter(path) as tlog:
            for s in samples:
                stamp = int(s.t_s * 1_000_000)
                fields = {
                    "time_boot_ms": int(s.t_s * 1000) & 0xFFFFFFFF, "lat": round(s.lat_deg * 1e7),
                    "lon": round(s.lon_deg * 1e7), "alt": 0, "relative_alt": round(s.alt_m * 1000),
                    "vx": 0, "vy": 0, "vz": 0, "hdg": 0,
                }  # fmt: skip
                tlog.write(
                    stamp,
                    codec.encode(OtherMessage(name="GLOBAL_POSITION_INT", fields=tuple(fields.items()))),
                )
                if s.seq != last_seq:
                    last_seq = s.seq
                    tlog.write(stamp, codec.encode(MissionCurrent(seq=s.seq, total=0)))
        return
    write_text_atomic(path, dump_track_csv(track_points(samples)))
