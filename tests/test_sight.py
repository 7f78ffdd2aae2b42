"""The promise on what the cameras see: over a DEM with a building, the ground at the foot of
its walls lies in the frames of images whose cameras look at it over the roof; the plan counts
only what each camera sees, says the share the building hides, and puts it in the gaps. The
count in the frames (the promise in sight and the hidden share together) is held to
tests/raycast.py's footprints counted by tests/independent.py, which share no code with the
planner; tests/test_line_of_sight.py holds the count in sight to a counter of its own on a
real city DSM."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from pyproj import CRS

from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.summary_text import summary_lines
from flightplan_gis.terrain import Dem
from tests.helpers import EPSG, ONE_FLIGHT, ORIGIN, area_from_metres, rotated_rect
from tests.independent import promise_share
from tests.raycast import Grid, plan_footprints

RES, N = 1.0, 500  # a 500 m square DEM of 1 m cells around the helpers' origin
X0, Y0 = ORIGIN[0] - N * RES / 2, ORIGIN[1] + N * RES / 2
GX, GY = np.meshgrid(X0 + (np.arange(N) + 0.5) * RES - ORIGIN[0], Y0 - (np.arange(N) + 0.5) * RES - ORIGIN[1])
#: a block 40 m square and 30 m tall in the middle of the area
HALF, TALL = 20.0, 30.0
BUILDING = (np.abs(GX) < HALF) & (np.abs(GY) < HALF)
AREA = area_from_metres(rotated_rect(200, 160, 0))


def _plan(z):
    dem = Dem.from_array(z, (RES, 0, X0, 0, -RES, Y0), CRS.from_epsg(EPSG).to_wkt())
    setup = ImagingSetup(CameraDatabase.load().get("DJI Mavic 3 Enterprise"), 12.29, long_side="across")
    settings = PlanSettings(
        height_m=60.0, dem=dem, terrain="strip", long_side="across", endurance_min=ONE_FLIGHT, position_error_m=0.0
    )
    return plan_survey(AREA, setup, settings)


@pytest.fixture(scope="module")
def city():
    z = 300.0 + np.where(BUILDING, TALL, 0.0)
    return z, _plan(z)


@pytest.mark.slow
def test_a_building_hides_the_foot_of_its_walls(city):
    z, plan = city
    cov = plan.coverage
    assert cov.on_ground and cov.hidden is not None and cov.hidden > 0.0
    assert cov.promised < 1.0
    assert f"{cov.hidden * 100:.1f}" == "0.9"  # as docs/guide/terrain.md says
    # the count in the frames, independently: the promise in sight and the hidden share
    st = plan.stations
    framed, _ = promise_share(
        AREA.utm, plan_footprints(plan, Grid(z, X0, Y0, RES, RES)), st.strip, np.ones(len(st)), 0.8, 0.6
    )
    assert abs(framed - (cov.promised + cov.hidden)) < 0.002, (framed, cov.promised, cov.hidden)
    # the hidden ground is at the building's foot (the wall is a cell-wide slope of the DEM's
    # surface, the count's cells 1.3 m), not on its roof nor away from it
    gaps = plan.promise_gaps
    assert gaps is not None and not gaps.is_empty
    o = np.array(ORIGIN)
    roof = shapely.box(*(o - HALF + 2.0), *(o + HALF - 2.0))
    foot = shapely.box(*(o - HALF - 8.0), *(o + HALF + 8.0)).difference(roof)
    assert gaps.intersection(foot).area > 0.999 * gaps.area, (gaps.area, gaps.intersection(foot).area)
    assert gaps.intersection(roof).area == 0.0
    # said: the summary's line and the warning
    lines = summary_lines(plan)
    assert any(line.startswith("Hidden") and "hidden from their cameras" in line for line in lines), lines
    assert any("hides" in w and "promise_gaps" in w for w in plan.warnings), plan.warnings


@pytest.mark.slow
def test_open_ground_hides_nothing():
    """The control: the same plan over open ground has nothing hidden and keeps the promise."""
    plan = _plan(np.full((N, N), 300.0))
    assert plan.coverage.hidden is None and plan.coverage.promised == 1.0


@pytest.mark.slow
def test_a_geographic_dem_hides_what_its_utm_twin_hides(city):
    """The same building on a DEM in longitude and latitude (its columns narrower on the
    ground than its rows, at 45 N): the same share hidden, within what the two grids' cells
    differ by. The windows about each station were sized in metres taken as the DEM's cells,
    and missed the roofs east and west of a station."""
    from pyproj import Transformer

    _, plan = city
    to_utm = Transformer.from_crs(4326, EPSG, always_xy=True)
    lon0, lat0 = Transformer.from_crs(EPSG, 4326, always_xy=True).transform(*ORIGIN)
    dlat, dlon = 1.0 / 111_132.0, 1.0 / (111_320.0 * np.cos(np.radians(lat0)))
    n = 500
    lons = lon0 + (np.arange(n) - n / 2 + 0.5) * dlon
    lats = lat0 + (n / 2 - np.arange(n) - 0.5) * dlat
    glon, glat = np.meshgrid(lons, lats)
    x, y = to_utm.transform(glon, glat)
    building = (np.abs(x - ORIGIN[0]) < HALF) & (np.abs(y - ORIGIN[1]) < HALF)
    z = 300.0 + np.where(building, TALL, 0.0)
    dem = Dem.from_array(z, (dlon, 0, lon0 - n / 2 * dlon, 0, -dlat, lat0 + n / 2 * dlat), CRS.from_epsg(4326).to_wkt())
    setup = ImagingSetup(CameraDatabase.load().get("DJI Mavic 3 Enterprise"), 12.29, long_side="across")
    settings = PlanSettings(
        height_m=60.0, dem=dem, terrain="strip", long_side="across", endurance_min=ONE_FLIGHT, position_error_m=0.0
    )
    geo = plan_survey(AREA, setup, settings)
    assert geo.coverage.hidden is not None
    assert geo.coverage.hidden == pytest.approx(plan.coverage.hidden, rel=0.25), (geo.coverage, plan.coverage)


@pytest.mark.parametrize(
    "crs",
    [
        "EPSG:4326",  # geographic: at 60 N a column is half as wide on the ground as a row is tall
        "+proj=tmerc +lat_0=0 +lon_0=15 +k=0.9996 +x_0=500000 +y_0=0 +ellps=WGS84 +units=us-ft +no_defs",
    ],
    ids=["geographic", "feet"],
)
def test_the_windows_about_a_station_reach_as_far_on_the_ground_in_any_crs(crs):
    """A 50 m tower 60 m east of a station: the highest ground and the steepest slope within
    80 m of the station see it, whatever the DEM's cells are on the ground."""
    from pyproj import Transformer

    wkt = CRS.from_user_input(crs).to_wkt()
    utm = 32633
    lon0, lat0 = 15.0, (60.0 if crs == "EPSG:4326" else 45.0)
    to_dem = Transformer.from_crs(4326, CRS.from_wkt(wkt), always_xy=True)
    to_utm = Transformer.from_crs(4326, utm, always_xy=True)
    cx, cy = to_dem.transform(lon0, lat0)
    sx, sy = to_utm.transform(lon0, lat0)
    # cells of 1 m north-south on the ground: 1 m in feet, or the degrees of 1 m of latitude
    step = 1.0 / 0.3048006096 if "ft" in crs else 1.0 / 111_400.0
    n = 400
    x0, y0 = cx - n / 2 * step, cy + n / 2 * step
    z = np.zeros((n, n))
    dem = Dem.from_array(z, (step, 0, x0, 0, -step, y0), wkt, unit="metre")
    # the tower: the cells 58 to 62 m east on the ground
    tx, ty = Transformer.from_crs(utm, CRS.from_wkt(wkt), always_xy=True).transform(
        np.array([sx + 58.0, sx + 62.0]), np.array([sy, sy])
    )
    c0, c1 = (np.array(tx) - x0) / step
    r = int((y0 - ty[0]) / step)
    z[r - 2 : r + 2, int(c0) : int(c1) + 1] = 50.0
    dem = Dem.from_array(z, (step, 0, x0, 0, -step, y0), wkt, unit="metre")
    col, row = dem.pixels(np.array([sx]), np.array([sy]), utm)
    cw, ch = dem.pixel_metres(sx, sy, utm)
    reach_c, reach_r = 80.0 / cw, 80.0 / ch
    assert dem.ceiling(col, row, reach_c, reach_r)[0] == 50.0
    assert dem.steepest(col, row, reach_c, reach_r, (cw, ch))[0] > 1.0
    # the cells as they lie on the ground: half as wide as tall at 60 N; 3.28 of the CRS's feet
    # square (1 m), where 80 of the CRS's units would have reached 24 m
    if crs == "EPSG:4326":
        assert cw == pytest.approx(0.5 * ch, rel=0.01)
    else:
        assert cw == pytest.approx(1.0, rel=0.01) and ch == pytest.approx(1.0, rel=0.01)


@pytest.mark.slow
def test_the_hidden_share_reaches_every_output(city, tmp_path):
    """The share the building hides, in the JSON's coverage, the GeoPackage's summary and the
    report's table, as the plan counted it."""
    import json

    import pyogrio

    from flightplan_gis.export import write_outputs
    from flightplan_gis.report import write_report

    _, plan = city
    assert plan.summary().to_dict()["coverage"]["hidden"] == plan.coverage.hidden
    write_outputs(plan, tmp_path / "out", ["gpkg"])
    table = pyogrio.read_dataframe(tmp_path / "out" / "test.gpkg", layer="plan_summary")
    written = json.loads(table.set_index("key").loc["coverage", "value"])
    assert written["hidden"] == plan.coverage.hidden and written["promised"] == plan.coverage.promised
    html = next(p for p in write_report(plan, tmp_path / "report") if p.suffix == ".html")
    text = html.read_text(encoding="utf-8")
    assert "Hidden by the relief" in text and f"{plan.coverage.hidden * 100:.1f}" in text


@pytest.mark.slow
def test_of_the_sensors_two_ways_round_only_the_plan_kept_is_counted_in_sight(monkeypatch):
    """With the long side chosen by the plan (``auto``) both ways round are planned and the
    faster kept; the line of sight, the costliest count over a DSM, is run for that one
    alone, and the plan is the one each way round planned with its long side given gives."""
    from flightplan_gis.planning import ground_fit

    z = 300.0 + np.where(BUILDING, TALL, 0.0)
    dem = Dem.from_array(z, (RES, 0, X0, 0, -RES, Y0), CRS.from_epsg(EPSG).to_wkt())
    cam = CameraDatabase.load().get("DJI Mavic 3 Enterprise")
    counted = []
    real = ground_fit.in_sight

    def traced(c):
        counted.append(c.plan.setup.long_side)
        return real(c)

    monkeypatch.setattr(ground_fit, "in_sight", traced)

    def plan(side):
        settings = PlanSettings(height_m=60.0, dem=dem, long_side=side, endurance_min=ONE_FLIGHT, position_error_m=0)
        return plan_survey(AREA, ImagingSetup(cam, 12.29), settings)

    auto = plan("auto")
    assert counted == [auto.setup.long_side]
    one = plan(auto.setup.long_side)
    assert (one.images, one.flight_time_s, one.coverage) == (auto.images, auto.flight_time_s, auto.coverage)
    assert auto.coverage.hidden is not None and auto.coverage.hidden > 0
