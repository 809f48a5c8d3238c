"""``inflight-report``: the report of a real flight (the daemon's flight record and the mock's
track, over loopback UDP, time-accelerated) holds the flown track, the mission before and after
the re-plan and when the obstacle appeared; refusals with their reason; the picture checked by
its elements and labels; a bad or missing file is one line and status 2, nothing written."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats.files import LineLog
from quicknav_mav.formats.flight_record import dump_record_line, parse_flight_record
from quicknav_mav.inflight_report import build_story, summary_text
from quicknav_mav.testing.autopilot_track import write_track

from .rigs import LOSSY_FIRST_LEG_M_S, fly_fake, fly_udp

SVG = "{http://www.w3.org/2000/svg}"


@dataclass(frozen=True)
class Flown:
    record: Path
    track_csv: Path
    track_tlog: Path
    track_points: int
    texts: tuple[str, ...]


def _fly(directory: Path, fly: Any) -> Flown:
    lines = LineLog(directory / "flight.jsonl")
    try:
        run = fly(lambda event: lines.write_line(dump_record_line(event)))
    finally:
        lines.close()
    flight = run.mock.flight
    assert flight is not None
    write_track(directory / "track.csv", flight.track)
    write_track(directory / "track.tlog", flight.track)
    return Flown(directory / "flight.jsonl", directory / "track.csv", directory / "track.tlog",
                 len(flight.track), tuple(run.texts))  # fmt: skip


@pytest.fixture(scope="module")
def udp_flight(tmp_path_factory: pytest.TempPathFactory) -> Flown:
    """An ArduPilot Copter flying; an obstacle appears on a leg ahead (the UDP scenario (a),
    10 % of the companion's frames lost both ways) and the daemon re-plans."""
    return _fly(
        tmp_path_factory.mktemp("udp"),
        lambda record: fly_udp(
            "copter", "ahead", loss=0.1, speedup=3.0, record=record, speed_m_s=LOSSY_FIRST_LEG_M_S / 3.0
        ),
    )


def _lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _shapes(svg: ET.Element, tag: str, css: str) -> list[ET.Element]:
    return [e for e in svg.iter(f"{SVG}{tag}") if e.get("class") == css]


def _points(element: ET.Element) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in (p.split(",") for p in (element.get("points") or "").split())]


def _title(element: ET.Element) -> str:
    title = element.find(f"{SVG}title")
    assert title is not None and title.text is not None
    return title.text


@pytest.mark.timeout(240)
def test_the_report_of_a_flight_shows_the_track_both_missions_and_when_the_obstacle_appeared(
    udp_flight: Flown, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    lines = _lines(udp_flight.record)
    start = min(e["t"] for e in lines)
    added = [e for e in lines if e["kind"] == "obstacle"]
    replans = [e for e in lines if e["kind"] == "replan"]
    # One obstacle added; re-planned (again only if a lossy upload had to be tried once more).
    assert [e["op"] for e in added] == ["add"] and replans, lines
    appeared_s = added[0]["t"] - start
    appeared = f"+{appeared_s:.1f} s"
    replanned = f"+{replans[0]['t'] - start:.1f} s"
    plot, page = tmp_path / "flight.svg", tmp_path / "flight.html"
    status = main(["inflight-report", str(udp_flight.record), "--track", str(udp_flight.track_csv),
                   "--plot", str(plot), "--html", str(page)])  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0
    # The text: when the obstacle appeared, the re-plan with its latency, no refusal.
    assert f"+{appeared_s:7.1f} s  crane-1 appeared at" in out
    assert f"latency {replans[0]['latency_s']:.3f} s" in out
    assert f"{replans[0]['items_before']} -> {replans[0]['items_after']} items" in out
    assert f"re-plans: {len(replans)}" in out
    assert f"track: {udp_flight.track_points} points from {udp_flight.track_csv}" in out

    svg = ET.fromstring(plot.read_text())
    (track,) = _shapes(svg, "polyline", "track")
    assert len(_points(track)) == udp_flight.track_points  # every sample of the flown track
    versions = {e.get("data-version"): e for e in _shapes(svg, "polyline", "mission-version")}
    assert set(versions) == {str(k) for k in range(len(replans) + 1)}
    before, after = versions["0"], versions["1"]
    assert len(_points(before)) == len(replans[0]["before"]) == 4  # the four waypoints
    assert len(_points(after)) == len(replans[0]["after"]) == 4 + replans[0]["inserted"]
    assert _title(before) == "mission v0: before the first re-plan"
    assert _title(after) == f"mission v1: after re-plan 1 at {replanned}"
    # Distinguishable: another colour, and the one before dashed.
    assert before.get("stroke") != after.get("stroke")
    assert before.get("stroke-dasharray") and not after.get("stroke-dasharray")
    (zone,) = _shapes(svg, "polygon", "safe-zone")
    assert zone.get("data-obstacle") == "crane-1"
    assert _title(zone) == f"crane-1 appeared {appeared}"
    labels = [t.text for t in svg.iter(f"{SVG}text")]
    assert f"crane-1 appeared {appeared}" in labels
    assert f"mission v1: after re-plan 1 at {replanned}" in labels and "flown track" in labels
    # A 24 m square (half size 12 m) in the map's metres: the zone is where the record put it.
    xs = [x for x, _ in _points(zone)]
    ys = [y for _, y in _points(zone)]
    assert max(xs) - min(xs) == pytest.approx(max(ys) - min(ys), abs=0.2)

    html = page.read_text()
    assert html.startswith("<!DOCTYPE html>")
    assert 'class="flight-map"' in html and 'class="mission-version" data-version="1"' in html
    assert '<table class="replans">' in html and f"latency {replans[0]['latency_s']:.3f} s" in html
    assert '<table class="obstacles">' in html and "crane-1" in html
    assert "http" not in html.replace("http://www.w3.org/2000/svg", "")  # loads nothing


def test_the_record_alone_draws_its_positions_and_a_tlog_track_reads_as_the_csv(
    udp_flight: Flown, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    positions = sum(1 for e in _lines(udp_flight.record) if e["kind"] == "position")
    plot = tmp_path / "own.svg"
    assert main(["inflight-report", str(udp_flight.record), "--plot", str(plot)]) == 0
    (track,) = _shapes(ET.fromstring(plot.read_text()), "polyline", "track")
    assert len(_points(track)) == positions > 3
    assert f"track: {positions} points from the flight record" in capsys.readouterr().out
    assert main(["inflight-report", str(udp_flight.record), "--track", str(udp_flight.track_tlog)]) == 0
    assert f"track: {udp_flight.track_points} points from {udp_flight.track_tlog}" in capsys.readouterr().out


def test_a_refusal_is_reported_with_its_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # (d): the obstacle appears around the vehicle: nothing can be planned, the mission stays.
    flown = _fly(tmp_path, lambda record: fly_fake("plane", "around", record=record))
    assert flown.texts == ("QuickNav: inside crane-1 at item 3; unchanged",)
    assert main(["inflight-report", str(flown.record), "--html", str(tmp_path / "r.html")]) == 0
    out = capsys.readouterr().out
    assert "re-plans: 0" in out and "refusals: 1" in out
    assert "vehicle-inside at item 3 (crane-1); the mission was left as it was" in out
    assert "vehicle-inside at item 3 (crane-1)" in (tmp_path / "r.html").read_text()


def test_zones_follow_each_move_and_removal_with_their_times() -> None:
    t0 = 1_750_000_000.0
    events = [
        {"kind": "position", "t": t0, "lat": -35.36, "lon": 149.16},
        {
            "kind": "obstacle",
            "t": t0 + 2,
            "op": "add",
            "id": "a",
            "lat": -35.361,
            "lon": 149.16,
            "half_size_m": 5,
        },
        {
            "kind": "obstacle",
            "t": t0 + 3,
            "op": "add",
            "id": "b",
            "lat": -35.362,
            "lon": 149.16,
            "half_size_m": 7,
        },
        {"kind": "obstacle", "t": t0 + 4.5, "op": "move", "id": "a", "lat": -35.363, "lon": 149.16},
        {"kind": "obstacle", "t": t0 + 6, "op": "expire", "id": "b", "lat": None, "lon": None},
        {"kind": "obstacle", "t": t0 + 8, "op": "clear", "id": None},
        {"kind": "blocked", "t": t0 + 9, "code": "too-late", "item": 4, "obstacles": ["a"]},
    ]
    text = "\n".join(dump_record_line(e) for e in events)
    story = build_story(parse_flight_record(text, path="r"))
    zones = [(z.obstacle_id, z.from_s, z.how, z.until_s, z.ended_by, z.half_size_m) for z in story.zones]
    assert zones == [
        ("a", 2.0, "add", 4.5, "move", 5.0),
        ("b", 3.0, "add", 6.0, "expire", 7.0),
        ("a", 4.5, "move", 8.0, "clear", None),  # a move without a size: the feed keeps the old one
    ]
    summary = summary_text(story, "r")
    assert "+    2.0 s  a appeared at -35.361000, 149.160000, half size 5 m, until +4.5 s (move)" in summary
    assert "+    6.0 s  b expired" in summary and "+    8.0 s  every obstacle cleared" in summary
    assert "+    9.0 s  too-late at item 4 (a); the mission was left as it was" in summary


@pytest.mark.parametrize(
    ("content", "says"),
    [
        (None, "no such file"),
        ("", "holds no flight record line"),
        ('{"kind": "position", "t": 1, "lat": 1}\n', "line 1, field lon: position line: missing"),
        (
            '{"kind": "position", "t": 1, "lat": 1, "lon": 2}\n{"kind": "replan", "t": 2, "latency_s": 1}\n',
            "line 2, field before",
        ),
        ("not json at all\n", "holds no flight record line"),
    ],
)
def test_a_bad_or_missing_record_is_one_line_and_status_2_and_nothing_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str | None, says: str
) -> None:
    record = tmp_path / "flight.jsonl"
    if content is not None:
        record.write_text(content)
    plot, page = tmp_path / "out.svg", tmp_path / "out.html"
    assert main(["inflight-report", str(record), "--plot", str(plot), "--html", str(page)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.splitlines()
    assert line.startswith(f"quicknav-mav: error: {record}") and says in line, line
    assert "Traceback" not in captured.err
    assert not plot.exists() and not page.exists()


def test_a_bad_track_or_plot_name_is_one_line_and_status_2(
    udp_flight: Flown, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad_track = tmp_path / "track.csv"
    bad_track.write_text("t_s,lat_deg,lon_deg,alt_m,seq,mode,armed\n1,x,2,3,4,auto,1\n")
    assert main(["inflight-report", str(udp_flight.record), "--track", str(bad_track)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "track.csv line 2, field lat_deg" in line
    assert main(["inflight-report", str(udp_flight.record), "--plot", str(tmp_path / "map.png")]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "--plot writes an .svg file" in line
    assert not (tmp_path / "map.png").exists()
