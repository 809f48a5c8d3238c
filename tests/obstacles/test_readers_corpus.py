"""Every real sample of the obstacle corpus reads, with counts taken independently of the readers."""

from __future__ import annotations

import collections
import gzip
import json
import re
import zipfile

import osmium
import pytest

from quicknav_mav.formats.files import iter_lines
from quicknav_mav.formats.obstacle_sources import scan_file, sniff_file
from quicknav_mav.formats.obstacles_dof import FT, scan_dof
from quicknav_mav.mission.obstacles import HeightRef, LineShape, PointShape, PolygonShape, Restriction
from tests.obstacles.corpus import CHG, DC, ED269, NATS, OBSTACLES, PBF, SF, SWISS, sample

DOF_STATES = sorted(p.name for p in (OBSTACLES / "dof").glob("*.Dat"))


def _dof_records(name: str) -> list[bytes]:
    """The records after the header rule, as the FAA lays them out: every non-blank line."""
    lines = sample(f"dof/{name}").read_bytes().split(b"\r\n")
    rule = next(i for i, line in enumerate(lines) if line.startswith(b"-----"))
    return [line for line in lines[rule + 1 :] if line.strip()]


@pytest.mark.parametrize("name", DOF_STATES)
def test_dof_state_files_read_every_record(name: str) -> None:
    records = _dof_records(name)
    result = scan_dof(iter_lines(sample(f"dof/{name}")), path=name)
    assert result.read == len(records) == len(result.obstacles)
    unverified = sum(line[10:11] == b"U" for line in records)
    assert sum("unverified" in spec.flags for spec in result.obstacles) == unverified
    assert [spec.id for spec in result.obstacles] == [line[:9].decode() for line in records]
    assert all(spec.height_ref is HeightRef.AMSL for spec in result.obstacles)


def test_dof_record_fields_are_converted_exactly() -> None:
    # 11-020095 O US DC DISTRICT OF COLU 38 47 33.64N 077 02 16.86W BRIDGE 1 00129 00129 R 1 B N ...
    first = scan_dof(iter_lines(sample(DC)), path=DC).obstacles[0]
    assert first.id == "11-020095" and first.kind == "BRIDGE"
    assert isinstance(first.shape, PointShape)
    assert first.shape.lat_deg == pytest.approx(38 + 47 / 60 + 33.64 / 3600, abs=1e-12)
    assert first.shape.lon_deg == pytest.approx(-(77 + 2 / 60 + 16.86 / 3600), abs=1e-12)
    assert first.height_m == pytest.approx(129 * FT)
    assert first.accuracy_m == pytest.approx(20 * FT) and first.vertical_accuracy_m == pytest.approx(10 * FT)
    assert first.flags == frozenset()


def test_alaska_and_pacific_records_keep_their_hemispheres() -> None:
    alaska = scan_dof(iter_lines(sample("dof/faa-dof-2024-02-18__02-AK.Dat"))).obstacles
    east = [s for s in alaska if s.shape.lon_deg > 0]  # type: ignore[union-attr]
    assert len(east) == 7  # Shemya Island, east of 180° (PROVENANCE.md)
    pacific = scan_dof(iter_lines(sample("dof/faa-dof-2024-02-18__Pacific.Dat"))).obstacles
    south = sum(1 for s in pacific if s.shape.lat_deg < 0)  # type: ignore[union-attr]
    assert south == sum(line[46:47] == b"S" for line in _dof_records("faa-dof-2024-02-18__Pacific.Dat"))


def test_dof_change_file_keeps_adds_and_new_and_cancels_the_rest() -> None:
    records = [line for line in sample(CHG).read_bytes().split(b"\r\n")[4:] if line.strip()]
    actions = collections.Counter(line[:10].strip().decode() for line in records)
    assert actions == {"ADD": 3947, "OLD": 1079, "NEW": 1079, "DISMANTLE": 98, "REMOVE": 3}
    result = scan_dof(iter_lines(sample(CHG)), path=CHG)
    assert result.read == len(records)
    assert len(result.obstacles) == actions["ADD"] + actions["NEW"]
    gone = {
        line[10:19].decode() for line in records if line[:10].strip() in (b"OLD", b"DISMANTLE", b"REMOVE")
    }
    assert result.cancelled == gone


def test_kml_samples_read_every_placemark_and_polygon() -> None:
    for name in (
        NATS,
        "kml/interuss-monitoring__che-flight_intents-conflicting_flights.kml",
        "kml/qgc__MissionManager-UnitTest-GoodPolygon.kml",
    ):
        text = sample(name).read_text()
        result, _ = scan_file(str(sample(name)), None)
        assert result.read == len(re.findall(r"<Placemark[\s>]", text)), name
        assert len(result.obstacles) == len(re.findall(r"<Polygon[\s>]", text)), name
        assert all(isinstance(s.shape, PolygonShape) for s in result.obstacles)
    nats, _ = scan_file(str(sample(NATS)), None)
    # Extruded relativeToGround: the upper limit in metres is every vertex's altitude.
    assert {s.height_ref for s in nats.obstacles} == {HeightRef.AGL}
    assert nats.obstacles[0].id == "EGD001 TREVOSE HEAD" and nats.obstacles[0].height_m == pytest.approx(
        304.8
    )
    intents, _ = scan_file(
        str(sample("kml/interuss-monitoring__che-flight_intents-conflicting_flights.kml")), None
    )
    assert {s.height_ref for s in intents.obstacles} == {HeightRef.AMSL}


@pytest.mark.parametrize(
    "name",
    ["geojson/zanppa-dronemap__fi-rajoitukset.geojson", "geojson/zanppa-dronemap__fi-valvottu.geojson"],
)
def test_geojson_samples_read_every_feature(name: str) -> None:
    document = json.loads(sample(name).read_text())
    result, _ = scan_file(str(sample(name)), None)
    assert result.read == len(document["features"]) == len(result.obstacles)
    assert [s.id for s in result.obstacles] == [f["id"] for f in document["features"]]
    assert all("height-unknown" in s.flags for s in result.obstacles)  # no heights in these files


def test_ed269_sample_reads_every_volume_with_its_limits() -> None:
    document = json.loads(sample(ED269).read_text())
    result, _ = scan_file(str(sample(ED269)), None)
    assert result.read == len(document["features"]) == 6
    assert len(result.obstacles) == sum(len(f["geometry"]) for f in document["features"]) == 10
    montreux = result.obstacles[0]
    assert montreux.restriction is Restriction.PROHIBITED and montreux.height_ref is HeightRef.AMSL
    assert montreux.height_m == 6259 and not montreux.schedule.permanent
    gantrisch = [s for s in result.obstacles if s.id.startswith("Gantrisch")]
    assert [s.height_m for s in gantrisch] == [pytest.approx(250 * FT)] * 2  # FT converted
    assert len({s.id for s in result.obstacles}) == 10  # the repeated identifier made unique


def test_ed318_samples_and_the_swiss_national_set() -> None:
    for name in sorted(p.name for p in (OBSTACLES / "ed318").glob("*.json")):
        if name.startswith("ed318-schema__examples-Invalid"):
            continue
        document = json.loads(sample(f"ed318/{name}").read_text())
        features = document["features"] if document.get("type") == "FeatureCollection" else [document]
        parts = sum(len(f["geometry"].get("geometries", [f["geometry"]])) for f in features)
        result, _ = scan_file(str(sample(f"ed318/{name}")), None)
        assert (result.read, len(result.obstacles)) == (len(features), parts), name
    with zipfile.ZipFile(sample(SWISS)) as archive:
        swiss = json.loads(archive.read("SwissGeozones_ED318_Testdaten.json"))
    assert sniff_file(str(sample(SWISS))) == "ed318"
    result, _ = scan_file(str(sample(SWISS)), None)
    assert result.read == len(swiss["features"]) == len(result.obstacles) == 1179
    assert {s.restriction for s in result.obstacles} == {Restriction.REQ_AUTHORISATION}
    scheduled = sum(1 for f in swiss["features"] if f["properties"].get("limitedApplicability"))
    assert sum(not s.schedule.permanent for s in result.obstacles) == scheduled == 57


def test_overpass_buildings_with_heights_levels_or_none() -> None:
    document = json.loads(gzip.decompress(sample(SF).read_bytes()))
    buildings = [e for e in document["elements"] if e["type"] != "node" and "building" in e.get("tags", {})]
    with_height = sum("height" in e["tags"] for e in buildings)
    levels_only = sum("height" not in e["tags"] and "building:levels" in e["tags"] for e in buildings)
    result, _ = scan_file(str(sample(SF)), None)
    assert result.read == len(buildings) == 617
    flags = collections.Counter(tuple(sorted(s.flags)) for s in result.obstacles)
    assert flags[()] == with_height == 574
    assert flags[("height-from-levels",)] == levels_only
    assert flags[("height-unknown",)] == len(buildings) - with_height - levels_only
    ucsf = next(s for s in result.obstacles if s.id == "way/86333738")  # height "15m"
    assert ucsf.height_m == 15.0 and ucsf.height_ref is HeightRef.AGL
    assert "ODbL" in (result.attribution or "")


class _Count(osmium.SimpleHandler):  # type: ignore[misc]
    """Independent counts: buildings (closed ways, multipolygon relations) and tall structures."""

    def __init__(self) -> None:
        super().__init__()
        self.count: collections.Counter[str] = collections.Counter()

    TALL = {
        "tower",
        "mast",
        "chimney",
        "communications_tower",
        "water_tower",
        "crane",
        "flagpole",
        "silo",
        "lighthouse",
        "storage_tank",
    }

    def node(self, node) -> None:  # type: ignore[no-untyped-def]
        tags = node.tags
        if (
            tags.get("building", "no") != "no"
            or tags.get("power") in ("tower", "portal")
            or tags.get("aerialway") == "pylon"
            or tags.get("man_made") in self.TALL
        ):
            self.count["node"] += 1

    def way(self, way) -> None:  # type: ignore[no-untyped-def]
        if "building" in way.tags:
            self.count["building way"] += 1

    def relation(self, relation) -> None:  # type: ignore[no-untyped-def]
        if "building" in relation.tags and relation.tags.get("type") == "multipolygon":
            self.count["building relation"] += 1


def test_osm_pbf_buildings_and_towers_without_heights() -> None:
    counter = _Count()
    counter.apply_file(str(sample(PBF)))
    result, _ = scan_file(str(sample(PBF)), None)
    assert counter.count["building way"] == 3722
    assert (
        result.read
        == counter.count["building way"] + counter.count["building relation"] + counter.count["node"]
    )
    kinds = collections.Counter(s.kind for s in result.obstacles)
    assert kinds["power=tower"] == 248
    assert all("height-unknown" in s.flags for s in result.obstacles)  # no height tags in 2013


@pytest.mark.parametrize("name", sorted(p.name for p in (OBSTACLES / "openair").glob("*.txt")))
def test_openair_airspaces_by_class(name: str) -> None:
    text = sample(f"openair/{name}").read_text()
    classes = collections.Counter(line[3:].strip() for line in text.splitlines() if line.startswith("AC "))
    result, _ = scan_file(str(sample(f"openair/{name}")), None)
    assert result.read == sum(classes.values()) == len(result.obstacles)
    assert (
        collections.Counter(s.kind.removeprefix("OpenAir class ") for s in result.obstacles if s.kind)
        == classes
    )
    if "de-full" in name:
        assert classes["R"] == 120 and classes["Q"] == 120
        assert {s.restriction for s in result.obstacles if s.kind == "OpenAir class R"} == {
            Restriction.REQ_AUTHORISATION
        }


@pytest.mark.parametrize(
    ("removed", "horizontal_m", "vertical_m"),
    [
        (r"<aixm:horizontalAccuracy[^>]*>25</aixm:horizontalAccuracy>", 50.0, 77 * FT),
        (r"<aixm:verticalAccuracy[^>]*>77</aixm:verticalAccuracy>", 25 * FT, 30.0),
    ],
)
def test_an_aixm_part_without_an_accuracy_is_taken_at_etod_area_1(
    tmp_path, removed: str, horizontal_m: float, vertical_m: float
) -> None:
    text = sample("aixm/swiftaixm__fixtures-aixm51-obstacles-uk.xml").read_text()
    stripped = tmp_path / "uk.xml"
    stripped.write_text(re.sub(removed, "", text))
    (mast,) = scan_file(str(stripped), None)[0].obstacles
    assert "accuracy-unknown" in mast.flags  # never 0 m, never silent
    assert mast.accuracy_m == pytest.approx(horizontal_m)
    assert mast.vertical_accuracy_m == pytest.approx(vertical_m)


def test_aixm_structures_and_parts() -> None:
    uk, _ = scan_file(str(sample("aixm/swiftaixm__fixtures-aixm51-obstacles-uk.xml")), None)
    (mast,) = uk.obstacles
    assert mast.id == "UK0229G149F" and mast.height_ref is HeightRef.AMSL
    assert mast.height_m == pytest.approx(977 * FT) and mast.accuracy_m == pytest.approx(25 * FT)
    assert mast.shape == PointShape(51.0665889, -3.6193167)  # EPSG::4326: latitude first
    text = sample("aixm/swiftaixm__fixtures-aixm51-obstacles-ch.xml").read_text()
    ch, _ = scan_file(str(sample("aixm/swiftaixm__fixtures-aixm51-obstacles-ch.xml")), None)
    assert ch.read == len(re.findall(r"<aixm:VerticalStructure ", text)) == 3
    parts = len(re.findall(r"<aixm:ElevatedPoint ", text)) + len(re.findall(r"<aixm:ElevatedCurve ", text))
    assert len(ch.obstacles) == parts == 34
    assert ch.dropped == {"no part with a geometry": 1}  # the CATENARY whose parts are all nil
    vegetation = ch.obstacles[0]
    assert vegetation.shape == PointShape(46.97553642, 8.37464869)  # CRS84: longitude first
    spans = [s for s in ch.obstacles if isinstance(s.shape, LineShape)]
    assert len(spans) == 16 and all("height-from-parts" in s.flags for s in spans)
    pylons = max(
        s.height_m for s in ch.obstacles if s.id.startswith("TL") and isinstance(s.shape, PointShape)
    )
    assert {s.height_m for s in spans} == {pylons}
