"""The station list: one row a camera station (the thesis's "text output file").

Columns ``seq, lon, lat, height_m`` first (Wade 2014, Appendix A: longitude, latitude and
height), then ``strip, flight, heading_deg`` (the track, the direction flown), ``yaw_deg``
(the aircraft's heading as the mission files command it: a quarter turn off the track for a
long-side-along plan), ``alt_rel_home_m, easting_m, northing_m, utm_epsg``, and with a DEM
``ground_m, alt_amsl_m``. Degrees are WGS84; ``height_m`` is above ground;
``alt_rel_home_m`` is above the take-off point (equal to it on flat ground with no terrain
model); ``ground_m`` and ``alt_amsl_m`` are in the DEM's vertical datum.
"""

from __future__ import annotations

import io
import os
from typing import TYPE_CHECKING

import numpy as np

from .layers import station_yaw

if TYPE_CHECKING:
    from ..model import FlightPlan

HEADER = "seq,lon,lat,height_m,strip,flight,heading_deg,yaw_deg,alt_rel_home_m,easting_m,northing_m,utm_epsg"


def write(plan: FlightPlan, path: str | os.PathLike[str]) -> None:
    st = plan.stations
    buf = io.StringIO()
    cols = [
        st.seq,
        st.lon,
        st.lat,
        st.height_agl_m,
        st.strip,
        st.flight,
        st.heading_deg,
        station_yaw(plan),
        st.alt_rel_home_m,
        st.x,
        st.y,
        np.full(len(st), plan.area.utm_epsg),
    ]
    fmt = ["%d", "%.8f", "%.8f", "%.2f", "%d", "%d", "%.2f", "%.2f", "%.2f", "%.3f", "%.3f", "%d"]
    header = HEADER
    if st.ground_m is not None:
        assert st.alt_amsl_m is not None  # set with ground_m, from the DEM
        cols += [st.ground_m, st.alt_amsl_m]
        fmt += ["%.2f", "%.2f"]
        header += ",ground_m,alt_amsl_m"
    buf.write(header + "\n")
    np.savetxt(buf, np.column_stack(cols), delimiter=",", fmt=fmt)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(buf.getvalue())


GCPS_HEADER = "id,role,easting_m,northing_m,utm_epsg,lon,lat,ground_m,images,strips,flights,photos"


def write_gcps(plan: FlightPlan, path: str | os.PathLike[str]) -> None:
    """The ground control points and checkpoints, one a row, for the GNSS rover: the survey's
    UTM coordinates and WGS84 degrees; ``ground_m`` from the DEM (blank without one);
    ``images`` and ``strips``: the photos of one flight and the strips that see it;
    ``photos``: their station numbers (the stations list's ``seq``)."""
    gc = plan.ground_control
    assert gc is not None  # written only for a plan with ground control
    lines = [GCPS_HEADER]
    for p in gc.points:
        ground = "" if p.ground_m is None else f"{p.ground_m:.2f}"
        lines.append(
            f"{p.id},{p.role},{p.x:.3f},{p.y:.3f},{plan.area.utm_epsg},{p.lon:.8f},{p.lat:.8f},{ground},"
            f"{p.images_one_flight},{p.strips},{' '.join(map(str, p.flights))},{' '.join(map(str, p.images))}"
        )
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines) + "\n")
