"""The transit router keeps its searches' answers (the orders ask the same hops many times):
what it gives from what it kept is what a router that never saw the hop gives, and what it
keeps stays within its bound. Lengths checked against the geometry: a hop round a square
zone is the two legs by its corner, never shorter than the straight line."""

from __future__ import annotations

import math

import numpy as np
import shapely

from flightplan_gis.planning import transits


def _zone():
    return shapely.box(-50.0, -50.0, 50.0, 50.0)


def _hops(n=60, seed=3):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-200, 200, (n, 2))
    b = rng.uniform(-200, 200, (n, 2))
    return a, b


def test_kept_answers_are_the_fresh_ones():
    kept = transits.Router(_zone())
    a, b = _hops()
    first = [float(kept.lengths_from(p, [q[0]], [q[1]])[0]) for p, q in zip(a, b)]
    again = [float(kept.lengths_from(p, [q[0]], [q[1]])[0]) for p, q in zip(a, b)]
    fresh = [float(transits.Router(_zone()).lengths_from(p, [q[0]], [q[1]])[0]) for p, q in zip(a, b)]
    assert again == first == fresh
    # the reverse hops are other keys, and the same lengths (a way round is the same both ways)
    back = [float(kept.lengths_from(q, [p[0]], [p[1]])[0]) for p, q in zip(a, b)]
    np.testing.assert_allclose(back, first, rtol=1e-9, atol=1e-6)
    # many targets at once, as the route asks them, give what one at a time gave
    for p in a[:5]:
        many = kept.lengths_from(p, b[:, 0], b[:, 1])
        one = [float(kept.lengths_from(p, [q[0]], [q[1]])[0]) for q in b]
        np.testing.assert_allclose(many, one, rtol=1e-12)


def test_a_hop_round_the_zone_is_the_way_by_its_corner():
    r = transits.Router(_zone(), clearance=5.0)
    p, q = (-100.0, 0.0), (100.0, 0.0)  # straight through the middle of the square
    for _ in range(2):  # the second from what was kept
        got = float(r.lengths_from(p, [q[0]], [q[1]])[0])
        # no shorter than the way by the square's own corners, no longer than by its corners
        # grown by 1.5 clearances (where the router's routing corners lie)
        assert 2.0 * math.hypot(50.0, 50.0) + 100.0 <= got <= 2.0 * math.hypot(42.5, 57.5) + 115.0 + 1e-6, got
    clear = float(r.lengths_from((-100.0, 80.0), [100.0], [80.0])[0])
    assert clear == 200.0  # clear of the zone: the straight line
    # from the same start, to ends that differ in one coordinate: each its own way
    beside = float(r.lengths_from(p, [100.0], [300.0])[0])
    assert beside == math.hypot(200.0, 300.0)
    assert float(r.lengths_from(p, [q[0]], [q[1]])[0]) == got


def test_what_is_kept_stays_within_its_bound(monkeypatch):
    monkeypatch.setattr(transits, "KEPT", 10)
    r = transits.Router(_zone())
    monkeypatch.setattr(transits, "KEPT_DISTANCES", 16 * len(r.nodes))  # 16 starts
    a, b = _hops(40, seed=9)
    got = [float(r.lengths_from(p, [q[0]], [q[1]])[0]) for p, q in zip(a, b)]
    assert len(r._ways) <= 10 and len(r._from) <= 16
    fresh = [float(transits.Router(_zone()).lengths_from(p, [q[0]], [q[1]])[0]) for p, q in zip(a, b)]
    assert got == fresh
