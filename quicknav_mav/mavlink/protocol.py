"""The mission protocol without I/O: upload, download and clear as state machines (h11 style).

Layer: adapters (mavlink). Pure: no pymavlink, no sockets, no clock, no logging of its own.

How a machine is driven (``client.MissionClient`` does exactly this)::

    machine = UploadMachine(wire_items, mission_type, config=TransferConfig())
    step = machine.start(now)
    while not step.done:
        send every message in step.send
        wait for a message until step.deadline
        step = machine.handle(message, now)   # or machine.handle(TIMEOUT, now) at the deadline
    if step.error: raise step.error

Every call returns a ``Step``: the messages to send, the next deadline (monotonic seconds, None
when finished), progress ``(done, total)``, and, when finished, either success or the typed
error. A machine never raises for anything the peer does; it raises ``LocalProtocolError`` only
when driven wrongly (a call before ``start`` or after it finished). Peer misbehaviour ends the
transfer with a ``RemoteProtocolError``: ``TransferTimeout`` when the retries are spent,
``MissionResultError`` (``UploadRejected`` for an upload) for a MISSION_ACK with an error
result, plain ``RemoteProtocolError`` for a protocol violation (an ACK before the last item, a
request beyond the count, a count that changes mid-download).

Messages for another mission type, and every message a state has no use for, are ignored. The
rules of each machine are in the header comment of ``upload.py`` and ``download.py``, next to
their transition tables.
"""

from __future__ import annotations

from .download import ClearMachine, DownloadMachine
from .protocol_base import (
    RESULT_TEXT,
    TIMEOUT,
    Machine,
    RetryTimer,
    State,
    Step,
    Timeout,
    TransferConfig,
    mission_result_error,
    type_name,
)
from .upload import UploadMachine

__all__ = [
    "ClearMachine",
    "DownloadMachine",
    "Machine",
    "RESULT_TEXT",
    "RetryTimer",
    "State",
    "Step",
    "TIMEOUT",
    "Timeout",
    "TransferConfig",
    "UploadMachine",
    "mission_result_error",
    "type_name",
]
