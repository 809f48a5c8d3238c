"""The names the package root promises exist, and the quick-start in its docstring works."""

from __future__ import annotations

from pathlib import Path

import quicknav_mav

ROOT = Path(__file__).resolve().parents[1]


def test_every_exported_name_resolves() -> None:
    missing = [name for name in quicknav_mav.__all__ if getattr(quicknav_mav, name, None) is None]
    assert missing == []


def test_quick_start_rewrites_the_example(tmp_path: Path) -> None:
    plan = quicknav_mav.read_flight_plan(ROOT / "missions" / "example.plan")
    obstacles = quicknav_mav.read_obstacles(ROOT / "missions" / "example-obstacles.yaml")
    result = quicknav_mav.rewrite_mission(plan, obstacles, clearance_m=2.0)
    assert result.plan is not None
    out = tmp_path / "example-rewritten.plan"
    quicknav_mav.write_flight_plan(out, result.plan)
    again = quicknav_mav.read_flight_plan(out)
    assert len(again.mission.items) > len(plan.mission.items)
    assert again.mission == result.plan.mission
