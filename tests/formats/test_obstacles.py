"""The obstacle YAML file: schema, local-metre shapes, errors that name the obstacle and field."""

from __future__ import annotations

import pytest

from quicknav_mav.errors import ObstacleFileError
from quicknav_mav.formats.obstacles import parse_obstacles
from quicknav_mav.mission.obstacles import (
    CircleShape,
    LocalBoxShape,
    LocalPointShape,
    PointShape,
    PolygonShape,
)

EXAMPLE = """\
safe_margin_m: 1.0          # default half-size p of a point obstacle's square safe zone
obstacles:
  - id: mast-1
    lat: -35.3629
    lon: 149.1651
    half_size_m: 5.0
    height_m: 40
  - id: hangar
    polygon: [[-35.3631, 149.1660], [-35.3631, 149.1664], [-35.3634, 149.1664]]
  - id: tree
    circle: {lat: -35.3640, lon: 149.1655, radius_m: 8}
  - id: crane
    x: 12.5
    y: -40
  - id: depot
    box: {xmin: 30, ymin: 10, xmax: 55, ymax: 22}
"""


def error(text: str) -> ObstacleFileError:
    with pytest.raises(ObstacleFileError) as caught:
        parse_obstacles(text, path="obstacles.yaml")
    return caught.value


def test_schema_example() -> None:
    obstacles = parse_obstacles(EXAMPLE, path="obstacles.yaml")
    assert obstacles.safe_margin_m == 1.0
    mast, hangar, tree, crane, depot = obstacles.obstacles
    assert mast.shape == PointShape(-35.3629, 149.1651) and mast.half_size_m == 5.0 and mast.height_m == 40.0
    assert isinstance(hangar.shape, PolygonShape) and len(hangar.shape.vertices) == 3
    assert tree.shape == CircleShape(-35.364, 149.1655, 8.0)
    assert crane.shape == LocalPointShape(12.5, -40.0)
    assert depot.shape == LocalBoxShape(30.0, 10.0, 55.0, 22.0)
    assert mast.source == "obstacles.yaml"


def test_empty_file_is_an_empty_set() -> None:
    assert parse_obstacles("").obstacles == ()
    assert parse_obstacles("obstacles: []\n").obstacles == ()


def test_typo_is_an_error_with_a_suggestion() -> None:
    err = error("obstacles:\n  - id: mast\n    lat: 1\n    lon: 2\n    heigth_m: 40\n")
    assert (err.item, err.field) == ("obstacles[0] (id mast)", "heigth_m")
    assert "did you mean 'height_m'?" in str(err)


def test_unknown_top_level_key() -> None:
    err = error("safe_margin: 2\nobstacles: []\n")
    assert err.field == "safe_margin" and "did you mean 'safe_margin_m'" in str(err)


def test_duplicate_key_names_the_line() -> None:
    err = error("obstacles:\n  - id: mast\n    lat: 1\n    lon: 2\n    lat: 3\n")
    assert err.line == 5 and "duplicate key 'lat' (first on line 3)" in str(err)
    assert str(err).startswith("obstacles.yaml line 5")


def test_yaml_syntax_error_names_the_line() -> None:
    err = error("obstacles:\n  - id: a\n    lat: [1, 2\n")
    assert err.line is not None and err.line >= 3 and "invalid YAML" in str(err)


@pytest.mark.parametrize(
    ("entry", "field", "words"),
    [
        ("{id: a, lat: 1}", "lon", "missing 'lon'"),
        ("{id: a, lat: 1, lon: 2, polygon: [[1, 2], [2, 3], [3, 4]]}", "shape", "exactly one shape"),
        ("{id: a}", "shape", "found none"),
        ("{lat: 1, lon: 2}", "id", "needs an id"),
        ("{id: a, lat: 100, lon: 2}", "lat", "outside -90..90"),
        ("{id: a, lat: x, lon: 2}", "lat", "expected a number"),
        ("{id: a, circle: {lat: 1, lon: 2}}", "circle.radius_m", "missing 'radius_m'"),
        ("{id: a, circle: {lat: 1, lon: 2, radius_m: -1}}", "radius_m", "positive"),
        ("{id: a, polygon: [[1, 2], [2, 3]]}", "polygon", "at least 3 vertices"),
        ("{id: a, box: {xmin: 5, ymin: 0, xmax: 1, ymax: 1}}", "box", "min corner"),
        ("{id: a, box: {xmin: 0, ymin: 0, xmax: 1, ymx: 1}}", "box.ymx", "did you mean 'ymax'"),
        ("{id: a, x: 1, y: 2, half_size_m: -3}", "half_size_m", "negative"),
        ("{id: a, x: 1, y: .nan}", "y", "not a finite number"),
    ],
)
def test_schema_errors_name_obstacle_and_field(entry: str, field: str, words: str) -> None:
    err = error(f"obstacles:\n  - {{id: ok, x: 0, y: 0}}\n  - {entry}\n")
    assert err.item is not None and err.item.startswith("obstacles[1]")
    assert err.field == field and words in str(err)


def test_duplicate_ids() -> None:
    err = error("obstacles:\n  - {id: a, x: 0, y: 0}\n  - {id: a, x: 1, y: 1}\n")
    assert (err.item, err.field) == ("obstacles[1] (id a)", "id") and "obstacles[0] already uses it" in str(
        err
    )


def test_bad_margin() -> None:
    assert error("safe_margin_m: -1\n").field == "safe_margin_m"
