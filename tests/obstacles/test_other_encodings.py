"""Formats without a real sample in the corpus, built from real records by the published layout (the
FAA daily CSV, KMZ), XML that tries entities, and the lazy imports of the heavy libraries."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats.files import iter_lines
from quicknav_mav.formats.obstacle_sources import scan_file, sniff_file
from quicknav_mav.formats.obstacles_dof import scan_dof
from tests.obstacles.corpus import DC, GOOD_KML, sample

HEADER = "OAS,VERIFIED STATUS,COUNTRY,STATE,CITY,LATDEC,LONDEC,DMSLAT,DMSLON,TYPE,QUANTITY,AGL,AMSL,LIGHTING,ACCURACY,MARKING,FAA STUDY,ACTION,JDATE"


def _csv_from_fixed_width(limit: int = 60) -> str:
    """Real DC records in the daily CSV's columns (decimal degrees to 6 places, as the FAA's)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\r\n")
    writer.writerow(HEADER.split(","))
    lines = sample(DC).read_bytes().decode("latin-1").split("\r\n")[4 : 4 + limit]
    for line in lines:

        def dms(text: str) -> float:
            d, m, s = text[:-1].split()
            value = int(d) + int(m) / 60 + float(s) / 3600
            return -value if text[-1] in "SW" else value

        writer.writerow(
            [line[0:9], line[10], line[12:14], line[15:17], line[18:34], f"{dms(line[35:47]):.6f}", f"{dms(line[48:61]):.6f}",
             line[35:47], line[48:61], line[62:80], line[81], line[83:88], line[89:94], line[95], f" {line[97]}{line[99]}",
             line[101], line[103:117], line[118], line[120:127]]
        )  # fmt: skip
    return out.getvalue()


def test_the_daily_csv_gives_the_same_obstacles_as_the_fixed_width_records(tmp_path: Path) -> None:
    target = tmp_path / "DAILY_DOF.CSV"
    target.write_text(_csv_from_fixed_width())
    assert sniff_file(str(target)) == "dof-csv"
    from_csv, _ = scan_file(str(target), None)
    fixed = scan_dof(iter_lines(sample(DC))).obstacles[:60]
    assert from_csv.read == 60
    for a, b in zip(from_csv.obstacles, fixed, strict=True):
        assert (a.id, a.kind, a.height_m, a.accuracy_m, a.vertical_accuracy_m, a.flags) == (
            b.id, b.kind, b.height_m, b.accuracy_m, b.vertical_accuracy_m, b.flags,
        )  # fmt: skip
        assert a.shape.lat_deg == pytest.approx(b.shape.lat_deg, abs=1e-6)  # type: ignore[union-attr]


def test_a_bad_csv_row_names_its_line_and_column(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = _csv_from_fixed_width(5).split("\r\n")
    cells = rows[3].split(",")
    cells[5] = "38.x"
    rows[3] = ",".join(cells)
    target = tmp_path / "DAILY_DOF.CSV"
    target.write_text("\r\n".join(rows))
    assert main(["obstacles", "info", str(target)]) == 2
    err = capsys.readouterr().err
    assert "DAILY_DOF.CSV line 4, field LATDEC" in err


def test_a_kmz_is_its_kml(tmp_path: Path) -> None:
    kmz = tmp_path / "polygon.kmz"
    with zipfile.ZipFile(kmz, "w") as archive:
        archive.write(sample(GOOD_KML), "doc.kml")
    assert sniff_file(str(kmz)) == "kml"
    result, _ = scan_file(str(kmz), None)
    plain, _ = scan_file(str(sample(GOOD_KML)), None)
    assert [s.shape for s in result.obstacles] == [s.shape for s in plain.obstacles]


def test_xml_entities_are_never_expanded(tmp_path: Path) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    text = (
        sample(GOOD_KML)
        .read_text()
        .replace(
            '<?xml version="1.0" encoding="UTF-8"?>',
            f'<?xml version="1.0" encoding="UTF-8"?>\n<!DOCTYPE kml [<!ENTITY leak SYSTEM "file://{secret}">]>',
        )
        .replace("<name>Untitled Polygon</name>", "<name>&leak;</name>")
    )
    kml = tmp_path / "xxe.kml"
    kml.write_text(text)
    result, _ = scan_file(str(kml), None)
    assert all("TOPSECRET" not in (s.name or "") + s.id for s in result.obstacles)


def test_the_daemon_start_up_path_does_not_import_the_format_libraries() -> None:
    code = (
        "import sys, quicknav_mav.cli.daemon_cmd, quicknav_mav.cli.convert_cmd\n"
        "print(sorted(m for m in ('fastkml', 'lxml', 'osmium', 'uas_standards', 'implicitdict', 'sqlite3')"
        " if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
