"""Same mission, same warnings: ``rewrite --connect`` prints the report ``convert`` prints."""

from __future__ import annotations

from pathlib import Path

import pytest

from quicknav_mav.cli import main
from quicknav_mav.formats import read_flight_plan
from quicknav_mav.mavlink.link import RealClock
from quicknav_mav.mavlink.link_udp import UdpLink
from quicknav_mav.testing.autopilot import MockAutopilot
from quicknav_mav.testing.autopilot_runner import AutopilotThread

ROOT = Path(__file__).resolve().parents[2]
PLAN = ROOT / "missions" / "example.plan"
OBSTACLES = ROOT / "missions" / "example-obstacles.yaml"
FAST = ["--timeout", "0.3", "--item-timeout", "0.08"]


def report_lines(out: str) -> list[str]:
    """The warnings and per-leg rows of a printed report, without its header (which names the
    source) and its lengths (on PX4 the first leg starts at the vehicle's own home)."""
    lines = out.splitlines()
    warnings = [line for line in lines if line.startswith("  warning [")]
    legs = [_without_numbers(line) for line in lines if line.startswith(("  1 ", "  3 ", "  7 ", "  8 "))]
    return warnings + legs


def _without_numbers(row: str) -> str:
    """A leg row up to its new seqs: its lengths and flown clearance (and the lever) dropped."""
    words = row.split()
    while words and (words[-1] in ("grow", "hold", "radius", "none") or _number(words[-1])):
        words.pop()
    return " ".join(words)


def _number(word: str) -> bool:
    try:
        float(word.replace(",", ""))
    except ValueError:
        return False
    return True


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
def test_rewrite_prints_the_legs_and_warnings_convert_prints(flavour: str, tmp_path: Path, capsys) -> None:
    # The .waypoints copy is what the vehicle holds (a .plan's speeds are not MAVLink items).
    source = tmp_path / "example.waypoints"
    assert main(["convert", str(PLAN), "-o", str(source)]) == 0
    capsys.readouterr()
    # rewrite --connect plans for the path the vehicle flies, with the parameters the mock serves
    # (its firmware's defaults): convert is told the same vehicle.
    vehicle = "copter" if flavour == "ardupilot" else "px4-mc"
    assert main(["convert", str(source), "--obstacles", str(OBSTACLES), "--clearance", "2", "--vehicle", vehicle]) == 0
    converted = report_lines(capsys.readouterr().out)
    assert any("warning [camera-distance]" in line for line in converted) and len(converted) >= 5

    link = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([link], RealClock(), flavour=flavour, mission=read_flight_plan(source).mission)
    with AutopilotThread(mock):
        url = f"udpout:127.0.0.1:{link.local_address[1]}"
        status = main(["rewrite", "--connect", url, "--obstacles", str(OBSTACLES), "--clearance", "2",
                       "--dry-run", *FAST])  # fmt: skip
    assert status == 0
    out = capsys.readouterr().out
    assert f"the vehicle on {url}: 4 of 8 legs rewritten" in out
    assert report_lines(out) == converted


def test_rewrite_reads_every_obstacle_format_convert_and_the_daemon_read(tmp_path: Path, capsys) -> None:
    geojson = tmp_path / "obstacles.geojson"  # the same obstacles, as GeoJSON (not YAML)
    assert main(["obstacles", "export", str(OBSTACLES), "--geojson", str(geojson)]) == 0
    link = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([link], RealClock(), flavour="ardupilot", mission=read_flight_plan(PLAN).mission)
    capsys.readouterr()
    with AutopilotThread(mock):
        url = f"udpout:127.0.0.1:{link.local_address[1]}"
        argv = ["rewrite", "--connect", url, "--clearance", "2", "--dry-run", *FAST]
        assert main([*argv, "--obstacles", str(OBSTACLES)]) == 0
        from_yaml = report_lines(capsys.readouterr().out)
        assert main([*argv, "--obstacles", str(geojson)]) == 0
        from_geojson = report_lines(capsys.readouterr().out)
    assert from_geojson == from_yaml and len(from_yaml) >= 5


def test_the_altitude_choice_is_asked_for_alike_by_convert_and_rewrite(tmp_path: Path, capsys) -> None:
    high = read_flight_plan(PLAN).mission
    high = high.with_items(
        tuple(item.with_changes(z=30.0) if item.z == 10.0 else item for item in high.items)
    )
    source = tmp_path / "high.waypoints"
    from quicknav_mav.formats import write_flight_plan
    from quicknav_mav.mission.model import FlightPlan

    write_flight_plan(source, FlightPlan(mission=high))
    assert (
        main(
            [
                "convert",
                str(source),
                "--obstacles",
                str(OBSTACLES),
                "--clearance",
                "2",
                "-o",
                str(tmp_path / "o.plan"),
            ]
        )
        == 2
    )
    converted = capsys.readouterr().err.split("field altitude: ")[-1]
    assert "more than the 10 m allowed without a choice" in converted and not (tmp_path / "o.plan").exists()
    link = UdpLink.listen("127.0.0.1", 0)
    mock = MockAutopilot([link], RealClock(), flavour="ardupilot", mission=read_flight_plan(source).mission)
    with AutopilotThread(mock):
        url = f"udpout:127.0.0.1:{link.local_address[1]}"
        assert (
            main(["rewrite", "--connect", url, "--obstacles", str(OBSTACLES), "--clearance", "2", *FAST]) == 2
        )
        assert mock.completed == []  # nothing uploaded
    assert capsys.readouterr().err.split("field altitude: ")[-1] == converted  # the same reason, word for word
