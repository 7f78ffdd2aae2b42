"""The kept plan's lines' order searched again from perturbations (``line_order.kicked``, an
iterated local search): never costlier than the order it starts from, as the hops are
measured here with shapely and a wall flown round (``tests/test_flown_hops``), the same order
every time for the same pass, and on random concave area 7 of bench/quality.py a shorter
path with the same photos."""

from __future__ import annotations

import numpy as np
import pytest

from flightplan_gis.planning import line_order as ordering
from flightplan_gis.planning import pipeline
from tests.helpers import plans_switched, same_stations
from tests.test_flown_hops import _as_flown, _wall
from tests.test_line_search import _closed_path, _segments
from tests.test_woven_order import _on_their_flights_paths


@pytest.mark.parametrize("seed", range(20))
def test_the_kicked_order_is_never_costlier_and_flies_every_line_once(seed):
    rng = np.random.default_rng(1300 + seed)
    segs = _segments(rng)
    start = (float(rng.uniform(-300, 300)), -60.0)
    flown = _wall(float(rng.uniform(150, 350)), 100.0, 100.0 + 29.0 * len(segs) * 0.6) if seed % 2 else None
    order = ordering.order_segments(segs, start, weave=None, flown=flown)
    kicked = ordering.kicked(segs, order, start, None, None, flown)
    assert sorted(i for i, _ in kicked) == list(range(len(segs)))
    measure = (lambda o: _as_flown(segs, o, start, flown)) if flown else (lambda o: _closed_path(segs, o, start))
    assert measure(kicked) <= measure(order) + 1e-6
    assert ordering.kicked(segs, order, start, None, None, flown) == kicked  # the same every time


def test_the_kicks_find_shorter_orders_than_the_search_alone():
    """Over twenty random passes the search from perturbations shortens some closed paths
    the local search had left (the moves of one to three lines do not undo a double bridge)."""
    gains = []
    for seed in range(20):
        rng = np.random.default_rng(1300 + seed)
        segs = _segments(rng)
        start = (float(rng.uniform(-300, 300)), -60.0)
        order = ordering.order_segments(segs, start, weave=None)
        gains.append(_closed_path(segs, order, start) - _closed_path(segs, ordering.kicked(segs, order, start), start))
    assert min(gains) >= -1e-6
    assert sum(g > 1.0 for g in gains) >= 3


def test_random_area_7_is_flown_shorter_with_its_order_kicked(db):
    from bench.quality import random_areas
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings

    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    _, area = random_areas(10)[6]
    # its lines joined across their gaps, as when the kicks came in (apart, the search alone
    # finds the order the kicks found then, and more)
    plans = plans_switched(
        area, setup, PlanSettings(gsd_m=0.02), "KICK", (True, False), laid_out={"LINES_APART": False}
    )
    kicked, alone = plans[True], plans[False]
    assert same_stations(kicked, alone)
    assert _on_their_flights_paths(kicked) < 1e-6
    # bench/quality.py, when the kicks came in: 8.28 -> 8.13 km
    assert kicked.path_length_m < alone.path_length_m - 50.0
    assert pipeline.cost_key(alone.speed_ms)(kicked) < pipeline.cost_key(alone.speed_ms)(alone)
