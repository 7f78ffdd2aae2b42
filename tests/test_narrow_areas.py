"""Areas narrower than a footprint get the fewest strips that keep the promise.

One camera (13.2 x 8.8 mm, 8.8 mm lens, 100 m, 80/60 %, long side across: a footprint of
150 m across and 100 m along), rectangles 1000 m long and 0.3 to 1.5 footprints wide at
three azimuths. The fewest strips is found here by brute force (any spacing up to the
nominal one, evenly placed), the fewest stations a strip by brute force on the lattice
(tests/test_promise.py), and the promise is counted on the footprints the plan writes to
its GeoPackage.
"""

from __future__ import annotations

import numpy as np
import pytest

from flightplan_gis.camera import Camera
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import area_from_metres, rotated_rect
from tests.test_promise import _fewest_on_a_lattice, written_promise

CAMERA = Camera(
    name="comparison camera",
    sensor_width_mm=13.2,
    sensor_height_mm=8.8,
    image_width_px=5472,
    image_height_px=3648,
    focal_mm=(8.8,),
    source="the camera of the peers' comparison",
)
SETUP = ImagingSetup(CAMERA, 8.8, forward=0.8, side=0.6, long_side="across")
ACROSS, ALONG, SPACING, BASE = 150.0, 100.0, 60.0, 20.0


def fewest_strips(width: float, footprint: float, max_spacing: float, views: int, step: float = 0.25) -> int:
    """By brute force: the fewest parallel strips, evenly spaced at any spacing up to
    ``max_spacing`` and centred on [0, width], that give every sample of it ``views`` strips
    within half a footprint."""
    pts = np.arange(0.0, width + step / 2, step)
    for n in range(views, 50):
        for d in np.linspace(max_spacing, max_spacing / 200, 200):
            v = width / 2 + (np.arange(n) - (n - 1) / 2) * d
            if ((np.abs(pts[:, None] - v[None, :]) <= footprint / 2).sum(axis=1) >= views).all():
                return n
    raise AssertionError("no strip count keeps the promise")


@pytest.mark.slow
@pytest.mark.parametrize("share", [0.3, 0.6, 0.9, 1.2, 1.5])
@pytest.mark.parametrize("deg", [0, 30, 75])
def test_the_fewest_strips_keep_the_promise(share, deg, tmp_path):
    width = share * ACROSS
    area = area_from_metres(rotated_rect(1000, width, deg))
    p = plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across", position_error_m=0.0))
    g = p.figures
    assert (float(g.footprint_across_m), float(g.footprint_along_m)) == pytest.approx((ACROSS, ALONG))
    assert (float(g.line_spacing_m), float(g.base_m)) == pytest.approx((SPACING, BASE))
    strips = fewest_strips(width, ACROSS, SPACING, 2)
    least = strips * _fewest_on_a_lattice(1000.0, ALONG, BASE, 5)
    assert p.strips == strips, (p.strips, strips)
    if share < 1.0:  # the issue's bar: within 1.05 times the least that keeps the promise
        assert p.images <= 1.05 * least, (p.images, least)
    else:
        assert p.images <= 1.10 * least, (p.images, least)
    found, _ = written_promise(p, tmp_path)
    assert found == 1.0 and p.coverage.promised == 1.0


def test_the_issues_rectangle_flies_two_strips_inside_it(tmp_path):
    """The issue's 1000 x 100 m rectangle at 30 degrees: 3 strips and 165 images, two of the
    strips 10 m outside it; now 2 strips at most 50 m apart (the footprint less the width
    across the chosen azimuth), inside it, said in a note."""
    area = area_from_metres(rotated_rect(1000, 100, 30))
    p = plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across", position_error_m=0.0))
    assert p.strips == 2 and p.images <= 1.05 * 110
    # said: the spacing the summary prints is the nominal one, these two fly closer
    (note,) = [n for n in p.summary().notes if n.startswith("narrower than a footprint")]
    import re

    apart = float(re.search(r"2 strips ([\d.]+) m apart where the spacing is 60.00 m", note).group(1))
    assert 0 < apart <= 50.0 + 1e-6  # at most the 150 m footprint less the 100 m width
    st = p.stations
    # across the strips every station lies inside the rectangle: within 50 m of its long axis
    # (along them the runs go past the ends as far as the forward promise needs)
    c = np.asarray(area.utm.minimum_rotated_rectangle.exterior.coords)[:4]
    sides = np.hypot(*(np.roll(c, -1, axis=0) - c).T)
    k = int(np.argmin(sides))  # a short side, and the one opposite it
    a, b = (c[k] + c[(k + 1) % 4]) / 2, (c[(k + 2) % 4] + c[(k + 3) % 4]) / 2  # the long axis' ends
    u = (b - a) / np.hypot(*(b - a))
    off = np.abs((st.x - a[0]) * u[1] - (st.y - a[1]) * u[0])  # across the axis, wherever along it
    assert off.max() <= 50.0, off.max()
