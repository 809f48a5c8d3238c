"""GeoJSON export: [lon, lat] order, closed CCW rings, roles, the route through destinations."""

from __future__ import annotations

import json

import pytest

from quicknav_mav.formats.geojson import dump_geojson, polygon_feature
from quicknav_mav.formats.obstacles import parse_obstacles
from quicknav_mav.mission.model import Mission, MissionItem

HOME = MissionItem(command=16, frame=0, x=-35.0, y=149.0, z=580.0)
ITEMS = (
    MissionItem(command=22, x=0.0, y=0.0, z=10.0),  # takeoff "where the vehicle is"
    MissionItem(command=16, x=-35.001, y=149.001, z=10.0),
    MissionItem(command=178, frame=2, param2=5.0),  # no position
    MissionItem(command=195, x=-35.5, y=149.5, z=0.0),  # ROI: a point, not on the route
    MissionItem(command=16, x=-35.002, y=149.003, z=10.0),
)


def by_role(text: str) -> dict[str, list[dict]]:
    document = json.loads(text)
    assert document["type"] == "FeatureCollection"
    roles: dict[str, list[dict]] = {}
    for feature in document["features"]:
        roles.setdefault(feature["properties"]["role"], []).append(feature)
    return roles


def test_mission_points_and_route() -> None:
    roles = by_role(dump_geojson(mission=Mission(items=ITEMS, home=HOME)))
    assert roles["home"][0]["geometry"]["coordinates"] == [149.0, -35.0]
    assert [f["properties"]["seq"] for f in roles["mission-item"]] == [2, 4, 5]
    assert roles["mission-item"][0]["properties"]["command"] == 16
    route = roles["mission-route"][0]["geometry"]
    assert route == {
        "type": "LineString",
        "coordinates": [[149.0, -35.0], [149.001, -35.001], [149.003, -35.002]],
    }


def test_obstacles_safe_zones_and_rewritten_route() -> None:
    obstacles = parse_obstacles(
        "obstacles:\n  - {id: mast, lat: -35.0, lon: 149.0, half_size_m: 3}\n"
        "  - {id: hall, polygon: [[-35.0, 149.0], [-35.1, 149.0], [-35.1, 149.1]]}\n"
        "  - {id: tree, circle: {lat: -35.2, lon: 149.2, radius_m: 8}}\n  - {id: box, x: 1, y: 2}\n"
    )
    zone = [(-35.0, 149.0), (-35.0, 149.1), (-35.1, 149.1), (-35.1, 149.0)]
    roles = by_role(
        dump_geojson(
            rewritten=Mission(items=ITEMS, home=HOME),
            obstacles=obstacles,
            safe_zones=[("hall", zone)],
            route=[(-35.0, 149.0), (-35.05, 149.2), (-35.002, 149.003)],
        )
    )
    assert [f["properties"]["id"] for f in roles["obstacle"]] == ["mast", "hall", "tree"]
    assert roles["obstacle"][0]["properties"]["half_size_m"] == 3.0
    assert roles["obstacle"][2]["properties"]["radius_m"] == 8.0
    assert len(roles["rewritten-route"]) == 1
    assert roles["rewritten-route"][0]["geometry"]["coordinates"][1] == [149.2, -35.05]
    assert roles["safe-zone"][0]["properties"]["id"] == "hall"
    assert "home" not in roles


@pytest.mark.parametrize("clockwise", [True, False])
def test_rings_are_closed_and_counter_clockwise(clockwise: bool) -> None:
    square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]  # (lat, lon)
    ring = polygon_feature(square[::-1] if clockwise else square, {})["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring) == 5
    area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:], strict=False))
    assert area2 > 0


def test_non_finite_coordinates_are_refused() -> None:
    with pytest.raises(ValueError, match="not a finite number"):
        dump_geojson(route=[(0.0, 0.0), (float("nan"), 1.0)])
