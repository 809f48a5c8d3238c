"""Build missions from QGC WPL 110 rows in tests, without depending on the formats adapter.

Rows are ``seq current frame command p1 p2 p3 p4 x y z autocontinue``; row 0 is home. This is a
test double for building small missions inline, not a file reader: tests of real files go
through ``quicknav_mav.formats``.
"""

from __future__ import annotations

from quicknav_mav.mission.model import Mission, MissionItem


def _number(text: str) -> float | None:
    value = float(text)
    return None if value != value else value


def item_from_row(row: str) -> MissionItem:
    fields = row.split()
    assert len(fields) == 12, row
    return MissionItem(
        current=int(fields[1]),
        frame=int(fields[2]),
        command=int(fields[3]),
        param1=_number(fields[4]),
        param2=_number(fields[5]),
        param3=_number(fields[6]),
        param4=_number(fields[7]),
        x=_number(fields[8]),
        y=_number(fields[9]),
        z=_number(fields[10]),
        autocontinue=int(fields[11]),
    )


def mission_from_rows(text: str, *, home: bool = True) -> Mission:
    """A mission from WPL rows (header and ``#`` lines ignored); row 0 is home if ``home``."""
    rows = [
        line
        for line in text.strip().splitlines()
        if line.strip() and not line.lstrip().startswith(("#", "QGC"))
    ]
    items = [item_from_row(row) for row in rows]
    if home:
        return Mission(home=items[0], items=tuple(items[1:]))
    return Mission(items=tuple(items))


def wp(
    lat: float, lon: float, alt: float = 20.0, *, command: int = 16, frame: int = 3, **params: float | None
) -> MissionItem:
    """A positioned item (NAV_WAYPOINT by default)."""
    return MissionItem(
        command=command, frame=frame, x=lat, y=lon, z=alt, param4=params.pop("param4", 0.0), **params
    )


def do(
    command: int,
    p1: float | None = 0.0,
    p2: float | None = 0.0,
    p3: float | None = 0.0,
    p4: float | None = 0.0,
) -> MissionItem:
    """A non-positioned item (DO_ / CONDITION_), frame MISSION-like 0 with 0, 0, 0."""
    return MissionItem(
        command=command, frame=0, param1=p1, param2=p2, param3=p3, param4=p4, x=0.0, y=0.0, z=0.0
    )


HOME_ROW = "0\t1\t0\t16\t0\t0\t0\t0\t-35.363261\t149.165230\t584.0\t1"


def home_item(lat: float = -35.363261, lon: float = 149.165230, alt_amsl: float = 584.0) -> MissionItem:
    return MissionItem(command=16, frame=0, x=lat, y=lon, z=alt_amsl, current=1)
