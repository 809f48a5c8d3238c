"""``convert --html FILE``: one self-contained page (map, every leg, warnings) that opens
offline; checked structurally, then rendered in headless Chromium."""

from __future__ import annotations

import json
import re
import struct
import zlib
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.geo.frame import LocalFrame
from tests.cli.html_checks import SVG_NAMESPACE, Page, run_chromium

ROOT = Path(__file__).resolve().parents[2]
FIGURE4 = ROOT / "missions" / "figure4.plan"
HOME = (-35.363261, 149.165230)


def _convert(tmp_path: Path, mission: Path, obstacles: Path, *more: str) -> tuple[str, dict]:
    html, report = tmp_path / "report.html", tmp_path / "report.json"
    args = ["convert", str(mission), "--obstacles", str(obstacles), "-o", str(tmp_path / "out.plan")]
    assert main([*args, "--html", str(html), "--report", str(report), *more]) == 0
    return html.read_text(encoding="utf-8"), json.loads(report.read_text())["missions"][0]


def _long_mission(tmp_path: Path) -> tuple[Path, Path]:
    """A 6 km survey line with a mast on its second leg: the detour is far smaller than the map."""
    frame = LocalFrame(*HOME)
    rows = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]}\t{HOME[1]}\t584\t1"]
    for seq, (x, y) in enumerate([(0, 2000), (0, 4000), (2000, 4000), (2000, 0)], start=1):
        lat, lon = frame.to_geodetic(x, y)
        rows.append(f"{seq}\t0\t3\t16\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t10\t1")
    mission = tmp_path / "long.waypoints"
    mission.write_text("\n".join(rows) + "\n")
    lat, lon = frame.to_geodetic(0, 3000)
    obstacles = tmp_path / "mast.yaml"
    obstacles.write_text(f"safe_margin_m: 8\nobstacles:\n  - id: mast\n    lat: {lat}\n    lon: {lon}\n")
    return mission, obstacles


def test_the_page_holds_the_map_every_leg_and_every_warning(tmp_path: Path) -> None:
    text, report = _convert(tmp_path, FIGURE4, ROOT / "missions" / "figure4-obstacles.yaml")
    page = Page(text)
    assert len(page.with_class("svg", "map")) == 1 and len(page.with_class("svg", "profile")) == 1
    assert page.with_class("g", "scale-bar") and page.with_class("g", "north-arrow")
    assert page.with_class("text", "lat") and page.with_class("text", "lon")
    # The leg table: one row per leg of the JSON report, in the input's numbering, same status.
    legs = [row for row in page.rows if row and row[0] != "leg (input seqs)"]
    assert [(row[0].split(" -> ")[0], row[2]) for row in legs] == [
        (str(leg["from_seq"]), leg["status"]) for leg in report["legs"]
    ]
    assert sum(int(row[5]) for row in legs) == report["totals"]["inserted"] == 4
    # Every warning the JSON report has, with its code and message.
    for warning in report["warnings"]:
        assert f"{warning['code']} {warning['message']}" in page.items
    # Every avoidance point is drawn and labelled with its output seq.
    labels = {t for t in re.findall(r'class="label">([^<]+)<', text)}
    assert {str(p["seq"]) for leg in report["legs"] for p in leg["inserted"]} <= labels


def test_the_page_loads_nothing_from_anywhere(tmp_path: Path) -> None:
    text, _ = _convert(tmp_path, FIGURE4, ROOT / "missions" / "figure4-obstacles.yaml")
    page = Page(text)
    assert not [
        t for t, _ in page.tags if t in ("script", "link", "img", "iframe", "object", "embed", "image")
    ]
    for tag, attrs in page.tags:
        for name, value in attrs.items():
            if name == "xmlns":
                assert value == SVG_NAMESPACE  # a name, never fetched
            else:
                assert not re.search(r"(https?:|//|url\()", value or ""), (tag, name, value)
    assert "@import" not in text and "url(" not in text


def test_a_long_mission_gets_an_inset_per_detour(tmp_path: Path) -> None:
    mission, obstacles = _long_mission(tmp_path)
    text, report = _convert(tmp_path, mission, obstacles)
    rewritten = [leg for leg in report["legs"] if leg["status"] == "rewritten"]
    assert len(rewritten) == 1
    assert len(Page(text).with_class("figure", "inset")) == 1
    # The short Figure 4 mission shows its detours on the map itself: no insets.
    small, _ = _convert(tmp_path, FIGURE4, ROOT / "missions" / "figure4-obstacles.yaml")
    assert not Page(small).with_class("figure", "inset")


def test_html_is_written_with_the_other_outputs_all_or_nothing(tmp_path: Path) -> None:
    html = tmp_path / "r.html"
    bad = tmp_path / "missing-obstacles.yaml"
    args = [
        "convert",
        str(FIGURE4),
        "--obstacles",
        str(bad),
        "-o",
        str(tmp_path / "o.plan"),
        "--html",
        str(html),
    ]
    assert main(args) == 2
    assert not html.exists() and not (tmp_path / "o.plan").exists()


def _png_pixels(png: bytes) -> tuple[int, int, bytes]:
    """Width, height and the RGB(A) rows of an 8-bit PNG (filters undone), stdlib only."""
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    at, data, width, height, channels = 8, b"", 0, 0, 0
    while at < len(png):
        (length,) = struct.unpack(">I", png[at : at + 4])
        kind, body = png[at + 4 : at + 8], png[at + 8 : at + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6)
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            data += body
        at += 12 + length
    raw, stride, out, previous = (
        zlib.decompress(data),
        width * channels,
        bytearray(),
        bytearray(width * channels),
    )
    for row in range(height):
        kind, line = (
            raw[row * (stride + 1)],
            bytearray(raw[row * (stride + 1) + 1 : (row + 1) * (stride + 1)]),
        )
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = previous[i], previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += line
        previous = line
    return width, channels, bytes(out)


_PROBE = """<script>
const boxes = [...document.querySelectorAll('svg.map text.label')].map(t => t.getBoundingClientRect());
let overlaps = 0;
for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++) {
  const a = boxes[i], b = boxes[j];
  if (a.left < b.right - 0.5 && b.left < a.right - 0.5 && a.top < b.bottom - 0.5 && b.top < a.bottom - 0.5) overlaps++;
}
const map = document.querySelector('svg.map').getBoundingClientRect();
const out = document.createElement('pre');
out.id = 'probe';
out.textContent = JSON.stringify({labels: boxes.length, overlaps, mapWidth: map.width, mapHeight: map.height,
  rows: document.querySelectorAll('table.legs tbody tr').length,
  fetched: performance.getEntriesByType('resource').length});
document.body.appendChild(out);
</script>"""


def test_the_page_renders_in_headless_chromium(tmp_path: Path) -> None:
    text, report = _convert(tmp_path, FIGURE4, ROOT / "missions" / "figure4-obstacles.yaml")
    page = tmp_path / "report.html"
    # The DOM as Chromium laid it out, with a probe script appended to a copy of the page.
    probed = tmp_path / "probed.html"
    probed.write_text(text.replace("</body>", _PROBE + "</body>"), encoding="utf-8")
    dom = run_chromium(probed, "--dump-dom", "--virtual-time-budget=5000")
    found = re.search(r'<pre id="probe">([^<]+)</pre>', dom.stdout)
    assert found, dom.stderr[-2000:]
    probe = json.loads(found.group(1).replace("&quot;", '"'))
    assert probe["rows"] == len(report["legs"])
    assert probe["labels"] >= 8 and probe["overlaps"] == 0
    assert probe["mapWidth"] > 500 and probe["mapHeight"] > 300
    assert probe["fetched"] == 0  # nothing loaded but the page itself
    # A screenshot of the page itself: the rewritten legs' green and the avoidance points' pink
    # are on screen, so the inline SVG was drawn.
    shot = tmp_path / "shot.png"
    done = run_chromium(page, f"--screenshot={shot}", "--window-size=1000,1400")
    assert shot.exists(), done.stderr[-2000:]
    width, channels, pixels = _png_pixels(shot.read_bytes())
    colours = {pixels[i : i + 3] for i in range(0, len(pixels), channels)}
    assert bytes.fromhex("1b9e77") in colours and bytes.fromhex("e7298a") in colours


@pytest.mark.parametrize("flag", ["--html"])
def test_html_flag_is_documented(flag: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["convert", "--help"])
    assert flag in capsys.readouterr().out
    assert flag in (ROOT / "docs" / "usage.md").read_text()


def test_a_waypoints_file_without_a_home_row_says_it_is_numbered_by_its_rows(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frame = LocalFrame(*HOME)
    rows = ["QGC WPL 110", f"0\t0\t3\t22\t0\t0\t0\t0\t{HOME[0]}\t{HOME[1]}\t10\t1"]
    for seq, (x, y) in enumerate([(0, 200), (100, 200)], start=1):
        lat, lon = frame.to_geodetic(x, y)
        rows.append(f"{seq}\t0\t3\t16\t0\t0\t0\t0\t{lat:.7f}\t{lon:.7f}\t10\t1")
    mission = tmp_path / "px4.waypoints"
    mission.write_text("\n".join(rows) + "\n")
    html = tmp_path / "r.html"
    assert main(["convert", str(mission), "--html", str(html)]) == 0
    note = "has no home row: this report numbers items by its rows (the first is row 0)"
    assert note in capsys.readouterr().out
    assert any(note in item for item in Page(html.read_text()).items)
    # A file with a home row is numbered as its rows are: no note.
    assert main(["convert", str(FIGURE4), "-o", str(tmp_path / "f.waypoints")]) == 0
    capsys.readouterr()
    assert main(["convert", str(tmp_path / "f.waypoints")]) == 0
    assert note not in capsys.readouterr().out
