"""The printed lower bound on images is one, for the area, not for the strips chosen.

A bound is checked against plans that keep the promise with fewer images than the planner
flies: built here, not by the planner. Every strip is a dense one (forward views a point) or
a sparse one (one image a point), alternating at half a footprint apart, so that every point
is seen by one dense and one sparse strip: the promise (5 images of one strip, 2 strips) with
6 images a point, where the planner's strips at 80 % forward give 10. The promise is counted
on those footprints by tests/independent.py. The bound must never be above such a plan, and
such a plan must come within a few tenths of the bound (a bound of 0 would pass the first).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import image_bound as bound
from tests.helpers import area_from_metres, rotated_rect
from tests.independent import promise_share
from tests.test_narrow_areas import ALONG, SETUP

ACROSS = 150.0


def cheap_plan(poly: Polygon, deg: float, along: float, across: float, kf: int = 5):
    """Footprints of a plan at azimuth ``deg`` (strips along the rotated x axis) that keeps
    the promise (``kf`` images of one strip, 2 strips) at about kf + 1 images a point: dense
    and sparse strips alternating ``across / 2`` apart, each run as long as its band's chord
    needs. Returns (footprints, strip numbers)."""
    local = shapely.affinity.rotate(poly, -deg, origin=(0, 0))
    x0, y0, x1, y1 = local.bounds
    half = across / 2
    width = y1 - y0
    # every point within half a footprint of two neighbouring strips, half a footprint apart
    # (two strips through the middle of an area narrower than a footprint)
    n = 2 if width <= across else math.ceil((width - across) / half) + 3
    d = 0.0 if n == 2 else half
    centres = 0.5 * (y0 + y1) + (np.arange(n) - (n - 1) / 2) * d
    fps, strip = [], []
    for i, c in enumerate(centres):
        band = shapely.box(x0 - 1, c - half, x1 + 1, c + half).intersection(local)
        if band.is_empty:
            continue
        u0, _, u1, _ = band.bounds
        # dense strips: floor(along / base) = kf images a point; sparse ones: one
        base = along / kf * 0.999 if i % 2 == 0 else along * 0.999
        for u in np.arange(u0 - along / 2 + 1e-6, u1 + along / 2, base):
            fps.append(shapely.box(u - along / 2, c - half, u + along / 2, c + half))
            strip.append(i)
    back = [shapely.affinity.rotate(f, deg, origin=(0, 0)) for f in fps]
    return back, np.array(strip)


CASES = [
    ("1000 x 100 at 30°", rotated_rect(1000, 100, 30), 30.0),
    ("1000 x 45 at 75°", rotated_rect(1000, 45, 75), 75.0),
    ("600 x 600 square", rotated_rect(600, 600, 0), 0.0),
    ("football field", rotated_rect(105, 68, 12), 12.0),
    ("2 km x 300 m", rotated_rect(2000, 300, 0), 0.0),
]


@pytest.mark.parametrize("name,poly,deg", CASES, ids=[c[0] for c in CASES])
def test_the_bound_is_below_a_plan_that_keeps_the_promise_and_near_it(name, poly, deg):
    # the camera's long side across the strips and along them: the cheaper of the two
    fps, strips = min(
        (cheap_plan(poly, deg, a, c) for a, c in ((ALONG, ACROSS), (ACROSS, ALONG))), key=lambda p: len(p[0])
    )
    share, _ = promise_share(poly, fps, strips, np.zeros(len(fps)), 0.8, 0.6, points=20_000)
    assert share == 1.0, (name, share)  # it keeps the promise, counted independently
    n = bound.images_lower_bound(poly, poly.area, ALONG, ACROSS, 5, 2)
    assert n <= len(fps), (name, n, len(fps))
    # and near it: such a plan pays for its runs' ends and for the footprint outside the area;
    # the bound is weakest on a thin area, which a lattice turned across it barely meets
    assert len(fps) <= (2.7 if name.startswith("1000 x 45") else 1.9) * n, (name, n, len(fps))


def test_the_lattice_bounds_areas_smaller_than_a_footprint():
    """A football field fits in one footprint: the area count says 3 images (6 views of
    7,140 m² over 15,000 m² a footprint), the lattice 6 (one point, 6 views), which 5
    images of one strip and 1 of another, each holding the whole field, reach."""
    poly = rotated_rect(105, 68, 12)
    assert bound.area_count(poly.area, ALONG, ACROSS, 5, 2) == 3
    assert bound.images_lower_bound(poly, poly.area, ALONG, ACROSS, 5, 2) == 6


@pytest.mark.parametrize("share,deg", [(0.3, 0), (0.6, 30), (0.9, 75), (1.5, 30)])
def test_the_printed_bound_is_never_above_the_plan(share, deg):
    area = area_from_metres(rotated_rect(1000, share * ACROSS, deg))
    p = plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across"))
    s = p.summary()
    assert s.images_promise_bound is not None
    assert s.images_promise_bound <= s.images <= s.images_laid_out


@pytest.mark.slow
def test_no_bound_is_printed_over_a_dem(hill_plans):
    p = next(iter(hill_plans.values()))
    assert p.summary().images_promise_bound is None
