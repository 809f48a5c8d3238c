"""docs/usage.md stays true and complete: its connection-string tables are what the parser does,
and every option of the commands a first-hour user runs is in it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from quicknav_mav.errors import ConfigError
from quicknav_mav.mavlink.link_url import parse_link_url
from tests.cli.test_cli_conventions import command

USAGE = (Path(__file__).resolve().parents[1] / "docs" / "usage.md").read_text()


def _table_rows(columns: int) -> list[list[str]]:
    rows = []
    for line in USAGE.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else []
        if len(cells) == columns and not set(cells[0]) <= set("-") and not cells[0].startswith("as you"):
            rows.append(cells)
    return rows


READ = [r for r in _table_rows(3) if r[1].startswith("`")]


def test_the_tables_are_there() -> None:
    assert len(READ) >= 12


@pytest.mark.parametrize(("typed", "canonical", "meaning"), READ)
def test_each_form_the_doc_says_is_read_is_read_so(typed: str, canonical: str, meaning: str) -> None:
    parsed = parse_link_url(typed.strip("`"))
    assert str(parsed) == canonical.strip("`") and parsed.describe() == meaning


@pytest.mark.parametrize(
    "typed", [r[0].strip("`") for r in _table_rows(2) if r[0].startswith("`") and "..." not in r[0]][5:]
)
def test_each_form_the_doc_says_is_refused_is_refused_in_one_line(typed: str) -> None:
    with pytest.raises(ConfigError) as caught:
        parse_link_url(typed)
    assert "expected udpin:HOST:PORT" in str(caught.value) and "\n" not in str(caught.value)


def _options(name: str) -> list[str]:
    found = []
    for action in command(name)._actions:
        longs = [o for o in action.option_strings if o.startswith("--") and o != "--help"]
        if longs:
            found.append(longs[0])
    return found


@pytest.mark.parametrize("name", ["convert", "download", "upload", "rewrite", "replay"])
def test_every_option_of_the_first_hour_commands_is_in_the_doc(name: str) -> None:
    missing = [o for o in _options(name) if not re.search(re.escape(o) + r"\b", USAGE)]
    assert not missing, f"docs/usage.md does not mention {missing} of {name}"
