"""The flight-model options shared by ``convert``, ``rewrite --connect`` and the daemon.

Layer: edge (cli). ``--vehicle`` names the firmware and vehicle, ``--params`` a parameter file
(ArduPilot ``.param`` or QGroundControl ``.params``); either turns the flight model on, so that
every rewritten leg is planned for the path the vehicle flies (``rewriting.flyable``).
``--flight-lever`` and ``--flight-policy`` say how (``docs/flight.md``).
"""

from __future__ import annotations

import argparse
import logging

from ..errors import ConfigError
from ..flight import MODELLED, Vehicle, VehicleParams, parse_vehicle, vehicle_label
from ..formats.params import guess_vehicle, read_params
from ..mavlink.client import MissionClient
from ..mavlink.params import read_vehicle_params
from ..report import report_dict
from ..rewriting.flyable import FLIGHT_LEVERS, FLIGHT_POLICIES, FlightOptions
from ..rewriting.result import RewriteResult

__all__ = [
    "add_flight_options",
    "describe_params",
    "flight_options",
    "flight_options_from",
    "flight_report",
    "vehicle_flight",
]

log = logging.getLogger(__name__)

VEHICLE_NAMES = ", ".join(v.value for v in MODELLED)


def add_flight_options(parser: argparse.ArgumentParser, *, vehicle_flag: bool = True) -> None:
    """Add ``--vehicle``, ``--params``, ``--flight-lever`` and ``--flight-policy``.

    Args:
        vehicle_flag: also add ``--vehicle`` (a command that learns the vehicle from its
            HEARTBEAT passes False).
    """
    group = parser.add_argument_group("the path the vehicle flies (docs/flight.md)")
    if vehicle_flag and not any("--vehicle" in action.option_strings for action in parser._actions):
        group.add_argument(
            "--vehicle", metavar="NAME", default=None,
            help=f"plan for this firmware's corners: {VEHICLE_NAMES} (with its defaults unless --params)",
        )  # fmt: skip
    group.add_argument(
        "--params", metavar="FILE", default=None,
        help="the vehicle's parameters: an ArduPilot .param/.parm or QGroundControl .params file",
    )  # fmt: skip
    group.add_argument(
        "--flight-lever", choices=FLIGHT_LEVERS, default="auto",
        help="how to keep the flown path clear: grow the detour's zones, write the item fields the "
        "firmware honours (hold time, acceptance radius), move the avoidance points outward for the "
        "turns, auto (planes: move, grow, fields; others: grow, fields, move), or none (measure only)",
    )  # fmt: skip
    group.add_argument(
        "--flight-policy", choices=FLIGHT_POLICIES, default="warn",
        help="a leg whose flown path stays closer than the clearance: warn (default) or error (refuse)",
    )  # fmt: skip


def flight_options_from(
    vehicle_name: str | None,
    params_path: str | None,
    *,
    lever: str = "auto",
    policy: str = "warn",
    vehicle_values: dict[str, float] | None = None,
    vehicle_source: str = "the vehicle",
) -> FlightOptions | None:
    """The flight options for a vehicle name and/or a parameter file; None when neither.

    Args:
        vehicle_name: ``--vehicle`` (None: guessed from the parameter file).
        params_path: ``--params`` (None: the vehicle's own values, else the firmware defaults).
        vehicle_values: parameters read from the vehicle itself (``rewrite --connect``, the
            daemon); a file given with ``--params`` wins over them.

    Raises:
        ConfigError: an unknown vehicle, or a parameter file whose vehicle cannot be told.
        ParamFileError, UserInputError: the parameter file is unreadable or malformed.
    """
    if vehicle_name is None and params_path is None and vehicle_values is None:
        return None
    vehicle: Vehicle | None = None
    if vehicle_name is not None:
        try:
            named = Vehicle.parse(vehicle_name)
            if named is Vehicle.GENERIC and params_path is None:
                # Neither ArduPilot nor PX4: no corners to model; legs are checked as straight lines.
                log.info("vehicle generic: no flight model, legs are checked as straight lines")
                return None
            vehicle = parse_vehicle(vehicle_name)
        except ValueError as exc:
            raise ConfigError(str(exc), field="--vehicle") from None
    if params_path is not None:
        read = read_params(params_path)
        if vehicle is None:
            vehicle = guess_vehicle(read)
            if vehicle is None:
                raise ConfigError(
                    f"cannot tell which vehicle these parameters are for; add --vehicle ({VEHICLE_NAMES})",
                    path=params_path,
                    field="--vehicle",
                )
            log.info("%s: parameters of a %s", params_path, vehicle_label(vehicle))
        params = VehicleParams.from_mapping(vehicle, read.values, source=params_path)
    elif vehicle_values is not None and vehicle is not None:
        params = VehicleParams.from_mapping(vehicle, vehicle_values, source=vehicle_source)
    else:
        assert vehicle is not None
        params = VehicleParams(vehicle)
    return FlightOptions(params=params, lever=lever, policy=policy)


def flight_options(args: argparse.Namespace) -> FlightOptions | None:
    """The flight options ``add_flight_options`` parsed; None when the model is off."""
    return flight_options_from(
        getattr(args, "vehicle", None),
        getattr(args, "params", None),
        lever=getattr(args, "flight_lever", "auto"),
        policy=getattr(args, "flight_policy", "warn"),
    )


def describe_params(options: FlightOptions) -> str:
    """The line the CLI prints before planning: which parameters, from where."""
    given = [row.name for row, _, read in options.params.used() if read]
    if not given:
        return f"flight model: {vehicle_label(options.params.vehicle)} with the firmware defaults (no parameters given)"
    return f"flight model: {options.params.describe()}"


def vehicle_flight(args: argparse.Namespace, client: MissionClient) -> FlightOptions | None:
    """The flight options for ``rewrite --connect``: the vehicle's own parameters (read with
    PARAM_REQUEST_READ), or ``--params FILE`` when given; the vehicle type from its HEARTBEAT
    unless ``--vehicle`` says it. None when the autopilot is one the model does not know."""
    lever = getattr(args, "flight_lever", "auto")
    policy = getattr(args, "flight_policy", "warn")
    if getattr(args, "params", None):
        options = flight_options_from(getattr(args, "vehicle", None), args.params, lever=lever, policy=policy)
    else:
        vehicle = None
        if getattr(args, "vehicle", None):
            try:
                vehicle = parse_vehicle(args.vehicle)
            except ValueError as exc:
                raise ConfigError(str(exc), field="--vehicle") from None
        params = read_vehicle_params(client, vehicle)
        options = None if params is None else FlightOptions(params=params, lever=lever, policy=policy)
    if options is not None:
        log.info("%s", describe_params(options))
    return options


def flight_report(result: RewriteResult) -> dict[str, object] | None:
    """The flight model's part of a rewrite report: the summary and each leg's flown clearance
    (the same fields as ``convert --report``)."""
    if result.flight is None:
        return None
    full = report_dict(result)
    return {**(full["flight"] or {}), "legs": [leg.get("flight") for leg in full["legs"]]}
