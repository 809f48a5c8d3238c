"""Options that mean one thing in every command that has them (edge layer).

* ``--planner``: the same choices and words wherever a mission is rewritten (``convert``,
  ``rewrite``, ``daemon``, ``replay``) as in ``plan``;
* MAVLink ids, named as MAVProxy names them: ``--source-system``/``--source-component`` are
  always this program's own ids (for ``mock-autopilot``, the vehicle it plays),
  ``--target-system``/``--target-component`` always the vehicle's. The older spellings stay
  as aliases with their old meaning in their command: ``--sysid``/``--compid`` are the
  vehicle's in ``download``/``upload``/``rewrite`` but ours in ``daemon`` and
  ``mock-autopilot``, which is why the new names exist; ``--our-sysid``/``--our-compid`` are
  ours.

* ``--altitude`` and ``--max-descent``: the avoidance altitude, and how far below its leg a
  detour at the default altitude may fly before the user must choose one
  (``rewriting.altitude_choice``), on every command that rewrites.

``daemon.config.PLANNERS`` is ``geo.PLANNERS`` and ``MAX_DESCENT_M`` is
``rewriting.altitude_choice.DEFAULT_MAX_DESCENT_M`` (a test keeps them equal): importing the
planner stack just to build ``--help`` would slow every command down.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..daemon.config import BLOCKED_POLICIES, PLANNERS
from ..mission.obstacles import BLOCK_CLASSES, block_classes

__all__ = [
    "DEFAULT_ALTITUDE_M",
    "MAX_DESCENT_M",
    "PLANNERS",
    "add_altitude_options",
    "add_block_class_option",
    "add_blocked_policy_option",
    "add_id_option",
    "add_planner_option",
    "altitude_choice",
    "altitude_value",
    "finite_value",
]

DEFAULT_ALTITUDE_M = 10.0
MAX_DESCENT_M = 10.0

_PLANNER_HELP = (
    "quicknav: the paper's corner rule (default); shortest: the exact shortest way round; "
    "bruteforce: the paper's exhaustive comparison (slow; refused beyond 200 zones)"
)


def block_class_type(text: str) -> str:
    """argparse ``type`` of ``--block-class``: the name as given, once it is known to be one."""
    try:
        block_classes([text])
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def add_block_class_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--block-class``, the same on ``convert``, ``rewrite`` and the daemon (``block_class``)."""
    parser.add_argument(
        "--block-class",
        type=block_class_type,
        action="append",
        metavar="CLASS",
        help=f"a geozone restriction class that blocks (repeatable): {', '.join(BLOCK_CLASSES[:-1])} or "
        "all; default PROHIBITED only",
    )


BLOCKED_POLICY_HELP = (
    "warn (default): rewrite what can be, name each leg that still crosses an obstacle (an RTL leg, "
    "a finite jump, a survey) or could not be checked; error: refuse when a leg still crosses; strict: "
    "refuse also when a leg could not be checked"
)


def add_blocked_policy_option(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup, *, default: str | None
) -> None:
    """``--blocked-policy`` (``rewriting.blocked_guard``): the same words in every command."""
    parser.add_argument(
        "--blocked-policy", choices=BLOCKED_POLICIES, default=default, help=BLOCKED_POLICY_HELP
    )


def add_planner_option(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup, *, default: str | None
) -> None:
    """``--planner`` with the choices and help every command shares."""
    parser.add_argument("--planner", choices=PLANNERS, default=default, help=_PLANNER_HELP)


def add_id_option(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    role: str,
    *,
    dest: str,
    default: int | None,
    whose: str,
    old: tuple[str, ...] = (),
) -> None:
    """One MAVLink id flag: ``--ROLE`` and its older aliases, with help that says whose id it is.

    Args:
        role: ``source-system``, ``source-component``, ``target-system`` or ``target-component``.
        dest: the attribute (the old one, so the command's code and config keys stay as they were).
        default: the default value (None: the command decides, e.g. from a config file).
        whose: what the id is, e.g. "the vehicle's (autopilot's) system id".
        old: the command's earlier names for it, kept working.
    """
    default_words = "" if default is None else f" (default {default})"
    alias_words = f"; {' and '.join(old)} is the older name" if old else ""
    parser.add_argument(
        f"--{role}", *old, dest=dest, type=int, default=default, metavar="N",
        help=f"{whose}{default_words}{alias_words}",
    )  # fmt: skip


def finite_value(text: str, expected: str, *, minimum: float = -math.inf) -> float:
    """An argparse number: finite and at least ``minimum``, else "expected ``expected``"."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= minimum):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def altitude_value(text: str) -> float | str:
    """An ``--altitude`` argument: finite metres above home, or ``leg``."""
    return text if text == "leg" else finite_value(text, "metres above home or 'leg'")


def _metres(text: str) -> float:
    return finite_value(text, "metres >= 0", minimum=0.0)


def add_altitude_options(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup, *, max_descent_default: float | None = MAX_DESCENT_M
) -> None:
    """``--altitude M|leg`` (default: unset, meaning 10 m above home, guarded) and ``--max-descent M``."""
    parser.add_argument(
        "--altitude", type=altitude_value, default=None, metavar="M|leg",
        help="avoidance waypoints' altitude: metres above home, or 'leg' to follow each leg. Not given: "
        f"{DEFAULT_ALTITUDE_M:g} m above home, but a detour that would fly more than --max-descent below "
        "its leg, or leave a terrain-following leg for home-relative altitude, is refused until you choose",
    )  # fmt: skip
    parser.add_argument(
        "--max-descent", type=_metres, default=max_descent_default, metavar="M",
        help="without --altitude: how far below its leg a detour at the default altitude may fly, metres "
        f"(default {MAX_DESCENT_M:g})",
    )  # fmt: skip


def altitude_choice(altitude: float | str | None, max_descent_m: float | None) -> dict[str, Any]:
    """``rewrite_mission``'s ``altitude`` and ``max_descent_m`` for an ``--altitude`` given or not."""
    if altitude is None:
        return {"altitude": DEFAULT_ALTITUDE_M, "max_descent_m": MAX_DESCENT_M if max_descent_m is None else max_descent_m}
    return {"altitude": altitude, "max_descent_m": None}
