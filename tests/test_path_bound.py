"""The lower bound on the flight path (flightplan_gis.planning.path_bound): never above a plan
the planner makes, close to it on a long rectangle, met within 1 % by a plan built by hand
whose promise is counted here, and printed beside the path."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from pyproj import Transformer
from shapely.geometry import Polygon

from bench.quality import comb, l_shape, pond
from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.errors import FlightPlanError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import path_bound as pb
from flightplan_gis.planning.dense_ends import LEAST_SHARE
from flightplan_gis.results import PlanSummary
from flightplan_gis.summary_text import summary_lines
from tests.conftest import SAMPLES
from tests.helpers import EPSG, ONE_FLIGHT, ORIGIN, area_from_metres, imaging_setup, rotated_rect


@pytest.fixture(scope="module")
def p4():
    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    return ImagingSetup(cam, 8.8, epoch_s=2.5)


def _within(p):
    """The plan's bound, asserted at most its path (a hair for the rounding of lengths)."""
    b = p.path_promise_bound_m
    assert b is not None and b > 0
    assert b <= p.path_length_m + 1e-6, (b, p.path_length_m)
    return b


def _samples():
    out = []
    for name in ("football_field.kml", "paddock_with_dam.kml", "quarry_l_shape.kml", "hill_site.geojson"):
        out.append((name, SurveyArea.read(SAMPLES / name)))
    return out


SETTINGS = [{}, {"dense_ends": True}, {"dense_ends": False}, {"stay_inside": True}, {"endurance_min": 6.0}]


@pytest.mark.parametrize("kw", SETTINGS, ids=lambda kw: ",".join(kw) or "defaults")
def test_never_above_the_plans_of_a_rectangle_and_an_l(kw, p4):
    for geom in (rotated_rect(1000, 100, 30), l_shape()):
        _within(plan_survey(area_from_metres(geom), p4, PlanSettings(gsd_m=0.02, **kw)))


@pytest.mark.slow
@pytest.mark.parametrize("kw", SETTINGS, ids=lambda kw: ",".join(kw) or "defaults")
def test_never_above_the_plans_of_the_samples_and_the_bench_shapes(kw, p4):
    areas = _samples() + [
        *((f"rectangle at {deg}", area_from_metres(rotated_rect(1000, 100, deg))) for deg in (0, 30, 45, 71)),
        ("comb", area_from_metres(comb())),
        ("pond", area_from_metres(pond())),
    ]
    for name, area in areas:
        try:
            p = plan_survey(area, p4, PlanSettings(gsd_m=0.02, **kw))
        except FlightPlanError:  # a piece too small to fly inside
            continue
        _within(p)
        if kw.get("endurance_min") and name.startswith("hill"):
            assert len(p.flights) > 1


def _star(rng):
    """A random star-shaped polygon (convex or concave), sometimes with a hole (as
    tests/test_properties.py draws them)."""
    n = int(rng.integers(4, 12))
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    rad = rng.uniform(60, 400, n)
    pts = np.column_stack([np.cos(ang) * rad, np.sin(ang) * rad])
    poly = Polygon(pts)
    if not poly.is_valid or poly.area < 2000:
        poly = shapely.convex_hull(shapely.MultiPoint(pts)).buffer(0)
    if rng.random() < 0.3:
        hole = poly.centroid.buffer(rng.uniform(10, 40), quad_segs=4)
        if poly.buffer(-5).contains(hole):
            poly = Polygon(poly.exterior.coords, [hole.exterior.coords])
    return poly


def _random_settings(rng, poly):
    kw = {"height_m": float(rng.uniform(20, 80)), "dense_ends": bool(rng.random() < 0.5)}
    r = rng.random()
    if r < 0.15:
        kw["crosshatch"] = True
    elif r < 0.35:
        kw["stay_inside"] = True
    if rng.random() < 0.3:
        kw["azimuth_deg"] = float(rng.uniform(0, 180))
    kw["endurance_min"] = float(rng.uniform(3, 10)) if rng.random() < 0.3 else ONE_FLIGHT
    c = poly.centroid
    if rng.random() < 0.2:
        zone = shapely.Point(c.x + rng.uniform(-50, 50), c.y + rng.uniform(-50, 50)).buffer(rng.uniform(5, 30))
        kw["no_fly"] = shapely.affinity.translate(zone, ORIGIN[0], ORIGIN[1])
    if rng.random() < 0.3:
        b = poly.bounds
        to = Transformer.from_crs(EPSG, 4326, always_xy=True)
        kw["home_lonlat"] = to.transform(
            b[2] + rng.uniform(-100, 300) + ORIGIN[0], b[3] + rng.uniform(-100, 300) + ORIGIN[1]
        )
    return kw


@pytest.mark.parametrize("seed", [0, 1] + [pytest.param(s, marks=pytest.mark.slow) for s in range(2, 8)])
def test_never_above_the_plans_of_random_concave_areas(seed):
    """Random areas, overlaps and settings: dense ends or not, a crosshatch, the path kept
    inside, a fixed azimuth, several flights, a no-fly zone, a take-off point away."""
    planned = 0
    for p in _random_plans(np.random.default_rng(seed), _star):
        _within(p)
        planned += 1
    assert planned >= 3


def _random_plans(rng, draw, count=6):
    """The plans of ``count`` areas ``draw(rng)`` gives, each with random overlaps and
    settings (:func:`_random_settings`); those refused left out."""
    for _ in range(count):
        poly = draw(rng)
        setup = imaging_setup(forward=float(rng.uniform(0.6, 0.9)), side=float(rng.uniform(0.2, 0.8)))
        kw = _random_settings(rng, poly)
        try:
            yield plan_survey(area_from_metres(poly), setup, PlanSettings(**kw))
        except FlightPlanError:
            continue


@pytest.mark.parametrize("dense, most", [(True, 1.02), (False, 1.05)])
def test_a_long_rectangle_flies_within_a_few_percent_of_it(p4, dense, most):
    """3 km x 100 m: four strips flown end to end, their ends and the transits all the path
    has beyond them; the lattice's ends (no dense ends) reach farther out."""
    p = plan_survey(area_from_metres(rotated_rect(3000, 100, 20)), p4, PlanSettings(gsd_m=0.02, dense_ends=dense))
    b = _within(p)
    assert p.path_length_m <= most * b, p.path_length_m / b


# --- a plan built by hand that meets the bound ------------------------------------------------

A, W, BASE, F, SIDE = 37.5, 25.0, 7.5, 5, 2  # footprint along and across, base, the promise
L, LINES = 600.0, np.array([0.0, 10.0, 20.0, 30.0])  # a 600 m x 30 m rectangle, four lines


def _hand_plan():
    """Stations (u, v) on four lines 10 m apart over a 600 m x 30 m rectangle, the strips
    along u: the two middle lines give every point its five images (their end stretches at
    LEAST_SHARE of the base), the outer two only see their edge (a photo every footprint);
    flown end to end, the middle lines one way each, and back to the first station."""
    d = LEAST_SHARE * BASE
    ends = (F - 1) * d
    full = np.r_[
        A / 2 - ends + d * np.arange(F - 1),
        np.linspace(A / 2, L - A / 2, round((L - A) / BASE) + 1),
        L - A / 2 + d * np.arange(1, F),
    ]
    seen = np.linspace(A / 2, L - A / 2, math.ceil((L - A) / A) + 1)
    rows = [seen, full, full, seen]
    order = [r if k % 2 == 0 else r[::-1] for k, r in enumerate(rows)]
    xy = np.concatenate([np.column_stack([u, np.full(len(u), v)]) for u, v in zip(order, LINES)])
    strip = np.concatenate([np.full(len(u), k) for k, u in enumerate(order)])
    return xy, strip


def _keeps_the_promise(xy, strip):
    """Every point of a fine grid over the rectangle, its edges and corners included, seen
    by F images of one strip and from SIDE strips (footprints as closed rectangles)."""
    u = np.linspace(0.0, L, 2401)
    v = np.linspace(0.0, LINES[-1], 121)
    eps = 1e-9
    images = np.stack([(np.abs(u[:, None] - xy[strip == k, 0][None, :]) <= A / 2 + eps).sum(axis=1) for k in range(4)])
    near = np.abs(v[:, None] - LINES[None, :]) <= W / 2 + eps  # (v, line)
    seen = (near[:, :, None] & (images[None, :, :] > 0)).sum(axis=1)  # (v, u)
    best = np.where(near[:, :, None], images[None, :, :], 0).max(axis=1)
    return bool(((seen >= SIDE) & (best >= F)).all())


def test_a_plan_built_by_hand_keeps_the_promise_within_1_percent_of_the_bound():
    xy, strip = _hand_plan()
    assert _keeps_the_promise(xy, strip)
    gaps = np.diff(np.sort(xy[:, 0][strip == 1]))
    assert gaps.min() >= LEAST_SHARE * BASE - 1e-9  # no photos closer than the planner's closest
    path = float(np.hypot(*np.diff(np.vstack([xy, xy[:1]]), axis=0).T).sum())  # and back to the first station
    region = shapely.box(0.0, 0.0, L, LINES[-1])
    passes = [pb.Strips(90.0, (0.0, 0.0), LINES)]  # at a grid azimuth of 90° the strip frame is (x, y)
    b = pb.path_bound(region, passes, A, W, BASE, F, SIDE, (float(xy[0, 0]), float(xy[0, 1])))
    assert b is not None and b <= path <= 1.01 * b, (b, path)
    # which lines give the ends their five images is the plan's to choose: a bound that asked
    # it of every line (as the planner's lattice does) would stand above this plan
    every_line = (L - A) * len(LINES) + 2 * len(LINES) * (F - 1) * LEAST_SHARE * BASE + 2 * float(LINES[-1])
    assert every_line > path


def test_the_hand_plan_without_one_photo_loses_the_promise():
    """The check above can fail: the outer lines' photos a footprint apart have none to spare."""
    xy, strip = _hand_plan()
    drop = np.flatnonzero(strip == 0)[3]
    assert not _keeps_the_promise(np.delete(xy, drop, axis=0), np.delete(strip, drop))


# --- where it is carried ----------------------------------------------------------------------


def test_it_is_printed_beside_the_path_and_carried_in_the_summary(p4):
    p = plan_survey(area_from_metres(rotated_rect(1000, 100, 0)), p4, PlanSettings(gsd_m=0.02))
    s = p.summary()
    assert s.path_promise_bound_m == round(p.path_promise_bound_m, 1)
    lines = summary_lines(p)
    flight = next(i for i, ln in enumerate(lines) if ln.startswith("Flight "))
    bound = lines[flight + 1]
    assert bound == (
        f"Path bound    any plan of these strips flies at least {s.path_promise_bound_m / 1000:.2f} km to keep the "
        f"promise on this area; this one flies {s.path_length_m / s.path_promise_bound_m:.2f}x that"
    )
    assert s.to_dict()["path_promise_bound_m"] == s.path_promise_bound_m
    assert PlanSummary.from_dict(s.to_dict()) == s
    # a summary written before it was counted
    old = {k: v for k, v in s.to_dict().items() if k != "path_promise_bound_m"}
    assert PlanSummary.from_dict(old).path_promise_bound_m is None


def test_the_stay_inside_line_says_where_the_promise_is_kept(p4):
    p = plan_survey(area_from_metres(l_shape()), p4, PlanSettings(gsd_m=0.02, stay_inside=True))
    assert p.coverage.promised < 1.0
    line = next(ln for ln in summary_lines(p) if ln.startswith("Path bound"))
    assert "to keep the promise where this one keeps it;" in line


def test_none_over_a_dem_and_no_line(p4):
    from flightplan_gis.terrain import Dem

    area = area_from_metres(shapely.box(0, 0, 300, 200))
    x0, y0, x1, y1 = area.utm.buffer(200).bounds
    z = np.full((int((y1 - y0) / 10) + 1, int((x1 - x0) / 10) + 1), 100.0)
    from pyproj import CRS

    dem = Dem("flat", z, (10.0, 0.0, x0, 0.0, -10.0, y1), CRS.from_epsg(area.utm_epsg).to_wkt(), 10.0)
    p = plan_survey(area, p4, PlanSettings(gsd_m=0.02, dem=dem))
    assert p.path_promise_bound_m is None and p.summary().path_promise_bound_m is None
    assert not [ln for ln in summary_lines(p) if ln.startswith("Path bound")]


# --- short lines: the run that takes the forward images is at least their span --------------

SHORT, REACH = 10.0, (F - 1) * LEAST_SHARE * BASE  # a 10 m x 30 m box on the four lines; 15 m


def _short_plan():
    """Stations (u, v) over the 10 m x 30 m box: the two middle lines take five photos each,
    LEAST_SHARE of the base apart (one run of REACH), which give every point its five
    images; the outer two one photo each; flown from the first station round and back. Every
    point is seen from two lines, and the bands that only two lines see ask one of them for
    the five images: a run of REACH on a line of each of the windows (0, 1) and (2, 3)."""
    d = LEAST_SHARE * BASE
    run = -2.5 + d * np.arange(F)  # -2.5 .. 12.5: every photo sees the whole box
    rows = [np.array([-2.5]), run, run[::-1], np.array([-2.5])]
    xy = np.concatenate([np.column_stack([u, np.full(len(u), v)]) for u, v in zip(rows, LINES)])
    strip = np.concatenate([np.full(len(u), k) for k, u in enumerate(rows)])
    return xy, strip


def _promise_kept(xy, strip, length, lines=LINES):
    """As _keeps_the_promise, over a box ``length`` long on ``lines``."""
    u = np.linspace(0.0, length, 401)
    v = np.linspace(0.0, lines[-1], 121)
    eps = 1e-9
    images = np.stack(
        [(np.abs(u[:, None] - xy[strip == k, 0][None, :]) <= A / 2 + eps).sum(axis=1) for k in range(len(lines))]
    )
    near = np.abs(v[:, None] - lines[None, :]) <= W / 2 + eps
    seen = (near[:, :, None] & (images[None, :, :] > 0)).sum(axis=1)
    best = np.where(near[:, :, None], images[None, :, :], 0).max(axis=1)
    return bool(((seen >= SIDE) & (best >= F)).all())


def test_a_short_box_is_met_exactly_by_a_plan_built_by_hand():
    """Every line's stretch is shorter than a footprint less REACH, so seeing it asks for no
    run at all; the five images still ask for two runs of REACH. The hand plan flies those
    two runs, the across legs and the way back, and nothing else: the bound is its path."""
    xy, strip = _short_plan()
    assert _promise_kept(xy, strip, SHORT)
    assert np.diff(np.sort(xy[strip == 1, 0])).min() >= LEAST_SHARE * BASE - 1e-9
    path = float(np.hypot(*np.diff(np.vstack([xy, xy[:1]]), axis=0).T).sum())
    assert path == pytest.approx(2 * REACH + 2 * LINES[-1])  # 90 m
    region = shapely.box(0.0, 0.0, SHORT, LINES[-1])
    passes = [pb.Strips(90.0, (0.0, 0.0), LINES)]
    b = pb.path_bound(region, passes, A, W, BASE, F, SIDE, (float(xy[0, 0]), float(xy[0, 1])))
    assert b is not None and b <= path + 1e-9 and b >= path - 1e-6, (b, path)


def test_the_short_hand_plan_needs_both_its_runs():
    """Its runs have no photo to spare: one photo fewer on either middle line, or the outer
    line's photo dropped, and some point loses its five images or its second strip."""
    xy, strip = _short_plan()
    for k in (1, 2, 0):
        drop = np.flatnonzero(strip == k)[0]
        assert not _promise_kept(np.delete(xy, drop, axis=0), np.delete(strip, drop), SHORT)


def test_the_short_lines_gain_counts_one_run_for_a_lines_two_ends():
    """The box 10 m x 10 m on the lines 0 and 1 (one window): one run of REACH on line 0
    gives both ends of the band their five images. The best plan flies it, out to one photo
    on line 1 and back: 40 m; the bound counts REACH once (twice would stand above it)."""
    lines = LINES[:2]
    run = -2.5 + LEAST_SHARE * BASE * np.arange(F)
    xy = np.vstack([np.column_stack([run, np.zeros(F)]), [[5.0, lines[1]]]])
    strip = np.r_[np.zeros(F, dtype=int), 1]
    assert _promise_kept(xy, strip, SHORT, lines)
    path = float(np.hypot(*np.diff(np.vstack([xy, xy[:1]]), axis=0).T).sum())
    assert path == pytest.approx(40.0)
    region = shapely.box(0.0, 0.0, SHORT, lines[-1])
    b = pb.path_bound(region, [pb.Strips(90.0, (0.0, 0.0), lines)], A, W, BASE, F, SIDE, (-2.5, 0.0))
    assert b is not None and REACH + 2 * lines[-1] - 1e-6 <= b <= path + 1e-9, (b, path)


def _spiky(rng):
    """A random star with sharp, narrow spikes: many lines cross a spike on a short stretch."""
    n = int(rng.integers(5, 9))
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    outer = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(150, 400, n)[:, None]
    mid = ang + np.diff(np.r_[ang, ang[0] + 2 * math.pi]) / 2
    inner = np.column_stack([np.cos(mid), np.sin(mid)]) * rng.uniform(30, 80, n)[:, None]
    pts = np.stack([outer, inner], axis=1).reshape(-1, 2)
    return Polygon(pts).buffer(0)


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow)])
def test_never_above_the_plans_of_spiky_areas_where_short_lines_count(seed, monkeypatch):
    """Spiky areas, the settings drawn as for the random concave ones (a crosshatch, no-fly
    zones, the path kept inside, several flights): the bound stays under every plan, and on
    some of them the short lines' runs raise it."""
    raised = []
    short_ends = pb._short_ends

    def watched(*args):
        got = short_ends(*args)
        raised.append(bool((got[0] > args[4] + 1e-9).any() or (got[1] > args[5] + 1e-9).any()))
        return got

    monkeypatch.setattr(pb, "_short_ends", watched)
    planned = 0
    for p in _random_plans(np.random.default_rng(100 + seed), _spiky):
        if p.path_promise_bound_m is not None:
            _within(p)
            planned += 1
    assert planned >= 3
    assert any(raised)
