"""What the exports share: the waypoints of a flight and the altitude references."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Waypoint:
    lon: float
    lat: float
    alt_rel_home_m: float
    kind: str  # "start" (trigger on), "end" (trigger off), "transit"
    strip: int
    heading_deg: float


def flight_segments(plan, flight: int | None):
    return [s for s in plan.segments if flight is None or s.flight == flight]


def strip_waypoints(plan, flight: int | None) -> list[Waypoint]:
    """Per photo segment a waypoint at its first and its last station, in flight order.

    Heights are relative to the home point; with no terrain model the ground is taken as
    flat at the home's elevation, so they equal the height above ground.
    """
    st = plan.stations
    out = []
    for s in flight_segments(plan, flight):
        for i, kind in ((s.first, "start"), (s.last, "end")):
            out.append(Waypoint(float(st.lon[i]), float(st.lat[i]), float(st.height_agl_m[i]), kind, s.strip,
                                s.heading_deg))
    return out


def flight_stations(plan, flight: int | None) -> np.ndarray:
    st = plan.stations
    return np.arange(len(st)) if flight is None else np.flatnonzero(st.flight == flight)
