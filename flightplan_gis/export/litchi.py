"""Litchi mission CSV: 46 columns, photos by distance interval, at most 99 waypoints a file.

Waypoints at each photo segment's start (photo_distinterval = the base) and end (-1: off).
Altitudes above the take-off point (altitudemode 0). A mission with more waypoints is split
into parts of whole segments (98 waypoints) that fly in order.
"""

from __future__ import annotations

from ..errors import ExportError
from .common import mission_items, photo_spans, strip_waypoints

MAX_WAYPOINTS = 99
PER_PART = 98  # waypoints a part: split at a segment's end where the segments allow

HEADER = (
    [
        "latitude",
        "longitude",
        "altitude(m)",
        "heading(deg)",
        "curvesize(m)",
        "rotationdir",
        "gimbalmode",
        "gimbalpitchangle",
    ]
    + [x for k in range(1, 16) for x in (f"actiontype{k}", f"actionparam{k}")]
    + [
        "altitudemode",
        "speed(m/s)",
        "poi_latitude",
        "poi_longitude",
        "poi_altitude(m)",
        "poi_altitudemode",
        "photo_timeinterval",
        "photo_distinterval",
    ]
)


def _chunks(wps) -> list[tuple[int, int]]:
    """Waypoint ranges of the parts: up to PER_PART each, cut between segments."""
    out, i = [], 0
    while i < len(wps):
        j = min(len(wps), i + PER_PART)
        if j < len(wps):
            cuts = [k for k in range(i + 1, j + 1) if wps[k].segment != wps[k - 1].segment]
            if cuts:
                j = cuts[-1]
        out.append((i, j))
        i = j
    return out or [(0, 0)]


def parts(plan, flight: int | None) -> int:
    return len(_chunks(strip_waypoints(plan, flight)))


def rows(plan, flight: int | None = None, part: int = 0) -> list[list]:
    allw = strip_waypoints(plan, flight)
    a, b = _chunks(allw)[part]
    wps = allw[a:b]
    if any(not -200 <= wp.alt_rel_home_m <= 500 for wp in wps):
        raise ExportError("Litchi takes altitudes from -200 to 500 m above take-off; this plan flies higher")
    photos = {}  # waypoint number -> trigger distance, for each waypoint that flies with the camera on
    for first, last, dist in photo_spans(mission_items(plan, flight)):
        photos.update({k: round(dist, 3) for k in range(first, last)})
    out = []
    for n, wp in enumerate(wps, start=a):
        actions = [-1, 0] * 15
        dist = photos.get(n, -1)
        out.append(
            [f"{wp.lat:.8f}", f"{wp.lon:.8f}", f"{wp.alt_rel_home_m:.2f}", f"{wp.yaw_deg % 360:.1f}", 0, 0, 2, -90]
            + actions
            + [0, f"{plan.speed_ms:.2f}", 0, 0, 0, 0, -1, dist]
        )
    return out


def write(plan, path, flight: int | None = None, part: int = 0) -> None:
    lines = [",".join(HEADER)] + [",".join(str(v) for v in r) for r in rows(plan, flight, part)]
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
