"""Strip mode never flies below its target height on the DEM as it is interpolated: the
highest ground under a strip's footprints is at least every bilinear elevation on them,
checked against the DEM's own sampling at dense points (random DEMs and footprints)."""

import numpy as np
import pytest
import shapely
from pyproj import CRS

from flightplan_gis.terrain import Dem

EPSG = 32633
RES = 10.0


def _dem(rng, n=60):
    z = rng.normal(300.0, 40.0, (n, n))
    z[rng.integers(0, n, 30), rng.integers(0, n, 30)] += rng.uniform(20, 80, 30)  # masts and crags
    return Dem.from_array(z, (RES, 0.0, 500_000.0, 0.0, -RES, 5_000_600.0), CRS.from_epsg(EPSG).to_wkt())


def _dense_max(dem, poly, step=0.5):
    x0, y0, x1, y1 = poly.bounds
    gx, gy = np.meshgrid(np.arange(x0, x1 + step, step), np.arange(y0, y1 + step, step))
    inside = shapely.contains_xy(poly, gx, gy)
    pts = np.column_stack([gx[inside], gy[inside]])
    edge = shapely.get_coordinates(shapely.segmentize(poly.exterior, step))
    pts = np.vstack([pts, edge])
    return float(np.nanmax(dem.sample(pts[:, 0], pts[:, 1], EPSG)))


@pytest.mark.parametrize("seed", range(6))
def test_the_highest_ground_under_a_footprint_is_never_below_its_interpolated_ground(seed):
    rng = np.random.default_rng(seed)
    dem = _dem(rng)
    for _ in range(25):
        cx, cy = rng.uniform(500_120, 500_480), rng.uniform(5_000_120, 5_000_480)
        w, h, a = rng.uniform(15, 90), rng.uniform(10, 60), rng.uniform(0, 180)
        poly = shapely.affinity.rotate(shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2), a)
        assert dem.highest_under(poly, EPSG) >= _dense_max(dem, poly) - 1e-9


def test_a_crag_just_outside_a_footprint_raises_the_ground_at_its_edge():
    """A crag one centre beyond the footprint's edge, farther than half a cell's diagonal from
    it but nearer than a whole one: the bilinear ground on the edge rises towards it."""
    z = np.full((40, 40), 100.0)
    z[20, 25] = 180.0  # the centre at x = 500,255, y = 5,000,195
    dem = Dem.from_array(z, (RES, 0.0, 500_000.0, 0.0, -RES, 5_000_400.0), CRS.from_epsg(EPSG).to_wkt())
    poly = shapely.box(500_150.0, 5_000_150.0, 500_247.0, 5_000_240.0)  # its edge 8 m short of the crag
    on_edge = float(dem.sample([500_247.0], [5_000_195.0], EPSG)[0])
    assert on_edge == pytest.approx(116.0)  # the interpolated ground the camera sees there: 100 + 0.2 x 80
    assert dem.highest_under(poly, EPSG) >= on_edge


@pytest.mark.slow
@pytest.mark.parametrize(
    "armed_at, stopped_in",
    [("the promise on the ground", "ray cast"), ("coverage", "coverage")],
)
def test_a_cancel_stops_the_long_stages_from_within(hill_plans, armed_at, stopped_in):
    """Cancelled once a long stage has begun, the run stops inside that stage (at its next
    step), not after it: the terrain fit's ray cast and the coverage count check for a
    cancel as they go (the plugin's cancel did nothing for the terrain fit's 6 s)."""
    from flightplan_gis.errors import Cancelled
    from flightplan_gis.plan import plan_survey

    plan = hill_plans["follow"]
    state = {"armed": False}

    def progress(stage, done, total):
        if stage == armed_at:
            state["armed"] = True

    with pytest.raises(Cancelled) as e:
        plan_survey(plan.area, plan.setup, plan.settings, progress=progress, cancelled=lambda: state["armed"])
    assert stopped_in in str(e.value)
