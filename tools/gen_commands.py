"""Generate quicknav_mav/mission/commands_table.py from the MAVLink XML that pymavlink ships.

Which MAV_CMDs carry a location (``hasLocation``) and which ones the vehicle flies to
(``isDestination``) is MAVLink's own knowledge; we take it from the definitions instead of a
hand-kept list. The mission model may not import pymavlink (it is a pure core module), so the
table is generated here and committed; ``tests/mission/test_commands_table.py`` fails when the
installed pymavlink disagrees with it.

Usage: python tools/gen_commands.py > quicknav_mav/mission/commands_table.py
"""

from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET

# ardupilotmega.xml includes common.xml and the vendor dialects ArduPilot speaks; development.xml
# adds the commands still being standardised. Includes are followed.
DIALECTS = ("ardupilotmega.xml", "development.xml")


def read_commands() -> dict[int, tuple[str, bool, bool, bool]]:
    """Return {value: (name, has_location, is_destination, mission_only)} over the dialects."""
    import pymavlink

    base = os.path.join(os.path.dirname(pymavlink.__file__), "dialects", "v20")
    table: dict[int, tuple[str, bool, bool, bool]] = {}
    seen: set[str] = set()
    order: list[str] = []

    def visit(dialect: str) -> None:
        # Depth first, includes before the includer, so common.xml's definitions win.
        if dialect in seen or not os.path.exists(os.path.join(base, dialect)):
            return
        seen.add(dialect)
        root = ET.parse(os.path.join(base, dialect)).getroot()
        for include in root.findall("include"):
            visit((include.text or "").strip())
        order.append(dialect)

    for dialect in DIALECTS:
        visit(dialect)
    for dialect in order:
        path = os.path.join(base, dialect)
        for enum in ET.parse(path).getroot().iter("enum"):
            if enum.get("name") != "MAV_CMD":
                continue
            for entry in enum.findall("entry"):
                value = int(entry.get("value", "-1"))
                name = entry.get("name", "").removeprefix("MAV_CMD_")
                # hasLocation/isDestination default to true in the MAVLink schema.
                has_location = entry.get("hasLocation", "true") == "true"
                is_destination = entry.get("isDestination", "true") == "true"
                mission_only = entry.get("missionOnly", "false") == "true"
                # Entries without the attributes are old ones whose params are not positions:
                # only trust the default when param 5 and 6 are latitude/longitude.
                if entry.get("hasLocation") is None:
                    labels = {
                        p.get("index"): (p.get("label") or p.text or "") for p in entry.findall("param")
                    }
                    lat = labels.get("5", "").lower()
                    has_location = "lat" in lat
                    is_destination = (
                        has_location and name.startswith("NAV_") and entry.get("isDestination") != "false"
                    )
                if value not in table:
                    table[value] = (name, has_location, is_destination, mission_only)
    return table


def main() -> None:
    table = read_commands()
    out = sys.stdout
    out.write('"""MAV_CMD facts generated from the MAVLink XML shipped with pymavlink. Do not edit.\n\n')
    out.write("Regenerate with ``python tools/gen_commands.py > quicknav_mav/mission/commands_table.py``.\n")
    out.write("Layer: core (mission); standard library only.\n")
    out.write('"""\n\n')
    out.write("# value: (name without MAV_CMD_, has_location, is_destination, mission_only)\n")
    out.write("COMMANDS: dict[int, tuple[str, bool, bool, bool]] = {\n")
    for value in sorted(table):
        name, loc, dest, only = table[value]
        out.write(f"    {value}: ({name!r}, {loc}, {dest}, {only}),\n")
    out.write("}\n")


if __name__ == "__main__":
    main()
