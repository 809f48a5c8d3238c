"""Subcommand module; its owner replaces this with the real command."""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: argparse._SubParsersAction[Any]) -> None:
    """Adds nothing yet."""
