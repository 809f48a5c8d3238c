"""AIXM 5.1 obstacles: ``VerticalStructure`` features (eTOD obstacle data sets).

Layer: adapters (formats). Pure: works on bytes; ``lxml`` with entity resolution and network
access off, no recovery (broken XML is refused with its line).

Each ``VerticalStructure`` (its first ``VerticalStructureTimeSlice``) has a ``name``, a
``type`` and ``part``\\ s; every part with a geometry becomes an obstacle (``name`` alone, or
``name#k`` for the k-th of several): an ``ElevatedPoint`` (point), an ``ElevatedCurve``
(``gml:posList``, a line) or an ``ElevatedSurface`` (its exterior ring, a polygon). Axis order
follows ``srsName``: ``urn:ogc:def:crs:EPSG::4326`` (AIXM 5.1's default) is latitude first,
``CRS84`` longitude first.

Heights: the point's ``elevation`` is the top above sea level (AMSL), with its
``verticalAccuracy``; else ``verticalExtent`` is the height above the ground (AGL), with
``verticalExtentAccuracy``; a part with neither takes the structure's tallest part (its
highest top above sea level, else its tallest height; flag ``height-from-parts``: a wire hangs
below its pylons' tops) or, without any, blocks at every altitude (``height-unknown``). ``horizontalAccuracy`` grows the safe zone; a part without one
is taken at eTOD Area 1's 50 m (30 m vertical), flagged ``accuracy-unknown``. Units: ``M``, ``FT``
(and ``KM``, ``NM`` for accuracies). A structure whose parts have no geometry at all (all
``xsi:nil``) is dropped and counted.
"""

from __future__ import annotations

from typing import Any

from ..mission.obstacles import HeightRef, LineShape, PointShape, PolygonShape, Shape
from .obstacle_geometry import FT, At, spec_or_error, unique_id
from .obstacle_scan import Near, ScanResult

__all__ = ["looks_like_aixm", "scan_aixm"]

AIXM = "{http://www.aixm.aero/schema/5.1}"
GML = "{http://www.opengis.net/gml/3.2}"
XSI_NIL = "{http://www.w3.org/2001/XMLSchema-instance}nil"
_UNITS = {"M": 1.0, "FT": FT, "KM": 1000.0, "NM": 1852.0}
AREA1_HORIZONTAL_M = 50.0
"""Horizontal accuracy taken for a part that publishes none, flagged ``accuracy-unknown``: the
loosest an eTOD obstacle data set may be (ICAO PANS-AIM, Doc 10066, Appendix 1, obstacle data,
Area 1: 50 m). Never 0 m: an accuracy left out is not a survey point (DOF's code 9 is likewise
taken at its code 6, ``obstacles_dof.UNKNOWN_ACCURACY_M``)."""
AREA1_VERTICAL_M = 30.0
"""Vertical accuracy taken for a known top that publishes none (Area 1: 30 m), flagged."""


def looks_like_aixm(head: bytes) -> bool:
    return b"aixm.aero/schema/5.1" in head[:8192]


def _parse(data: bytes, at: At) -> Any:
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False, recover=False)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise at.error(
            f"not well-formed XML: {exc.msg}", line=exc.position[0] if exc.position else None
        ) from exc


def _measure(element: Any, at: At, field: str) -> float | None:
    if element is None or element.get(XSI_NIL) == "true" or not (element.text or "").strip():
        return None
    unit = (element.get("uom") or "M").upper()
    if unit not in _UNITS:
        raise at.error(f"unknown unit {unit!r}; AIXM uses M or FT", field, element.sourceline)
    try:
        return float(element.text) * _UNITS[unit]
    except ValueError:
        raise at.error(f"{element.text!r} is not a number", field, element.sourceline) from None


def _positions(text: str, srs: str, at: At, field: str, line: int | None) -> list[tuple[float, float]]:
    try:
        numbers = [float(v) for v in text.split()]
    except ValueError:
        raise at.error(f"{text!r:.60} is not a list of numbers", field, line) from None
    if len(numbers) % 2 or not numbers:
        raise at.error("positions need an even count of numbers (2-D)", field, line)
    lon_first = "CRS84" in srs.upper()
    points = []
    for first, second in zip(numbers[::2], numbers[1::2], strict=True):
        lat, lon = (second, first) if lon_first else (first, second)
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise at.error(
                f"position ({first} {second}) is out of range for {srs or 'EPSG:4326'}", field, line
            )
        points.append((lat, lon))
    return points


def _srs(element: Any) -> str:
    while element is not None:
        if element.get("srsName"):
            return str(element.get("srsName"))
        element = element.getparent()
    return "urn:ogc:def:crs:EPSG::4326"


def _part(part: Any, at: At) -> tuple[Shape, Any] | None:
    """The part's shape and the element that carries its elevation/accuracy, or None."""
    point = part.find(f"{AIXM}horizontalProjection_location/{AIXM}ElevatedPoint")
    if point is not None:
        pos = point.find(f"{GML}pos")
        if pos is None or not (pos.text or "").strip():
            return None
        (vertex,) = _positions(pos.text, _srs(pos), at, "gml:pos", pos.sourceline)[:1]
        return PointShape(*vertex), point
    curve = part.find(f"{AIXM}horizontalProjection_linearExtent/{AIXM}ElevatedCurve")
    if curve is not None:
        points = [
            p
            for plist in curve.iter(f"{GML}posList")
            for p in _positions(plist.text or "", _srs(plist), at, "gml:posList", plist.sourceline)
        ]
        return (LineShape(tuple(points)), curve) if len(points) >= 2 else None
    surface = part.find(f"{AIXM}horizontalProjection_surface/{AIXM}ElevatedSurface")
    if surface is not None:
        ring = next(surface.iter(f"{GML}exterior"), None)
        plist = None if ring is None else next(ring.iter(f"{GML}posList"), None)
        if plist is None:
            return None
        points = _positions(plist.text or "", _srs(plist), at, "gml:posList", plist.sourceline)
        if len(points) > 1 and points[0] == points[-1]:
            points.pop()
        return (PolygonShape(tuple(points)), surface) if len(points) >= 3 else None
    return None


def scan_aixm(data: bytes, *, path: str | None = None, near: Near | None = None) -> ScanResult:
    """Read an AIXM 5.1 message's VerticalStructures (see the module docstring).

    Raises:
        ObstacleFileError: not XML or not AIXM, a bad unit, number or position (names the line
            and the element).
    """
    at = At(path)
    root = _parse(data, at)
    result = ScanResult(format="AIXM 5.1")
    seen: dict[str, int] = {}
    structures = list(root.iter(f"{AIXM}VerticalStructure"))
    if not structures and AIXM not in str(root.tag):
        raise at.error("no AIXM 5.1 VerticalStructure in the file", "VerticalStructure")
    for number, structure in enumerate(structures, start=1):
        result.read += 1
        slice_ = next(structure.iter(f"{AIXM}VerticalStructureTimeSlice"), None)
        name = (slice_.findtext(f"{AIXM}name") if slice_ is not None else None) or f"structure-{number}"
        kind = slice_.findtext(f"{AIXM}type") if slice_ is not None else None
        where = At(path, f"VerticalStructure {name}")
        found = []
        for part in slice_.iter(f"{AIXM}VerticalStructurePart") if slice_ is not None else []:
            shaped = _part(part, where)
            if shaped is None:
                continue
            shape, carrier = shaped
            top = _measure(carrier.find(f"{AIXM}elevation"), where, "elevation")
            extent = _measure(part.find(f"{AIXM}verticalExtent"), where, "verticalExtent")
            height: float | None
            if top is not None:
                height, ref = top, HeightRef.AMSL
                vacc = _measure(carrier.find(f"{AIXM}verticalAccuracy"), where, "verticalAccuracy")
            else:
                height, ref = extent, HeightRef.AGL
                vacc = _measure(part.find(f"{AIXM}verticalExtentAccuracy"), where, "verticalExtentAccuracy")
            hacc = _measure(carrier.find(f"{AIXM}horizontalAccuracy"), where, "horizontalAccuracy")
            found.append((shape, height, ref, vacc, hacc))
        if not found:
            result.drop("no part with a geometry")
            continue
        # Tops above sea level compare across parts; heights above the ground only when no
        # part has a top.
        known = [f for f in found if f[1] is not None and f[2] is HeightRef.AMSL] or [
            f for f in found if f[1] is not None
        ]
        tallest = max(known, key=lambda f: f[1] or 0.0, default=None)
        for index, (shape, height, ref, vacc, hacc) in enumerate(found):
            flags = set()
            if height is None and tallest is not None:
                height, ref, vacc = tallest[1], tallest[2], tallest[3]
                flags = {"height-from-parts"}
            elif height is None:
                flags.add("height-unknown")
            if hacc is None or (vacc is None and height is not None):
                flags.add("accuracy-unknown")
                hacc = AREA1_HORIZONTAL_M if hacc is None else hacc
                vacc = AREA1_VERTICAL_M if vacc is None and height is not None else vacc
            spec = spec_or_error(
                where,
                id=unique_id(name if len(found) == 1 else f"{name}#{index + 1}", seen),
                shape=shape,
                height_m=height,
                height_ref=ref,
                vertical_accuracy_m=vacc or 0.0,
                accuracy_m=hacc or 0.0,
                flags=frozenset(flags),
                kind=kind,
                name=name,
                source=path,
            )
            result.offer(spec, near)
    return result
