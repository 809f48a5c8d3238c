"""Malformed obstacle files, made from the real samples, are refused through the CLI: one line naming
the file, the line or record and the field, status 2, nothing written."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats import dump_plan
from tests.obstacles.corpus import DC, ED269, GOOD_KML, MISSIONS, NATS, sample
from tools.obstacle_missions import mission_plan


def _dof_line(number: int, edit: Callable[[bytes], bytes]) -> Callable[[Path], Path]:
    def make(folder: Path) -> Path:
        lines = sample(DC).read_bytes().split(b"\r\n")
        lines[number - 1] = edit(lines[number - 1])
        target = folder / "broken.Dat"
        target.write_bytes(b"\r\n".join(lines))
        return target

    return make


def _replace(line: bytes, start: int, text: bytes) -> bytes:
    return line[:start] + text + line[start + len(text) :]


def _broken_kml(folder: Path) -> Path:
    data = sample(NATS).read_bytes()
    target = folder / "cut.kml"
    target.write_bytes(data[: len(data) // 2])  # a download cut half-way
    return target


def _bad_xml_kml(folder: Path) -> Path:
    target = folder / "PolygonBadXml.kml"
    shutil.copy(sample("kml/qgc__MissionManager-UnitTest-PolygonBadXml.kml"), target)
    return target


def _swapped_geojson(folder: Path) -> Path:
    # QGroundControl's Redmond polygon written [lat, lon]: latitude -122.1 cannot be.
    text = sample(GOOD_KML).read_text()
    ring = [
        [float(v) for v in p.split(",")[:2]]
        for p in text.split("<coordinates>")[1].split("</coordinates>")[0].split()
    ]
    feature = {
        "type": "Feature",
        "properties": {},
        "geometry": {"type": "Polygon", "coordinates": [[[lat, lon] for lon, lat in ring]]},
    }
    target = folder / "swapped.geojson"
    target.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}))
    return target


def _ed269_unit(folder: Path) -> Path:
    document = json.loads(sample(ED269).read_text())
    document["features"][1]["geometry"][0]["uomDimensions"] = "YD"
    target = folder / "unit.json"
    target.write_text(json.dumps(document))
    return target


CASES = {
    "truncated DOF line": (
        _dof_line(9, lambda line: line[:80]),
        ["broken.Dat line 9", "field record", "truncated"],
    ),
    "bad DMS": (
        _dof_line(7, lambda line: _replace(line, 35, b"38 67 33.64N")),
        ["broken.Dat line 7", "field latitude"],
    ),
    "unknown accuracy code": (
        _dof_line(6, lambda line: _replace(line, 97, b"X")),
        ["broken.Dat line 6", "field horizontal accuracy"],
    ),
    "KML that is not XML": (_bad_xml_kml, ["PolygonBadXml.kml line 1", "not well-formed XML"]),
    "KML cut half-way": (_broken_kml, ["cut.kml line ", "not well-formed XML"]),
    "GeoJSON in [lat, lon]": (
        _swapped_geojson,
        ["swapped.geojson", "features[0]", "field geometry.coordinates[0][0]", "[lat, lon]"],
    ),
    "ED-269 unknown unit": (
        _ed269_unit,
        ["unit.json", "item features[1]", "field geometry[0].uomDimensions", "'YD'"],
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_malformed_file_is_one_line_status_2_nothing_written(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    make, expected = CASES[case]
    bad = make(tmp_path)
    mission = tmp_path / "mission.plan"
    shutil.copy(MISSIONS / "dof-washington.plan", mission)
    before = sorted(p.name for p in tmp_path.iterdir())
    status = main(
        [
            "convert",
            str(mission),
            "--obstacles",
            str(bad),
            "-o",
            str(tmp_path / "out.plan"),
            "--report",
            str(tmp_path / "r.json"),
        ]
    )
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1, err
    for part in expected:
        assert part in err, (part, err)
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_swapped_geojson_inside_the_valid_range_is_caught_near_the_route(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Finland written [lat, lon] is a valid place (in Iran): only the route tells it is wrong.
    document = json.loads(sample("geojson/zanppa-dronemap__fi-valvottu.geojson").read_text())
    for feature in document["features"]:
        feature["geometry"]["coordinates"] = [
            [[lat, lon] for lon, lat in ring] for ring in feature["geometry"]["coordinates"]
        ]
    swapped = tmp_path / "fi.geojson"
    swapped.write_text(json.dumps(document))
    helsinki = tmp_path / "helsinki.plan"
    helsinki.write_text(dump_plan(mission_plan(60.10, 24.60, 50.0, 40.0, [(60.50, 24.90)])))
    assert main(["convert", str(helsinki), "--obstacles", str(swapped)]) == 2
    err = capsys.readouterr().err
    assert "fi.geojson" in err and "field coordinates" in err and "[lat, lon]" in err
    # The file as published reads, and its controlled-airspace polygon blocks the leg.
    shutil.copy(sample("geojson/zanppa-dronemap__fi-valvottu.geojson"), tmp_path / "fi-ok.geojson")
    # --altitude 10 chosen: the leg flies at 40 m, and the default would ask for the choice
    assert main(["convert", str(helsinki), "--obstacles", str(tmp_path / "fi-ok.geojson"), "--altitude", "10"]) == 0
    assert "EFHK" in capsys.readouterr().out


def test_unknown_format_is_refused_naming_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    odd = tmp_path / "notes.dat"
    odd.write_text("these are not obstacles\n")
    assert main(["obstacles", "info", str(odd)]) == 2
    err = capsys.readouterr().err
    assert "notes.dat line 1, field format" in err and "cannot tell" in err


@pytest.mark.parametrize(
    "name, expected",
    [
        (
            "kml/qgc__MissionManager-UnitTest-MissingPolygonNode.kml",
            ["MissingPolygonNode.kml, field geometry", "1 placemark without geometry"],
        ),
        (
            "kml/qgc__MissionManager-UnitTest-PolygonBadXml.kml",
            ["PolygonBadXml.kml line 1", "not well-formed XML"],
        ),
        (
            "ed318/ed318-schema__examples-InvalidExample_GeoZone_2_Layers.json",
            ["item features[0], field properties.type", "ED-269 spelling"],
        ),
    ],
)
def test_the_corpus_own_broken_files_are_refused(
    name: str, expected: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["obstacles", "info", str(sample(name))]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(part in err for part in expected), err
