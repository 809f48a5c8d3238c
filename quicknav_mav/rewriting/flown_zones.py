"""The safe zones as the flown-clearance measurement asks them, and what its measurements share.

Layer: use case (rewriting). ``flight``, ``geo`` and this package; pure.

``Zones`` indexes the zones for the queries of ``flown`` (cells as wide as a query's reach);
``closest_zone`` finds the closest zone to one leg as the firmware flies it; ``FlownMemo``
keeps, between the measurements of one rewrite, every leg's answer under a key that holds all
it depends on, so that a leg flown as before is not measured again.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..flight import FlightProfile, PathPoint, flight_envelope
from ..flight.envelope import FlightEnvelope
from ..flight.leg_view import BOUND_SLACK_M, LegView
from ..flight.polygons import ConvexPolygon
from ..flight.profiles import SCurveProfile
from ..flight.turns import Turn
from ..geo.boxes import GridIndex
from ..geo.shapes import Box
from .altitude import blocks
from .result import SafeZone

__all__ = ["FlownMemo", "Zones", "closest_zone"]

_SCAN_ZONES = 256  # up to this many zones a scan beats the grid index


class Zones:
    """The safe zones, indexed, and which of them count for a leg."""

    def __init__(self, zones: Sequence[SafeZone], reach_m: float) -> None:
        self.zones = tuple(zones)
        # Every query reaches ``reach_m`` beyond a leg: cells that size answer one in a few
        # lookups (cells the size of a 2 m mast took hundreds); the index returns a superset
        # either way, which the callers test exactly.
        boxes = [z.box.as_tuple() for z in self.zones]
        sizes = sorted(max(b[2] - b[0], b[3] - b[1]) for b in boxes) or [1.0]
        cell = max(2.0 * sizes[len(sizes) // 2], 1.0, reach_m)
        self.index = GridIndex(boxes, cell_m=cell) if self.zones else None

    def near(self, bounds: Box, reach_m: float) -> list[int]:
        if self.index is None:
            return []
        xmin, ymin = bounds.xmin - reach_m, bounds.ymin - reach_m
        xmax, ymax = bounds.xmax + reach_m, bounds.ymax + reach_m
        if len(self.zones) <= _SCAN_ZONES:
            # A plane's corner pieces span hundreds of metres: walking the grid's cells over them
            # costs more than looking at every zone.
            return [
                i
                for i, z in enumerate(self.zones)
                if z.box.xmin <= xmax and z.box.xmax >= xmin and z.box.ymin <= ymax and z.box.ymax >= ymin
            ]
        return sorted(self.index.query_box(xmin, ymin, xmax, ymax))


class FlownMemo:
    """What the measurements of one rewrite share, so that a leg flown as before is not
    measured again.

    ``rewrite_flyable`` measures the whole mission after every round of its levers, and a round
    changes a few legs. Everything a leg's flown clearance depends on is in the key of its
    entry here (its ends, the corner pieces at them, its altitude, the zones left out for it),
    and the zones, the profile, the speed and the clearance in the memo's own: so a leg that
    hits an entry gets the answer measuring it would give. The envelopes of local paths are
    kept the same way (a pure function of the path).
    """

    def __init__(self) -> None:
        self._setting: tuple[object, ...] | None = None
        self.index: Zones | None = None
        self.envelopes: dict[tuple[object, ...], FlightEnvelope] = {}
        self.corners: dict[tuple[object, ...], tuple[Turn | None, tuple[ConvexPolygon, ...]]] = {}
        self.crossed: dict[tuple[object, ...], frozenset[int]] = {}
        """Zones a leg's line runs into, by its ends and altitude."""
        self.excluded: dict[tuple[object, ...], frozenset[int]] = {}
        """Zones an end of a leg lies inside and flies above, by its ends and altitude."""
        """S-curve corners by their three points, speed and stop (what they depend on)."""
        self.views: dict[tuple[object, ...], tuple[float | None, int | None]] = {}

    def prepared(
        self, zones: Sequence[SafeZone], profile: FlightProfile, reach_m: float, speed_m_s: float
    ) -> Zones:
        """The zones' index; the entries are dropped when anything they depend on changed."""
        setting = (profile, reach_m, speed_m_s)
        if self.index is None or setting != self._setting or tuple(zones) != self.index.zones:
            self._setting = setting
            self.index = Zones(zones, reach_m)
            self.envelopes.clear()
            self.corners.clear()
            self.crossed.clear()
            self.excluded.clear()
            self.views.clear()
        return self.index

    def envelope(self, path: list[PathPoint], profile: FlightProfile, speed_m_s: float) -> FlightEnvelope:
        key = tuple(path)
        found = self.envelopes.get(key)
        if found is None:
            found = self.envelopes[key] = flight_envelope(
                path,
                profile,
                speeds_m_s=[speed_m_s] * (len(path) - 1),
                scurve_corners=self.corners if isinstance(profile, SCurveProfile) else None,
            )
        return found


def closest_zone(
    index: Zones,
    view: LegView,
    candidates: list[int],
    skip: frozenset[int],
    altitude: float | None,
    reach: float,
) -> tuple[float | None, int | None]:
    """The closest zone within ``reach`` of the leg ``view`` (of ``candidates``, which hold
    every zone near it; the first in index order on a tie) and its distance, or (None, None)."""
    bounds = view.bounds
    xmin, ymin = bounds.xmin - reach, bounds.ymin - reach
    xmax, ymax = bounds.xmax + reach, bounds.ymax + reach
    best: float | None = None
    best_zone: int | None = None
    for z in candidates:
        zone = index.zones[z]
        box = zone.box
        if box.xmin > xmax or box.xmax < xmin or box.ymin > ymax or box.ymax < ymin:
            continue
        if z in skip or not blocks(zone.height_m, altitude):
            continue
        if best is not None and -min(box.xmax - box.xmin, box.ymax - box.ymin) / 2 >= best:
            continue  # even through its centre it would not come closer than ``best``
        # Farther than the reach, or than the best so far, by a bound: no closer exactly. (A
        # bound of 0 says nothing: the leg may enter the zone, to any depth.)
        bound = view.lower_bound(box)
        if bound > reach + BOUND_SLACK_M or (best is not None and bound > max(best, 0.0) + BOUND_SLACK_M):
            continue
        gap = view.distance_to_box(box)
        if gap <= reach and (best is None or gap < best):
            best, best_zone = gap, z
    return best, best_zone
