"""Terrain plans as classes: strip mode flies each strip above the highest DEM cell under
its footprints, whatever lies between sampling lines (a mast one cell wide, at several
places across a strip); a follow-mode plan that could only be flown at a crawl is refused,
not printed. The check reads the footprints from the written GeoPackage and the DEM's cells
directly."""

import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.terrain import Dem
from tests.conftest import SAMPLES

AREA = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
CELL = 5.0


def _dem(path, z):
    c = AREA.utm.centroid
    x0, y0 = c.x - CELL * z.shape[1] / 2, c.y + CELL * z.shape[0] / 2
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=z.shape[1],
        height=z.shape[0],
        count=1,
        dtype="float32",
        crs=f"EPSG:{AREA.utm_epsg}",
        transform=from_origin(x0, y0, CELL, CELL),
    ) as dst:
        dst.write(z.astype("float32"), 1)
    return (x0, y0)


@pytest.mark.slow
@pytest.mark.parametrize("across", [0.18, 0.33, 0.77])
def test_strip_mode_clears_a_mast_between_the_sampling_lines(tmp_path, db, across):
    import geopandas as gpd
    import shapely

    from flightplan_gis.export import write_outputs

    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29)
    z = np.full((240, 240), 100.0)
    flat = plan_survey(AREA, setup, PlanSettings(height_m=60, azimuth_deg=90.0))
    st = flat.stations
    strip = int(np.median(st.strip))
    on = st.strip == strip
    # a mast a fraction of the way from one strip to the next, mid-strip
    nxt = st.strip == strip + 1
    mx = float(np.median(st.x[on]))
    my = float(np.median(st.y[on]) + across * (np.median(st.y[nxt]) - np.median(st.y[on])))
    x0, y0 = _dem(tmp_path / "probe.tif", z)
    col, row = int((mx - x0) // CELL), int((y0 - my) // CELL)
    z[row, col] = 125.0  # 25 m above the ground, one cell
    _dem(tmp_path / "mast.tif", z)
    dem = Dem.open(tmp_path / "mast.tif", AREA.utm, AREA.utm_epsg, margin_m=400)
    plan = plan_survey(AREA, setup, PlanSettings(height_m=60, azimuth_deg=90.0, dem=dem, terrain="strip"))
    (gpkg,) = write_outputs(plan, tmp_path / "out", ["gpkg"])
    fps = gpd.read_file(gpkg, layer="footprints", engine="pyogrio").sort_values("seq")
    cell = shapely.box(x0 + col * CELL, y0 - (row + 1) * CELL, x0 + (col + 1) * CELL, y0 - row * CELL)
    over = fps.geometry.intersects(cell).to_numpy()
    assert over.any()
    alt = plan.stations.alt_amsl_m
    assert np.all(alt[over] >= 125.0 + 60 - 0.01), (alt[over].min(), across)


def test_follow_mode_refuses_a_cliff_it_could_only_crawl_up(tmp_path, db):
    z = np.full((240, 240), 50.0)
    z[:, 120:] = 350.0  # a 300 m cliff, one cell wide
    _dem(tmp_path / "cliff.tif", z)
    dem = Dem.open(tmp_path / "cliff.tif", AREA.utm, AREA.utm_epsg)
    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29)
    with pytest.raises(InputError, match="below the 0.5 m/s"):
        plan_survey(AREA, setup, PlanSettings(height_m=60, azimuth_deg=90.0, dem=dem, terrain="follow"))


def _bilinear(z, x0, y0, x, y):
    """The test's own bilinear sample of the DEM array at UTM points (cell centres as nodes)."""
    col = (np.asarray(x) - x0) / CELL - 0.5
    row = (y0 - np.asarray(y)) / CELL - 0.5
    c0, r0 = np.floor(col).astype(int), np.floor(row).astype(int)
    fc, fr = col - c0, row - r0
    return (1 - fr) * ((1 - fc) * z[r0, c0] + fc * z[r0, c0 + 1]) + fr * (
        (1 - fc) * z[r0 + 1, c0] + fc * z[r0 + 1, c0 + 1]
    )


@pytest.mark.slow
@pytest.mark.parametrize("step_m", [25.0, 45.0])
def test_follow_mode_keeps_every_station_within_its_tolerance_over_steps(tmp_path, db, step_m):
    """Terraces with steps one cell wide, across the strips: every station within the
    tolerance of its height above the ground under it, by the test's own bilinear sample."""
    z = np.full((240, 240), 80.0)
    for k, c0 in enumerate(range(40, 220, 37)):
        z[:, c0:] += step_m if k % 2 == 0 else -0.6 * step_m
    x0, y0 = _dem(tmp_path / "terraces.tif", z)
    dem = Dem.open(tmp_path / "terraces.tif", AREA.utm, AREA.utm_epsg)
    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29)
    tol = 5.0
    plan = plan_survey(
        AREA,
        setup,
        PlanSettings(
            height_m=60, azimuth_deg=90.0, dem=dem, terrain="follow", terrain_tolerance_m=tol, max_climb_ms=15.0
        ),
    )
    st = plan.stations
    agl = st.alt_amsl_m - _bilinear(z, x0, y0, st.x, st.y)
    assert np.all(np.abs(agl - 60.0) <= tol + 0.05), (agl.min(), agl.max())
