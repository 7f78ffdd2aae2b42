"""The line of sight's march over a DEM's block tops judges the same steps as a march one
step at a time, and the bounds it passes runs over by hold every sample under them; the
ceiling and steepest slope reduced a band of rows at a time are those of the whole DEM."""

import math

import numpy as np
import pytest
from pyproj import CRS

from flightplan_gis import terrain
from flightplan_gis.planning import ground_promise as gp
from flightplan_gis.terrain import Dem
from tests.helpers import EPSG, fractal_relief


def city(n: int = 256, seed: int = 5) -> Dem:
    """Relief with box buildings and a few nodata cells, 0.5 m cells."""
    rng = np.random.default_rng(seed)
    z = fractal_relief(n, relief=20.0, seed=seed) + 50.0
    for _ in range(60):
        r, c = rng.integers(0, n - 20, 2)
        bh, bw = rng.integers(4, 20, 2)
        z[r : r + bh, c : c + bw] = z[r : r + bh, c : c + bw].max() + rng.uniform(3, 20)
    z[rng.integers(0, n, 40), rng.integers(0, n, 40)] = np.nan
    return Dem.from_array(z, (0.5, 0, 0.0, 0, -0.5, n * 0.5), CRS.from_epsg(EPSG).to_wkt())


def one_step_at_a_time(dem, c0, r0, dc, dr, cells, reach, steps, z, rise):
    """The march as it was: every step sampled."""
    hidden = np.zeros(len(z), dtype=bool)
    active = np.flatnonzero(steps > 0)
    k = 1
    while active.size:
        frac = np.minimum(k * gp.SIGHT_STEP / cells[active], reach[active])
        gz = dem.sample_pixels(c0[active] + dc[active] * frac, r0[active] + dr[active] * frac)
        hid = np.nan_to_num(gz, nan=-np.inf) > z[active] + rise[active] * frac + gp.SIGHT_TOLERANCE_M
        hidden[active[hid]] = True
        active = active[~hid & (steps[active] > k)]
        k += 1
    return hidden


def rays(dem: Dem, m: int, seed: int = 1):
    """``m`` rays from the DEM's ground towards cameras 20 to 90 m above it, some reaching
    off the DEM."""
    rng = np.random.default_rng(seed)
    h, w = dem.data.shape
    c0, r0 = rng.uniform(-3, w + 3, m), rng.uniform(-3, h + 3, m)
    sc, sr = c0 + rng.uniform(-120, 120, m), r0 + rng.uniform(-120, 120, m)
    z = np.nan_to_num(dem.sample_pixels(c0, r0), nan=50.0)
    rise = rng.uniform(20, 90, m)
    dc, dr = sc - c0, sr - r0
    cells = np.hypot(dc, dr)
    reach = rng.uniform(0.05, 1.0, m)
    steps = np.ceil(reach * cells / gp.SIGHT_STEP).astype(np.int64)
    return c0, r0, dc, dr, cells, reach, steps, z, rise


def test_the_march_over_block_tops_hides_what_one_step_at_a_time_hides():
    dem = city()
    c0, r0, dc, dr, cells, reach, steps, z, rise = rays(dem, 20_000)
    want = one_step_at_a_time(dem, c0, r0, dc, dr, cells, reach, steps, z, rise)
    on = steps > 0
    got = np.zeros(len(z), dtype=bool)
    got[on] = gp._march(dem, (c0[on], r0[on], dc[on], dr[on]), cells[on], reach[on], steps[on], (z[on], rise[on]))
    # the buildings hide a fair share, and leave most seen: neither answer is the test's
    assert 0.05 < want.mean() < 0.95, want.mean()
    assert np.array_equal(got, want), np.flatnonzero(got != want)[:10]


@pytest.mark.parametrize("level", range(len(terrain.BLOCK_SIDES)))
def test_a_block_top_holds_every_sample_whose_centres_lie_in_its_square(level):
    """Samples whose four centres span no more than the block side and one: each at or
    under the bound the square of its least centre gives."""
    dem = city()
    tops = dem.block_tops
    side = int(terrain.BLOCK_SIDES[level])
    rng = np.random.default_rng(level)
    h, w = dem.data.shape
    corner_c, corner_r = rng.integers(-2, w + 2, 5000), rng.integers(-2, h + 2, 5000)
    # a sample anywhere whose floor is within side - 1 of the corner
    col = corner_c + rng.uniform(0, side - 1 + 0.999, 5000)
    row = corner_r + rng.uniform(0, side - 1 + 0.999, 5000)
    z = dem.sample_pixels(col, row)
    bound = tops.bound(np.full(5000, level), corner_c, corner_r, (h, w))
    ok = np.isnan(z) | (z <= bound + 1e-9)
    assert ok.all(), np.column_stack([col, row, z, bound])[~ok][:5]
    # and it is no bound of the whole DEM: a square's top is often below the highest
    assert (bound < np.nanmax(dem.data) - 1.0).mean() > 0.3


def whole(dem: Dem, values: np.ndarray, col, row, reach_c, reach_r, off):
    """The ceiling's and steepest slope's reduction as it was, over the whole grid at once."""
    h, w = values.shape
    sc, sr = max(1, math.ceil(reach_c + 1.5)), max(1, math.ceil(reach_r + 1.5))
    nbr, nbc = -(-h // sr), -(-w // sc)
    padded = np.full((nbr * sr, nbc * sc), -np.inf)
    padded[:h, :w] = values
    blocks = padded.reshape(nbr, sr, nbc, sc).max(axis=(1, 3))
    return terrain._near_most(blocks, sc, sr, col, row, off)


@pytest.mark.parametrize("reach", [(0.0, 0.0), (3.2, 7.9), (40.0, 25.5)])
def test_the_ceiling_and_slope_by_bands_are_the_whole_dem_s(monkeypatch, reach):
    monkeypatch.setattr(terrain, "BAND_CELLS", 3000)  # many bands of a few rows
    dem = city(n=203)
    rng = np.random.default_rng(2)
    col, row = rng.uniform(-5, 208, 3000), rng.uniform(-5, 208, 3000)
    z = dem.data
    ceiling = whole(dem, np.where(np.isnan(z), -np.inf, z), col, row, *reach, float(np.nanmax(z)))
    along, down = np.abs(np.diff(z, axis=1)), np.abs(np.diff(z, axis=0))
    cell = (0.5, 0.5)
    slope = np.hypot(np.maximum(along[:-1], along[1:]) / cell[0], np.maximum(down[:, :-1], down[:, 1:]) / cell[1])
    square = np.full(z.shape, np.inf)
    square[:-1, :-1] = np.where(np.isnan(slope), np.inf, slope)
    steep = whole(dem, square, col, row, reach[0] + 1.0, reach[1] + 1.0, np.inf)
    assert np.array_equal(dem.ceiling(col, row, *reach), ceiling)
    assert np.array_equal(dem.steepest(col, row, *reach, cell), steep)
    assert np.array_equal(dem.ceiling(col, row, *reach), ceiling)  # kept, and the same
    # nodata makes some slopes infinite; near enough points miss it (a wide reach meets it everywhere)
    assert np.isinf(steep).any() and (reach[0] > 10 or np.isfinite(steep).any())


def ray_depths_one_step(dem, epsg, xc, yc, ac, dx, dy, iterations):
    """The ray cast's march as it was: every step sampled, then bisected."""
    shape = np.broadcast_shapes(dx.shape, dy.shape, xc.shape, ac.shape)
    zmin, zmax = float(np.nanmin(dem.data)), float(np.nanmax(dem.data))
    nadir = np.nan_to_num(dem.sample(xc.ravel(), yc.ravel(), epsg), nan=zmin).reshape(xc.shape)
    rx, ry, ra, rn, rdx, rdy = (np.broadcast_to(v, shape).reshape(-1) for v in (xc, yc, ac, nadir, dx, dy))

    def under(t, sel=slice(None)):
        gz = dem.sample(rx[sel] + rdx[sel] * t, ry[sel] + rdy[sel] * t, epsg)
        return ra[sel] - t <= np.where(np.isnan(gz), rn[sel], gz)

    a = np.broadcast_to(ac, shape)
    t0 = np.maximum(a - zmax, 0.0).reshape(-1)
    t1 = np.maximum(a - zmin + 1.0, t0.reshape(shape)).reshape(-1)
    slope = np.broadcast_to(np.hypot(dx, dy), shape).reshape(-1)
    step = np.maximum(
        terrain.MARCH_CELL * dem.resolution_m / np.maximum(slope, 1e-9), (t1 - t0) / terrain.MAX_MARCH_STEPS
    )
    stp = np.minimum(np.maximum(step, 1e-6), np.maximum(t1 - t0, 1e-6))
    lo, hi = t0.copy(), t1.copy()
    start = under(t0)
    hi[start] = lo[start]
    active = np.flatnonzero(~start)
    k = 1
    while active.size:
        t = np.minimum(t0[active] + k * stp[active], t1[active])
        hit = under(t, active)
        done = active[hit]
        hi[done], lo[done] = t[hit], np.maximum(t[hit] - stp[done], t0[done])
        left = ~hit & (t < t1[active])
        lo[active[left]] = t[left]
        active = active[left]
        k += 1
    todo = np.flatnonzero(hi > lo)
    for _ in range(iterations):
        mid = 0.5 * (lo[todo] + hi[todo])
        down = under(mid, todo)
        hi[todo[down]] = mid[down]
        lo[todo[~down]] = mid[~down]
    return (0.5 * (lo + hi)).reshape(shape)


@pytest.mark.parametrize("crs", ["utm", "geographic"])
def test_the_ray_cast_over_block_tops_meets_the_ground_where_one_step_at_a_time_does(crs):
    """Rays from cameras over buildings, nodata and past the DEM's edge, in the plan's UTM
    zone and over a geographic twin of the DEM: the same depths to the last bit."""
    from pyproj import Transformer

    from tests.helpers import ORIGIN

    n = 256
    base = city(n)
    if crs == "utm":
        dem = Dem.from_array(base.data, (0.5, 0, ORIGIN[0], 0, -0.5, ORIGIN[1] + n * 0.5), CRS.from_epsg(EPSG).to_wkt())
    else:
        lon, lat = Transformer.from_crs(EPSG, 4326, always_xy=True).transform(ORIGIN[0], ORIGIN[1] + n * 0.5)
        d = 0.5 / 111_320.0
        dem = Dem.from_array(
            base.data, (d / math.cos(math.radians(lat)), 0, lon, 0, -d, lat), CRS.from_epsg(4326).to_wkt()
        )
    rng = np.random.default_rng(4)
    m = 400
    xc = ORIGIN[0] + rng.uniform(-10, n * 0.5 + 10, m)[:, None]
    yc = ORIGIN[1] + rng.uniform(-10, n * 0.5 + 10, m)[:, None]
    ac = rng.uniform(90, 160, m)[:, None]
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    dx, dy = 0.6 * np.sin(ang)[None, :] * np.ones((m, 1)), 0.45 * np.cos(ang)[None, :] * np.ones((m, 1))
    got = terrain.ray_depths(dem, EPSG, xc, yc, ac, dx, dy, terrain.RAY_ITERATIONS)
    want = ray_depths_one_step(dem, EPSG, xc, yc, ac, dx, dy, terrain.RAY_ITERATIONS)
    assert np.array_equal(got, want), np.flatnonzero(got != want)[:10]
    # the rays meet roofs and open ground at many depths, and some run off the DEM
    assert np.ptp(got) > 30.0


@pytest.mark.parametrize("transform", [(0.5, 0.0, 100.0, 0.0, -0.5, 300.0), (0.4, 0.1, 100.0, 0.12, -0.45, 300.0)])
def test_the_highest_centre_under_a_polygon_by_tiles_is_that_of_the_centres_tested_one_by_one(transform):
    """The DEM's own tiles wholly inside a polygon and the window give their highest cell at
    once: the same as the highest of every centre under it tested one by one (NaN where one is
    nodata, -inf where none lies under it), for polygons across the window's edges too."""
    import shapely

    rng = np.random.default_rng(11)
    n = 300
    z = fractal_relief(n, relief=30.0, seed=2) + 50.0
    holed = z.copy()
    holed[rng.integers(0, n, 6), rng.integers(0, n, 6)] = np.nan
    a, b, c, d, e, f = transform
    seen = set()
    for data in (z, holed):
        dem = Dem.from_array(data, transform, CRS.from_epsg(EPSG).to_wkt())
        for k in range(24):
            x, y = c + rng.uniform(10, 130), f - rng.uniform(10, 120)
            poly = shapely.Point(x, y).buffer(rng.uniform(1.0, 40.0), quad_segs=3)
            if k % 2:  # a long thin strip across the window's edges
                poly = shapely.affinity.rotate(shapely.box(x - 30, y - 3, x + 30, y + 3), rng.uniform(0, 180))
            window = (
                int(rng.integers(0, 60)),
                int(rng.integers(0, 60)),
                int(rng.integers(200, 300)),
                int(rng.integers(200, 300)),
            )
            c0, r0, c1, r1 = window
            cc, rr = np.meshgrid(np.arange(c0, c1) + 0.5, np.arange(r0, r1) + 0.5)
            under = shapely.contains_xy(poly, c + a * cc + b * rr, f + d * cc + e * rr)
            values = data[r0:r1, c0:c1][under]
            want = -np.inf if not values.size else np.nan if np.isnan(values).any() else float(values.max())
            got = dem._highest_centre_in(poly, window)
            assert got == want or (np.isnan(got) and np.isnan(want)), (k, got, want)
            seen.add("none" if want == -np.inf else "nodata" if np.isnan(want) else "some")
    assert seen >= {"some", "nodata"}, seen


def test_infinite_elevations_are_nodata():
    """A DEM whose nodata is -inf (or that holds infinities) reads them as nodata: the highest
    ground under a footprint over them is refused, not planned over the ground around them."""
    import shapely

    from flightplan_gis.terrain import TerrainError

    z = np.full((100, 100), 50.0)
    z[40:45, 40:45] = -np.inf
    z[80, 80] = np.inf
    dem = Dem.from_array(z, (1.0, 0, 0, 0, -1.0, 100.0), CRS.from_epsg(EPSG).to_wkt(), nodata=-np.inf)
    assert np.isnan(dem.data[40:45, 40:45]).all() and np.isnan(dem.data[80, 80])
    assert np.isfinite(dem.data).sum() == 100 * 100 - 26
    with pytest.raises(TerrainError, match="no data under part of the footprints"):
        dem.highest_under(shapely.box(30, 40, 70, 70), EPSG)
    assert dem.highest_under(shapely.box(5, 70, 25, 95), EPSG) == 50.0


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["strip", "follow"])
def test_the_frames_cut_to_their_reach_find_the_same_cells(hill_plans, mode, monkeypatch):
    """Each image's candidate cells cut to what its frame can reach on the lowest ground about
    it: the same (station, cell) pairs in the frames and in sight, so the same count, as
    testing every cell of the widened box."""
    plan = hill_plans[mode]
    fps = gp.ground_footprints(plan)
    real, boxes = gp._framed_at_most, []

    def recorded(plan, box, ground, grid):
        boxes.append((box, real(plan, box, ground, grid)))
        return boxes[-1][1]

    monkeypatch.setattr(gp, "_framed_at_most", recorded)
    cut = gp.promise_on_the_ground(plan, fps, fine=True, sight=True, keep=False)
    ((wide, narrow),) = boxes

    def cells(b):
        c0, r0, c1, r1 = b
        return int((np.maximum(c1 - c0 + 1, 0) * np.maximum(r1 - r0 + 1, 0)).sum())

    assert cells(narrow) < 0.9 * cells(wide)  # the cut tests fewer cells
    calls = []

    def whole(plan, box, ground, grid):
        calls.append(box)
        return box

    monkeypatch.setattr(gp, "_framed_at_most", whole)
    every = gp.promise_on_the_ground(plan, fps, fine=True, sight=True, keep=False)
    assert calls  # the uncut boxes were tested
    assert cut.measured == every.measured and cut.in_sight[0] == every.in_sight[0]
    assert cut.highest_above_m == every.highest_above_m
    assert np.array_equal(cut.short_along_xy, every.short_along_xy)
