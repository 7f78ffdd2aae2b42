"""The one counter of the overlap promise (flightplan_gis.promise): its rule on small rasters
worked by hand, and every front-end (the flat plan, a corridor, the ground under a DEM, the
photos as taken) judged by it: a counter that lets no cell keep the promise makes each of
them report 0 %."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from flightplan_gis import check, promise
from flightplan_gis.plan import plan_survey
from flightplan_gis.planning import ground_promise
from tests.test_cancel import _corridor, flat, flown_photos, hill, missions  # noqa: F401 (fixtures)


def test_a_cell_keeps_the_promise_with_enough_images_of_one_strip_and_enough_strips():
    # 4 cells in a row; promise: 3 images of one strip, 2 strips (80/60 % overlaps)
    count = promise.PromiseCount(np.ones(4, dtype=bool), (3, 2))
    count.strip(np.array([3, 3, 2, 0]))  # strip 1: cells 0-1 in three images, cell 2 in two
    count.strip(np.array([1, 0, 5, 1]))  # strip 2
    count.end_pass()
    # cell 0: 3 of one strip, 2 strips: kept; cell 1: one strip only; cell 2: 5 of one strip
    # (the best strip counts, not the sum), 2 strips: kept; cell 3: one image
    assert count.holds.tolist() == [True, False, True, False]
    assert count.promised == 0.5
    assert count.worst_images == 1 and count.worst_strips == 1
    assert count.total.tolist() == [4, 3, 7, 1]


def test_each_pass_keeps_it_on_its_own_and_cells_outside_do_not_count():
    inside = np.array([True, True, True, False])
    count = promise.PromiseCount(inside, (1, 1))
    count.strip(np.array([1, 1, 1, 0]))
    count.end_pass()
    count.strip(np.array([0, 1, 1, 1]))  # the second pass misses cell 0
    count.end_pass()
    assert count.fails.tolist() == [True, False, False, False]
    assert count.promised == pytest.approx(2 / 3)
    m = count.measured(0.5, None)
    assert m["cells"] == 3 and m["images_min"] == 0 and m["seen_2"] == pytest.approx(2 / 3)


def test_pairs_count_the_images_of_each_strip_at_each_cell():
    count = promise.PromiseCount(np.ones(3, dtype=bool), (2, 2))
    # (strip, cell) of every image that sees a cell: strip 7 sees cell 0 twice and cell 1 once,
    # strip 8 sees cells 0 and 2 twice
    count.pairs(np.array([7, 7, 7, 8, 8, 8, 8]), np.array([0, 0, 1, 0, 0, 2, 2]))
    assert count.best.tolist() == [2, 1, 2] and count.distinct.tolist() == [2, 1, 1]
    count.end_pass()
    assert count.holds.tolist() == [True, False, False]


def test_gaps_are_the_failing_cells_clipped_to_the_area():
    inside = np.ones((2, 2), dtype=bool)
    count = promise.PromiseCount(inside, (1, 1))
    count.strip(np.array([[1, 0], [1, 1]]))  # the lower right cell (row 0, column 1) is missed
    count.end_pass()
    area = shapely.box(0, 0, 2, 2)
    gaps = count.gaps(0.0, 0.0, 1.0, area)
    assert gaps is not None and gaps.equals(shapely.box(1, 0, 2, 1))


@pytest.mark.slow
def test_every_front_end_is_judged_by_the_one_counter(db, flat, hill, flown_photos, monkeypatch):  # noqa: F811
    kept = {
        "flat": flat.coverage.promised,
        "corridor": plan_survey(*_corridor(db)).coverage.promised,
        "ground": ground_promise.promise_on_the_ground(hill).measured["promised"],
        "photos": check.check_photos(flown_photos, flat.area, flat.setup, 40.0).promised,
    }
    assert min(kept.values()) > 0.9, kept  # each keeps it, as counted
    monkeypatch.setattr(promise, "keeps", lambda best, distinct, views: np.zeros(np.shape(best), dtype=bool))
    denied = {
        "flat": plan_survey(flat.area, flat.setup, flat.settings).coverage.promised,
        "corridor": plan_survey(*_corridor(db)).coverage.promised,
        "ground": ground_promise.promise_on_the_ground(hill).measured["promised"],
        "photos": check.check_photos(flown_photos, flat.area, flat.setup, 40.0).promised,
    }
    assert denied == dict.fromkeys(kept, 0.0), denied
