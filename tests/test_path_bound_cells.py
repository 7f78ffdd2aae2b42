"""The path bound's forward images shared out exactly (one line may serve several ends) and its
ground taken as the cells the promise is counted on: tighter than before, never above a plan."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely

from bench.quality import comb, l_shape
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import cells
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import path_bound as pb
from tests.helpers import area_from_metres, rotated_rect


@pytest.fixture(scope="module")
def p4():
    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    return ImagingSetup(cam, 8.8, epoch_s=2.5)


# --- the forward images' raises: exact, by brute force ---------------------------------------


def _brute(start, gain, side, n):
    """The least total raise over every choice of one line per end (each line's raise the
    most its ends ask of it)."""
    asks = [r for r in range(len(start)) if gain[r].max() > 1e-9]
    best = np.inf
    for pick in itertools.product(range(side), repeat=len(asks)):
        c = np.zeros(n)
        for r, i in zip(asks, pick):
            c[start[r] + i] = max(c[start[r] + i], gain[r, i])
        best = min(best, float(c.sum()))
    return 0.0 if not asks else best


@pytest.mark.parametrize("seed", range(40))
def test_the_raises_are_the_least_any_choice_of_lines_gives(seed):
    rng = np.random.default_rng(seed)
    side = int(rng.integers(1, 4))
    n = int(rng.integers(side, 9))
    m = int(rng.integers(1, 8))
    start = rng.integers(0, n - side + 1, m)
    gain = np.round(rng.uniform(0, 10, (m, side)), 1) * (rng.random((m, side)) < 0.8)
    got = pb._least_raise(start, gain, np.ones(m, dtype=bool), side, n)
    assert got == pytest.approx(_brute(start, gain, side, n))
    # never below the ends that share no line (the bound before), which it replaces
    assert got >= pb._scheduled(start, gain.min(axis=1), side, n) - 1e-9


def test_an_end_that_does_not_ask_is_left_out():
    start = np.array([0, 1])
    gain = np.array([[5.0, 7.0], [6.0, 2.0]])
    # line 0 raised 5 and line 2 raised 2, or line 1 raised 7 for both: 7 (each to its
    # cheaper line, 5 + 2, only by chance the same; line 0 and line 1: 11)
    assert pb._least_raise(start, gain, np.array([True, True]), 2, 3) == pytest.approx(7.0)
    assert pb._least_raise(start, gain, np.array([True, False]), 2, 3) == pytest.approx(5.0)
    gain[1] = [8.0, 3.0]  # now line 1's raise of 7 no longer serves the second end
    assert pb._least_raise(start, gain, np.array([True, True]), 2, 3) == pytest.approx(8.0)


def test_a_staircase_asks_every_step_where_ends_sharing_no_line_asked_every_other():
    """A slanted edge: each line reaches a step beyond the one before, so the cheapest way
    to give the end between lines k and k + 1 its images is line k + 1's raise of
    ``reach - step``. Every end asks it; ends sharing no line are only every other one."""
    n, reach, stepped = 10, 40.0, 25.0
    start = np.arange(n - 1)
    gain = np.column_stack([np.full(n - 1, reach), np.full(n - 1, reach - stepped)])
    got = pb._least_raise(start, gain, np.ones(n - 1, dtype=bool), 2, n)
    assert got == pytest.approx((n - 1) * (reach - stepped))
    assert pb._scheduled(start, gain.min(axis=1), 2, n) == pytest.approx(5 * (reach - stepped))


def test_too_many_states_fall_back_to_the_ends_sharing_no_line(monkeypatch):
    rng = np.random.default_rng(7)
    start = rng.integers(0, 8, 30)
    gain = rng.uniform(1, 10, (30, 3))
    exact = pb._least_raise(start, gain, np.ones(30, dtype=bool), 3, 10)
    monkeypatch.setattr(pb, "MAX_STATES", 1)
    fallback = pb._least_raise(start, gain, np.ones(30, dtype=bool), 3, 10)
    assert fallback == pytest.approx(pb._scheduled(start, gain.min(axis=1), 3, 10))
    assert fallback <= exact + 1e-9


# --- the cells the promise is counted on -----------------------------------------------------


def test_the_rows_are_the_counted_cells_centres_in_the_pass_frame():
    """A random mask on a raster at 30°, read in a strip frame about another centre (and the
    opposite sense): every stretch's ends are its first and last cell centres, turned."""
    rng = np.random.default_rng(3)
    mask = rng.random((6, 9)) < 0.6
    minu, minv, cell, frame = -20.0, -12.0, 2.5, (30.0, 100.0, 200.0)
    sp = pb.Strips(30.0 + 180.0 - 1e-9, (140.0, 170.0), np.array([0.0]))
    rows = pb.cell_rows(mask, minu, minv, cell, frame, sp)
    assert rows is not None
    want = []
    for r in range(mask.shape[0]):
        on = np.flatnonzero(mask[r])
        for run in np.split(on, np.flatnonzero(np.diff(on) > 1) + 1) if len(on) else []:
            u = minu + (run[[0, -1]] + 0.5) * cell
            x, y = lay.unturn(u, np.full(2, minv + (r + 0.5) * cell), 30.0, 100.0, 200.0)
            a, b = lay.turn(x, y, sp.azimuth_deg, *sp.centre)
            want.append((float(b.mean()), float(a.min()), float(a.max())))
    got = sorted(zip(rows.v.tolist(), rows.u0.tolist(), rows.u1.tolist()))
    assert np.allclose(got, sorted(want), atol=1e-6)
    assert pb.cell_rows(mask, minu, minv, cell, frame, pb.Strips(31.0, (0.0, 0.0), np.array([0.0]))) is None


def test_the_plans_rows_hold_every_counted_cell_and_none_of_its_gaps(p4):
    """The path kept inside an L: the promise falls short along its edges; the rows hold the
    counted cells less those of the gaps, each centre once."""
    p = plan_survey(area_from_metres(l_shape()), p4, PlanSettings(gsd_m=0.02, stay_inside=True))
    assert p.coverage.promised < 1.0 and p.promise_gaps is not None
    st = p.stations
    passes = pb.strips_of(st.x, st.y, st.strip, np.ones(len(st)), st.grid_heading_deg)
    rows = p._counted_rows(passes)
    assert rows is not None
    g = p.figures
    r = cells.raster(p.area.utm, p.grid_azimuth_deg, float(g.base_m), float(g.line_spacing_m))
    assert r.cell == pytest.approx(p.coverage.cell_m)
    centres = round(float(((rows.u1 - rows.u0) / r.cell + 1).sum()))
    rr, cc = np.nonzero(r.inside)
    x, y = lay.unturn(r.minu + (cc + 0.5) * r.cell, r.minv + (rr + 0.5) * r.cell, r.az_deg, *r.centre)
    in_gaps = shapely.contains_xy(p.promise_gaps, x, y)
    assert in_gaps.any()
    assert centres == int(r.inside.sum()) - int(in_gaps.sum())
    # and no stretch's end lies in a gap
    sx, sy = lay.unturn(np.r_[rows.u0, rows.u1], np.r_[rows.v, rows.v], passes[0].azimuth_deg, *passes[0].centre)
    assert not shapely.contains_xy(p.promise_gaps, sx, sy).any()


@pytest.mark.parametrize("geom", [rotated_rect(1000, 100, 30), l_shape(), comb()], ids=["rectangle", "L", "comb"])
def test_the_cells_ask_more_than_the_ground_a_half_cell_in_and_stay_under_the_plan(geom, p4, monkeypatch):
    """The bound on the counted cells' centres, against the one on the ground a half cell's
    diagonal in with every footprint a cell larger (what it was): higher, and never above
    the plan's path."""
    p = plan_survey(area_from_metres(geom), p4, PlanSettings(gsd_m=0.02))
    on_cells = p.path_promise_bound_m
    assert on_cells is not None and on_cells <= p.path_length_m + 1e-6
    monkeypatch.setattr(type(p), "_counted_rows", lambda self, passes: None)
    again = plan_survey(area_from_metres(geom), p4, PlanSettings(gsd_m=0.02))
    half_in = again.path_promise_bound_m
    assert half_in is not None and again.path_length_m == pytest.approx(p.path_length_m)
    assert half_in < on_cells, (half_in, on_cells)


# --- the runs and transits along: a closed path crosses every place an even number of times ---


def test_a_place_one_run_lies_over_is_crossed_again():
    """One least run [0, 10] (an interval of 0 .. 10 + a): the path flies it and back, 10 m
    along beyond it; a run more over [10, 14] (an end's forward images) makes that 14."""
    a = 37.5
    c0, c1 = np.array([-a / 2]), np.array([10.0 + a / 2])
    assert pb._odd(c0, c1, a) == pytest.approx(10.0)
    assert pb._odd(c0, c1, a, (np.array([10.0]), np.array([14.0]))) == pytest.approx(18.0)
    # two runs over a place are flown there twice already: nothing more
    assert pb._odd(np.r_[c0, c0], np.r_[c1, c1], a) == pytest.approx(0.0)


def test_the_runs_more_count_only_windows_that_share_no_line():
    """Three last ends, windows (0, 1), (1, 2), (2, 3), each asking past every line's least
    run over the same stretch: line 1 or 2 may serve two of them, so two runs more there,
    not three."""
    a, reach, side, n = 37.5, 15.0, 2, 4
    start = np.array([0, 1, 2])
    wl = start[:, None] + np.arange(side)[None, :]
    l0, l1 = np.full(n, 0.0), np.full(n, 100.0)  # every line's last interval [0, 100]
    f0, f1 = l0.copy(), l1.copy()
    ur = np.full(3, 100.0)  # each window's end at 100: the run reaches 100 - a/2 + reach
    asks = (np.ones(3, dtype=bool), np.zeros(3, dtype=bool))  # last ends ask, first ends not
    got0, got1 = pb._forced_cover(start, wl, asks, (np.zeros(3), ur), (f0, f1, l0, l1), a, reach, side)
    assert len(got0) == 2
    assert np.allclose(got0, 100.0 - a / 2) and np.allclose(got1, 100.0 - a / 2 + reach)


SLANT, LEN = 1.0, 300.0  # a parallelogram: u from v to LEN + v, v from 0 to 30
A, W, BASE, F = 37.5, 25.0, 7.5, 5  # footprint along and across, base, forward images


def _slanted_plan():
    """Every line of the four photographs all the ground within half a footprint across of it
    with five images, its end stretches LEAST_SHARE of the base apart: the promise kept, and a
    plan of these strips. Flown end to end and back to its first photo."""
    from flightplan_gis.planning.dense_ends import LEAST_SHARE

    d, reach = LEAST_SHARE * BASE, (F - 1) * LEAST_SHARE * BASE
    rows = []
    for v in (0.0, 10.0, 20.0, 30.0):
        lo_v, hi_v = max(0.0, v - W / 2), min(30.0, v + W / 2)
        lo, hi = SLANT * lo_v, LEN + SLANT * hi_v  # the ground this line's footprints reach
        first, last = lo + A / 2 - reach, hi - A / 2 + reach
        inner = np.linspace(first + reach, last - reach, int(np.ceil((last - first - 2 * reach) / BASE)) + 1)
        rows.append(np.r_[first + d * np.arange(F - 1), inner, last - reach + d * np.arange(1, F)])
    order = [r if k % 2 == 0 else r[::-1] for k, r in enumerate(rows)]
    xy = np.concatenate([np.column_stack([u, np.full(len(u), 10.0 * k)]) for k, u in enumerate(order)])
    strip = np.concatenate([np.full(len(u), k) for k, u in enumerate(order)])
    return xy, strip


def _slanted_promise(xy, strip):
    v = np.linspace(0.0, 30.0, 61)
    t = np.linspace(0.0, 1.0, 1201)
    uu, vv = (SLANT * v[:, None] + LEN * t[None, :]).ravel(), np.repeat(v, len(t))
    lines = np.array([0.0, 10.0, 20.0, 30.0])
    eps = 1e-9
    images = np.stack([(np.abs(uu[:, None] - xy[strip == k, 0][None, :]) <= A / 2 + eps).sum(axis=1) for k in range(4)])
    near = (np.abs(vv[None, :] - lines[:, None]) <= W / 2 + eps) & (images > 0)
    best = np.where(np.abs(vv[None, :] - lines[:, None]) <= W / 2 + eps, images, 0).max(axis=0)
    return bool(((near.sum(axis=0) >= 2) & (best >= F)).all())


def test_a_slanted_edge_asks_the_runs_along_and_stays_under_a_plan(monkeypatch):
    xy, strip = _slanted_plan()
    assert _slanted_promise(xy, strip)
    assert not _slanted_promise(xy[strip != 0], strip[strip != 0])  # the count can fail
    path = float(np.hypot(*np.diff(np.vstack([xy, xy[:1]]), axis=0).T).sum())
    region = shapely.Polygon([(0, 0), (LEN, 0), (LEN + 30 * SLANT, 30), (30 * SLANT, 30)])
    passes = [pb.Strips(90.0, (0.0, 0.0), np.array([0.0, 10.0, 20.0, 30.0]))]
    home = (float(xy[0, 0]), float(xy[0, 1]))
    b = pb.path_bound(region, passes, A, W, BASE, F, 2, home)
    assert b is not None and b <= path, (b, path)
    monkeypatch.setattr(pb, "_forced_cover", lambda *args: (np.empty(0), np.empty(0)))
    without = pb.path_bound(region, passes, A, W, BASE, F, 2, home)
    assert without is not None and without < b, (without, b)
