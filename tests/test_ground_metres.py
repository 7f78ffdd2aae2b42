"""Lengths are ground metres, not UTM grid metres.

On the UTM grid a ground metre is k grid metres (k = 0.9996 on the central meridian, about
1.001 at a zone's edge). The layout is drawn on the grid with the base and spacing times k,
so the stations written out are a base apart on the ground: checked with pyproj's geodesics
between the written lon/lat, to 5 mm, on the central meridian and at a zone's edge (where
grid metres were 2 cm short on a 22 m base).
"""

import numpy as np
import pytest
import shapely
from pyproj import Geod

from flightplan_gis.area import SurveyArea
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import imaging_setup

GEOD = Geod(ellps="WGS84")


def _area(lon, lat, name):
    # about 700 x 450 m, drawn in degrees
    w, h = 0.0045, 0.002
    return SurveyArea.from_geometry(shapely.box(lon - w, lat - h, lon + w, lat + h), name=name)


@pytest.mark.parametrize("where, lon, lat", [("central meridian", 15.0, 45.0), ("zone edge", 17.95, 5.0)])
def test_geodesic_base_and_spacing_equal_the_planned(where, lon, lat):
    area = _area(lon, lat, where.replace(" ", "_"))
    assert area.utm_epsg == 32633
    k = area.scale_factor
    assert (k < 0.99961) if where == "central meridian" else (k > 1.0008)
    plan = plan_survey(area, imaging_setup(), PlanSettings(height_m=60, azimuth_deg=0.0))
    st = plan.stations
    base, spacing = float(plan.figures.base_m), float(plan.figures.line_spacing_m)
    same = st.segment[1:] == st.segment[:-1]
    _, _, d = GEOD.inv(st.lon[:-1][same], st.lat[:-1][same], st.lon[1:][same], st.lat[1:][same])
    # each segment on its own base: the layout's, or a line end's drawn in closer (dense ends)
    planned = np.array([plan.segments[i].trigger_distance_m for i in st.segment[:-1][same]])
    assert (np.abs(planned - base) < 1e-9).mean() > 0.5  # most stations on the layout's base
    assert np.abs(d - planned).max() < 0.005, (where, np.abs(d - planned).max())
    # side: a station and the station of the next strip beside it (the pass shares one lattice)
    h = np.radians(st.grid_heading_deg[0])
    u = st.x * np.sin(h) + st.y * np.cos(h)
    gaps = []
    for s in np.unique(st.strip)[:-1]:
        a, b = np.flatnonzero(st.strip == s), np.flatnonzero(st.strip == s + 1)
        du = np.abs(u[a][:, None] - u[b][None, :])
        i, j = np.nonzero(du < 1e-3)
        _, _, dd = GEOD.inv(st.lon[a[i]], st.lat[a[i]], st.lon[b[j]], st.lat[b[j]])
        gaps.append(dd)
    gaps = np.concatenate(gaps)
    assert len(gaps) > 20
    assert np.abs(gaps - spacing).max() < 0.005, (where, np.abs(gaps - spacing).max())


def test_path_length_and_area_on_the_ellipsoid():
    area = _area(17.95, 5.0, "edge")
    plan = plan_survey(area, imaging_setup(), PlanSettings(height_m=60, azimuth_deg=0.0))
    fl = plan.flights[0]
    lon, lat = area.lonlat(*np.asarray(fl.path).T)
    assert fl.length_m == pytest.approx(GEOD.line_length(lon, lat), rel=2e-5)
    lon, lat = area.wgs84.exterior.coords.xy
    assert area.area_m2 == pytest.approx(abs(GEOD.polygon_area_perimeter(lon, lat)[0]), rel=1e-9)
    assert area.utm.area == pytest.approx(area.area_m2 * area.scale_factor**2, rel=2e-4)  # the grid's is larger here
