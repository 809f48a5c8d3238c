"""The numbers the operator reads: the model's seqs as the mission's source numbers its items.

Layer: core (pure; no I/O).

The model numbers items from 1 after home (seq 0), as ArduPilot, QGroundControl and the
MAVLink wire do. A ``QGC WPL 110`` file without a home row (PX4-style files, MAVProxy fence and
rally lists) numbers its first item 0 in its INDEX column, so its item at model seq N is the
file's row N - 1. A report about such a file that said "leg 1 -> 2" for the file's rows 0 and 1
would send the operator to the wrong rows.

Every text the core writes for the operator formats item numbers through ``shown``. The offset
is a context, like ``decimal.localcontext``: the converter sets it around the rewrite and the
report of one input (``numbered_as``), and nothing else ever does, so the daemon, the MAVLink
client and every other caller keep the model's (the vehicle's) numbering. A context rather than
a parameter because the numbers are written in some eighty messages, many layers below the one
call that knows where the mission came from; the seqs in the data (``from_seq``, ``seq``, JSON
fields) never change, only the texts.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

__all__ = ["WPL_WITHOUT_HOME", "numbered_as", "offset", "shown"]

WPL_WITHOUT_HOME = -1
"""The offset for a ``.waypoints`` file without a home row: its row INDEX is model seq - 1."""

_OFFSET: ContextVar[int] = ContextVar("quicknav_mav_seq_offset", default=0)


def shown(seq: int) -> int:
    """The number the operator's source gives the item at model seq ``seq``."""
    return seq + _OFFSET.get()


def offset() -> int:
    """The offset in effect (0: the model's numbering)."""
    return _OFFSET.get()


@contextmanager
def numbered_as(offset_: int) -> Iterator[None]:
    """Texts written inside the block number items as ``seq + offset_``."""
    token = _OFFSET.set(offset_)
    try:
        yield
    finally:
        _OFFSET.reset(token)
