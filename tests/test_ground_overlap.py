"""Issue #18: the overlap on the real ground, checked by rays cast from every written station
through its image onto the DEM (tests/raycast.py, its own code, not the planner's).

Over the hill sample the plans kept 80/60 % only under the nadir: with the ground inside
the footprints nearer the camera, forward overlap fell to 74.9 % and side to 53.9 %. Base
and spacing are now narrowed until every pair of neighbouring photos overlaps by the target
on the ground; the flat control keeps the flat plan's figures.
"""

import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

from flightplan_gis.area import SurveyArea
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.setup import ImagingSetup
from flightplan_gis.terrain import Dem
from tests.conftest import SAMPLES
from tests.helpers import EPSG, ORIGIN, area_from_metres, imaging_setup, rotated_rect
from tests.raycast import from_raster, plan_overlaps

#: The issue's bar: every pair within half a point of the target.
SLACK = 0.005


def surface(path, fn):
    """A DEM in UTM 33N around the helpers' origin: z = fn(x, y) in metres from it, 5 m cells."""
    res, n = 5.0, 400
    x0, y0 = ORIGIN[0] - 1000, ORIGIN[1] + 1000
    gx, gy = np.meshgrid(x0 + (np.arange(n) + 0.5) * res, y0 - (np.arange(n) + 0.5) * res)
    z = fn(gx - ORIGIN[0], gy - ORIGIN[1]).astype("float32")
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=n,
        height=n,
        count=1,
        dtype="float32",
        transform=from_origin(x0, y0, res, res),
        crs=f"EPSG:{EPSG}",
    ) as dst:
        dst.write(z, 1)
    return path


SURFACES = {
    "flat": lambda x, y: np.full_like(x, 300.0),
    "tilted": lambda x, y: 300.0 + 0.10 * x + 0.05 * y,  # a 10 % plane rising east (and 5 % north)
    "valley": lambda x, y: 300.0 + 40.0 * (1 - np.exp(-((x / 120.0) ** 2))) + 0.03 * y,  # across the strips
}


def _check(plan, grid):
    fwd, side = plan_overlaps(plan, grid)
    assert len(fwd) > 100 and len(side) > 100
    assert fwd.min() >= plan.setup.forward - SLACK, (fwd.min(), int(np.sum(fwd < plan.setup.forward - SLACK)))
    assert side.min() >= plan.setup.side - SLACK, (side.min(), int(np.sum(side < plan.setup.side - SLACK)))
    return fwd, side


@pytest.mark.parametrize("mode", ["strip", "follow"])
@pytest.mark.parametrize("shape", ["flat", "tilted", "valley"])
def test_overlap_on_synthetic_ground(shape, mode, tmp_path):
    path = surface(tmp_path / f"{shape}.tif", SURFACES[shape])
    area = area_from_metres(rotated_rect(500, 360, 20))
    dem = Dem.open(path, area.utm, area.utm_epsg)
    plan = plan_survey(area, imaging_setup(), PlanSettings(height_m=40, dem=dem, terrain=mode, terrain_tolerance_m=3))
    fwd, side = _check(plan, from_raster(path, area.utm_epsg))
    assert plan.coverage.promised == 1.0
    if shape == "flat":  # the control: nothing to narrow, the flat plan's base and spacing
        flat = plan_survey(area, imaging_setup(), PlanSettings(height_m=40, terrain=mode))
        assert plan.coverage.ground_narrowed == (1.0, 1.0)
        if mode == "strip":
            assert plan.images == flat.images and float(plan.geometry.base_m) == float(flat.geometry.base_m)
            assert fwd.min() == pytest.approx(0.80, abs=0.002) and side.min() == pytest.approx(0.60, abs=0.002)


@pytest.mark.parametrize("mode", ["strip", "follow"])
def test_overlap_on_the_hill_sample(db, mode):
    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg)
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    plan = plan_survey(area, setup, PlanSettings(height_m=60, dem=dem, terrain=mode, terrain_tolerance_m=4))
    _check(plan, from_raster(SAMPLES / "hill_dem.tif", area.utm_epsg))
    kf, ks = plan.coverage.ground_narrowed
    assert kf < 1.0 or ks < 1.0  # the hill needed it: the flat figures broke the overlap (issue #18)
    assert plan.coverage.ground_forward_min >= 0.8 - 0.002 and plan.coverage.ground_side_min >= 0.6 - 0.002


def test_strip_ends_are_not_side_pairs(db):
    """At 45 degrees the strips of the hill's rectangle end at different places; the last
    photo of a strip is not a side pair of the neighbour's photo two bases beyond its end
    (other photos see that ground). Counting it narrowed the spacing to 50 % (1,620 -> 2,798
    images) for a side overlap of 66 %."""
    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg)
    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29)
    plan = plan_survey(area, setup, PlanSettings(height_m=60, dem=dem, azimuth_deg=45, long_side="across"))
    _check(plan, from_raster(SAMPLES / "hill_dem.tif", area.utm_epsg))
    assert plan.coverage.ground_narrowed[1] > 0.8
    assert plan.coverage.ground_side_min < 0.6 + 0.02  # narrowed to the target, not far past it
