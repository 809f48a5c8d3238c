"""How long an in-flight upload can take, at a stated risk, from the link's own loss.

Layer: edge (daemon), but pure: numbers in, a bound out.

The upload is a chain of exchanges: MISSION_COUNT -> the request for item 0, item k -> the
request for item k + 1, the last item -> the final MISSION_ACK (``n + 1`` for ``n`` items), then,
on ArduPilot when the item flown to changed, MAV_CMD_DO_SET_MISSION_CURRENT -> COMMAND_ACK.
An exchange goes through when both of its frames do; with a share ``p`` of the frames lost each
way it fails with ``q = 1 - (1 - p)^2`` and is tried again. How many attempts fail before all
``E`` exchanges went through is negative-binomial (``E`` successes of chance ``1 - q``, a lost
retry counted again); ``failures_quantile`` is its upper quantile at ``risk``: more failures than
that happen in at most ``risk`` of the uploads.

A failed exchange costs at most the longest wait that recovers it (``RetryTimers.per_failure_s``):

* ArduPilot re-requests the item it waits for after 1 s plus the link's stream slowdown
  (``MissionItemProtocol::update``: ``wp_recv_timeout_ms = 1000U + get_stream_slowdown_ms()``;
  ``libraries/GCS_MAVLink/MissionItemProtocol.cpp``), and gives up after 8 s without an item
  (``upload_timeout_ms = 8000``, ``MissionItemProtocol.h``);
* PX4 re-requests after 250 ms (``MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT``) and gives up after
  5 s (``MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT``; ``src/modules/mavlink/mavlink_mission.h``,
  ``MavlinkMissionManager::check_active_mission`` / ``send``);
* our client resends MISSION_COUNT after its ``timeout`` and the last answer on its item timer
  (at most ``item_timeout``), and waits ``timeout`` for each COMMAND_ACK.

ArduPilot sends the final ACK once: when it is lost the client waits one ``timeout`` and reads
the list back (``mavlink/upload.py``), ``n + 1`` more exchanges, before the DO_SET_MISSION_CURRENT
can follow. That path counts whenever the vehicle must get that command before a deadline
(``after_ack``) and the final ACK can be lost at all.

The bound adds the time the plan took (the vehicle flew on meanwhile), the position's age (the
vehicle has flown since the GLOBAL_POSITION_INT the decision used) and the link's pace: the
mean time per exchange measured on the last transfers, ``UPLOAD_MARGIN`` times, for every
exchange (``inflight_timing.upload_estimate_s``, the rule on a loss-free link, kept as it was).
The loss rate is measured from the autopilot toward us (``mavlink.link_loss``); the other
direction cannot be seen from here and is taken to lose as much.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..firmware import Firmware
from .inflight_timing import upload_estimate_s

__all__ = [
    "ARDUPILOT_REREQUEST_S",
    "DEFAULT_RISK",
    "PX4_REREQUEST_S",
    "Bound",
    "RetryTimers",
    "command_attempts",
    "exchange_failure",
    "failures_quantile",
    "upload_bound",
]

ARDUPILOT_REREQUEST_S = 1.0
"""``MissionItemProtocol::update``: an item is re-requested 1000 ms (plus the stream slowdown)
after the last request."""
PX4_REREQUEST_S = 0.25
"""``mavlink_mission.h``: ``MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT`` = 250000 us."""
DEFAULT_RISK = 1e-4
"""The share of uploads allowed to take longer than the bound (config ``in_flight_risk``)."""
_MAX_FAILURES = 1_000_000  # the quantile's search stops here (a link that loses everything)


@dataclass(frozen=True, slots=True)
class RetryTimers:
    """The waits that recover a lost exchange, seconds.

    Args:
        rerequest_s: the autopilot's re-request interval for the item it waits for.
        client_timeout_s: our client's protocol timeout (MISSION_COUNT again, the final ACK,
            each COMMAND_ACK).
        client_item_s: our client's item timer's ceiling (a repeat of the last answer on upload,
            a re-request on download).
        stream_slowdown_s: ArduPilot's stream slowdown on this link, added to its re-request
            interval (0 on a link whose radio does not report a full buffer).
    """

    rerequest_s: float
    client_timeout_s: float
    client_item_s: float
    stream_slowdown_s: float = 0.0

    @classmethod
    def for_firmware(cls, firmware: Firmware, *, client_timeout_s: float, client_item_s: float) -> RetryTimers:
        rerequest = PX4_REREQUEST_S if firmware is Firmware.PX4 else ARDUPILOT_REREQUEST_S
        return cls(rerequest, client_timeout_s, client_item_s)

    @property
    def per_failure_s(self) -> float:
        """The longest any one lost exchange can cost: whichever side recovers it last."""
        return max(self.rerequest_s + self.stream_slowdown_s, self.client_timeout_s, self.client_item_s)


@dataclass(frozen=True, slots=True)
class Bound:
    """An upload's worst-case duration at ``risk`` and what it is made of (for the log)."""

    bound_s: float
    loss_rate: float
    exchanges: int
    failures: int
    """The upper quantile of failed exchanges at ``risk``."""
    per_failure_s: float
    pace_s: float
    """The pace term: ``UPLOAD_MARGIN`` times the measured time per exchange, for every exchange."""
    planning_s: float
    position_age_s: float
    risk: float
    read_back: bool
    """The lost-final-ACK path (a timeout and a read-back before the command) is counted."""

    def fields(self) -> dict[str, float | int | bool]:
        """The bound's inputs, for the JSON log events."""
        return {
            "bound_s": round(self.bound_s, 3),
            "loss_rate": round(self.loss_rate, 4),
            "exchanges": self.exchanges,
            "failures_quantile": self.failures,
            "per_failure_s": round(self.per_failure_s, 3),
            "position_age_s": round(self.position_age_s, 3),
            "risk": self.risk,
            "read_back_counted": self.read_back,
        }


def command_attempts(loss_rate: float, risk: float, *, at_least: int = 3) -> int:
    """How many times a command must be sent for all of them to fail (each exchange on its
    own) in at most ``risk`` of the cases: the DO_SET_MISSION_CURRENT that turns the vehicle."""
    q = exchange_failure(loss_rate)
    if q <= 0.0:
        return at_least
    if q >= 1.0:
        return max(at_least, 100)
    return max(at_least, math.ceil(math.log(risk) / math.log(q)))


def exchange_failure(loss_rate: float) -> float:
    """The chance an exchange (one frame each way) fails when each frame is lost at that rate."""
    p = min(max(loss_rate, 0.0), 1.0)
    return 1.0 - (1.0 - p) ** 2


def failures_quantile(exchanges: int, q: float, risk: float) -> int:
    """The least k with P(more than k failed attempts before ``exchanges`` successes) <= ``risk``.

    Failed attempts before the last success, each attempt failing with chance ``q`` on its own:
    negative binomial, P(F = k) = C(E + k - 1, k) (1 - q)^E q^k.
    """
    if exchanges <= 0 or q <= 0.0:
        return 0
    if q >= 1.0:
        return _MAX_FAILURES
    # In logs: (1 - q)^E underflows for long lists on a bad link.
    log_pmf = exchanges * math.log1p(-q)
    log_q = math.log(q)
    tail = 1.0  # P(F >= k)
    k = 0
    while k < _MAX_FAILURES:
        tail -= math.exp(log_pmf)  # now P(F >= k + 1)
        if tail <= risk:
            return k
        k += 1
        log_pmf += math.log((exchanges + k - 1) / k) + log_q
    return _MAX_FAILURES


def upload_bound(
    *,
    items: int,
    per_item_s: float,
    loss_rate: float,
    timers: RetryTimers,
    risk: float,
    planning_s: float = 0.0,
    position_age_s: float = 0.0,
    fixed_s: float = 0.0,
    after_ack: bool = False,
    ack_sent_once: bool = True,
) -> Bound:
    """The time an upload of ``items`` items takes, at most, except in ``risk`` of the uploads.

    Args:
        per_item_s: the link's measured mean time per exchange (the pace).
        loss_rate: the share of frames lost, each way.
        after_ack: what the deadline needs comes after the final ACK (ArduPilot's
            DO_SET_MISSION_CURRENT): one more exchange, and the lost-ACK path.
        ack_sent_once: the autopilot sends its final ACK once (ArduPilot); PX4 answers a
            repeated last item with it again, which is one more failed exchange, no read-back.
        fixed_s: a fixed time on top (the client's item timeout, as the loss-free rule had it).
    """
    if not 0.0 < risk < 1.0:
        raise ValueError("the risk must be between 0 and 1")
    p = min(max(loss_rate, 0.0), 1.0)
    exchanges = items + 1 + (1 if after_ack else 0)
    read_back = after_ack and ack_sent_once and p > 0.0
    if read_back:
        exchanges += items + 1  # REQUEST_LIST -> COUNT, then every item
    failures = failures_quantile(exchanges, exchange_failure(p), risk)
    per_failure = timers.per_failure_s
    # The loss-free rule as it was (its n + 2 exchanges count the command), and the read-back's.
    pace = upload_estimate_s(items, per_item_s) + (upload_estimate_s(items - 1, per_item_s) if read_back else 0.0)
    wait_ack = timers.client_timeout_s if read_back else 0.0
    total = planning_s + position_age_s + pace + fixed_s + failures * per_failure + wait_ack
    return Bound(
        bound_s=total, loss_rate=p, exchanges=exchanges, failures=failures, per_failure_s=per_failure,
        pace_s=pace, planning_s=planning_s, position_age_s=position_age_s, risk=risk, read_back=read_back,
    )  # fmt: skip
