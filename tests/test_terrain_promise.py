"""The promise on the real ground, at a cost a surveyor accepts.

Over six DEMs built here (a ridge across and one along the strips, 150 m of fractal relief,
an 80 m cliff, a 60 m pit, flat ground), in both terrain modes, every written station's
footprint is cast onto the DEM by tests/raycast.py (its own ray caster: first crossing, then
bisection) and the promise counted on 40,000 points by tests/independent.py: it holds on
99.9 % of the area wherever the plan prints 100 %, the printed count is the ground's, and a
terrain plan costs at most 1.5 times the flat plan's images (the bar for slopes up to
35 degrees; the fractal's and the pit's steepest cells are steeper) and 2.5 times over an
80 m cliff face (76 degrees). Following an 80 m cliff one cell wide needs a climb no aircraft
makes at survey speed: refused, with the way out.
"""

from __future__ import annotations

import numpy as np
import pytest
from pyproj import CRS

from flightplan_gis.camera import CameraDatabase
from flightplan_gis.errors import InputError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.terrain import Dem
from tests.helpers import EPSG, ONE_FLIGHT, ORIGIN, area_from_metres, fractal_relief, rotated_rect
from tests.independent import promise_share
from tests.raycast import Grid, plan_footprints, promise_by_projection

RES, N = 4.0, 300  # a 1.2 km square DEM of 4 m cells around the helpers' origin
X0, Y0 = ORIGIN[0] - N * RES / 2, ORIGIN[1] + N * RES / 2
GX, GY = np.meshgrid(X0 + (np.arange(N) + 0.5) * RES - ORIGIN[0], Y0 - (np.arange(N) + 0.5) * RES - ORIGIN[1])


SURFACES = {
    "flat": np.zeros_like(GX),
    "ridge_across": 60.0 * np.exp(-((GX / 90.0) ** 2)),
    "ridge_along": 60.0 * np.exp(-((GY / 90.0) ** 2)),
    "fractal": fractal_relief(N),
    "cliff": np.where(GX > 0, 80.0, 0.0),
    "cliff_face": np.clip((GX + 10.0) / 20.0, 0.0, 1.0) * 80.0,  # 80 m over 20 m: a 76 degree face
    "pit": -60.0 * np.exp(-((np.hypot(GX, GY) / 80.0) ** 4)),
}
AREA = area_from_metres(rotated_rect(600, 400, 0))
CASES = [(s, m, 100) for s in SURFACES for m in ("strip", "follow")] + [
    ("fractal", "follow", 60),
    ("ridge_across", "follow", 60),
    ("cliff_face", "follow", 60),
]
#: the issue's bars: 1.5 times the flat plan's images, 2.5 times over an 80 m cliff
COST = {"cliff": 2.5, "cliff_face": 2.5}


@pytest.fixture(scope="module")
def setup():
    return ImagingSetup(CameraDatabase.load().get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5, long_side="across")


@pytest.fixture(scope="module")
def flat_images(setup):
    """The flat plan's images at each height, and as laid out before its run ends were left
    to the neighbouring strips (a plan over a DEM keeps every strip on its own band)."""

    def flat(h, stagger=True):
        settings = PlanSettings(height_m=h, long_side="across", endurance_min=ONE_FLIGHT, stagger_ends=stagger)
        return plan_survey(AREA, setup, settings).images

    return {h: flat(h) for h in (60, 100)} | {("laid out", h): flat(h, False) for h in (60, 100)}


@pytest.mark.slow
@pytest.mark.parametrize("surface, mode, height", CASES)
def test_the_promise_holds_on_the_ground_at_a_bounded_cost(surface, mode, height, setup, flat_images):
    z = SURFACES[surface] + 300.0
    dem = Dem.from_array(z, (RES, 0, X0, 0, -RES, Y0), CRS.from_epsg(EPSG).to_wkt())
    settings = PlanSettings(height_m=height, dem=dem, terrain=mode, long_side="across", endurance_min=ONE_FLIGHT)
    if surface == "cliff" and mode == "follow":
        with pytest.raises(InputError, match=r"slopes up to \d+ deg.*use --terrain strip, raise --max-climb"):
            plan_survey(AREA, setup, settings)
        return
    plan = plan_survey(AREA, setup, settings)
    st = plan.stations
    share, _ = promise_share(
        AREA.utm, plan_footprints(plan, Grid(z, X0, Y0, RES, RES)), st.strip, np.ones(len(st)), 0.8, 0.6
    )
    assert plan.coverage.on_ground
    # the count in the images' frames: the promise in sight and the share the relief hides
    # (a vertical cliff hides its foot from the cameras above its top; tests/los.py counts
    # what the cameras see on its own)
    hidden = plan.coverage.hidden or 0.0
    assert abs(share - (plan.coverage.promised + hidden)) < 0.002, (share, plan.coverage.promised, hidden)
    assert hidden == 0.0 or surface in ("cliff", "fractal", "cliff_face", "pit"), hidden
    if plan.coverage.promised >= 1.0:
        assert share >= 0.999, share
        # and counted without footprint outlines: every ground point projected into every image
        assert promise_by_projection(plan, Grid(z, X0, Y0, RES, RES)) >= 0.999
    assert plan.coverage.promised + hidden >= 0.999
    assert plan.images <= COST.get(surface, 1.5) * flat_images[height], (plan.images, flat_images[height])
    if surface == "flat":  # the control: nothing to fit, the flat plan's own stations in strip mode
        assert plan.coverage.ground_narrowed == (1.0, 1.0)
        if mode == "strip":
            assert plan.images == flat_images[("laid out", height)]
