"""Scripted failures for the mock autopilot, after QGroundControl's MockLink.

Layer: testing (pure). Standard library only.

QGroundControl tests its PlanManager against ``MockLinkMissionItemHandler::FailureMode_t``
(``src/comm/MockLinkMissionItemHandler.h``): 21 modes that withhold or corrupt one message of
a transfer at item 0 or 1. The modes here are the same, with the item number ``N`` and the
MAV_MISSION_RESULT of the error ACKs as parameters, so that every step and every result can be
exercised. A spec string is ``MODE[:N][:RESULT][:once]``, for example
``write-request-error-ack:3:NO_SPACE`` or ``read-list-no-response:once``.

==============================  ==========================================  =====================
mode                            what the autopilot does                     QGC FailureMode_t
==============================  ==========================================  =====================
read-list-no-response           ignores MISSION_REQUEST_LIST                FailReadRequestList*
read-item-no-response:N         never answers a request for item N          FailReadRequest0/1No*
read-item-wrong-seq:N           answers request N with item N+1             ...IncorrectSequence
read-item-error-ack:N:R         answers request N with MISSION_ACK(R)       FailReadRequest0/1ErrorAck
write-count-no-response         ignores MISSION_COUNT                       FailWriteMissionCount*
write-count-error-ack:R         answers MISSION_COUNT with MISSION_ACK(R)   (NACK at the start)
write-request-no-response:N     never requests item N (goes silent)         FailWriteRequest1NoResponse
write-request-wrong-seq:N       requests N+1 where it means N               FailWriteRequest0/1IncorrectSeq
write-request-error-ack:N:R     sends MISSION_ACK(R) instead of request N   FailWriteRequest0/1ErrorAck
write-final-ack-no-response     stores the mission, never sends the ACK     FailWriteFinalAckNoResponse
write-final-ack-error:R         ends the upload with MISSION_ACK(R)         FailWriteFinalAckErrorAck
write-missing-requests:N        ACCEPTED after N items, before the rest     FailWriteFinalAckMissingRequests
==============================  ==========================================  =====================

``once`` makes a mode fire only the first time (QGC's ``...FirstResponse`` variants); without it
the mode fires every time, retries included. ``silent-before-ack`` is an alias of
``write-final-ack-no-response``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from .autopilot_items import Result

__all__ = ["Failure", "FailureMode", "parse_failure"]


class FailureMode(StrEnum):
    """Where in a transfer the scripted failure strikes."""

    READ_LIST_NO_RESPONSE = "read-list-no-response"
    READ_ITEM_NO_RESPONSE = "read-item-no-response"
    READ_ITEM_WRONG_SEQ = "read-item-wrong-seq"
    READ_ITEM_ERROR_ACK = "read-item-error-ack"
    WRITE_COUNT_NO_RESPONSE = "write-count-no-response"
    WRITE_COUNT_ERROR_ACK = "write-count-error-ack"
    WRITE_REQUEST_NO_RESPONSE = "write-request-no-response"
    WRITE_REQUEST_WRONG_SEQ = "write-request-wrong-seq"
    WRITE_REQUEST_ERROR_ACK = "write-request-error-ack"
    WRITE_FINAL_ACK_NO_RESPONSE = "write-final-ack-no-response"
    WRITE_FINAL_ACK_ERROR = "write-final-ack-error"
    WRITE_MISSING_REQUESTS = "write-missing-requests"


_ALIASES = {"silent-before-ack": FailureMode.WRITE_FINAL_ACK_NO_RESPONSE}

_NEEDS_SEQ = {
    FailureMode.READ_ITEM_NO_RESPONSE,
    FailureMode.READ_ITEM_WRONG_SEQ,
    FailureMode.READ_ITEM_ERROR_ACK,
    FailureMode.WRITE_REQUEST_NO_RESPONSE,
    FailureMode.WRITE_REQUEST_WRONG_SEQ,
    FailureMode.WRITE_REQUEST_ERROR_ACK,
    FailureMode.WRITE_MISSING_REQUESTS,
}

_TAKES_RESULT = {
    FailureMode.READ_ITEM_ERROR_ACK,
    FailureMode.WRITE_COUNT_ERROR_ACK,
    FailureMode.WRITE_REQUEST_ERROR_ACK,
    FailureMode.WRITE_FINAL_ACK_ERROR,
}


@dataclass(slots=True)
class Failure:
    """One scripted failure.

    Args:
        mode: where it strikes.
        seq: the item number N for the per-item modes (wire seq, as the autopilot numbers it).
        result: the MAV_MISSION_RESULT of the error-ACK modes (default ERROR).
        once: strike only the first time.
    """

    mode: FailureMode
    seq: int | None = None
    result: Result = Result.ERROR
    once: bool = False
    fired: int = field(default=0, compare=False)

    def __post_init__(self) -> None:
        if self.mode in _NEEDS_SEQ and self.seq is None:
            raise ValueError(f"failure mode {self.mode.value} needs an item number, e.g. {self.mode.value}:1")
        if self.result is Result.ACCEPTED and self.mode in _TAKES_RESULT:
            raise ValueError(f"failure mode {self.mode.value} needs an error result, not ACCEPTED")

    def strikes(self, mode: FailureMode, seq: int | None = None) -> bool:
        """True when this failure applies now (and records that it fired)."""
        if mode is not self.mode or (self.once and self.fired):
            return False
        if self.mode in _NEEDS_SEQ and seq != self.seq:
            return False
        self.fired += 1
        return True

    def __str__(self) -> str:
        parts = [self.mode.value]
        if self.seq is not None:
            parts.append(str(self.seq))
        if self.mode in _TAKES_RESULT:
            parts.append(self.result.name)
        if self.once:
            parts.append("once")
        return ":".join(parts)


def parse_failure(spec: str) -> Failure:
    """Parse ``MODE[:N][:RESULT][:once]``.

    Raises:
        ValueError: naming the part of ``spec`` that is wrong and the valid choices.
    """
    name, *rest = spec.strip().split(":")
    mode = _ALIASES.get(name)
    if mode is None:
        try:
            mode = FailureMode(name)
        except ValueError:
            choices = ", ".join([m.value for m in FailureMode] + list(_ALIASES))
            raise ValueError(f"unknown failure mode {name!r}; choose one of: {choices}") from None
    seq: int | None = None
    result = Result.ERROR
    once = False
    for part in rest:
        if part.isdigit():
            seq = int(part)
        elif part.lower() == "once":
            once = True
        elif part.upper().removeprefix("MAV_MISSION_") in Result.__members__:
            result = Result[part.upper().removeprefix("MAV_MISSION_")]
        else:
            results = ", ".join(Result.__members__)
            raise ValueError(
                f"failure {spec!r}: {part!r} is neither an item number, 'once' nor a result ({results})"
            )
    return Failure(mode, seq, result, once)
