"""The lines' order counts its hops as the transits fly them (routed round the no-fly zones
and the ground beyond the plan's reach): once its order holds a hop flown longer than
straight, the search counts it so and searches again, and keeps the order cheapest as flown.
Checked with a wall whose way round is measured here with shapely, not by the code under
test, and on the comb sample, whose one tip-to-tip hop over three teeth the router flies round."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from flightplan_gis.planning import line_order as ordering
from tests.helpers import plans_switched, same_stations
from tests.test_line_search import _segments


def _wall(x: float, y0: float, y1: float):
    """How long a hop is flown past a wall from (x, y0) to (x, y1): straight where it does
    not cross it, else round the nearer end."""
    wall = shapely.LineString([(x, y0), (x, y1)])
    ends = [(x, y0 - 1.0), (x, y1 + 1.0)]

    def flown(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = []
        for p, q in zip(a.tolist(), b.tolist()):
            if shapely.LineString([p, q]).crosses(wall):
                out.append(min(math.dist(p, e) + math.dist(e, q) for e in ends))
            else:
                out.append(math.dist(p, q))
        return np.asarray(out)

    return flown


def _as_flown(segs, order, start, flown) -> float:
    """The closed path's hops as ``flown`` flies them, from ``start`` and back."""
    pts = [start]
    for i, rev in order:
        s = segs[i]
        a, b = ((s.u1, s.v), (s.u0, s.v)) if rev else ((s.u0, s.v), (s.u1, s.v))
        pts += [a, b]
    pts.append(start)
    a = np.asarray(pts[0::2], dtype=float)
    b = np.asarray(pts[1::2], dtype=float)
    return float(flown(a, b).sum())


def _walls(*walls):
    """Hops flown round several walls, each on its own (the longest way round of them)."""
    each = [_wall(*w) for w in walls]

    def flown(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.max([f(a, b) for f in each], axis=0)

    return flown


@pytest.mark.parametrize("rounds", [1, 2, ordering.FLOWN_ROUNDS])
@pytest.mark.parametrize("seed", range(12))
def test_the_search_never_flies_its_hops_longer_than_the_straight_search_does(seed, rounds, monkeypatch):
    """However few times it searches again (``rounds``), the order kept is one whose hops
    were all counted as flown."""
    monkeypatch.setattr(ordering, "FLOWN_ROUNDS", rounds)
    rng = np.random.default_rng(700 + seed)
    segs = _segments(rng)
    start = (float(rng.uniform(-300, 300)), -60.0)
    # walls across the strips at both ends of the lines, where they turn
    top = 29.0 * len(segs)
    flown = _walls(
        (float(rng.uniform(150, 350)), 0.2 * top, 0.6 * top), (float(rng.uniform(-350, -150)), 0.4 * top, 0.9 * top)
    )
    straight = ordering.order_segments(segs, start, weave=None)
    counted = ordering.order_segments(segs, start, weave=None, flown=flown)
    assert sorted(i for i, _ in counted) == list(range(len(segs)))
    assert _as_flown(segs, counted, start, flown) <= _as_flown(segs, straight, start, flown) + 1e-6
    assert ordering.order_cost(segs, counted, start, None, None, flown) == pytest.approx(
        _as_flown(segs, counted, start, flown), abs=1e-6
    )


def test_a_wall_where_the_lines_turn_is_flown_round_less():
    """Six lines turning at their east ends, where a wall stands between the third and the
    fourth: the straight search turns across it (a hop round the wall as flown); counted as
    flown, the order turns where the wall leaves room."""
    from flightplan_gis.planning import layout as lay

    segs = [lay.Segment(k + 1, k * 30.0, -200.0, 200.0 + (20.0 if k % 2 else 0.0), 0, 0) for k in range(6)]
    flown = _wall(215.0, 40.0, 200.0)
    start = (-200.0, -30.0)
    straight = ordering.order_segments(segs, start, weave=None)
    counted = ordering.order_segments(segs, start, weave=None, flown=flown)
    assert _as_flown(segs, counted, start, flown) < _as_flown(segs, straight, start, flown) - 30.0


def _hops_longer_than_straight_m(plan) -> float:
    """What the flights fly between their photo segments beyond the straight hops, measured
    on the written paths (grid metres)."""
    runs = sum(math.dist(s.start, s.end) for s in plan.segments)
    straight = 0.0
    for f in plan.flights:
        segs = [s for s in plan.segments if s.flight == f.number]
        pts = [plan.home_xy] + [q for s in segs for q in (s.start, s.end)] + [plan.home_xy]
        straight += sum(math.dist(pts[i], pts[i + 1]) for i in range(0, len(pts) - 1, 2))
    path = sum(float(np.hypot(*np.diff(np.asarray(f.path), axis=0).T).sum()) for f in plan.flights)
    return path - runs - straight


def test_the_comb_flies_less_round_the_ground_beyond_its_reach(db):
    """The comb of bench/quality.py: its teeth's odd lines leave one hop between tips, over
    the gaps, that the transits fly round the ground beyond the plan's reach (half a footprint
    out). Counted as flown, the search finds an order whose way round is shorter, and the path
    as routed is shorter, the same photos."""
    from bench.quality import comb
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings
    from tests.helpers import area_from_metres

    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = area_from_metres(comb())
    plans = plans_switched(area, setup, PlanSettings(gsd_m=0.02), "FLOWN_HOPS", (True, False))
    counted, straight = plans[True], plans[False]
    assert same_stations(counted, straight)
    assert _hops_longer_than_straight_m(straight) > 200.0  # the case: a long way round
    assert _hops_longer_than_straight_m(counted) < _hops_longer_than_straight_m(straight) - 30.0
    assert counted.path_length_m < straight.path_length_m - 30.0


def test_an_order_whose_new_hops_were_not_counted_as_flown_is_not_kept(monkeypatch):
    """One hop of the straight order flown 1 km longer, every hop it does not hold 5 km:
    searched again once, the new order's hops, not yet counted, fly far longer; the order kept
    is the first, whose hops were all counted."""
    from flightplan_gis.planning import layout as lay

    monkeypatch.setattr(ordering, "FLOWN_ROUNDS", 1)
    segs = [lay.Segment(k + 1, k * 30.0, -200.0, 200.0 + (25.0 if k % 2 else 0.0), 0, 0) for k in range(8)]
    start = (-200.0, -30.0)
    straight = ordering.order_segments(segs, start)
    pts = [start]
    for i, rev in straight:
        s = segs[i]
        pts += [(s.u1, s.v), (s.u0, s.v)] if rev else [(s.u0, s.v), (s.u1, s.v)]
    pts.append(start)
    held = {(tuple(pts[k]), tuple(pts[k + 1])) for k in range(0, len(pts) - 1, 2)}
    held |= {(q, p) for p, q in held}
    dear = (tuple(pts[2]), tuple(pts[3]))  # the first hop between two lines

    def flown(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = []
        for p, q in zip(map(tuple, a.tolist()), map(tuple, b.tolist())):
            d = math.dist(p, q)
            out.append(d + (1000.0 if (p, q) in (dear, dear[::-1]) else 0.0 if (p, q) in held else 5000.0))
        return np.asarray(out)

    counted = ordering.order_segments(segs, start, flown=flown)
    assert _as_flown(segs, counted, start, flown) == pytest.approx(_as_flown(segs, straight, start, flown))
