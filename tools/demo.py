"""``make demo``: quicknav-mav's main jobs on the bundled example, in a few seconds.

1. Plan the bundled planner scenario (local metres) and plot it, as the paper's figures do.
2. Rewrite the bundled mission (near ArduPilot's SITL home) around its obstacles: the report,
   the rewritten ``.plan`` and ``.waypoints``, the plot and the GeoJSON, all in ``out/``.
3. The daemon at work on loopback: a mock autopilot, the companion daemon and a ground-station
   upload of the same mission, ending with the rewritten mission read back from the autopilot.

Each step prints the command a user would type, then runs it in this process.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from quicknav_mav.cli import main as cli

ROOT = Path(__file__).resolve().parents[1]
OUT = Path("out")


def run(title: str, argv: list[str]) -> None:
    print(f"\n== {title}\n$ quicknav-mav {shlex.join(argv)}", flush=True)
    status = cli(argv)
    if status != 0:
        raise SystemExit(f"demo step failed with exit status {status}: quicknav-mav {shlex.join(argv)}")


def main() -> int:
    OUT.mkdir(exist_ok=True)
    run(
        "1. Plan the example scenario (10 waypoints, 20 obstacles, p = 1 m) and plot it",
        ["plan", "missions/scenarios/example.json", "--plot", str(OUT / "scenario.png")],
    )
    run(
        "2. Rewrite the example mission around its obstacles",
        [
            "convert",
            "missions/example.plan",
            "--obstacles",
            "missions/example-obstacles.yaml",
            "--clearance",
            "2",
            "-o",
            str(OUT / "example-rewritten.plan"),
            "--report",
            str(OUT / "example-report.json"),
            "--plot",
            str(OUT / "example-rewritten.png"),
            "--geojson",
            str(OUT / "example-rewritten.geojson"),
        ],
    )
    run(
        "   ... and the same mission as QGC WPL 110 for Mission Planner",
        ["convert", str(OUT / "example-rewritten.plan"), "-o", str(OUT / "example-rewritten.waypoints")],
    )
    daemon_demo = ROOT / "tools" / "demo_daemon.py"
    if daemon_demo.exists():
        print("\n== 3. The companion daemon at work on loopback", flush=True)
        sys.path.insert(0, str(ROOT))
        from tools import demo_daemon

        status = demo_daemon.main([])
        if status != 0:
            raise SystemExit(f"daemon demo failed with exit status {status}")
    print(f"\nOutputs are in {OUT.resolve()}:")
    for path in sorted(OUT.iterdir()):
        print(f"  {path.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
