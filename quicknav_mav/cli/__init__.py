"""The ``quicknav-mav`` command line (edge layer).

Each subcommand lives in its own module with a ``register(subparsers)`` function that adds its
parser and sets ``handler``: a function taking the parsed arguments and returning an exit status.
Only this package parses argv, configures logging and turns errors into exit statuses:

* 0 success; 2 a user error (bad file, flag or mission), one line on stderr, nothing written;
* 3 a link or vehicle failure (timeout, NACK, verify mismatch); 1 an internal error;
* 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from ..errors import EXIT_USER, QuicknavError
from .logs import configure_logging

# Each command's module and its one-line help, in the order ``--help`` lists them. The modules register their
# commands with these lines; ``main`` lists every command from here and imports only the module
# of the command given, so ``--help`` (and a mistyped command) loads no implementation.
COMMANDS = {
    "plan": ("plan_cmd", "plan routes around obstacles in local-metre scenario files"),
    "convert": ("convert_cmd", "rewrite mission files around obstacles, or convert between .plan and .waypoints"),
    "obstacles": (
        "obstacles_cmd",
        "build an obstacle index (.qno), or see what obstacle files hold near a mission",
    ),
    "download": ("transfer_cmd", "read a mission, fence or rally list from a vehicle into a file"),
    "upload": ("transfer_cmd", "upload a .plan or .waypoints file to a vehicle, verified"),
    "rewrite": ("transfer_cmd", "download the vehicle's mission, route it around obstacles, upload and verify it"),
    "mock-autopilot": ("mock_cmd", "run an ArduPilot- or PX4-like autopilot that serves the mission protocol"),
    "daemon": ("daemon_cmd", "companion-computer service: rewrite every mission uploaded to the autopilot"),
    "replay": ("replay_cmd", "list and rebuild the mission transfers in a .tlog, and rewrite them"),
    "inflight-report": (
        "inflight_report_cmd",
        "summarise and draw a flight record: the track, each re-plan, when obstacles appeared",
    ),
}


def command_help(name: str) -> str:
    """The one-line help of command ``name`` (its module registers it with this)."""
    return COMMANDS[name][1]

PROG = "quicknav-mav"


def build_parser(command: str | None = None, *, full: bool = True) -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered.

    With ``full=False`` only the module of ``command`` (none if it is not a command) is
    imported and registered; every other command is listed with its help and no arguments of
    its own, which is all that parsing a command line for ``command`` or ``--help`` needs.
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Rewrite MAVLink missions so that every leg flies around known obstacles.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv: debug)")
    parser.add_argument("-q", "--quiet", action="store_true", help="only warnings and errors")
    parser.add_argument("--log-json", action="store_true", help="log one JSON object per line on stderr")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    wanted = COMMANDS[command][0] if command in COMMANDS else None
    registered: set[str] = set()
    for name, (module_name, summary) in COMMANDS.items():
        if module_name in registered:
            continue
        if full or module_name == wanted:
            importlib.import_module(f"{__name__}.{module_name}").register(subparsers)
            registered.add(module_name)
        else:
            subparsers.add_parser(name, help=summary, add_help=False)
    for sub in _sub_parsers(parser):
        _add_logging_options(sub)
    return parser


def _sub_parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """Every sub-command's parser, nested ones (``obstacles info``) included."""
    found: list[argparse.ArgumentParser] = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):  # aliases share a parser
                found.append(sub)
                found.extend(_sub_parsers(sub))
    return found


def _add_logging_options(parser: argparse.ArgumentParser) -> None:
    """``-v``, ``-q`` and ``--log-json`` after the sub-command too (``daemon -v``), as before it.

    Their own destinations (added to the global ones in ``main``): argparse copies a
    sub-parser's values over the global ones, so a shared one would forget ``-v daemon -v``.
    """
    group = parser.add_argument_group("logging (also accepted before the command)")
    group.add_argument(
        "-v", "--verbose", dest="sub_verbose", action="count", default=argparse.SUPPRESS,
        help="more log output (-vv: debug)",
    )  # fmt: skip
    group.add_argument(
        "-q", "--quiet", dest="sub_quiet", action="store_true", default=argparse.SUPPRESS,
        help="only warnings and errors",
    )  # fmt: skip
    group.add_argument(
        "--log-json", dest="sub_log_json", action="store_true", default=argparse.SUPPRESS,
        help="log one JSON object per line on stderr",
    )  # fmt: skip


def _version() -> str:
    from .. import __version__

    return __version__


_MAX_ERROR_CHARS = 2000


def one_line(text: str) -> str:
    """``text`` as one printable line: a newline or a control character from a file name or a
    file's content (``\\n``, ``\\x1b``) is shown escaped, and the line is cut at 2,000 characters."""
    shown = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)
    return shown if len(shown) <= _MAX_ERROR_CHARS else f"{shown[:_MAX_ERROR_CHARS]}..."


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (the console script passes it to ``sys.exit``)."""
    words = list(sys.argv[1:] if argv is None else argv)
    # The global options take no value, so the first other word is the command.
    command = next((word for word in words if not word.startswith("-")), None)
    parser = build_parser(command, full=False)
    args = parser.parse_args(words)
    args.verbose += getattr(args, "sub_verbose", 0)
    args.quiet = args.quiet or getattr(args, "sub_quiet", False)
    args.log_json = args.log_json or getattr(args, "sub_log_json", False)
    if getattr(args, "handler", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USER
    configure_logging(verbose=args.verbose, quiet=args.quiet, json_lines=args.log_json)
    try:
        status: int = args.handler(args)
        return status
    except QuicknavError as exc:
        print(f"{PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        logging.getLogger(__name__).debug("error detail", exc_info=True)
        return exc.exit_status
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
