"""Litchi mission CSV: 46 columns, photos by distance interval, at most 99 waypoints a file.

Waypoints at each photo segment's start and between (photo_distinterval = the base, rounded
down to the millimetre) and at its end (-1: off, and a take-photo action: the run's last
photo); a run of one station is one waypoint with a take-photo action. Each waypoint carries
the aircraft's heading, which Litchi flies in its Custom heading mode. Altitudes above the
take-off point (altitudemode 0). A mission with more waypoints is split into parts of whole
segments (98 waypoints) that fly in order; legs are 0.6 to 1999 m (Litchi's limits).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..errors import ExportError
from .common import (
    DJI_MAX_SPEED_MS,
    LITCHI_STYLE,
    WpKind,
    flight_segments,
    mission_speed,
    parts_of,
    strip_waypoints,
    trigger_distance,
    waypoint_speeds,
)

if TYPE_CHECKING:
    from ..model import FlightPlan

TAKE_PHOTO = 1  # Litchi's action type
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


def parts(plan: FlightPlan, flight: int | None) -> int:
    return len(parts_of(strip_waypoints(plan, flight, LITCHI_STYLE), PER_PART))


def check_limits(plan: FlightPlan) -> None:
    """Refuses a plan Litchi cannot fly, before any file is written."""
    from ..errors import InputError

    if plan.speed_ms > DJI_MAX_SPEED_MS + 1e-9:
        raise InputError(
            f"the plan flies {plan.speed_ms:.1f} m/s and Litchi's missions (DJI's SDK) fly at most "
            f"{DJI_MAX_SPEED_MS:g} m/s: give ⟦max_speed_ms⟧ {DJI_MAX_SPEED_MS:g}"
        )


def rows(plan: FlightPlan, flight: int | None = None, part: int = 0) -> list[list[object]]:
    check_limits(plan)
    allw = strip_waypoints(plan, flight, LITCHI_STYLE)
    a, b = parts_of(allw, PER_PART)[part]
    wps = allw[a:b]
    if any(not -200 <= wp.alt_rel_home_m <= 500 for wp in wps):
        raise ExportError("Litchi takes altitudes from -200 to 500 m above take-off; this plan flies higher")
    segs = flight_segments(plan, flight)
    speed = mission_speed(plan, segs, LITCHI_STYLE)
    out: list[list[object]] = []
    speeds = waypoint_speeds(wps, speed)
    for wp, v in zip(wps, speeds):
        actions = [-1, 0] * 15
        if wp.kind in (WpKind.END, WpKind.SHOT):
            actions[0:2] = [TAKE_PHOTO, 0]
        on = wp.kind in (WpKind.START, WpKind.FOLLOW)
        dist = trigger_distance(float(segs[wp.segment].trigger_distance_m), speed, LITCHI_STYLE) if on else -1
        out.append(
            [f"{wp.lat:.8f}", f"{wp.lon:.8f}", f"{wp.alt_rel_home_m:.2f}", f"{wp.yaw_deg % 360:.1f}", 0, 0, 2, -90]
            + actions
            + [0, f"{v:.2f}", 0, 0, 0, 0, -1, dist]
        )
    return out


def write(plan: FlightPlan, path: str | os.PathLike[str], flight: int | None = None, part: int = 0) -> None:
    lines = [",".join(HEADER)] + [",".join(str(v) for v in r) for r in rows(plan, flight, part)]
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
