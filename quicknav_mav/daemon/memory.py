"""Give back what a rewrite left behind, once it is over.

Layer: edge (daemon). A rewrite of a long mission builds many short-lived objects (the planner's
graphs, the flight model's samples, the read-back's copies); CPython keeps the memory they used
in its own arenas and glibc's heap after they are freed, so the idle daemon's resident memory
stayed at its peak. After each check that rewrote, a full collection frees the cycles at once
and ``malloc_trim`` returns the free heap pages to the system (glibc only; elsewhere it is
skipped). Measured in docs/performance.md ("Idle daemon"); it runs after the upload, never
during a transfer.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
from functools import cache

__all__ = ["release_memory"]


@cache
def _malloc_trim() -> ctypes._NamedFuncPointer | None:
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        trim = ctypes.CDLL(name).malloc_trim
    except (OSError, AttributeError):  # not glibc (musl, macOS)
        return None
    trim.argtypes = [ctypes.c_size_t]
    trim.restype = ctypes.c_int
    return trim


def release_memory() -> None:
    """A full garbage collection, then the free heap back to the system where glibc allows."""
    gc.collect()
    trim = _malloc_trim()
    if trim is not None:
        trim(0)
