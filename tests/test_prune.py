"""Strip ends staggered, each run ending where its neighbours see to the rest.

The planner's strips each kept the promise on their own band; a run's end stations are now
dropped where the neighbouring strips already give those points their images of one strip
and their strips (flightplan_gis/prune.py, counted exactly on the cells of the footprints'
edges). Checked here with tests/independent.py on the footprints the plan writes: the
promise holds with every station, and no run end can go (each is needed somewhere).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.conftest import SAMPLES
from tests.helpers import ONE_FLIGHT, area_from_metres
from tests.independent import promise_share
from tests.test_promise import written_promise

DB = CameraDatabase.load(use_user_file=False)
SETUP = ImagingSetup(DB.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)

AREAS = {
    "paddock": lambda: SurveyArea.read(SAMPLES / "paddock_with_dam.kml"),
    "quarry": lambda: SurveyArea.read(SAMPLES / "quarry_l_shape.kml"),
    "disc 800 m": lambda: area_from_metres(shapely.Point(0, 0).buffer(800, quad_segs=32)),
}


@pytest.fixture(scope="module")
def plans():
    return {k: plan_survey(f(), SETUP, PlanSettings(gsd_m=0.02, endurance_min=ONE_FLIGHT)) for k, f in AREAS.items()}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(AREAS))
def test_the_promise_holds_with_fewer_images(name, plans, tmp_path):
    p = plans[name]
    found, missed = written_promise(p, tmp_path)
    assert found == 1.0, missed[:3]
    s = p.summary()
    # fewer than every strip on its own band takes, never below the lower bound
    assert s.images_promise_bound < s.images < s.images_laid_out
    # the paddock took 260 images before the ends were staggered, the disc 3562
    assert s.images <= {"paddock": 0.85 * 260, "quarry": 0.85 * 359, "disc 800 m": 0.95 * 3562}[name]


@pytest.mark.slow
def test_every_run_end_is_needed(plans):
    """The control: the ends stop where the promise needs them. Without any one run's first
    or last station, some point of the paddock loses it (counted independently)."""
    p = plans["paddock"]
    fps = np.asarray(p.footprints(), dtype=object)
    st = p.stations
    ends = {s.first for s in p.segments} | {s.last for s in p.segments}
    # a run spaced closer at its ends (dense ends) is segments meeting a base apart: not its ends
    base = float(p.figures.base_m) * p.area.scale_factor
    for s, t in zip(p.segments[:-1], p.segments[1:]):
        if s.line == t.line and np.hypot(t.start[0] - s.end[0], t.start[1] - s.end[1]) <= base * 1.001:
            ends -= {s.last, t.first}
    assert len(ends) >= 2 * len({s.line for s in p.segments})
    for i in sorted(ends):
        keep = np.ones(len(fps), dtype=bool)
        keep[i] = False
        share, _ = promise_share(p.area.utm, fps[keep], st.strip[keep], st.pass_no[keep], 0.8, 0.6)
        assert share < 1.0, i


def test_ends_are_staggered(plans):
    """Neighbouring strips no longer all reach past the disc's edge as far: along the strips,
    the runs' first stations lie at different depths inside the outline."""
    p = plans["disc 800 m"]
    st = p.stations
    area = p.area.utm
    firsts = np.array([s.first for s in p.segments])
    inside = shapely.contains_xy(area, st.x[firsts], st.y[firsts])
    assert inside.any() and not inside.all()  # some runs now start inside the area


@pytest.mark.slow
def test_crosshatch_and_dem_plans_are_left_as_laid_out(monkeypatch, db):
    """Over a DEM the ground fit counts the promise on the real footprints; a crosshatch's
    two passes are two frames over one area: neither is pruned."""
    from flightplan_gis.planning import run_ends as prune
    from flightplan_gis.terrain import Dem

    def refused(*a, **k):
        raise AssertionError("pruned")

    monkeypatch.setattr(prune, "prune_run_ends", refused)
    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg)
    plan_survey(area, SETUP, PlanSettings(height_m=80, dem=dem, endurance_min=ONE_FLIGHT))
    plan_survey(area, SETUP, PlanSettings(height_m=80, crosshatch=True, endurance_min=ONE_FLIGHT))


@pytest.mark.slow
def test_a_comb_gives_up_the_stations_its_gaps_do_not_need(monkeypatch):
    """The comb of bench/quality.py: the lines over the gaps between its teeth need photos only
    where they cross the spine; the run ends give up all the others, however many (there
    were at most eight an end, and ten photos flew down into each gap). Without any one run's
    last station in a gap, some point loses the promise (counted independently). The ends near
    a gap all taken back at once, as when this was found: with an end stretch drawn in its two
    bases, the station before the stretch, over a gap, may be one no point needs, and the run
    ends are pruned before the ends are drawn in."""
    from bench.quality import comb
    from flightplan_gis.planning import pipeline

    monkeypatch.setattr(pipeline, "LEAST_FIRST", 0)

    area = area_from_metres(comb())
    p = plan_survey(area, SETUP, PlanSettings(gsd_m=0.02, endurance_min=ONE_FLIGHT))
    fps = np.asarray(p.footprints(), dtype=object)
    st = p.stations
    # a station over a gap: its nadir point outside the comb
    out = ~shapely.contains_xy(area.utm, st.x, st.y)
    ends = sorted(({s.first for s in p.segments} | {s.last for s in p.segments}) & set(np.flatnonzero(out).tolist()))
    assert ends
    for i in ends:
        keep = np.ones(len(fps), dtype=bool)
        keep[i] = False
        share, _ = promise_share(area.utm, fps[keep], st.strip[keep], st.pass_no[keep], 0.8, 0.6)
        assert share < 1.0, i
