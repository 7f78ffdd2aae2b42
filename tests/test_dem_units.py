"""Every vertical unit a DEM declares is honoured or refused: a band unit in feet, a
compound CRS whose vertical axis is in feet, an unknown unit, two that disagree. The DEMs
are written here with rasterio and the expected ground is computed by hand (feet times
0.3048), not by the code under test."""

import numpy as np
import pytest
import rasterio
from pyproj import CRS
from rasterio.transform import from_origin

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import TerrainError
from flightplan_gis.terrain import Dem
from tests.conftest import SAMPLES

AREA = SurveyArea.read(SAMPLES / "football_field.geojson")


def _dem(path, crs, units=None, value=1000.0, corner=None, cell=10.0):
    """A GeoTIFF of one elevation, 400 cells square: by default the field's own UTM zone, 2 km
    around it; ``corner``: its top-left corner in ``crs``."""
    c = AREA.utm.centroid
    x0, y0 = corner if corner is not None else (c.x - 2000, c.y + 2000)
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=400,
        height=400,
        count=1,
        dtype="float32",
        crs=rasterio.crs.CRS.from_wkt(crs.to_wkt()),
        transform=from_origin(x0, y0, cell, cell),
    ) as dst:
        dst.write(np.full((400, 400), value, dtype="float32"), 1)
        if units is not None:
            dst.units = (units,)
    return path


def _ground(path):
    dem = Dem.open(path, AREA.utm, AREA.utm_epsg)
    c = AREA.utm.centroid
    return float(dem.sample([c.x], [c.y], AREA.utm_epsg)[0])


def test_band_units(tmp_path):
    utm = CRS.from_epsg(AREA.utm_epsg)
    assert _ground(_dem(tmp_path / "m.tif", utm, "metre")) == pytest.approx(1000.0)
    assert _ground(_dem(tmp_path / "none.tif", utm)) == pytest.approx(1000.0)
    assert _ground(_dem(tmp_path / "ft.tif", utm, "ft")) == pytest.approx(304.8)
    assert _ground(_dem(tmp_path / "usft.tif", utm, "US survey foot")) == pytest.approx(1000 * 1200 / 3937)
    with pytest.raises(TerrainError, match="'fathom'"):
        _ground(_dem(tmp_path / "odd.tif", utm, "fathom"))


def test_a_compound_crs_in_feet_and_units_that_disagree(tmp_path):
    feet = CRS.from_user_input(f"EPSG:{AREA.utm_epsg}+8228")  # NAVD88 height (ft)
    assert _ground(_dem(tmp_path / "navd_ft.tif", feet)) == pytest.approx(304.8)
    assert _ground(_dem(tmp_path / "navd_ft2.tif", feet, "ft")) == pytest.approx(304.8)
    with pytest.raises(TerrainError, match="two vertical units"):
        _ground(_dem(tmp_path / "clash.tif", feet, "m"))
    metres = CRS.from_user_input(f"EPSG:{AREA.utm_epsg}+5703")  # NAVD88 height (m)
    assert _ground(_dem(tmp_path / "navd_m.tif", metres)) == pytest.approx(1000.0)


def test_a_plan_over_a_dem_in_feet_flies_its_height_above_the_real_ground(tmp_path, db):
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    path = _dem(tmp_path / "ft.tif", CRS.from_epsg(AREA.utm_epsg), "ft", value=2000.0)
    plan = plan_survey(
        AREA,
        ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29),
        PlanSettings(height_m=50, dem=Dem.open(path, AREA.utm, AREA.utm_epsg), terrain="strip"),
    )
    assert np.allclose(plan.stations.alt_amsl_m, 2000 * 0.3048 + 50, atol=0.01)


def test_a_high_plan_reads_as_much_dem_as_its_stations_need(tmp_path):
    """A DEM 2 km around the field and a plan at 400 m: the stations and footprints reach
    ~500 m past the field, beyond the fixed 200 m margin that was read."""
    import json
    import subprocess
    import sys

    path = _dem(tmp_path / "wide.tif", CRS.from_epsg(AREA.utm_epsg), "m", value=30.0)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis",
            "plan",
            str(SAMPLES / "football_field.geojson"),
            "--camera",
            "DJI Mavic 3 Enterprise",
            "--height",
            "400",
            "--dem",
            str(path),
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["images"] > 0
    with pytest.raises(TerrainError, match="no data under"):  # the old fixed margin, as the control
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.imaging import ImagingSetup
        from flightplan_gis.plan import PlanSettings, plan_survey

        cam = CameraDatabase.load(use_user_file=False).get("DJI Mavic 3 Enterprise")
        plan_survey(
            AREA,
            ImagingSetup(cam, 12.29),
            PlanSettings(height_m=400, dem=Dem.open(path, AREA.utm, AREA.utm_epsg, margin_m=200.0), terrain="strip"),
        )


def _feet_crs():
    """A transverse Mercator on the field's own meridian, in US survey feet (a state plane's kind)."""
    lon, _ = AREA.lonlat([AREA.utm.centroid.x], [AREA.utm.centroid.y])
    return CRS.from_proj4(
        f"+proj=tmerc +lat_0=0 +lon_0={float(lon[0])} +k=0.9999 +x_0=0 +y_0=0 +ellps=GRS80 +units=us-ft"
    )


def _feet_dem(path, units=None):
    """12,000 ft around the field in :func:`_feet_crs`, 30 ft cells."""
    from pyproj import Transformer

    crs = _feet_crs()
    lon, lat = AREA.lonlat([AREA.utm.centroid.x], [AREA.utm.centroid.y])
    x, y = Transformer.from_crs(4326, crs, always_xy=True).transform(float(lon[0]), float(lat[0]))
    return _dem(path, crs, units, corner=(x - 6000, y + 6000), cell=30.0)


def test_a_dem_laid_out_in_feet_that_declares_no_vertical_unit_is_refused(tmp_path):
    """A state-plane DEM in feet with no vertical unit: its 1,000 (feet) read as metres is
    plausible ground, and the plan flew 3.3 times its height off the real ground. It is
    refused with the way out; declared, either unit is honoured."""
    from flightplan_gis.errors import FlightPlanError

    with pytest.raises(TerrainError, match="laid out in .*foot.* declares no unit") as e:
        _ground(_feet_dem(tmp_path / "undeclared.tif"))
    assert isinstance(e.value, FlightPlanError) and "gdal_edit.py -units ft" in str(e.value)  # exit 2, one line
    assert _ground(_feet_dem(tmp_path / "ft.tif", "ft")) == pytest.approx(304.8)
    assert _ground(_feet_dem(tmp_path / "m.tif", "metre")) == pytest.approx(1000.0)
    # in metres, undeclared: metres, as before
    assert _ground(_dem(tmp_path / "plain.tif", CRS.from_epsg(AREA.utm_epsg))) == pytest.approx(1000.0)
