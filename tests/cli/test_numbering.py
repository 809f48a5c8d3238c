"""A .waypoints file without a home row is reported in its own numbering: by its rows.

The same mission, once with a home row and once without (PX4-style, rows from 0), converted with
the same obstacles: every number the operator reads about the home-less file is the row it is on
in that file (or, for inserted points, in the file written), and the file with a home row keeps
the model's numbering, which is its rows too.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from quicknav_mav.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "missions" / "example.plan"
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"
DO_JUMP = "177"
DO_LAND_START = "189"


def _rows(path: Path) -> list[list[str]]:
    return [line.split("\t") for line in path.read_text().splitlines()[1:] if not line.startswith("#")]


def _without_home(with_home: Path, target: Path) -> None:
    """The file as a PX4-style list: no home row, rows from 0, jump targets by row."""
    rows = _rows(with_home)[1:]
    for index, row in enumerate(rows):
        row[0] = str(index)
        if row[3] == DO_JUMP:
            row[4] = str(int(float(row[4])) - 1)
    target.write_text("QGC WPL 110\n" + "".join("\t".join(row) + "\n" for row in rows))


def _convert(source: Path, out: Path, report: Path, capsys: pytest.CaptureFixture[str]) -> str:
    args = ["convert", str(source), "--obstacles", str(OBSTACLES), "-o", str(out), "--report", str(report)]
    assert main(args) == 0
    return capsys.readouterr().out


def _table(text: str) -> dict[str, str]:
    """Rewritten legs of the text report: label -> new seqs."""
    found = re.findall(r"^  (\d+ -> \d+(?: \(jump [\d >-]+\))?)\s+rewritten\s+\S+\s+(\d+(?:-\d+)?)", text, re.M)
    return dict(found)


def _shifted(label: str, by: int) -> str:
    return re.sub(r"\d+", lambda m: str(int(m.group()) + by), label)


@pytest.fixture
def pair(tmp_path: Path) -> tuple[Path, Path]:
    with_home = tmp_path / "home.waypoints"
    assert main(["convert", str(EXAMPLE), "-o", str(with_home)]) == 0
    without = tmp_path / "px4.waypoints"
    _without_home(with_home, without)
    return with_home, without


def test_a_file_without_a_home_row_is_reported_by_its_rows(
    pair: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with_home, without = pair
    capsys.readouterr()
    text_home = _convert(with_home, tmp_path / "a.waypoints", tmp_path / "a.json", capsys)
    text = _convert(without, tmp_path / "b.waypoints", tmp_path / "b.json", capsys)

    legs_home, legs = _table(text_home), _table(text)
    assert legs, text  # the example has rewritten legs to compare
    # The same legs, one lower: the rows of the file without home. (The with-home run also
    # rewrites the leg from home, which the home-less file cannot check.)
    assert {_shifted(label, +1) for label in legs} <= set(legs_home)

    # The inserted points are on the rows the report names, in the file it wrote.
    out_rows = _rows(tmp_path / "b.waypoints")
    report = json.loads((tmp_path / "b.json").read_text())["missions"][0]
    assert report["text_seq_offset"] == -1
    rewritten = [leg for leg in report["legs"] if leg["status"] == "rewritten"]
    assert {leg["label"] for leg in rewritten} == set(legs)
    for leg in rewritten:
        named = [int(n) for n in legs[leg["label"]].split("-")]
        rows = [point["seq"] - 1 for point in leg["inserted"]]  # seq fields stay the model's
        assert [rows[0], rows[-1]][: len(named)] == named
        for row, point in zip(rows, leg["inserted"], strict=True):
            assert int(out_rows[row][0]) == row
            got = (float(out_rows[row][8]), float(out_rows[row][9]))
            assert got == pytest.approx((point["lat"], point["lon"]), abs=1e-7)
        # and the leg's ends are the input's rows named by its label
        start, end = (int(n) for n in leg["label"].split(" -> "))
        assert (start, end) == (leg["from_seq"] - 1, leg["to_seq"] - 1)

    # Warnings name rows too: the DO_LAND_START the text names is on that row of the input.
    landing = re.search(r"DO_LAND_START at seq (\d+)", text)
    assert landing is not None, text
    assert _rows(without)[int(landing.group(1))][3] == DO_LAND_START
    camera = re.search(r"DO_SET_CAM_TRIGG_DIST\) on leg (\d+ -> \d+)", text)
    assert camera is not None and camera.group(1) in legs
    assert "this report numbers items by its rows" in text


def test_a_file_with_a_home_row_keeps_the_model_numbering(
    pair: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with_home, _ = pair
    capsys.readouterr()
    text = _convert(with_home, tmp_path / "a.waypoints", tmp_path / "a.json", capsys)
    report = json.loads((tmp_path / "a.json").read_text())["missions"][0]
    assert report["text_seq_offset"] == 0
    landing = re.search(r"DO_LAND_START at seq (\d+)", text)
    assert landing is not None
    assert _rows(with_home)[int(landing.group(1))][3] == DO_LAND_START
    for leg in report["legs"]:
        assert leg["label"].startswith(f"{leg['from_seq']} -> ")
    assert "[numbering]" not in text
