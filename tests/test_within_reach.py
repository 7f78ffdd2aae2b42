"""The transits kept within half a footprint of the area's outline where a way round is
found: the turns, the ways between runs and the leg home round a concave area's arms rather
than across the ground beyond them. Measured on the flight lines and the mission files as
written, against the area's outline (its holes filled), with shapely alone."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from pyproj import Transformer

from flightplan_gis.export import write_outputs
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import line_order, pipeline
from tests.helpers import area_from_metres


def _star(seed: int):
    """bench/quality.py's random concave areas: star polygons 150 to 450 m from their centre."""
    rng = np.random.default_rng(1000 + seed)
    k = int(rng.integers(6, 12))
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    r = rng.uniform(150, 450, k)
    return area_from_metres(shapely.Polygon(np.column_stack([r * np.cos(ang), r * np.sin(ang)])).buffer(0))


def _farthest(lines, outline) -> float:
    pts = shapely.points(shapely.get_coordinates(shapely.segmentize(shapely.MultiLineString(lines), 0.5)))
    return float(shapely.distance(pts, outline).max())


@pytest.fixture(scope="module")
def p4rtk(db):
    return ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)


def _star_within(seed: int, setup):
    """The star ``seed`` planned (2 cm): it keeps the promise, and its path goes no farther
    out of its outline than half a footprint. (area, outline, plan, half a footprint)."""
    area = _star(seed)
    outline = shapely.Polygon(area.utm.exterior)
    plan = plan_survey(area, setup, PlanSettings(gsd_m=0.02))
    half = 0.5 * float(plan.figures.footprint_along_m) * area.scale_factor
    assert plan.coverage.promised == 1.0
    assert _farthest([shapely.LineString(f.path) for f in plan.flights], outline) <= half + 1e-6
    return area, outline, plan, half


@pytest.mark.parametrize("seed", [6, 15])
def test_no_path_goes_farther_out_than_half_a_footprint(seed, p4rtk, monkeypatch, tmp_path):
    monkeypatch.setattr(pipeline, "STRIP_SHIFTS", ())  # the strips centred, the control's as the plan's
    # the strips flown on across the gaps between the star's arms, as the control needs them
    # (apart, seed 15's path keeps within even with the transits anywhere; the default's:
    # :func:`test_the_lines_apart_keep_within_half_a_footprint_too`)
    monkeypatch.setattr(lay, "LINES_APART", False)
    area, outline, plan, half = _star_within(seed, p4rtk)
    # the missions fly it so too: the .plan's waypoints, home to home
    write_outputs(plan, tmp_path, ["qgc"])
    items = json.loads(next(tmp_path.glob("*.plan")).read_text())["mission"]["items"]
    to_utm = Transformer.from_crs(4326, area.utm_epsg, always_xy=True)
    lonlat = [(it["params"][5], it["params"][4]) for it in items if it["command"] == 16]
    wps = np.column_stack(to_utm.transform(*np.array(lonlat).T))
    assert _farthest([shapely.LineString(wps)], outline) <= half + 1e-6
    # the control: with the transits anywhere, the same area's path goes farther out (both
    # with the lines nearest first: the order's search alone keeps this star's path within)
    monkeypatch.setattr(line_order, "SEARCH_LINES", 0)
    near = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    assert _farthest([shapely.LineString(f.path) for f in near.flights], outline) <= half + 1e-6
    monkeypatch.setattr(pipeline, "_within_reach", lambda area, settings, fly: settings)
    free = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    assert free.images == near.images
    assert _farthest([shapely.LineString(f.path) for f in free.flights], outline) > half
    assert near.path_length_m <= 1.02 * free.path_length_m  # and the way round costs little


def test_a_no_fly_zone_the_reach_leaves_no_way_round_is_still_kept_out_of(p4rtk):
    """Where the ground beyond the reach and a no-fly zone together leave no way, the transit
    goes round the no-fly zone alone: never through it. A wall across the area and 250 m past
    both its sides: the one way between its halves goes round an end of the wall, beyond the
    reach (routed round both, the route finds no way and refuses the plan)."""
    area = area_from_metres(shapely.box(-300, -150, 300, 150))
    c = area.utm.centroid
    wall = shapely.box(c.x - 10, c.y - 400, c.x + 10, c.y + 400)
    plan = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, no_fly=wall))
    for f in plan.flights:
        assert wall.buffer(-1e-3).intersection(shapely.LineString(f.path)).length < 1e-3


def test_of_the_layouts_compared_one_whose_path_stays_within_reach_is_kept(p4rtk, monkeypatch):
    """A star whose cheapest layout by flight time (its path outside weighed) flies a photo
    line 57 m out of the outline, past half the footprint's 54.7 m (at that azimuth a line
    crosses a notch): of the layouts the planner routes, it keeps the cheapest that stays
    within (the strips centred, as the control was found)."""
    monkeypatch.setattr(pipeline, "STRIP_SHIFTS", ())
    area = _star(29)
    outline = shapely.Polygon(area.utm.exterior)
    plan = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    half = 0.5 * float(plan.figures.footprint_along_m) * area.scale_factor
    assert plan.coverage.promised == 1.0
    assert _farthest([shapely.LineString(f.path) for f in plan.flights], outline) <= half + 1e-6
    # the control: by the cost alone the plan goes farther out, and costs no more
    monkeypatch.setattr(pipeline, "_beyond_reach", lambda plan: False)
    cheapest = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    assert _farthest([shapely.LineString(f.path) for f in cheapest.flights], outline) > half
    key = pipeline.cost_key(cheapest.speed_ms)
    assert key(cheapest) <= key(plan)


@pytest.mark.parametrize("seed", [6, 15])
def test_the_lines_apart_keep_within_half_a_footprint_too(seed, p4rtk):
    """The stars as planned by default, each strip's pieces lines of their own (the test
    above pins them joined): the path within half a footprint."""
    _star_within(seed, p4rtk)
