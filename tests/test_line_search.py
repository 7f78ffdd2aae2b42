"""The search that shortens the hops between the photo lines (``line_order.shorter``):
never a costlier closed path than the nearest-first order it starts from, every line flown
once, the outside part of a hop's cost as shapely measures it, and on the comb sample a path
as flown shorter than the nearest-first order's."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import line_order as ordering


def _segments(rng: np.random.Generator) -> list[lay.Segment]:
    """Lines on parallel strips with random ends, some cut in two by a gap (a concave field)."""
    segs = []
    for k in range(int(rng.integers(2, 40))):
        lo, hi = float(rng.uniform(-400, -50)), float(rng.uniform(50, 400))
        if rng.random() < 0.3:
            m = float(rng.uniform(lo + 20, hi - 20))
            segs.append(lay.Segment(k + 1, k * 29.0, lo, m - 10, 0, 0))
            segs.append(lay.Segment(k + 1, k * 29.0, m + 10, hi, 0, 0))
        else:
            segs.append(lay.Segment(k + 1, k * 29.0, lo, hi, 0, 0))
    return segs


def _closed_path(segs, order, start, outline=None, weight=0.0, end=None) -> float:
    """The path's hops (straight, from ``start`` where given and back to it, or to ``end``, or
    nowhere where ``end`` is "free"; with no start from the last line's end back to the
    first's start), each metre outside ``outline`` counted ``1 + weight`` times: measured with
    shapely, not with the code under test."""
    pts = []
    for i, rev in order:
        s = segs[i]
        a, b = ((s.u1, s.v), (s.u0, s.v)) if rev else ((s.u0, s.v), (s.u1, s.v))
        pts += [a, b]
    hops = [(pts[k], pts[k + 1]) for k in range(1, len(pts) - 1, 2)]
    if end != "free":
        hops.append((pts[-1], end if end is not None else start if start is not None else pts[0]))
    if start is not None:
        hops.append((start, pts[0]))
    total = 0.0
    for p, q in hops:
        total += math.dist(p, q)
        if outline is not None and weight > 0 and math.dist(p, q) > 0:
            total += weight * shapely.LineString([p, q]).difference(outline).length
    return total


@pytest.mark.parametrize("seed", range(40))
def test_the_search_never_lengthens_the_closed_path_and_flies_every_line_once(seed):
    rng = np.random.default_rng(seed)
    segs = _segments(rng)
    start = None if seed % 3 == 0 else (float(rng.uniform(-600, 600)), float(rng.uniform(-200, 1200)))
    greedy = ordering.nearest_first(segs, start)
    found = ordering.order_segments(segs, start)
    assert sorted(i for i, _ in found) == list(range(len(segs)))
    assert _closed_path(segs, found, start) <= _closed_path(segs, greedy, start) + 1e-6


@pytest.mark.parametrize("seed", range(20))
def test_a_pass_that_ends_elsewhere_is_never_flown_longer(seed):
    """A crosshatch's first pass goes on to the next from where it ends (a free end), its last
    back to home from where it started: both never longer than nearest first."""
    rng = np.random.default_rng(500 + seed)
    segs = _segments(rng)
    start = (float(rng.uniform(-600, 600)), float(rng.uniform(-200, 1200)))
    end = "free" if seed % 2 else (float(rng.uniform(-600, 600)), float(rng.uniform(-200, 1200)))
    greedy = ordering.nearest_first(segs, start)
    found = ordering.order_segments(segs, start, None, end)
    assert sorted(i for i, _ in found) == list(range(len(segs)))
    assert _closed_path(segs, found, start, end=end) <= _closed_path(segs, greedy, start, end=end) + 1e-6


def test_the_search_shortens_an_order_that_leaves_lines_behind():
    """Two blocks of full lines with short lines between them near one end only (a comb's
    spine and gap): the nearest entry walks the first block and the short lines and leaves a
    long hop; the search's closed path is shorter by more than a line spacing."""
    segs = [lay.Segment(k + 1, k * 30.0, -300.0, 300.0, 0, 0) for k in range(3)]
    segs += [lay.Segment(k + 1, k * 30.0, 250.0, 300.0, 0, 0) for k in range(3, 6)]
    segs += [lay.Segment(k + 1, k * 30.0, -300.0, 300.0, 0, 0) for k in range(6, 9)]
    greedy = ordering.nearest_first(segs, None)
    found = ordering.order_segments(segs, None)
    assert _closed_path(segs, found, None) < _closed_path(segs, greedy, None) - 30.0


@pytest.mark.parametrize("seed", range(12))
def test_with_an_outside_weight_the_search_never_costs_more_as_shapely_counts_it(seed):
    rng = np.random.default_rng(100 + seed)
    segs = _segments(rng)
    # an outline with a notch, the lines' ends in and out of it
    outline = shapely.Polygon([(-350, -20), (350, -20), (350, 1200), (-350, 1200), (-350, 600), (0, 500), (-350, 400)])
    start = (float(rng.uniform(-300, 300)), 0.0)
    w = float(rng.choice([0.5, 1.0, 3.0]))
    greedy = ordering.nearest_first(segs, start)
    found = ordering.order_segments(segs, start, ordering.Outside(outline, w))
    assert sorted(i for i, _ in found) == list(range(len(segs)))
    assert _closed_path(segs, found, start, outline, w) <= _closed_path(segs, greedy, start, outline, w) + 1e-6


@pytest.mark.parametrize("seed", range(5))
def test_a_hops_outside_cost_is_its_length_outside_the_outline(seed):
    rng = np.random.default_rng(seed)
    ring = [
        (float(np.cos(a) * r), float(np.sin(a) * r))
        for a, r in zip(np.linspace(0, 2 * np.pi, 13)[:-1], rng.uniform(100, 400, 12))
    ]
    outline = shapely.Polygon(ring)
    if seed % 2:  # two parts
        outline = shapely.MultiPolygon([outline, shapely.box(600, -100, 900, 100)])
    pts = rng.uniform(-500, 950, (25, 2))
    pts[:5] = np.asarray(shapely.get_coordinates(outline))[:5]  # points on the outline's corners
    cost = ordering.hop_costs(pts, ordering.Outside(outline, 2.0))
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            line = shapely.LineString([pts[i], pts[j]])
            want = line.length + 2.0 * line.difference(outline).length
            assert cost[i, j] == pytest.approx(want, abs=1e-6)
            assert cost[j, i] == pytest.approx(want, abs=1e-6)


def test_the_comb_is_flown_cheaper_with_its_order_searched(monkeypatch):
    """The comb sample (bench/quality.py): its teeth's lines and the short lines of the gaps'
    spine, ordered nearest first, leave hops the search takes out; the plan as routed is
    cheaper by the planner's own measure (flight time with the path outside weighed) and
    keeps the promise, counted independently."""
    from bench.quality import comb
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from flightplan_gis.planning import pipeline
    from tests.helpers import area_from_metres
    from tests.independent import promise_share

    setup = ImagingSetup(CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = area_from_metres(comb())
    searched = plan_survey(area, setup, PlanSettings(gsd_m=0.02))
    with monkeypatch.context() as m:
        m.setattr(ordering, "SEARCH_LINES", 0)  # the nearest-first order as it stands
        nearest = plan_survey(area, setup, PlanSettings(gsd_m=0.02))
    key = pipeline.cost_key(nearest.speed_ms)
    assert key(searched) < key(nearest)
    assert searched.path_length_m < nearest.path_length_m
    share, _ = promise_share(
        area.utm,
        searched.footprints(),
        searched.stations.strip,
        np.ones(len(searched.stations)),
        0.8,
        0.6,
        200_000,
        0.005,
    )
    assert share == 1.0


def test_a_hop_through_a_vertex_or_along_an_edge_is_counted_as_shapely_counts_it():
    """Rounding puts a crossing through a vertex a hair off both its edges: the hop from inside
    a turned square out through its corner is still outside past the corner; and a hop along a
    U's top edges across the mouth of its notch is outside over the mouth alone (shapely's
    length outside the outline grown by a micrometre: along an edge is on it)."""
    from shapely import affinity

    square = affinity.rotate(shapely.box(0, 0, 10, 10), 37, origin=(3, 3))
    u = affinity.rotate(
        shapely.Polygon([(0, 0), (10, 0), (10, 10), (6, 10), (6, 4), (2, 4), (2, 10), (0, 10)]), 37, origin=(3, 3)
    )

    def turned(p):
        return affinity.rotate(shapely.Point(p), 37, origin=(3, 3)).coords[0]

    for outline, a, b in (
        (square, (4, 1), (-8, -2)),
        (u, (0, 10), (8, 10)),
        (u, (-2, 10), (12, 10)),
        (u, (1, 10), (10, 10)),
    ):
        pts = np.array([turned(a), turned(b)])
        cost = ordering.hop_costs(pts, ordering.Outside(outline, 1.0))
        line = shapely.LineString(pts)
        # a stretch along an edge is on the outline (turned, a rounding off it either way)
        grown = outline.buffer(1e-6)
        assert cost[0, 1] == pytest.approx(line.length + line.difference(grown).length, abs=1e-5), (a, b)


def test_a_far_start_and_lines_that_end_at_one_place_are_ordered_at_once():
    """One photo's line (its ends one point) and a home 95 m away: the buckets of the nearest
    entry are a hair wide, and the search by rings around the start would not end; the far
    start is searched point by point."""
    one = [lay.Segment(1, 0.0, 5.0, 5.0, 0, 0)]
    assert ordering.order_segments(one, (100.0, 0.0)) == [(0, False)]
    same = [lay.Segment(k + 1, 0.0, 5.0, 5.0, 0, 0) for k in range(4)]
    assert sorted(i for i, _ in ordering.order_segments(same, (-300.0, 40.0))) == [0, 1, 2, 3]


@pytest.mark.parametrize("seed", range(10))
def test_a_first_pass_with_no_home_is_an_open_path(seed):
    """A crosshatch's first pass with no home point starts anywhere and goes on to the next
    pass from where it ends: neither end's hop is flown, and the search never makes the
    path between them longer than nearest first's."""
    rng = np.random.default_rng(900 + seed)
    segs = _segments(rng)
    greedy = ordering.nearest_first(segs, None)
    found = ordering.order_segments(segs, None, None, "free")
    assert sorted(i for i, _ in found) == list(range(len(segs)))

    def open_path(order):
        pts = []
        for i, rev in order:
            s = segs[i]
            pts += [(s.u1, s.v), (s.u0, s.v)] if rev else [(s.u0, s.v), (s.u1, s.v)]
        return sum(math.dist(pts[k], pts[k + 1]) for k in range(1, len(pts) - 1, 2))

    assert open_path(found) <= open_path(greedy) + 1e-6


def test_the_weight_is_counted_on_a_pass_of_75_lines_over_a_200_edge_outline():
    disc = shapely.Point(0, 0).buffer(100, quad_segs=50)
    pts = np.random.default_rng(0).uniform(-150, 150, (152, 2))
    weighed = ordering.hop_costs(pts, ordering.Outside(disc, 5.0))
    assert (weighed > ordering.hop_costs(pts) + 1e-9).any()
