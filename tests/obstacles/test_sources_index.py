"""Reading obstacle files together: formats by content, change files, classes, the area widening
while a detour leaves it, the ``.qno`` index and the ``obstacles`` command."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats import dump_plan, read_flight_plan
from quicknav_mav.formats.files import iter_lines
from quicknav_mav.formats.obstacle_index import query_index
from quicknav_mav.formats.obstacle_scan import Near
from quicknav_mav.formats.obstacle_sources import ObstacleSources, sniff_file
from quicknav_mav.formats.obstacles_dof import scan_dof
from quicknav_mav.geo.check import first_violation
from quicknav_mav.geo.frame import LocalFrame
from quicknav_mav.mission.model import FlightPlan, Mission, MissionItem
from quicknav_mav.mission.nearby import area_around
from quicknav_mav.mission.obstacles import Restriction
from quicknav_mav.rewriting.near import rewrite_near
from tests.obstacles.corpus import CHG, DC, ED269, GOOD_KML, MISSIONS, SWISS, sample


@pytest.mark.parametrize(
    "name, kind",
    [(DC, "dof"), (CHG, "dof-change"), (GOOD_KML, "kml"), (ED269, "ed269"), (SWISS, "ed318"),
     ("osm/osm2pgsql__liechtenstein-2013-08-03.osm.pbf", "osm-pbf"), ("aixm/swiftaixm__fixtures-aixm51-obstacles-uk.xml", "aixm"),
     ("openair/openaip-openair-parser__self-intersecting-airspaces.txt", "openair"),
     ("osm/osmnx__overpass-response-2__sf-buildings-height.json.gz", "overpass"),
     ("geojson/zanppa-dronemap__fi-valvottu.geojson", "geojson")],
)  # fmt: skip
def test_format_is_told_by_content_whatever_the_suffix(name: str, kind: str, tmp_path: Path) -> None:
    renamed = tmp_path / "obstacles.bin"
    shutil.copy(sample(name), renamed)
    assert sniff_file(str(renamed)) == kind


def test_a_change_file_updates_the_file_before_it(tmp_path: Path) -> None:
    # A base file made of the change file's OLD records (the records as they were), then the
    # change file: each OLD is replaced by its NEW, DISMANTLE/REMOVE would disappear.
    lines = sample(CHG).read_bytes().split(b"\r\n")
    old = [line[10:129] + b" " + line[129:136] + b" " for line in lines if line.startswith(b"OLD")][:50]
    base = tmp_path / "base.Dat"
    base.write_bytes(b"\r\n".join(sample(DC).read_bytes().split(b"\r\n")[:4] + old) + b"\r\n")
    assert len(scan_dof(iter_lines(base)).obstacles) == 50
    sources = ObstacleSources([str(base), str(sample(CHG))])
    found = sources.fetch(None)
    ids = [s.id for s in found.obstacles]
    assert len(ids) == len(set(ids))  # the NEW records, not the OLD ones twice
    base_summary, change_summary = sources.summaries
    assert base_summary.kept == 0 and dict(base_summary.dropped) == {
        f"replaced or removed by {sample(CHG)}": 50
    }
    assert change_summary.kept == 3947 + 1079


def test_repeated_ids_across_files_are_made_unique(tmp_path: Path) -> None:
    copy = tmp_path / "again.kml"
    shutil.copy(sample(GOOD_KML), copy)
    found = ObstacleSources([str(sample(GOOD_KML)), str(copy)]).fetch(None)
    assert [s.id for s in found.obstacles] == ["Untitled Polygon", "Untitled Polygon~2"]


def test_block_classes_and_the_default(tmp_path: Path) -> None:
    everything = ObstacleSources([str(sample(ED269))], block_classes=frozenset(Restriction)).fetch(None)
    default = ObstacleSources([str(sample(ED269))]).fetch(None)
    assert len(everything.obstacles) == 10
    assert {s.restriction for s in default.obstacles} == {Restriction.PROHIBITED}


def _geojson(path: Path, frame: LocalFrame, features: list[tuple[str, list[tuple[float, float]]]]) -> None:
    collection = []
    for name, corners in features:
        ring = [list(reversed(frame.to_geodetic(x, y))) for x, y in corners]
        geometry = (
            {"type": "Point", "coordinates": ring[0]}
            if len(ring) == 1
            else {"type": "Polygon", "coordinates": [ring + ring[:1]]}
        )
        collection.append(
            {"type": "Feature", "id": name, "properties": {"half_size_m": 1.0}, "geometry": geometry}
        )
    path.write_text(json.dumps({"type": "FeatureCollection", "features": collection}))


def test_the_area_widens_until_the_detour_is_covered(tmp_path: Path) -> None:
    # A 600 m wide block on a 1 km leg; two posts 301 m off the leg, beyond the first area
    # (200 m + their 1 m), exactly where the detour round the block runs.
    frame = LocalFrame(47.0, 8.0)
    block = [(-300, 400), (300, 400), (300, 600), (-300, 600)]
    _geojson(
        tmp_path / "o.geojson", frame, [("block", block), ("post-w", [(-301, 500)]), ("post-e", [(301, 500)])]
    )
    mission = Mission(
        home=MissionItem(command=16, frame=0, x=47.0, y=8.0, z=400.0),
        items=(
            MissionItem(command=22, x=47.0, y=8.0, z=20.0),
            MissionItem(command=16, x=frame.to_geodetic(0, 1000)[0], y=8.0, z=20.0),
        ),
    )
    sources = ObstacleSources([str(tmp_path / "o.geojson")])
    first = sources.fetch(area_around([[(47.0, 8.0), frame.to_geodetic(0, 1000)]], 200.0))
    assert [s.id for s in first.obstacles] == ["block"]
    near = rewrite_near(FlightPlan(mission=mission), sources.fetch, margin_m=200.0)
    assert near.rounds >= 2 and {s.id for s in near.obstacles.obstacles} == {"block", "post-w", "post-e"}
    route = [frame.to_local(lat, lon) for leg in near.result.legs for lat, lon in leg.route]
    boxes = [z.box.as_tuple() for z in near.result.zones]
    assert first_violation(route, boxes) is None


def test_index_holds_everything_and_answers_like_the_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    files = [str(sample(DC)), str(sample(ED269)), str(sample(GOOD_KML))]
    index = tmp_path / "area.qno"
    assert main(["obstacles", "import", *files, "-o", str(index)]) == 0
    assert "obstacles indexed" in capsys.readouterr().out
    with sqlite3.connect(index) as db:
        assert db.execute("SELECT COUNT(*) FROM obstacles").fetchone()[0] == 503 + 10 + 1
    direct = ObstacleSources(files, block_classes=frozenset(Restriction)).fetch(None)
    plan = read_flight_plan(MISSIONS / "dof-washington.plan")
    legs = [[(i.x, i.y) for i in plan.mission.items]]
    for margin in (50.0, 500.0, 5000.0):
        near = Near(area_around(legs, margin))
        specs, total = query_index(str(index), near)
        assert total == 514
        assert sorted(specs, key=lambda s: s.id) == sorted(
            (s for s in direct.obstacles if near.keeps(s)), key=lambda s: s.id
        )
    # convert reads the index as it reads the file: the same rewrite.
    outputs = []
    for source in (str(index), str(sample(DC))):
        out = tmp_path / "out.plan"
        assert (
            main(
                [
                    "convert",
                    str(MISSIONS / "dof-washington.plan"),
                    "--obstacles",
                    source,
                    "--clearance",
                    "2",
                    "--altitude",
                    "10",  # chosen: the mission flies at 60 m (rewriting.altitude_choice)
                    "-o",
                    str(out),
                ]
            )
            == 0
        )
        outputs.append(out.read_text())
    assert outputs[0] == outputs[1]
    capsys.readouterr()
    assert main(["obstacles", "info", str(index)]) == 0
    assert "index of 514 obstacles" in capsys.readouterr().out


def test_index_refuses_what_it_is_not(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    other = tmp_path / "other.qno"
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE meta(key TEXT, value TEXT)")
    assert main(["obstacles", "info", str(other)]) == 2
    assert "not a quicknav-mav obstacle index" in capsys.readouterr().err
    assert main(["obstacles", "import", str(sample(DC)), "-o", str(tmp_path / "x.db")]) == 2
    assert not (tmp_path / "x.db").exists()


def test_info_list_export_near_a_mission(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mission = str(MISSIONS / "dof-washington.plan")
    assert main(["obstacles", "info", str(sample(DC)), "--near", mission, "--clearance", "2", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    (source,) = info["sources"]
    assert (
        source["read"] == 503
        and source["kept"] == info["kept"]
        and source["dropped"]["far from the route"] == 503 - info["kept"]
    )
    assert info["route"]["on the route"] == 2
    assert main(["obstacles", "list", str(sample(DC)), "--near", mission, "--clearance", "2"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert len(listing) == info["kept"] and any(
        "on the route" in line and "±152.4 m" in line for line in listing
    )
    out = tmp_path / "near.geojson"
    assert main(["obstacles", "export", str(sample(DC)), "--near", mission, "--geojson", str(out)]) == 0
    features = json.loads(out.read_text())["features"]
    assert len(features) == info["kept"] and all(f["properties"]["height_ref"] == "amsl" for f in features)


def test_buildings_the_route_passes_over_are_below_it(capsys: pytest.CaptureFixture[str]) -> None:
    sf = str(MISSIONS / "osmnx__overpass-response-2__sf-buildings-height.json.gz")
    assert main(["obstacles", "info", sf, "--near", str(MISSIONS / "osm-sunset.plan"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["route"]["below the route"] >= 1 and info["route"]["on the route"] >= 1
    assert any("ODbL" in credit for credit in info["attributions"])


def test_a_mission_far_from_every_obstacle_keeps_none(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tools.obstacle_missions import mission_plan

    far = tmp_path / "far.plan"
    far.write_text(dump_plan(mission_plan(40.0, -100.0, 500.0, 30.0, [(40.01, -100.0)])))
    assert main(["convert", str(far), "--obstacles", str(sample(DC))]) == 0
    assert "503 records read, 0 obstacles kept (503 far from the route)" in capsys.readouterr().out


def test_the_first_fetch_covers_the_legs_from_the_vehicles_home(tmp_path: Path) -> None:
    # A mission without a home (PX4's, a file without a home row) flown from the vehicle's home:
    # the leg home -> first waypoint passes a mast; the first fetch already holds it.
    from quicknav_mav.mission.model import AltFrame, Position

    frame = LocalFrame(47.0, 8.0)
    _geojson(tmp_path / "o.geojson", frame, [("mast", [(0, 500)])])
    north = frame.to_geodetic(0, 1000)
    mission = Mission(items=(MissionItem(command=16, x=north[0], y=north[1], z=20.0),))
    near = rewrite_near(
        FlightPlan(mission=mission), ObstacleSources([str(tmp_path / "o.geojson")]).fetch, margin_m=200.0,
        vehicle_home=Position(47.0, 8.0, 400.0, AltFrame.AMSL), altitude="leg",
    )  # fmt: skip
    assert near.rounds == 1 and [s.id for s in near.obstacles.obstacles] == ["mast"]
    assert near.result.changed  # the home leg is rewritten round the mast


def test_an_export_reads_back_as_the_same_obstacles(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Circles are written as their centre Point (radius_m) and a drawn outline polygon for other
    # tools; reading the export back gives each obstacle once, circles as circles.
    from quicknav_mav.formats import read_obstacles

    source = MISSIONS.parent / "example-obstacles.yaml"
    out = tmp_path / "export.geojson"
    assert main(["obstacles", "export", str(source), "--geojson", str(out)]) == 0
    original = read_obstacles(source).obstacles
    assert f"{len(original)} obstacles" in capsys.readouterr().out
    again = ObstacleSources([str(out)]).fetch(None).obstacles
    assert sorted(s.id for s in again) == sorted(s.id for s in original)
    assert {s.id: type(s.shape).__name__ for s in again} == {s.id: type(s.shape).__name__ for s in original}
    assert any(type(s.shape).__name__ == "CircleShape" for s in original)  # the case that matters
