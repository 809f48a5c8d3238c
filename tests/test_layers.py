"""The architecture holds: core modules import no adapters, pymavlink stays in mavlink/."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_hold() -> None:
    lint_imports = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run(
        [str(lint_imports), "--no-cache"], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_core_import_does_not_pull_in_adapters() -> None:
    code = (
        "import sys, quicknav_mav.geo, quicknav_mav.mission;"
        "bad = [m for m in ('pymavlink', 'mavsdk', 'matplotlib', 'yaml', 'socket') if m in sys.modules];"
        "print(','.join(bad))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    # socket may be imported by the standard library's own machinery; the others must not be.
    assert set(filter(None, result.stdout.strip().split(","))) <= {"socket"}
