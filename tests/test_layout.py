"""The planner on areas built in metres: strips, azimuth, coverage, holes, no-fly, batteries."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import line_order as ordering
from flightplan_gis.planning.azimuth import longest_edge_azimuth
from tests.helpers import area_from_metres, imaging_setup, plan, rotated_rect


@pytest.mark.parametrize("deg", [0, 17, 45, 90, 133.3])
def test_rectangle_1000_by_100_has_11_strips_along_its_long_axis(deg):
    """Issue: a 1000 m x 100 m rectangle at any rotation, 10 m line spacing: 11 strips."""
    p = plan(rotated_rect(1000, 100, deg))
    assert float(p.figures.line_spacing_m) == pytest.approx(10.0)
    assert p.strips == 11
    long_axis_grid = (90.0 - deg) % 180.0  # the rectangle's long side, clockwise from grid north
    d = abs((p.grid_azimuth_deg - long_axis_grid + 90) % 180 - 90)
    assert d < 0.01
    assert p.coverage.seen_2 == 1.0


CONVEX = {
    "triangle": Polygon([(0, 0), (800, 0), (300, 500)]),
    "hexagon": Polygon([(math.cos(a) * 300, math.sin(a) * 200) for a in np.linspace(0, 2 * math.pi, 7)[:-1]]),
    "parallelogram": Polygon([(0, 0), (600, 0), (900, 250), (300, 250)]),
    "rectangle": rotated_rect(400, 160, 28),
}


def min_width(poly):
    """The convex polygon's smallest width over its edge directions."""
    best = math.inf
    c = np.asarray(poly.exterior.coords)
    for (x0, y0), (x1, y1) in zip(c[:-1], c[1:]):
        a = math.atan2(x1 - x0, y1 - y0)
        n = np.array([-math.cos(a), math.sin(a)])
        proj = c @ n
        best = min(best, proj.max() - proj.min())
    return best


def min_width_azimuth(poly):
    """Grid azimuth along the edge of the convex polygon's smallest width."""
    best, az = math.inf, 0.0
    c = np.asarray(poly.exterior.coords)
    for (x0, y0), (x1, y1) in zip(c[:-1], c[1:]):
        a = math.atan2(x1 - x0, y1 - y0)
        n = np.array([-math.cos(a), math.sin(a)])
        proj = c @ n
        if proj.max() - proj.min() < best:
            best, az = proj.max() - proj.min(), math.degrees(a) % 180
    return az


@pytest.mark.parametrize("name", sorted(CONVEX))
def test_convex_strip_bound(name):
    """Issue: for convex areas, strips <= ceil(width / spacing) + 1 at the best azimuth, the width
    measured across the strips; and the best azimuth is no slower than flying along the
    narrowest width (the fewest strips), chosen by flight time alone."""
    geom = CONVEX[name]
    p = plan(geom, outside_weight=0.0)
    spacing = float(p.figures.line_spacing_m)
    c = p.area.utm.centroid
    _, v0, _, v1 = lay.turn_geom(p.area.utm, p.grid_azimuth_deg, c.x, c.y).bounds
    assert p.strips <= math.ceil((v1 - v0) / spacing) + 1
    narrow = time_at(geom, min_width_azimuth(geom))
    assert narrow.strips <= math.ceil(min_width(geom) / spacing) + 1
    assert p.flight_time_s <= narrow.flight_time_s * 1.001
    assert p.coverage.seen_2 == 1.0


def time_at(geom, az_grid):
    area = area_from_metres(geom)
    return plan_survey(area, imaging_setup(), PlanSettings(height_m=25, azimuth_deg=az_grid + area.convergence_deg))


def sawtooth_rectangle():
    """1000 m x 200 m with both long sides broken into 50 m teeth: its longest edges are the
    200 m short sides, so the longest-edge rule flies across it."""
    top = [(x, 200 + (8 if i % 2 else 0)) for i, x in enumerate(range(1000, -1, -50))]
    bottom = [(x, (-8 if i % 2 else 0)) for i, x in enumerate(range(0, 1001, 50))]
    return Polygon(bottom + top)


@pytest.mark.parametrize(
    "geom",
    [
        sawtooth_rectangle(),
        CONVEX["parallelogram"],
        CONVEX["triangle"],
        Polygon([(0, 0), (500, 0), (500, 150), (150, 150), (150, 400), (0, 400)]),
    ],
)
def test_best_azimuth_never_worse_than_longest_edge(geom):
    best = plan(geom)
    edge = time_at(geom, longest_edge_azimuth(area_from_metres(geom).utm))
    assert best.flight_time_s <= edge.flight_time_s * 1.001


def test_best_azimuth_clearly_better_on_a_sawtooth():
    geom = sawtooth_rectangle()
    best = plan(geom)
    edge = time_at(geom, longest_edge_azimuth(area_from_metres(geom).utm))
    # flying across has ~5x the turns; the run-outs past the ends are short, so the distance
    # flown is about the same both ways and the turns make the difference (~7 % with the
    # lines' ends on the lattice, ~4 % with them drawn in, which shortens the many short lines
    # across more than the few along)
    assert best.flight_time_s < 0.97 * edge.flight_time_s
    assert best.strips * 2 < edge.strips


def test_stations_share_one_phase_and_run_past_the_ends():
    # the lattice: every line's ends on its base (dense ends draw them in: tests/test_dense_ends.py)
    p = plan(rotated_rect(300, 100, 0), azimuth_deg=None, position_error_m=0.0, dense_ends=False)
    st = p.stations
    u, v = lay.turn(st.x, st.y, p.grid_azimuth_deg, *map(float, p.area.utm.centroid.coords[0]))
    k = p.area.scale_factor  # the layout is on the UTM grid: a ground metre is k grid metres
    base = float(p.figures.base_m) * k
    phase = np.mod(u - u[0], base)
    assert np.all(np.minimum(phase, base - phase) < 1e-6)
    half = 0.5 * float(p.figures.footprint_along_m) * k
    assert u.min() <= -150 - half + base + 1e-6 and u.max() >= 150 + half - base - 1e-6


def test_hole_is_not_photographed_and_strips_split():
    outer = rotated_rect(600, 400, 0)
    hole = rotated_rect(300, 200, 0)
    p = plan(Polygon(outer.exterior.coords, [hole.exterior.coords]), azimuth_deg=None)
    lines_per_strip: dict[int, set[int]] = {}
    for s in p.segments:
        lines_per_strip.setdefault(s.strip, set()).add(s.line)
    assert max(len(v) for v in lines_per_strip.values()) == 2  # strips over the hole are split
    # no station over the hole's inside beyond the along-strip margin
    a = p.area.utm
    hole_utm = shapely.Polygon(list(a.interiors[0].coords))
    inner = hole_utm.buffer(-0.5 * float(p.figures.footprint_along_m) - 1e-6)
    assert not shapely.contains_xy(inner, p.stations.x, p.stations.y).any()
    assert p.coverage.seen_2 == 1.0


def test_no_fly_zone_is_never_entered():
    area = area_from_metres(rotated_rect(600, 300, 0))
    nf_local = shapely.box(-60, -200, 60, 40)  # cuts in from the south edge
    nf = area.project(area_from_metres(nf_local).wgs84)
    p = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, no_fly=nf))
    assert not shapely.contains_xy(nf, p.stations.x, p.stations.y).any()
    for fl in p.flights:
        assert nf.intersection(shapely.LineString(fl.path)).length < 1e-3


def test_battery_split_each_flight_fits_and_resumes():
    area = area_from_metres(rotated_rect(800, 500, 0))
    s = PlanSettings(height_m=25, endurance_min=12, reserve=0.2)
    p = plan_survey(area, imaging_setup(), s)
    assert len(p.flights) > 1
    assert all(f.time_s <= 12 * 60 * 0.8 + 1e-6 for f in p.flights)
    # flights take consecutive stations: each resumes where the last stopped
    assert [f.first for f in p.flights] == [0] + [f.last + 1 for f in p.flights[:-1]]
    assert p.flights[-1].last == p.images - 1
    assert np.array_equal(np.unique(p.stations.flight), np.arange(1, len(p.flights) + 1))


def test_crosshatch_adds_a_pass_at_90_degrees():
    one = plan(rotated_rect(300, 200, 0))
    two = plan(rotated_rect(300, 200, 0), crosshatch=True)
    assert two.images > one.images
    heads = np.round(two.stations.heading_deg - two.stations.heading_deg[0]) % 90
    assert set(np.unique(heads)) == {0}
    assert two.coverage.seen_2 == 1.0


def test_speed_is_the_trigger_limit_or_the_aircraft():
    p = plan(rotated_rect(300, 200, 0), max_speed_ms=2.0)
    assert p.speed_ms == 2.0 and any("limited" in w for w in p.warnings)
    q = plan(rotated_rect(300, 200, 0))
    assert q.speed_ms == pytest.approx(float(q.figures.max_speed_ms))


def test_gsd_target_sets_the_height():
    p = plan(rotated_rect(300, 200, 0), height=None, gsd_m=0.01)
    assert p.gsd_m == pytest.approx(0.01)


def test_turnaround_lengthens_each_strip_by_twice_the_run():
    a = plan(rotated_rect(400, 200, 0), azimuth_deg=None)
    b = plan(rotated_rect(400, 200, 0), azimuth_deg=a.azimuth_deg, turnaround_m=30.0)
    assert b.images == a.images
    lines = len({s.line for s in a.segments})  # a line's runs are flown on, one turnaround each end
    assert b.path_length_m > a.path_length_m + 2 * 30.0 * lines * 0.9
    s = b.segments[0]
    k = b.area.scale_factor  # 30 ground metres on the grid
    assert math.dist(s.lead_in, s.start) == pytest.approx(30.0 * k) and math.dist(s.end, s.lead_out) == pytest.approx(
        30.0 * k
    )


def _greedy_reference(segments, start):
    """The nearest-cell order by brute force: every entry of every cell left compared."""
    cells = ordering._cells(list(segments))
    left = list(range(len(cells)))
    pos = start
    order = []
    while left:
        best = None
        for c in left:
            for from_end in (False, True):
                seq = cells[c][::-1] if from_end else cells[c]
                first = segments[seq[0]]
                for rev in (False, True):
                    d = math.hypot((first.u1 if rev else first.u0) - pos[0], first.v - pos[1])
                    if best is None or (d, c, from_end, rev) < best:
                        best = (d, c, from_end, rev)
        _, c, from_end, rev = best
        for i in cells[c][::-1] if from_end else cells[c]:
            order.append((i, rev))
            s = segments[i]
            pos = (s.u0 if rev else s.u1, s.v)
            rev = not rev
        left.remove(c)
    return order


@pytest.mark.parametrize("seed", range(6))
def test_segment_order_equals_the_brute_force_greedy(seed):
    rng = np.random.default_rng(seed)
    segs = []
    for k in range(int(rng.integers(3, 30))):
        u = -500.0
        for _ in range(int(rng.integers(1, 5))):
            u0 = u + float(rng.uniform(5, 200))
            u1 = u0 + float(rng.uniform(1, 300))
            segs.append(lay.Segment(k + 1, k * 25.0, u0, u1, 0, 0))
            u = u1
    start = (float(rng.uniform(-600, 600)), float(rng.uniform(-100, 800)))
    assert ordering.nearest_first(segs, start) == _greedy_reference(segs, start)


@pytest.mark.slow
def test_the_strips_lines_at_once_equal_them_one_by_one():
    """The layout merges every zone-free strip's station ranges into runs and lines at once;
    on 3,000 random sets of strips, ranges and gaps it gives what the one-strip routine
    gives strip by strip."""
    from flightplan_gis.planning.layout import _lines_of_strips, _strip_lines_of

    rng = np.random.default_rng(0)
    for _ in range(3000):
        n = int(rng.integers(1, 30))
        owner = np.sort(rng.integers(0, 6, n))
        a = rng.integers(-20, 60, n)
        b = a + rng.integers(0, 15, n)
        gap = int(rng.integers(0, 8))
        one_by_one = [
            (int(k), runs)
            for k in np.unique(owner)
            for runs in _strip_lines_of(list(zip(a[owner == k].tolist(), b[owner == k].tolist())), [], gap)
        ]
        assert list(_lines_of_strips(owner, a, b, gap)) == one_by_one
