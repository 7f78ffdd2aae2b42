"""A strip's pieces of band a hole or a bay parts, flight lines of their own
(``layout.LINES_APART``): the line order routes them apart, each with its own
ends drawn in, instead of flying the strip on across the hole with the camera off; two lines
of a strip flown one into the other are one flight line (no turn between them), and the
order's search counts the turn that saves. The promise and the path over the hole counted
independently (``tests/independent.py``, shapely), not with the code under test."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import line_order as ordering
from flightplan_gis.planning import run_ends
from flightplan_gis.planning.sequence import sequence_stations
from tests.helpers import area_from_metres
from tests.independent import length_outside, promise_share


def _share(plan) -> float:
    passes = plan.stations.strip > 10**9  # one pass
    share, _ = promise_share(
        plan.area.utm, plan.footprints(), plan.stations.strip, passes, plan.setup.forward, plan.setup.side
    )
    return share


def _over(plan, ground) -> float:
    """The length of the plan's flights over ``ground`` (UTM), by shapely."""
    return sum(shapely.LineString(f.path).intersection(ground).length for f in plan.flights)


def _holed(w: float, h: float, hole) -> shapely.Polygon:
    return shapely.Polygon(shapely.box(0, 0, w, h).exterior.coords, [hole.exterior.coords])


@pytest.mark.parametrize(
    "outline",
    [
        _holed(1000.0, 130.0, shapely.box(425.0, 30.0, 575.0, 100.0)),
        _holed(800.0, 300.0, shapely.box(320.0, 110.0, 480.0, 190.0)),
        _holed(500.0, 350.0, shapely.Point(260, 170).buffer(70, quad_segs=8)),  # bench/quality.py's pond
    ],
    ids=["1000x130 m, a 150x70 m hole", "800x300 m, a 160x80 m hole", "500x350 m with a pond"],
)
def test_a_hole_across_a_strips_band_parts_its_line_and_the_plan_flies_shorter(db, outline):
    """A field with a hole across the band of a strip (DJI Phantom 4 RTK, 2 cm, 80/60 %):
    joined, the strip is flown on across the hole (with the camera off, or on where its photos
    see both sides); apart, its two pieces are flown as lines of their own, routed apart, each
    end drawn in over the hole. When this came in: 1000 m x 130 m, 714.0 -> 666.7 s and
    5,767 -> 5,301 m; 800 m x 300 m, 1,210.6 -> 1,159.4 s and 9,397 -> 8,897 m; the pond field
    (its parted strip's pieces abut on the lattice), 931.7 -> 904.7 s and 6,723 -> 6,414 m."""
    from flightplan_gis.imaging import ImagingSetup

    p4rtk = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = area_from_metres(outline, "holed")
    plans = {}
    for apart in (False, True):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(lay, "LINES_APART", apart)
            # the lines parted by their bands alone, as when this came in: a run's inner
            # stretch the promise does not need parts a line too (tests/test_inner_stretches.py)
            mp.setattr(run_ends, "INNER_STRETCHES", False)
            plans[apart] = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    joined, apart = plans[False], plans[True]
    assert _share(joined) == 1.0 and _share(apart) == 1.0
    assert len({s.key for s in apart.segments}) == len({s.key for s in joined.segments}) + 1  # one strip in two
    assert apart.images <= joined.images
    assert apart.flight_time_s < 0.98 * joined.flight_time_s
    assert apart.path_length_m < 0.96 * joined.path_length_m
    # the hole flown over less, and the ground outside the area in all
    over_hole = shapely.Polygon(area.utm.interiors[0])
    assert _over(apart, over_hole) < _over(joined, over_hole) - 100.0
    lines = {k: [shapely.LineString(f.path) for f in p.flights] for k, p in plans.items()}
    assert length_outside(lines[True], area.utm, 0.01) < length_outside(lines[False], area.utm, 0.01) - 100.0
    # the path's lower bound holds for the plan flown apart
    assert apart.summary().path_promise_bound_m <= apart.path_length_m


def _pass(segments) -> lay.Pass:
    # azimuth 90: the strips along +x, the frame's u = x and v = y about (0, 0)
    return lay.Pass(90.0, (0.0, 0.0), 0.0, 20.0, 30.0, 3, tuple(segments))


def _lines_of(seq) -> list[int]:
    return [r.line for r in seq.runs]


def test_two_lines_of_a_strip_flown_one_into_the_other_are_one_flight_line():
    """Three strips, the middle one in two pieces 100 m apart, a turn worth 200 m of hop: the
    middle strip's two pieces flown one into the other, the one way, are one flight line (the
    second run goes on from the first: no turn between them). Where the way between them is
    not clear (a no-fly zone parted the strip), they stay two lines."""
    segs = [
        lay.Segment(1, 0.0, 0.0, 1000.0, 0, 50),
        lay.Segment(2, 30.0, 0.0, 400.0, 0, 20),
        lay.Segment(2, 30.0, 500.0, 1000.0, 25, 50),
        lay.Segment(3, 60.0, 0.0, 1000.0, 0, 50),
    ]
    seq = sequence_stations([_pass(segs)], (-50.0, 0.0), join_m=200.0)
    strips = [r.strip for r in seq.runs]
    assert strips.count(2) == 2
    k = strips.index(2)
    assert strips[k + 1] == 2  # the two pieces one after the other
    assert seq.runs[k].line == seq.runs[k + 1].line and seq.runs[k + 1].continues
    assert len(set(_lines_of(seq))) == 3
    assert sorted(set(_lines_of(seq))) == [0, 1, 2]  # counted in flight order, none skipped

    parted = [segs[0], lay.Segment(2, 30.0, 0.0, 400.0, 0, 20, flies_on=False)]
    parted += [lay.Segment(2, 30.0, 500.0, 1000.0, 25, 50, flies_on=False), segs[3]]
    seq = sequence_stations([_pass(parted)], (-50.0, 0.0), join_m=200.0)
    assert len(set(_lines_of(seq))) == 4
    assert not any(r.continues for r in seq.runs)


def test_the_order_search_counts_the_turn_saved_where_two_lines_of_a_strip_join():
    """Two pieces of a strip 200 m apart and a line between them 60 m across, from a home
    above: the shortest hops fly the three lines each its own (551.2 m of hops); the order
    that flies the two pieces one into the other hops 647.2 m but saves a turn. Worth 150 m,
    the search flies them so; worth nothing, it does not."""
    segs = [
        lay.Segment(1, 0.0, 0.0, 100.0, 0, 5),
        lay.Segment(1, 0.0, 300.0, 400.0, 15, 20),
        lay.Segment(2, 60.0, 120.0, 280.0, 6, 14),
    ]
    home = (200.0, 100.0)

    def joined(order) -> bool:
        return any({a[0], b[0]} == {0, 1} and a[1] == b[1] for a, b in zip(order[:-1], order[1:]))

    free = ordering.order_segments(segs, home)
    assert not joined(free)
    assert ordering.order_cost(segs, free, home) == pytest.approx(551.2, abs=0.1)
    worth = ordering.order_segments(segs, home, join_m=150.0)
    assert joined(worth)
    assert ordering.order_cost(segs, worth, home) == pytest.approx(647.2, abs=0.1)
    assert ordering.order_cost(segs, worth, home, join_m=150.0) == pytest.approx(497.2, abs=0.1)
    assert ordering.order_cost(segs, free, home, join_m=150.0) == pytest.approx(551.2, abs=0.1)


def _joined_compared(db, index: int, long_side: str):
    """Random concave area ``index`` of bench/quality.py at 40 m (DJI Phantom 4 RTK, the
    sensor's long side as ``long_side`` says), planned with its layout kept as laid out and
    with it routed joined too (``pipeline.JOINED_COMPARED``): (setup, apart, kept)."""
    from bench.quality import random_areas
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.planning import pipeline

    cam = db.get("DJI Phantom 4 RTK")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    _, area = random_areas(10)[index]
    plans = {}
    for compared in (False, True):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(pipeline, "JOINED_COMPARED", compared)
            plans[compared] = plan_survey(area, setup, PlanSettings(height_m=40.0, long_side=long_side))
    return setup, plans[False], plans[True]


def test_the_plan_kept_flies_its_strips_joined_where_that_is_cheaper(db):
    """Random concave area 2 of bench/quality.py at 40 m (DJI Phantom 4 RTK): its layout
    flies a strip in two pieces; the same layout with the strip flown on across its gap is
    cheaper routed, its path outside weighed (3,387.2 -> 3,353.8 s when this came in), and is
    the plan kept. Both keep the promise as the planner counts it, at its raster cells'
    centres, and counted independently a cell in from the edge (two of the independent
    points, 0.3 m in from the edge, are seen from one strip only, in either plan)."""
    from flightplan_gis.planning import pipeline

    setup, apart, kept = _joined_compared(db, 1, "auto")
    key = pipeline.cost_key(apart.speed_ms)
    assert key(kept) < key(apart)
    assert kept.grid_azimuth_deg == apart.grid_azimuth_deg  # the same layout, its strip joined
    assert len({s.key for s in kept.segments}) == len({s.key for s in apart.segments}) - 1
    for plan in (kept, apart):
        assert plan.coverage.promised == 1.0
        inner = shapely.buffer(plan.area.utm, -plan.coverage.cell_m)
        share, _ = promise_share(
            inner, plan.footprints(), plan.stations.strip, plan.stations.strip > 10**9, setup.forward, setup.side
        )
        assert share == 1.0


def test_a_slanted_slit_whose_pieces_overlap_along_the_strip_keeps_the_strip_one_line():
    """A slit across a strip's band, slanted so that its two pieces of band overlap along the
    strip, with one image of a strip asked (30 % forward): their stations need not overlap,
    but ground of the band lies beside the slit all along, and the path bound asks the strip
    for one stretch there (``path_bound._region_parts``, ``_merged``): the strip stays one
    line, apart or not, and the bound's one stretch is what it flies."""
    from flightplan_gis.planning import path_bound as pb

    # a 100 m x 100 m footprint, 30 % forward (one image, a 70 m base), 60 % side (two strips)
    pr = lay.Promise(forward=1, side=2, base=70.0, spacing=40.0, along=100.0, across=100.0)
    slit = shapely.Polygon([(300, 10), (302, 10), (356, 190), (354, 190)])  # 2 m wide, 0.3 along a metre across
    area = shapely.Polygon(shapely.box(0, 0, 700, 200).exterior.coords, [slit.exterior.coords])
    for apart in (False, True):
        p = lay.layout_pass(area, 90.0, pr, None, (0.0, 0.0), apart=apart)
        assert len(p.segments) == len({s.strip for s in p.segments})  # every strip one line
    vs = np.array(sorted({s.v for s in p.segments}))
    sp = pb.Strips(90.0, (0.0, 0.0), vs)
    pu0, pu1, start, _ = pb._region_parts(area, sp, vs, pr.across, pr.side)
    line = (start[:, None] + np.arange(pr.side)[None, :]).ravel()
    c_line, _, _ = pb._merged(line, np.repeat(pu0, pr.side), np.repeat(pu1, pr.side))
    assert len(c_line) == len(set(c_line.tolist()))  # and the bound asks each for one stretch


def test_the_strips_moved_across_are_said_on_the_plan_kept_joined(db):
    """Random concave area 1 of bench/quality.py at 40 m, the sensor's long side across
    (DJI Phantom 4 RTK): its strips moved across their room, and its layout kept with a
    parted strip joined again; the plan says the strips moved."""
    from flightplan_gis.planning import pipeline

    # the line ends drawn in as the raster's count judged them, as when this came in: with the
    # exact check (pipeline.EXACT_DRAWS) this area's ends are drawn in less, and its layout
    # kept apart; what is asked here is the note on a layout kept joined
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "EXACT_DRAWS", False)
        _, apart, kept = _joined_compared(db, 0, "across")
    assert len({s.key for s in kept.segments}) < len({s.key for s in apart.segments})  # joined kept
    assert any(n.startswith("the strips moved") for n in kept.notes)
    assert any(n.startswith("the strips moved") for n in apart.notes)


def test_a_flight_cut_between_two_pieces_of_a_line_turns_with_a_run_in_and_a_run_out(db):
    """A 400 m x 200 m field with a 120 m x 150 m hole, home in the hole, a 4 min battery
    (three flights), 10 m turnarounds: where a flight ends on a piece of a line that the next
    flight flies on from, the one still has its run-out and the other its run-in (measured
    from the written segments, straight along the strip)."""
    from pyproj import Transformer

    from flightplan_gis.imaging import ImagingSetup
    from tests.helpers import EPSG, ORIGIN

    p4rtk = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = area_from_metres(_holed(400.0, 200.0, shapely.box(140, 25, 260, 175)), "ditch")
    home = Transformer.from_crs(EPSG, 4326, always_xy=True).transform(ORIGIN[0] + 200.0, ORIGIN[1] + 100.0)
    settings = PlanSettings(gsd_m=0.02, endurance_min=4.0, turnaround_m=10.0, home_lonlat=home)
    plan = plan_survey(area, p4rtk, settings)
    segs = plan.segments
    cuts = [(a, b) for a, b in zip(segs[:-1], segs[1:]) if a.flight != b.flight]
    assert len(cuts) >= 2
    assert any(a.line == b.line for a, b in cuts)  # a flight cut between two runs of one line
    k = plan.area.scale_factor
    for a, b in cuts:
        assert math.dist(a.end, a.lead_out) / k == pytest.approx(10.0, abs=1e-6)
        assert math.dist(b.lead_in, b.start) / k == pytest.approx(10.0, abs=1e-6)
