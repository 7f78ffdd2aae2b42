"""Coordinates as people type them: decimal degrees or degrees-minutes-seconds.

Wade (2014) Appendix A takes the survey area's NW, NE, SE and SW corners from Google Earth,
in decimal degrees or in degrees, minutes and seconds. A point is written latitude first,
as Google Earth shows it: ``-32.8921, 151.7013`` or ``32°53'31.6"S 151°42'04.7"E``; with
hemisphere letters the order may be either.
"""

from __future__ import annotations

import math
import re

from .errors import InputError

_DMS = re.compile(
    r"""^\s*(?P<h1>[NSEW])?\s*
    (?P<deg>[+-]?\d+(?:\.\d+)?)\s*(?:°|º|d|deg|\s|:)?\s*
    (?:(?P<min>\d+(?:\.\d+)?)\s*(?:'|′|m|min|\s|:)?\s*)?
    (?:(?P<sec>\d+(?:\.\d+)?)\s*(?:"|″|''|sec)?\s*)?
    (?P<h2>[NSEW])?\s*$""",
    re.IGNORECASE | re.VERBOSE,
)


def parse_angle(text: str) -> tuple[float, str | None]:
    """One angle in decimal degrees or D M S; returns (degrees, hemisphere letter or None)."""
    s = text.strip()
    m = _DMS.match(s)
    if not s or m is None or (m.group("h1") and m.group("h2")):
        raise InputError(
            f"cannot read {text!r} as an angle: write decimal degrees (-32.8921) or "
            "degrees minutes seconds (32°53'31.6\"S)"
        )
    if (
        (m.group("h2") or "").upper() == "S"
        and re.search(r"\d\s*s\s*$", s, re.I)
        and re.search(r"\d\s*(m|min)\b|\d\s*m\s*\d", s, re.I)
    ):
        # "32d53m31.6s": the letter s is both seconds and south; a guess would put the point
        # on the other side of the equator
        raise InputError(
            f"cannot read {text!r}: is its last 's' seconds or south? write the seconds with \" "
            'and the hemisphere after it (32d53m31.6"S), or give decimal degrees'
        )
    deg = float(m.group("deg"))
    minutes = float(m.group("min")) if m.group("min") else 0.0
    seconds = float(m.group("sec")) if m.group("sec") else 0.0
    if minutes >= 60 or seconds >= 60:
        raise InputError(f"cannot read {text!r}: minutes and seconds must be below 60")
    if (m.group("min") or m.group("sec")) and "." in m.group("deg"):
        raise InputError(f"cannot read {text!r}: with minutes or seconds the degrees must be whole")
    value = abs(deg) + minutes / 60.0 + seconds / 3600.0
    if deg < 0 or s.startswith("-"):
        value = -value
    hemi = (m.group("h1") or m.group("h2") or "").upper() or None
    if hemi in ("S", "W"):
        if value < 0:
            raise InputError(f"cannot read {text!r}: a minus sign and {hemi} together")
        value = -value
    return value, hemi


def _split_pair(text: str) -> list[str]:
    s = text.strip()
    if "," in s:
        parts = s.split(",")
    else:
        # "32°53'31.6"S 151°42'04.7"E": split after the first hemisphere letter
        m = re.match(r"^(.*?[NSns])\s*(.+)$", s)
        parts = [m.group(1), m.group(2)] if m else s.split()
    return [p for p in (x.strip() for x in parts) if p]


def parse_point(text: str) -> tuple[float, float]:
    """``LAT,LON`` (or ``LON,LAT`` when hemisphere letters say so) -> (lon, lat) degrees."""
    parts = _split_pair(text)
    if len(parts) != 2:
        raise InputError(f"cannot read {text!r} as a point: write LAT,LON, e.g. -32.8921,151.7013")
    (a, ha), (b, hb) = parse_angle(parts[0]), parse_angle(parts[1])
    if ha in ("E", "W") or hb in ("N", "S"):
        (a, ha), (b, hb) = (b, hb), (a, ha)
    lat, lon = a, b
    if not -90.0 <= lat <= 90.0:
        hint = " (is it LON,LAT? write LAT,LON)" if -90 <= lon <= 90 else ""
        raise InputError(f"latitude {lat:g} in {text!r} is outside -90..90{hint}")
    if not -180.0 <= lon <= 360.0 or not math.isfinite(lon):
        raise InputError(f"longitude {lon:g} in {text!r} is outside -180..180")
    return lon, lat


def parse_corners(text: str) -> list[tuple[float, float]]:
    """Four corners NW;NE;SE;SW, each LAT,LON -> list of (lon, lat)."""
    parts = [p for p in text.split(";") if p.strip()]
    if len(parts) != 4:
        raise InputError(f"⟦corners⟧ takes four points NW;NE;SE;SW separated by ';', got {len(parts)}")
    pts = [parse_point(p) for p in parts]
    # longitudes unwrapped about the NW corner, so corners across the antimeridian compare right
    lon0 = pts[0][0]
    (nw, ne, se, sw) = [(lon0 + ((lon - lon0 + 180.0) % 360.0 - 180.0), lat) for lon, lat in pts]
    corners = [nw, ne, se, sw]
    if len(set(corners)) < 4:
        raise InputError("⟦corners⟧: two or more of the four corners are the same point; give four distinct corners")
    far = _farthest_corner(corners)
    if far is not None:
        k, km = far
        raise InputError(
            f"⟦corners⟧: corner {k + 1} ({parts[k].strip()}) lies {km:,.0f} km from the others: "
            "check its hemisphere letter or sign"
        )
    if not (nw[1] > sw[1] and ne[1] > se[1] and ne[0] > nw[0] and se[0] > sw[0]):
        raise InputError("⟦corners⟧ must be given in the order NW;NE;SE;SW (north-west first, clockwise)")
    return pts


#: A corner farther than this from the others' centre (km) is a typo, not a survey area's.
CORNER_SPREAD_KM = 200.0


def _farthest_corner(corners: list[tuple[float, float]]) -> tuple[int, float] | None:
    """The corner (index, km) lying far from the other three, when one does."""
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    worst = None
    for k, (lon, lat) in enumerate(corners):
        rest = [c for j, c in enumerate(corners) if j != k]
        clon = sum(c[0] for c in rest) / 3.0
        clat = sum(c[1] for c in rest) / 3.0
        spread = max(geod.inv(clon, clat, c[0], c[1])[2] for c in rest)
        d = geod.inv(clon, clat, lon, lat)[2]
        if d > CORNER_SPREAD_KM * 1e3 and d > 10 * spread and (worst is None or d > worst[1] * 1e3):
            worst = (k, d / 1e3)
    return worst
