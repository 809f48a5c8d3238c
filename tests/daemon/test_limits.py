"""The daemon's settings are range-checked, and ``--once`` always ends.

Regressions: ``timeout: 1e-9`` in the config was accepted (and the daemon never finished a
transfer), and ``daemon --once`` against a vehicle that never answers the list request was still
running after 90 s.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.daemon.config import ALTITUDE_RANGE_M, RANGES, load_settings
from quicknav_mav.errors import EXIT_LINK, ConfigError

from .helpers import CROSSING, fake_rig

BASE = "connect: udpin:127.0.0.1:14550\nobstacles: a.yaml\n"


def bad_values(low: float, high: float) -> list[object]:
    below = low - max(abs(low) * 0.5, 0.001) if low else -0.001
    return [below, high * 2 + 1, math.nan, math.inf, 10**400, "fast", True]


CASES = [(key, value) for key, (low, high) in RANGES.items() for value in bad_values(low, high)]
CASES += [("altitude", value) for value in bad_values(*ALTITUDE_RANGE_M) if value is not True]
CASES += [("timeout", 1e-9), ("retries", 101), ("retries", -1), ("sysid", 0), ("link_id", 256)]


@pytest.mark.parametrize(("key", "value"), CASES, ids=[f"{k}={v!r}"[:40] for k, v in CASES])
def test_every_number_setting_out_of_range_is_one_error_naming_the_key(
    key: str, value: object, tmp_path: Path
) -> None:
    path = tmp_path / "daemon.yaml"
    shown = {math.inf: ".inf", -math.inf: "-.inf"}.get(value, value) if isinstance(value, float) else value
    if isinstance(value, float) and math.isnan(value):
        shown = ".nan"
    path.write_text(BASE + f"{key}: {shown}\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_settings({}, config_path=path)
    assert info.value.field == key and str(path) in str(info.value)
    assert len(str(info.value)) < 300  # one line, even for a 400-digit number
    # The same value as a flag (the CLI passes flags as the same keys) names the key too.
    if not isinstance(value, str | bool):
        with pytest.raises(ConfigError) as flag_info:
            load_settings({"connect": "udpin:127.0.0.1:14550", "obstacles": ["a.yaml"], key: value})
        assert flag_info.value.field == key


@pytest.mark.parametrize("key", sorted(RANGES))
def test_the_ends_of_every_range_are_accepted(key: str, tmp_path: Path) -> None:
    low, high = RANGES[key]
    for value in (low, high):
        path = tmp_path / "daemon.yaml"
        path.write_text(BASE + f"{key}: {value}\n", encoding="utf-8")
        assert getattr(load_settings({}, config_path=path), key) == value


def test_a_bad_flag_is_status_2_and_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    obstacles = tmp_path / "o.yaml"
    obstacles.write_text("obstacles: []\n", encoding="utf-8")
    argv = ["daemon", "--connect", "udpin:127.0.0.1:0", "--obstacles", str(obstacles), "--once",
            "--once-timeout", "0"]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "once_timeout" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_once_against_a_vehicle_that_never_answers_the_list_request_ends_at_its_deadline(flavour: str) -> None:
    with fake_rig(flavour, CROSSING, failure="read-list-no-response") as rig:
        daemon = rig.daemon(once=True, once_timeout=20.0, timeout=0.5, retries=2)
        start = rig.clock.monotonic()
        assert daemon.run() == EXIT_LINK
        took = rig.clock.monotonic() - start
        # It gives up at the deadline (the check under way is cut there: it is a read, not an
        # upload), not after the retries of every later check.
        assert 20.0 <= took < 22.0
        assert daemon.stats.checks >= 1 and rig.mock.completed == []
