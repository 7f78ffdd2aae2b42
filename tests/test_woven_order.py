"""The lines' cells woven (every other line out, the others back) as a second start of the
order's search, and the cheaper order kept: never a costlier closed path than either start
alone, the cost as measured with shapely (``tests/test_line_search``), not with the code
under test; on a field whose lines' ends are staggered (every other line reaching farther, to
give the edge its forward images) the path is shorter, as routed, with the same photos; a plan
cut into flights keeps the cheaper as flown of that order and the one not woven."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from pyproj import Geod

from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import line_order as ordering
from flightplan_gis.planning import pipeline
from tests.helpers import same_stations
from tests.test_line_search import _closed_path, _segments


def test_a_cell_is_woven_every_other_line_out_and_the_others_back():
    assert ordering.woven([3, 4, 5, 6, 7, 8]) == [3, 5, 7, 8, 6, 4]
    assert ordering.woven([0, 1, 2, 3, 4]) == [0, 2, 4, 3, 1]
    assert ordering.woven([0, 1, 2]) == [0, 1, 2]  # fewer than four: as it is


def _staggered(n: int, reach: float = 44.0, spacing: float = 29.0) -> list[lay.Segment]:
    """``n`` lines of one cell, every other one reaching ``reach`` farther at both ends."""
    return [lay.Segment(k + 1, k * spacing, -300.0 - reach * (k % 2), 300.0 + reach * (k % 2), 0, 0) for k in range(n)]


@pytest.mark.parametrize("n", [6, 8, 12])
def test_staggered_ends_are_flown_woven_with_level_hops(n):
    """Boustrophedon, each hop flies the stagger along; woven, the hops join lines whose ends
    are level, two spacings across, and a cell of an even number of lines ends beside its
    start. From the first line's start: the woven closed path is the least of the two."""
    segs = _staggered(n)
    start = (-300.0, -29.0)
    plain = ordering.order_segments(segs, start, weave=False)
    woven = ordering.order_segments(segs, start, weave=True)
    kept = ordering.order_segments(segs, start, weave=None)
    assert sorted(i for i, _ in kept) == list(range(n))
    lengths = [_closed_path(segs, o, start) for o in (plain, woven, kept)]
    assert lengths[2] == pytest.approx(min(lengths[:2]), abs=1e-6)
    assert lengths[2] < lengths[0] - 29.0
    # woven: every hop but the one that joins the two halves level (two spacings across), and
    # the cell's last line beside its first (the leg back across the cell saved)
    ends = [(segs[i].u1, segs[i].u0) if rev else (segs[i].u0, segs[i].u1) for i, rev in kept]
    across = [abs(segs[kept[k + 1][0]].v - segs[kept[k][0]].v) for k in range(n - 1)]
    level = [abs(ends[k][1] - ends[k + 1][0]) < 1e-9 for k in range(n - 1)]
    assert sum(level) == n - 2
    assert all(a == pytest.approx(58.0) for a, flat in zip(across, level) if flat)
    assert abs(segs[kept[-1][0]].v - segs[kept[0][0]].v) == pytest.approx(29.0)


@pytest.mark.parametrize("seed", range(30))
def test_the_order_kept_is_never_costlier_than_either_start(seed):
    rng = np.random.default_rng(900 + seed)
    segs = _segments(rng)
    start = None if seed % 3 == 0 else (float(rng.uniform(-600, 600)), float(rng.uniform(-200, 1200)))
    end = "free" if seed % 5 == 1 else None
    kept = ordering.order_segments(segs, start, None, end, weave=None)
    assert sorted(i for i, _ in kept) == list(range(len(segs)))
    got = _closed_path(segs, kept, start, end=end)
    for weave in (False, True):
        alone = ordering.order_segments(segs, start, None, end, weave=weave)
        assert got <= _closed_path(segs, alone, start, end=end) + 1e-6
    assert ordering.order_cost(segs, kept, start, None, end) == pytest.approx(got, abs=1e-6)


def _geodesic_path_m(plan) -> float:
    """The flights' paths measured on the ellipsoid from their longitudes and latitudes."""
    geod = Geod(ellps="WGS84")
    total = 0.0
    for f in plan.flights:
        xy = np.asarray(f.path, dtype=float)
        lon, lat = plan.area.lonlat(xy[:, 0], xy[:, 1])
        total += float(geod.line_length(lon, lat))
    return total


@pytest.fixture(scope="module")
def l_shape_plans(db):
    from bench.quality import l_shape
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.helpers import area_from_metres

    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = area_from_metres(l_shape())
    out = {}
    for weave in (None, False):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(pipeline, "WEAVE", weave)
            mp.setattr(pipeline, "KICK", False)  # the two starts alone
            out[weave] = plan_survey(area, setup, PlanSettings(gsd_m=0.02))
    return out


def test_an_l_shaped_field_is_flown_shorter_woven_with_the_same_photos(l_shape_plans):
    kept, plain = l_shape_plans[None], l_shape_plans[False]
    assert len(kept.flights) == len(plain.flights) == 1
    # the same stations, in another order
    assert same_stations(kept, plain)
    assert not np.array_equal(kept.stations.x, plain.stations.x)
    # measured on the ellipsoid: woven, 2 % shorter or more (bench/quality.py: 6.72 -> 6.52 km)
    assert _geodesic_path_m(kept) < 0.98 * _geodesic_path_m(plain)
    assert pipeline.cost_key(plain.speed_ms)(kept) < pipeline.cost_key(plain.speed_ms)(plain)


def _on_their_flights_paths(plan) -> float:
    """The farthest any station lies from its own flight's path (grid metres)."""
    st, far = plan.stations, 0.0
    for f in plan.flights:
        mine = st.flight == f.number
        d = shapely.distance(shapely.points(st.x[mine], st.y[mine]), shapely.LineString(f.path))
        far = max(far, float(d.max()))
    return far


def test_a_plan_cut_into_flights_keeps_the_order_not_woven_where_it_flies_cheaper(db):
    """The L shape kept inside its outline on a 10 min battery: two flights, short of the
    promise (the ground beyond the edge is not flown). Woven, its closed path is the shorter,
    but cut into two flights it flies 789 s against 774 s not woven: the plan keeps the order
    not woven, its stations on their own flights' paths, and the warning that the promise is
    not kept everywhere."""
    from bench.quality import l_shape
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.helpers import area_from_metres

    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = area_from_metres(l_shape())
    plans = {}
    for weave in (None, False, True):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(pipeline, "WEAVE", weave)
            mp.setattr(pipeline, "KICK", False)  # the two starts alone
            plans[weave] = plan_survey(area, setup, PlanSettings(gsd_m=0.02, stay_inside=True, endurance_min=10.0))
    key = pipeline.cost_key(plans[None].speed_ms)
    assert len(plans[None].flights) == len(plans[True].flights) == 2
    assert key(plans[True]) > key(plans[False])  # the case: woven dearer as flown
    assert key(plans[None]) == key(plans[False])
    assert np.array_equal(plans[None].stations.x, plans[False].stations.x)
    assert _on_their_flights_paths(plans[None]) < 1e-6
    assert plans[None].coverage.promised < 1.0
    assert any("promise" in w for w in plans[None].warnings)
    assert plans[None].warnings == plans[False].warnings


def test_an_order_the_battery_cannot_fly_from_its_own_first_station_is_left_out(db):
    """Random concave area 6 of bench/quality.py with no home point on a 3.26 min battery:
    each order's home is its own first station, from which the order not woven has a station
    the battery cannot reach and come back from. The plan is the woven order's, routed, not
    an error."""
    from bench.quality import random_areas
    from flightplan_gis.errors import InputError
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    _, area = random_areas(10)[5]
    settings = PlanSettings(gsd_m=0.02, endurance_min=3.26)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "WEAVE", False)
        with pytest.raises(InputError, match="battery"):
            plan_survey(area, setup, settings)
        mp.setattr(pipeline, "WEAVE", True)
        woven = plan_survey(area, setup, settings)
    kept = plan_survey(area, setup, settings)
    assert len(kept.flights) == len(woven.flights) > 2
    assert kept.flight_time_s == pytest.approx(woven.flight_time_s)
    assert _on_their_flights_paths(kept) < 1e-6


@pytest.mark.slow
def test_where_the_woven_closed_path_is_dearer_cut_into_flights_the_order_not_woven_is_kept(db):
    """Random concave area 6 of bench/quality.py on the Phantom's 30 min battery: two flights.
    Its woven order's closed path is the shorter, but cut into two flights it flies 10.99 km
    against 10.75 km not woven (measured when the weave came in): the plan keeps the one
    cheaper as flown, and it keeps the promise, counted independently."""
    from bench.quality import random_areas
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.independent import promise_share

    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    _, area = random_areas(10)[5]
    plans = {}
    for weave in (None, False, True):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(pipeline, "WEAVE", weave)
            mp.setattr(pipeline, "KICK", False)  # the two starts alone
            plans[weave] = plan_survey(area, setup, PlanSettings(gsd_m=0.02))
    key = pipeline.cost_key(plans[None].speed_ms)
    assert len(plans[None].flights) == len(plans[True].flights) == 2
    assert key(plans[True]) > key(plans[False])  # the case: woven dearer as flown
    assert key(plans[None]) == key(plans[False])
    assert _geodesic_path_m(plans[None]) < _geodesic_path_m(plans[True])
    assert _on_their_flights_paths(plans[None]) < 1e-6
    st = plans[None].stations
    share, _ = promise_share(area.utm, plans[None].footprints(), st.strip, np.ones(len(st)), 0.8, 0.6, 200_000, 0.005)
    assert share == 1.0


def test_the_order_cost_weighs_the_path_outside_where_the_search_does():
    """The search weighs the hops outside only while hops times the outline's edges are at
    most ``OUTSIDE_WORK``, its points the lines' ends and, where the path has ends (a start,
    or a free end), two more: 75 lines over a 700-edge outline are weighed as a closed tour
    (150 points) but not as a path with a free end (152), and the order's cost says so."""
    rng = np.random.default_rng(3)
    segs = [
        lay.Segment(k + 1, k * 29.0, float(rng.uniform(-400, -50)), float(rng.uniform(50, 400)), 0, 0)
        for k in range(75)
    ]
    ang = np.linspace(0, 2 * np.pi, 701)[:-1]
    disc = shapely.Polygon(np.column_stack([300 * np.cos(ang), 1100 + 1200 * np.sin(ang)]))
    assert len(ordering.ring_edges(disc).reshape(-1, 2, 2)) == 700
    assert 150 * 149 // 2 * 700 <= ordering.OUTSIDE_WORK < 152 * 151 // 2 * 700
    out = ordering.Outside(disc, 3.0)
    order = [(i, bool(i % 2)) for i in range(75)]
    closed = ordering.order_cost(segs, order, None, out, None)
    assert closed == pytest.approx(_closed_path(segs, order, None, disc, 3.0), abs=1e-6)
    assert closed > ordering.order_cost(segs, order, None, None, None) + 1.0
    free = ordering.order_cost(segs, order, None, out, "free")
    assert free == pytest.approx(ordering.order_cost(segs, order, None, None, "free"), abs=1e-9)
