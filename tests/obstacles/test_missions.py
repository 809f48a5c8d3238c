"""The missions among real obstacles: rewritten through the CLI, then every flown leg checked by the
independent predicate (``geo.check``) in the local frame against boxes this test builds itself."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats import read_flight_plan
from quicknav_mav.formats.obstacle_sources import ObstacleSources
from quicknav_mav.geo.check import segment_enters_box
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.legs import find_legs
from quicknav_mav.mission.obstacles import CircleShape, HeightRef, ObstacleSpec, PointShape, PolygonShape
from tests.obstacles.corpus import MISSIONS, OBSTACLES

CLEARANCE = 2.0
CASES = {
    "dof-washington": ("faa-dof-2024-02-18__11-DC.Dat", "2024-03-01T12:00Z"),
    "kml-redmond": ("qgc__MissionManager-UnitTest-GoodPolygon.kml", "2024-03-01T12:00Z"),
    "osm-sunset": ("osmnx__overpass-response-2__sf-buildings-height.json.gz", "2024-03-01T12:00Z"),
    "ed269-montreux": (
        "interuss-uas_standards__tests-test_eurocae_ed269.json",
        "2022-06-18T18:00Z",
    ),  # a Saturday
}


def test_mission_obstacle_files_are_the_corpus_files_unedited() -> None:
    sums = dict(reversed(line.split(None, 1)) for line in (MISSIONS / "SHA256SUMS").read_text().splitlines())
    for name, digest in sums.items():
        data = (MISSIONS / name).read_bytes()
        assert hashlib.sha256(data).hexdigest() == digest, name
        assert [p.read_bytes() for p in OBSTACLES.rglob(name)] == [data], name


def _box(spec: ObstacleSpec, frame: LocalFrame) -> tuple[float, float, float, float]:
    """The safe zone as docs/obstacles.md defines it, computed here from the definition."""
    grow = (1.0 if spec.half_size_m is None else spec.half_size_m) + spec.accuracy_m + CLEARANCE
    shape = spec.shape
    if isinstance(shape, PointShape | CircleShape):
        x, y = frame.to_local(shape.lat_deg, shape.lon_deg)
        r = grow + (shape.radius_m if isinstance(shape, CircleShape) else 0.0)
        return (x - r, y - r, x + r, y + r)
    assert isinstance(shape, PolygonShape)
    points = [frame.to_local(lat, lon) for lat, lon in shape.vertices]
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    return (min(xs) - grow, min(ys) - grow, max(xs) + grow, max(ys) + grow)


def _top_above_home(spec: ObstacleSpec, home_amsl: float) -> float:
    if spec.height_m is None:
        return math.inf
    top = spec.height_m + spec.vertical_accuracy_m
    return top - home_amsl if spec.height_ref is HeightRef.AMSL else top


def _rewrite(
    name: str, at: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> tuple[Path, dict, str]:  # type: ignore[type-arg]
    obstacles, _ = CASES[name]
    out = tmp_path / f"{name}.plan"
    status = main(
        [
            "convert", str(MISSIONS / f"{name}.plan"), "--obstacles", str(MISSIONS / obstacles),
            "--clearance", str(CLEARANCE), "--altitude", "leg", "--at", at, "-o", str(out),
            "--report", str(tmp_path / "report.json"), "--plot", str(tmp_path / "plot.svg"),
        ]
    )  # fmt: skip
    text = capsys.readouterr().out
    assert status == 0, text
    return out, json.loads((tmp_path / "report.json").read_text())["missions"][0], text


@pytest.mark.parametrize("name", CASES)
def test_mission_among_real_obstacles_is_rewritten_and_independently_clear(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    obstacles, at = CASES[name]
    out, report, text = _rewrite(name, at, tmp_path, capsys)
    assert report["totals"]["inserted"] > 0 and report["totals"]["blocked"] == 0
    plan = read_flight_plan(out)
    home = plan.mission.home_position
    assert home is not None and home.alt_m is not None
    frame = LocalFrame(home.lat_deg, home.lon_deg)
    # Every obstacle of the file near enough to matter, read again here (no class/time filter
    # but the one the CLI was given: the report's sources say what was dropped and why).
    from datetime import datetime

    sources = ObstacleSources(
        [str(MISSIONS / obstacles)], at=datetime.fromisoformat(at.replace("Z", "+00:00"))
    )
    specs = [
        s
        for s in sources.fetch(None, 3600.0).obstacles
        if frame.max_radius_m > math.hypot(*frame.to_local(*_anchor(s)))
    ]
    checked = 0
    for leg in find_legs(plan.mission).legs:
        a = frame.to_local(leg.start.lat_deg, leg.start.lon_deg)
        b = frame.to_local(leg.end.lat_deg, leg.end.lon_deg)
        low = min(leg.start.alt_m or 0.0, leg.end.alt_m or 0.0)
        for spec in specs:
            if _top_above_home(spec, home.alt_m) >= low:
                assert not segment_enters_box(a[0], a[1], b[0], b[1], _box(spec, frame)), (leg.label, spec.id)
                checked += 1
    assert checked > 0
    # The accuracy buffer is in the report and the plot.
    svg = (tmp_path / "plot.svg").read_text()
    if name == "dof-washington":
        buffered = [o for o in report["obstacles"] if o["accuracy_m"] > 0]
        assert buffered and "accuracy buffer:" in text and "horizontal accuracy" in svg
        detected = {i for leg in report["legs"] for i in leg["detected"]}
        assert all(
            o["accuracy_m"] == pytest.approx(152.4) for o in report["obstacles"] if o["id"] in detected
        )
    if name == "osm-sunset":
        assert "ODbL" in text and any("ODbL" in a for a in report["attributions"])
    assert report["obstacle_sources"][0]["read"] > 0


def _anchor(spec: ObstacleSpec) -> tuple[float, float]:
    shape = spec.shape
    if isinstance(shape, PointShape | CircleShape):
        return shape.lat_deg, shape.lon_deg
    assert isinstance(shape, PolygonShape)
    return shape.vertices[0]


def test_prohibited_zone_blocks_while_active_and_not_when_its_schedule_is_off(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, active, _ = _rewrite("ed269-montreux", "2022-06-18T18:00Z", tmp_path, capsys)  # Saturday evening
    assert {i for leg in active["legs"] for i in leg["detected"]} == {"Montreux Concert Area"}
    _, monday, text = _rewrite("ed269-montreux", "2022-06-20T10:00Z", tmp_path, capsys)  # Monday morning
    assert monday["totals"]["inserted"] == 0 and monday["obstacles"] == []
    assert monday["obstacle_sources"][0]["dropped"]["not active during the flight (--at)"] >= 1
    assert "not active during the flight" in text
    # A flight that starts before the evening window but lasts into it is blocked.
    _, late, _ = _rewrite("ed269-montreux", "2022-06-18T16:30Z", tmp_path, capsys)
    assert late["totals"]["inserted"] > 0
    # And after the zone's last period (2023-06-15) it never blocks.
    _, after, _ = _rewrite("ed269-montreux", "2023-06-17T18:00Z", tmp_path, capsys)
    assert after["totals"]["inserted"] == 0


def test_classes_decide_what_blocks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The Montreux wildlife preserve is REQ_AUTHORISATION: it blocks only when asked.
    from quicknav_mav.formats import dump_plan
    from tools.obstacle_missions import mission_plan

    plan = tmp_path / "preserve.plan"
    plan.write_text(dump_plan(mission_plan(46.37, 6.78, 375.0, 40.0, [(46.42, 6.97)])))
    ed269 = str(MISSIONS / CASES["ed269-montreux"][0])
    # --altitude 10 chosen: the legs fly at 40 m, and the default would ask for the choice
    assert main(["convert", str(plan), "--obstacles", ed269, "--at", "2022-06-20T10:00Z", "--altitude", "10"]) == 0
    default = capsys.readouterr().out
    assert (
        main(
            [
                "convert",
                str(plan),
                "--obstacles",
                ed269,
                "--at",
                "2022-06-20T10:00Z",
                "--block-class",
                "REQ_AUTHORIZATION",
                "--altitude",
                "10",
            ]
        )
        == 0
    )
    asked = capsys.readouterr().out
    assert "MONTREUX Wildlife Preserve" not in default.split("obstacles:")[0]
    assert "MONTREUX Wildlife Preserve" in asked.split("obstacles:")[0]
