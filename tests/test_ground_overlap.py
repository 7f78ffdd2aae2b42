"""The overlap on the real ground, checked by rays cast from every written station
through its image onto the DEM (tests/raycast.py, its own code, not the planner's), the
promise counted on those footprints (tests/independent.py).

Over the hill sample the plans kept 80/60 % only under the nadir. The fit was then judged
by every pair of neighbouring photos overlapping by the target, the whole plan narrowed by
its worst pair: many times the images the promise needs. It is now judged by the promise
itself on the ground: every point seen by 5 images of one strip and from 2 strips; the
flat control keeps the flat plan's figures.
"""

import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.terrain import Dem
from tests.conftest import SAMPLES
from tests.helpers import EPSG, ORIGIN, area_from_metres, imaging_setup, rotated_rect
from tests.independent import promise_share
from tests.raycast import from_raster, plan_footprints, plan_overlaps

#: the promise on the ray-cast ground on at least this share of the area
KEPT = 0.999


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
    """The promise on the independent ray-cast ground holds on KEPT of 40,000 points, and the
    plan's own count (printed) says the same within 0.2 %; the pair overlaps it prints are
    the independent ones."""
    st = plan.stations
    passes = st.pass_no if st.pass_no is not None else np.ones(len(st), dtype=int)
    share, _ = promise_share(
        plan.area.utm, plan_footprints(plan, grid), st.strip, passes, plan.setup.forward, plan.setup.side
    )
    assert share >= KEPT, share
    assert plan.coverage.on_ground and abs(share - plan.coverage.promised) < 0.002, (share, plan.coverage.promised)
    fwd, side = plan_overlaps(plan, grid)
    assert len(fwd) > 100 and len(side) > 100
    assert plan.coverage.ground_forward_min == pytest.approx(fwd.min(), abs=0.01)
    assert plan.coverage.ground_side_min == pytest.approx(side.min(), abs=0.01)
    return fwd, side


@pytest.mark.slow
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
        # laid out as over a DEM: each strip on its own band (no run ends left to neighbours)
        flat = plan_survey(area, imaging_setup(), PlanSettings(height_m=40, terrain=mode, stagger_ends=False))
        assert plan.coverage.ground_narrowed == (1.0, 1.0)
        if mode == "strip":
            assert plan.images == flat.images and float(plan.figures.base_m) == float(flat.figures.base_m)
            # the overlaps the base and spacing give: 80 % and 60 %, or more where the position
            # error's slack narrows them (1 - base / length)
            g = plan.figures
            assert fwd.min() == pytest.approx(1 - float(g.base_m / g.footprint_along_m), abs=0.002)
            assert side.min() == pytest.approx(1 - float(g.line_spacing_m / g.footprint_across_m), abs=0.002)
            assert fwd.min() >= 0.80 - 0.002 and side.min() >= 0.60 - 0.002


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["strip", "follow"])
def test_overlap_on_the_hill_sample(db, mode):
    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg)
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    plan = plan_survey(area, setup, PlanSettings(height_m=60, dem=dem, terrain=mode, terrain_tolerance_m=4))
    _check(plan, from_raster(SAMPLES / "hill_dem.tif", area.utm_epsg))
    # at a cost a surveyor accepts: at most 1.5 times the flat plan's images
    flat = plan_survey(area, setup, PlanSettings(height_m=60))
    assert plan.images <= 1.5 * flat.images, (plan.images, flat.images)


@pytest.mark.slow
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
