"""Dense line ends (``PlanSettings.dense_ends``): each flight line's last stations drawn in
towards the area's edge, spaced closer. The promise is counted independently, from the
plans' footprint polygons (``tests.independent``) and from the photos each mission takes as
its flight software flies it (``tests.test_as_flown``), never by the planner's own count;
the share of the path outside the area is measured from the written flight paths."""

from __future__ import annotations

import statistics

import numpy as np
import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import dense_ends
from flightplan_gis.planning import layout as lay
from tests.conftest import SAMPLES
from tests.helpers import area_from_metres
from tests.independent import length_outside, promise_share, shortfall
from tests.test_within_reach import _star


@pytest.fixture(scope="module")
def p4rtk(db):
    return ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)


def _independent_share(plan) -> float:
    passes = np.ones(len(plan.stations), dtype=int)
    share, _ = promise_share(
        plan.area.utm, plan.footprints(), plan.stations.strip, passes, plan.setup.forward, plan.setup.side
    )
    return share


def _outside_m(plan) -> float:
    return length_outside([shapely.LineString(f.path) for f in plan.flights], plan.area.utm)


@pytest.mark.parametrize("a,b,ks,ke", [(0, 30, 2, 2), (0, 30, 1, 0), (0, 30, 0, 2), (3, 9, 2, 2), (5, 8, 1, 1)])
def test_a_drawn_run_keeps_its_stations_and_spaces_them_no_closer_than_half_a_base(a, b, ks, ke):
    m = 4  # five images of one strip
    pieces = dense_ends._stretches(a, b, ks, ke, m)
    # as the sequence lays a narrowed stretch out: its ends and evenly between, share * base apart
    count = sum(int(np.ceil((hi - lo) / s - 1e-9)) + 1 if s < 1 else hi - lo + 1 for lo, hi, s in pieces)
    assert count == b - a + 1
    assert all(s >= dense_ends.LEAST_SHARE for _, _, s in pieces)
    first, last = pieces[0][0], pieces[-1][1]
    drawn = len(pieces) > 1 or pieces[0][2] < 1
    assert (first, last) == ((a + ks, b - ke) if drawn else (a, b))
    assert all(hi < lo2 for (_, hi, _), (lo2, _, _) in zip(pieces[:-1], pieces[1:]))  # in order, no station twice


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paddock_with_dam.geojson", "quarry_l_shape.geojson", "hill_site.geojson"])
def test_dense_ends_keep_the_promise_with_no_more_images_and_less_flown_outside(name, p4rtk):
    area = SurveyArea.read(SAMPLES / name)
    lattice = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, dense_ends=False))
    dense = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, dense_ends=True))
    assert dense.coverage.promised == 1.0
    assert _independent_share(dense) >= 0.9999
    assert dense.images <= lattice.images
    # the lines' ends are most of what the lattice flies outside: bench/quality.py measures
    # 1.25 -> 0.42 km on the paddock, 2.00 -> 0.69 on the quarry, 3.44 -> 1.67 on the hill site
    assert _outside_m(dense) < 0.6 * _outside_m(lattice)
    assert dense.path_length_m < lattice.path_length_m
    assert any("line ends drawn in towards the area's edge" in n for n in dense.notes)
    assert not any("line ends drawn in" in n for n in lattice.notes)
    # the end stretches are segments of their own, each with a trigger distance no closer than
    # half the base, and the rest of the plan on the base
    base = float(dense.figures.base_m)
    trig = np.array([s.trigger_distance_m for s in dense.segments])
    assert (trig < base - 1e-6).any() and (trig >= dense_ends.LEAST_SHARE * base - 1e-6).all()


@pytest.mark.slow
def test_the_median_share_of_the_path_outside_is_at_most_a_tenth(p4rtk):
    """bench/quality.py's ten areas, the Phantom 4 RTK at GSD 2 cm: the median share of the
    path flown outside the area, with the ends on the lattice and drawn in."""
    from bench.quality import areas

    shares = {True: [], False: []}
    for _, area in areas():
        for dense in (False, True):
            plan = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, dense_ends=dense))
            if dense:
                assert _independent_share(plan) >= 0.9999
            shares[dense].append(_outside_m(plan) / plan.path_length_m)
    assert statistics.median(shares[False]) > 0.10  # the case this is about
    assert statistics.median(shares[True]) <= 0.10, shares[True]


@pytest.mark.slow
@pytest.mark.parametrize(
    "name,cam,side", [("paddock_with_dam.geojson", "m3e", "along"), ("quarry_l_shape.geojson", "p4rtk", "along")]
)
def test_dense_ends_keep_the_promise_as_flown(name, cam, side, db, tmp_path):
    from tests.test_as_flown import _setup, assert_kept_as_flown

    c = db.get({"m3e": "DJI Mavic 3 Enterprise", "p4rtk": "DJI Phantom 4 RTK"}[cam])
    plan = plan_survey(SurveyArea.read(SAMPLES / name), _setup(c, side), PlanSettings(height_m=100, dense_ends=True))
    assert plan.coverage.promised == 1.0
    assert any(s.trigger_distance_m < float(plan.figures.base_m) - 1e-6 for s in plan.segments)
    assert_kept_as_flown(plan, tmp_path)


def test_qgroundcontrols_survey_item_is_refused_with_dense_ends_and_nothing_written(p4rtk, tmp_path):
    """QGroundControl's Survey item holds one trigger distance: a plan with its ends drawn in
    cannot be one, and the message says why and what to leave out."""
    from flightplan_gis.errors import InputError
    from flightplan_gis.export import write_outputs
    from flightplan_gis.export.common import MissionOptions

    plan = plan_survey(
        SurveyArea.read(SAMPLES / "football_field.geojson"), p4rtk, PlanSettings(gsd_m=0.02, dense_ends=True)
    )
    assert len({round(s.trigger_distance_m, 3) for s in plan.segments}) > 1
    with pytest.raises(InputError, match=r"ends are drawn in.*dense.ends.*leave out"):
        write_outputs(plan, tmp_path / "out", ["qgc"], mission=MissionOptions(qgc_survey=True))
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_each_end_stretch_is_flown_no_faster_than_a_photo_every_trigger_interval(p4rtk):
    """Over flat ground as over a DEM, a stretch spaced closer than the base is a slow
    stretch of its line: its legs' speeds (the ones every mission writes) give the camera its
    trigger interval between two photos, and the plan's time counts them."""
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    plan = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, dense_ends=True))
    base, epoch = float(plan.figures.base_m), p4rtk.epoch_s
    dense = [s for s in plan.segments if s.trigger_distance_m < base - 1e-6]
    assert dense
    for s in dense:
        assert s.speeds, s  # a speed of its own on every leg
        assert max(s.speeds) * epoch <= s.trigger_distance_m + 1e-6, (max(s.speeds), s.trigger_distance_m)
    assert plan.speed_ms * epoch > min(s.trigger_distance_m for s in dense)  # the case this is about
    # the time: the path at the survey speed, and what the slow legs add on top
    k = plan.area.scale_factor
    extra = 0.0
    for s in dense:
        legs = np.hypot(*np.diff(np.asarray(s.profile)[:, :2], axis=0).T) / k
        extra += float(np.sum(legs * (1.0 / np.asarray(s.speeds) - 1.0 / plan.speed_ms)))
    assert extra > 0
    assert plan.flight_time_s >= plan.path_length_m / plan.speed_ms + extra - 1e-6


def test_the_distance_out_of_the_area_is_shapelys_on_holes_and_parts():
    """The ends' distance out of the area, read off a tree of its edges, equals shapely's
    distance to the polygon (0 inside, to the rim inside a hole, to the nearer part)."""
    outer = shapely.box(0, 0, 400, 300)
    hole = shapely.Point(200, 150).buffer(60)
    area = shapely.MultiPolygon(
        [shapely.Polygon(outer.exterior.coords, [hole.exterior.coords]), shapely.box(600, 0, 700, 90)]
    )
    rng = np.random.default_rng(7)
    xy = np.column_stack([rng.uniform(-150, 850, 2000), rng.uniform(-150, 450, 2000)])
    want = shapely.distance(shapely.points(xy), area)
    got = dense_ends.distance_out(xy, area)
    assert (want == 0).any() and (want > 0).any()
    assert shapely.contains_xy(hole, xy[:, 0], xy[:, 1]).any()  # points in the hole: out of the area
    assert np.allclose(got, want, atol=1e-9)


@pytest.mark.parametrize("span,out0,out1", [(4, 56.2, 12.5), (4, 12.5, 56.2), (5, 40.0, 40.0), (6, 60.0, 30.0)])
def test_a_short_line_with_both_ends_out_is_drawn_in_as_far_as_its_spacing_allows(span, out0, out1):
    """A line of one run too short for an end stretch at each end (a short line along a slanted
    edge): both ends drawn in by what they lie outside would space its stations closer than
    half a base, so the end less far out gives up its draw first; the end farther out still
    comes in, and the run's stations stay at least half a base apart."""
    base = 20.0
    sg = lay.Segment(1, 0.0, 0.0, span * base, 0, span, runs=((0, span),))
    p = lay.Pass(0.0, (0.0, 0.0), 0.0, base, 30.0, 1, (sg,))
    pr = lay.Promise(forward=5, side=2, base=base, spacing=30.0, along=100.0, across=75.0)
    # the outline: a box the line's two ends lie out0 and out1 outside of
    area = shapely.box(out0, -50.0, span * base - out1, 50.0)
    draw = dense_ends.proposed([p], pr, area)
    ks, ke = draw.get((0, 0, 0), 0), draw.get((0, 0, 1), 0)
    assert ks + ke > 0
    far, near = (ks, ke) if out0 >= out1 else (ke, ks)
    assert far == min(2, int(np.ceil(max(out0, out1) / base)))  # the farther end drawn in fully
    left = span - ks - ke
    assert left >= 1 and left / span >= dense_ends.LEAST_SHARE
    # what was given up could not be kept: a base more on the nearer end spaces them too close
    wanted = min(2, int(np.ceil(min(out0, out1) / base)))
    if near < wanted:
        assert (span - ks - ke - 1) / span < dense_ends.LEAST_SHARE or span - ks - ke - 1 < 1
    pieces = dense_ends._stretches(0, span, ks, ke, pr.forward - 1)
    assert all(s >= dense_ends.LEAST_SHARE for _, _, s in pieces)
    assert (pieces[0][0], pieces[-1][1]) == (ks, span - ke)


def test_a_gap_takes_back_first_only_the_ends_near_it_drawn_in_the_least():
    """Where the promise falls short with every end drawn in, the ends near each gap are drawn
    in a base less: first, of those near a gap, only the ones drawn in the least (an edge
    line's end drawn in a base beside an end drawn in two); then every one near a gap."""
    draw = {(0, 0, 1): 1, (0, 1, 1): 2, (0, 5, 1): 2, (0, 9, 1): 2}
    ends = {(0, 0, 1): (100.0, 0.0), (0, 1, 1): (100.0, 30.0), (0, 5, 1): (100.0, 150.0), (0, 9, 1): (100.0, 400.0)}
    gaps = shapely.MultiPolygon([shapely.box(110.0, -10.0, 120.0, 10.0), shapely.box(110.0, 140.0, 120.0, 160.0)])
    reach = 40.0  # ends 0 and 1 near the first gap, end 5 near the second, end 9 near none
    first = dense_ends.back_off(draw, ends, gaps, reach, least_first=True)
    assert first == {(0, 1, 1): 2, (0, 5, 1): 1, (0, 9, 1): 2}
    every = dense_ends.back_off(draw, ends, gaps, reach)
    assert every == {(0, 1, 1): 1, (0, 5, 1): 1, (0, 9, 1): 2}
    assert dense_ends.back_off(draw, ends, shapely.Polygon(), reach, least_first=True) == {}


def test_the_least_drawn_ends_taken_back_first_fly_a_pond_field_shorter_with_the_promise_kept(p4rtk, monkeypatch):
    """A 500 m x 350 m field with a pond (bench/quality.py's): drawn in fully, each corner's
    edge line loses the corner's views. Taking back that line's end alone keeps the line
    beside it, which gives the edge its images, drawn in two bases; taking back both ends
    at once (as before) left it a base further out. bench/quality.py: 6.88 -> 6.79 km,
    1.16 -> 1.09 km outside."""
    from flightplan_gis.planning import layout, pipeline

    # the lines joined across the pond, as when the ends were first taken back so (apart, the
    # line the pond parts is flown in two, and the two ways of taking back differ less outside)
    monkeypatch.setattr(layout, "LINES_APART", False)
    outer = shapely.box(0, 0, 500, 350)
    pond = shapely.Point(260, 170).buffer(70, quad_segs=8)
    area = area_from_metres(shapely.Polygon(outer.exterior.coords, [pond.exterior.coords]), "pond")
    least = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    with monkeypatch.context() as m:
        m.setattr(pipeline, "LEAST_FIRST", 0)
        every = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    assert least.coverage.promised == 1.0 and _independent_share(least) == 1.0
    assert least.images <= every.images
    assert least.path_length_m < 0.995 * every.path_length_m, (least.path_length_m, every.path_length_m)
    assert _outside_m(least) < 0.97 * _outside_m(every), (_outside_m(least), _outside_m(every))


@pytest.mark.parametrize(
    "seed,height",
    [
        (1, 70.0),
        pytest.param(1, 40.0, marks=pytest.mark.slow),
        pytest.param(3, 50.0, marks=pytest.mark.slow),
        pytest.param(0, 70.0, marks=pytest.mark.slow),
    ],
)
def test_ends_drawn_in_leave_no_sliver_between_the_rasters_cells(seed, height, p4rtk):
    """Random concave areas with their run ends pruned and their line ends drawn in: where a
    neighbour's end is drawn in off an edge its footprints just reached, the ground between
    its footprints and the edge, narrower than the cells of the raster that counts the plan,
    was left seen from one strip (8, 8, 9 and 5 of 200,000 points here, the planner's
    own count 100 %). Counted independently at 200,000 points from the footprints, every
    point keeps the promise, with ends still drawn in."""
    plan = plan_survey(_star(seed), p4rtk, PlanSettings(height_m=height))
    assert any("line ends drawn in" in n for n in plan.notes), plan.notes
    passes = np.ones(len(plan.stations), dtype=int)
    share, bad = promise_share(
        plan.area.utm,
        plan.footprints(),
        plan.stations.strip,
        passes,
        plan.setup.forward,
        plan.setup.side,
        points=200_000,
    )
    assert share == 1.0, bad[:5]
    short, gaps = shortfall(
        plan.area.utm, plan.footprints(), plan.stations.strip, passes, plan.setup.forward, plan.setup.side
    )
    assert short == 0.0, gaps.wkt[:200]  # and none of the area, counted face by face


def test_ends_drawn_in_that_cannot_be_counted_exactly_say_so(p4rtk, monkeypatch):
    """Where the exact count's cells are too many (a plan of some 10,000 stations; here its
    limit set low), the ends are judged at the raster's cells alone, and the plan's note on
    them says so; a plan counted exactly says nothing of it."""
    from flightplan_gis.planning import run_ends

    area = _star(1)
    exact = plan_survey(area, p4rtk, PlanSettings(height_m=70.0))
    drawn = [n for n in exact.notes if "line ends drawn in" in n]
    assert drawn and "raster's cells alone" not in drawn[0]
    monkeypatch.setattr(run_ends, "MAX_CELLS", 1000)
    rough = plan_survey(area, p4rtk, PlanSettings(height_m=70.0))
    drawn = [n for n in rough.notes if "line ends drawn in" in n]
    assert drawn and "counted at the raster's cells alone" in drawn[0], rough.notes


def _keeps(pts, stations, pr) -> np.ndarray:
    """Whether each point (u, v) keeps the promise with ``stations`` ((u, v, strip) in one
    frame), each footprint ``pr``'s less its tolerance: counted point by point, here."""
    u, v, s = stations
    h0, h1 = 0.5 * pr.along - pr.tol, 0.5 * pr.across - pr.tol
    sees = (np.abs(pts[:, None, 0] - u[None]) < h0) & (np.abs(pts[:, None, 1] - v[None]) < h1)
    out = np.zeros(len(pts), dtype=bool)
    for i, row in enumerate(sees):
        _, counts = np.unique(s[row], return_counts=True)
        out[i] = len(counts) >= pr.side and counts.max() >= pr.forward
    return out


def test_the_exact_count_in_bands_of_strips_finds_what_the_whole_count_finds(p4rtk, monkeypatch):
    """The exact count of the drawn-in ends, made in bands of strips across where the whole
    pass's cells are too many: on every count a random area's plan asks for, the bands lay
    the losses at the same ends as the whole count (a band that left out a strip reaching
    into it from the next would miss some), and each cell they give loses the promise,
    counted point by point from the stations."""
    from flightplan_gis.planning import pipeline, run_ends, slides

    asked = []
    whole_count = slides.sliding_losses

    def both(drawn, slid, slide, pr, area, margin=True):
        whole = whole_count(drawn, slid, slide, pr, area, margin)
        if not margin:
            cells = []

            def banded_cells(p, before, after, pr, area, margin=True):
                lost = run_ends._lost_in_bands(p, before, after, pr, area, margin)
                cells.append((lost, before, after, pr))
                return lost

            with pytest.MonkeyPatch.context() as m:
                m.setattr(slides, "lost_cells", banded_cells)
                asked.append((whole, whole_count(drawn, slid, slide, pr, area, margin), cells))
        return whole

    monkeypatch.setattr(pipeline.slides, "sliding_losses", both)
    plan_survey(_star(1), p4rtk, PlanSettings(height_m=70.0))
    assert len(asked) >= 3 and any(whole for whole, _, _ in asked)
    for whole, banded, cells in asked:
        assert banded == whole
        for lost, before, after, pr in cells:
            assert lost is not None
            if len(lost):
                assert np.all(_keeps(lost, before, pr) & ~_keeps(lost, after, pr))


def test_a_plan_too_large_for_the_whole_exact_count_is_counted_in_bands(p4rtk, monkeypatch):
    """With the whole pass's cells too many for the exact count (its limit set below this
    plan's, above its bands'), the drawn-in ends are counted in bands: the same plan as
    counted whole, and its note says nothing of the raster's cells."""
    from flightplan_gis.planning import run_ends

    area = _star(1)
    whole = plan_survey(area, p4rtk, PlanSettings(height_m=70.0))
    monkeypatch.setattr(run_ends, "MAX_CELLS", 200_000)
    banded = plan_survey(area, p4rtk, PlanSettings(height_m=70.0))
    assert np.array_equal(whole.stations.x, banded.stations.x) and np.array_equal(whole.stations.y, banded.stations.y)
    assert not any("raster's cells alone" in n for n in banded.notes)
