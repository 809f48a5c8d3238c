"""Scenario JSON: every obstacle form, strict numbers and keys, and parse(dump(s)) == s."""

from __future__ import annotations

import pytest
from hypothesis import given, settings

from quicknav_mav.errors import ScenarioError
from quicknav_mav.formats.scenario import Scenario, dump_scenario, parse_scenario
from quicknav_mav.geo import Box, Point2

from .strategies import scenarios


def test_obstacle_forms_and_default_ids() -> None:
    s = parse_scenario(
        '{"p": 1.5, "name": "n", "waypoints": [[0, 0], [10, 2.5]], "obstacles": ['
        '[5, 0], {"center": [1, 2], "half_size": 0.5}, {"center": [3, 3]},'
        ' {"box": [0, 5, 4, 6], "id": "roof"}]}',
        path="s.json",
    )
    assert s.waypoints == (Point2(0, 0), Point2(10, 2.5))
    assert [o.id for o in s.obstacles] == ["O1", "O2", "O3", "roof"]
    assert [o.box for o in s.obstacles] == [
        Box(3.5, -1.5, 6.5, 1.5),
        Box(0.5, 1.5, 1.5, 2.5),
        Box(1.5, 1.5, 4.5, 4.5),
        Box(0, 5, 4, 6),
    ]
    assert s.p == 1.5 and s.name == "n"


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ('{"waypoints": [[0, 0], [1, 1]], "obstacles": [], "p": true}', "p"),
        ('{"waypoints": [[0, 0], [1, "1"]], "obstacles": []}', "waypoints[1][1]"),
        ('{"waypoints": [[0, 0], [1, 1, 1]], "obstacles": []}', "waypoints[1]"),
        ('{"waypoints": [[0, 0], [1, 1]], "obstacles": [{"box": [0, 0, 0, 1]}]}', "obstacles[0].box"),
        (
            '{"waypoints": [[0, 0], [1, 1]], "obstacles": [{"box": [0, 0, 1, 1], "center": [0, 0]}]}',
            "obstacles[0]",
        ),
        ('{"waypoints": [[0, 0], [1, 1]], "obstacles": [{"centre": [0, 0]}]}', "obstacles[0].centre"),
        (
            '{"waypoints": [[0, 0], [1, 1]], "obstacles": [{"id": "a", "box": [0, 0, 1, 1]}, {"id": "a", "box": [2, 2, 3, 3]}]}',
            "obstacles[1].id",
        ),
        ('{"waypoints": [[0, 0], [1, 1]], "obstacles": [7]}', "obstacles[0]"),
        ('{"waypoints": {"a": 1}, "obstacles": []}', "waypoints"),
    ],
)
def test_malformed_fields_are_named(text: str, field: str) -> None:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, path="bad.json")
    assert err.value.field == field and err.value.path == "bad.json"
    assert str(err.value).startswith("bad.json")


@pytest.mark.parametrize("text", ["[1, 2]", '{"waypoints": [[0, Infinity], [1, 1]], "obstacles": []}', "{"])
def test_not_a_scenario(text: str) -> None:
    with pytest.raises(ScenarioError):
        parse_scenario(text)


@settings(max_examples=100, deadline=None)
@given(scenarios())
def test_dump_then_parse_is_identity(scenario: tuple[list[Point2], list]) -> None:  # type: ignore[type-arg]
    wps, obs = scenario
    original = Scenario(waypoints=tuple(wps), obstacles=tuple(obs), p=1.0, name="x", description="y")
    assert parse_scenario(dump_scenario(original)) == original
