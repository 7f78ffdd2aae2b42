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
