"""The hops' costs kept for the next order of the same lines (``line_order.hop_costs``): what
comes back from what was kept is what is computed afresh, a change to what was given back
does not reach what is kept, and another outline, weight or set of points is costed anew. The
costs checked against the geometry: a hop along a square's inside edge costs its length, one
across the outside costs its length and its weight times the length outside."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from flightplan_gis.planning import line_order


def _square():
    return line_order.Outside(shapely.box(0.0, 0.0, 100.0, 100.0), 1.0)


def _pts():
    # inside, inside, outside to the right, outside above
    return np.array([[10.0, 10.0], [90.0, 10.0], [150.0, 10.0], [10.0, 160.0]])


@pytest.fixture(autouse=True)
def _empty():
    line_order._COSTS.clear()
    yield
    line_order._COSTS.clear()


def test_the_costs_are_the_lengths_and_the_weight_outside():
    c = line_order.hop_costs(_pts(), _square())
    assert c[0, 1] == pytest.approx(80.0)  # inside
    assert c[1, 2] == pytest.approx(60.0 + 1.0 * 50.0)  # 50 m of it outside, counted twice
    assert c[0, 3] == pytest.approx(150.0 + 60.0)
    np.testing.assert_allclose(c, c.T)


def test_what_is_kept_is_what_is_computed_afresh_and_stays_as_it_was():
    first = line_order.hop_costs(_pts(), _square())
    assert len(line_order._COSTS) == 1
    first[1, 2] = -5.0  # a caller's change to its copy (the search adds the hops as flown)
    again = line_order.hop_costs(_pts(), _square())
    assert len(line_order._COSTS) == 1
    kept = again.copy()
    again[0, 1] = -1.0  # and to the copy of what was kept
    np.testing.assert_array_equal(line_order.hop_costs(_pts(), _square()), kept)
    line_order._COSTS.clear()
    fresh = line_order.hop_costs(_pts(), _square())
    np.testing.assert_array_equal(kept, fresh)
    assert kept[1, 2] == pytest.approx(110.0)


def test_another_outline_weight_or_points_is_costed_anew():
    base = line_order.hop_costs(_pts(), _square())
    heavier = line_order.hop_costs(_pts(), line_order.Outside(_square().outline, 3.0))
    assert heavier[1, 2] == pytest.approx(60.0 + 3.0 * 50.0) and base[1, 2] == pytest.approx(110.0)
    wider = line_order.hop_costs(_pts(), line_order.Outside(shapely.box(0.0, 0.0, 130.0, 100.0), 1.0))
    assert wider[1, 2] == pytest.approx(60.0 + 20.0)
    moved = _pts() + np.array([0.0, 5.0])
    assert line_order.hop_costs(moved, _square())[0, 3] == pytest.approx(150.0 + 65.0)
    assert len(line_order._COSTS) == 4


def test_only_so_many_are_kept(monkeypatch):
    monkeypatch.setattr(line_order, "COSTS_KEPT", 3)
    for k in range(6):
        line_order.hop_costs(_pts() + k, _square())
    assert len(line_order._COSTS) == 3
    monkeypatch.setattr(line_order, "COSTS_POINTS", 3)  # a larger problem is not kept
    line_order._COSTS.clear()
    line_order.hop_costs(_pts(), _square())
    assert not line_order._COSTS
