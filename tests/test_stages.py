"""The walk of the settings through the planner: the pipeline hands them to each stage that
needs them, and each stage is entered with them once for every layout it builds, never from
another stage; the route (the tail) once for every plan, not for the layouts tried on the
way. Traced with ``sys.setprofile`` on real plans: flat ground with both sensor sides
planned, and a follow-mode plan over fractal terrain, which the ground fit lays out again
on narrower figures (tests/test_terrain_promise.py's DEM)."""

import inspect
import sys
from collections import Counter

import numpy as np
import pytest
from pyproj import CRS

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.model import PlanSettings
from flightplan_gis.plan import plan_survey
from flightplan_gis.planning import pipeline
from flightplan_gis.terrain import Dem
from tests.conftest import SAMPLES
from tests.helpers import EPSG, ONE_FLIGHT

PIPELINE = "flightplan_gis.planning.pipeline"
#: the stages that take the settings, and the pipeline's function each is entered from once
ONCE_PER = {
    "flightplan_gis.planning.figures": "_first",  # once a sensor side
    "flightplan_gis.planning.ground_fit": "_fitted",
    "flightplan_gis.planning.altitudes": "_counted",  # once a layout counted (dense ends' drawn in too)
}
ROUTE = "flightplan_gis.planning.route"


def _walk(area, setup, settings):
    """(entries of a library module with a PlanSettings argument, from another module) and
    the calls of the pipeline's own functions."""
    entries: Counter = Counter()
    calls: Counter = Counter()
    resumed: set = set()  # a generator's frame is "called" again at each resume: entered once

    def profile(frame, event, arg):
        if event != "call" or frame in resumed:
            return
        if frame.f_code.co_flags & inspect.CO_GENERATOR:
            resumed.add(frame)
        mod = frame.f_globals.get("__name__", "")
        if not mod.startswith("flightplan_gis"):
            return
        code = frame.f_code
        if mod in (PIPELINE, ROUTE):
            calls[code.co_name if mod == PIPELINE else (mod, code.co_name)] += 1
        caller = frame.f_back.f_globals.get("__name__", "") if frame.f_back else ""
        if caller == mod or code.co_name == "__init__":
            return
        args = code.co_varnames[: code.co_argcount + code.co_kwonlyargcount]
        if args[:1] == ("self",) and isinstance(frame.f_locals.get("self"), PlanSettings):
            return  # the settings' own properties (PlanSettings.avoid), not a stage
        if any(isinstance(frame.f_locals.get(a), PlanSettings) for a in args):
            entries[(mod, caller)] += 1

    sys.setprofile(profile)
    try:
        plan_survey(area, setup, settings)
    finally:
        sys.setprofile(None)
    return entries, calls


@pytest.mark.slow
@pytest.mark.parametrize("ground", ["flat", "fractal_follow"])
def test_each_stage_is_entered_with_the_settings_once_a_plan(db, ground, monkeypatch):
    # the strips centred: moving them across routes more layouts a side (counted below)
    monkeypatch.setattr(pipeline, "STRIP_SHIFTS", ())
    # the plan kept not searched again from perturbations: that lays out and routes its order
    # once more (Candidate.finished), outside the layouts counted below
    monkeypatch.setattr(pipeline, "KICK", False)
    # nor laid out with the line a dam parts whole again: that routes the layout kept once
    # more (pipeline._lines_compared; counted in the test after the next)
    monkeypatch.setattr(pipeline, "WHOLE_COMPARED", False)
    if ground == "flat":
        area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
        # by flight time alone: the weight on the path outside routes more than one azimuth a side
        settings = PlanSettings(height_m=80.0, long_side="auto", endurance_min=ONE_FLIGHT, outside_weight=0.0)
    else:
        from tests.test_terrain_promise import AREA, RES, SURFACES, X0, Y0

        area = AREA
        wkt = CRS.from_epsg(EPSG).to_wkt()
        dem = Dem.from_array(SURFACES["fractal"] + 300.0, (RES, 0, X0, 0, -RES, Y0), wkt)
        settings = PlanSettings(height_m=60.0, dem=dem, terrain="follow", long_side="across", endurance_min=ONE_FLIGHT)
    cam = db.get("DJI Phantom 4 RTK")
    entries, calls = _walk(area, ImagingSetup(cam, 8.8, epoch_s=2.5), settings)
    stages = {mod for mod, _ in entries} - {PIPELINE}
    callers = {caller for mod, caller in entries if mod != PIPELINE}
    assert callers == {PIPELINE}, entries  # no stage hands the settings to another
    sides = calls["_first"]
    assert sides == (2 if ground == "flat" else 1)
    if ground != "flat":
        assert calls["_assemble"] > 1  # the ground fit laid out again
    # the tail once a plan: each sensor side's plan is routed (their flight times choose between
    # them), the layouts the ground fit tried are not
    assert calls[(ROUTE, "route")] == sides, calls[(ROUTE, "route")]
    for mod, per in ONCE_PER.items():
        if mod == "flightplan_gis.planning.ground_fit" and ground == "flat":
            assert entries[(mod, PIPELINE)] == 0
            continue
        assert entries[(mod, PIPELINE)] == calls[per], (mod, entries[(mod, PIPELINE)], per, calls[per])
    assert stages <= set(ONCE_PER) | {ROUTE}, stages - set(ONCE_PER)  # a stage not named here takes no settings


@pytest.mark.slow
def test_over_a_dem_the_slower_sensor_side_is_not_fitted_to_the_ground(db):
    """With the long side auto over the hill DEM, the side whose first plan is already slower
    than the other's plan fitted to the ground is not fitted (the fit only slows a plan): the
    ground fit runs once, and the plan is the faster of the two sides planned each on its own."""
    from dataclasses import replace

    from flightplan_gis.terrain import margin_for

    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    cam = db.get("DJI Mavic 3 Enterprise")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg, margin_m=margin_for(setup, 60.0, None, 0.0))
    # by flight time alone, as the best below is chosen
    settings = PlanSettings(height_m=60.0, dem=dem, long_side="auto", endurance_min=ONE_FLIGHT, outside_weight=0.0)
    entries, calls = _walk(area, setup, settings)
    assert calls["_first"] == 2 and calls["_fitted"] == 1, calls
    auto = plan_survey(area, setup, settings)
    each = [plan_survey(area, setup, replace(settings, long_side=side)) for side in ("along", "across")]
    best = min(each, key=lambda p: (round(p.flight_time_s, 1), p.images))
    other = max(each, key=lambda p: (round(p.flight_time_s, 1), p.images))
    assert other.flight_time_s > best.flight_time_s  # the case this is about: one side clearly slower
    assert auto.setup.long_side == best.setup.long_side
    assert auto.images == best.images and auto.flight_time_s == best.flight_time_s
    assert (auto.stations.x == best.stations.x).all() and (auto.stations.alt_amsl_m == best.stations.alt_amsl_m).all()
    assert auto.coverage == best.coverage


#: the planner's stages: none runs while the ground fit is on the call stack
PLANNER = {
    PIPELINE,
    *(
        f"flightplan_gis.planning.{m}"
        for m in ("figures", "azimuth", "layout", "run_ends", "bends", "sequence", "altitudes", "route", "coverage")
    ),
}


@pytest.mark.slow
def test_the_ground_fit_asks_for_layouts_and_calls_no_stage(db):
    """The ground fit is a refiner: it yields each layout it wants judged (a ground_fit.Edit)
    and the pipeline lays it out and sends the plan back; no stage of the planner runs with
    the fit on the call stack (it handed the fit a re-planner before), and the pipeline lays
    out one plan for the first and one for each edit, each through every stage once."""
    from flightplan_gis.planning.ground_fit import Edit
    from tests.test_terrain_promise import AREA, RES, SURFACES, X0, Y0

    wkt = CRS.from_epsg(EPSG).to_wkt()
    dem = Dem.from_array(SURFACES["fractal"] + 300.0, (RES, 0, X0, 0, -RES, Y0), wkt)
    settings = PlanSettings(
        height_m=60.0, dem=dem, terrain="follow", long_side="across", endurance_min=14.0
    )  # a few batteries
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    inside_fit: Counter = Counter()
    calls: Counter = Counter()
    edits = []
    counted = []  # the plans the fit counts on the ground

    def profile(frame, event, arg):
        if event != "call":
            return
        mod = frame.f_globals.get("__name__", "")
        if frame.f_code.co_name == "__init__" and isinstance(frame.f_locals.get("self"), Edit):
            edits.append(frame)
        if mod == "flightplan_gis.planning.ground_fit" and frame.f_code.co_name == "counted_on_the_ground":
            counted.append(frame.f_locals["plan"])
        if mod not in PLANNER:
            return
        calls[(mod, frame.f_code.co_name)] += 1
        up = frame.f_back
        while up is not None:
            if up.f_globals.get("__name__") == "flightplan_gis.planning.ground_fit":
                inside_fit[(mod, frame.f_code.co_name)] += 1
                break
            up = up.f_back

    sys.setprofile(profile)
    try:
        plan = plan_survey(AREA, setup, settings)
    finally:
        sys.setprofile(None)
    assert not inside_fit, inside_fit
    assert edits, "the fit asked for no layout: the case this is about is a plan fitted again"
    assert calls[(PIPELINE, "plan_with")] == 1 + len(edits)
    for stage in ("_assemble", "_passes"):
        assert calls[(PIPELINE, stage)] == 1 + len(edits), (stage, calls[(PIPELINE, stage)])
    stages = ("sequence", "sequence_stations"), ("altitudes", "altitudes"), ("coverage", "coverage")
    for mod, fn in stages:
        assert calls[(f"flightplan_gis.planning.{mod}", fn)] == 1 + len(edits), (mod, calls)
    # the tail once, on the layout kept: the layouts the fit judges are not routed, so what it
    # reads of their runs (the ends' reach, the pairs along a run) is never a battery's cut
    assert calls[(ROUTE, "route")] == 1, calls[(ROUTE, "route")]
    assert counted and all(not p.flights and len(p.segments) == int(p.stations.segment.max()) + 1 for p in counted)
    assert all((np.diff(p.stations.segment) >= 0).all() for p in counted)
    assert len(plan.flights) > 1 and plan.path_length_m > 0 and plan.coverage.on_ground


@pytest.mark.slow
def test_with_the_path_outside_weighed_each_side_routes_at_most_its_compared_azimuths(db, monkeypatch):
    """The weight on the path outside routes, on each sensor side, the azimuth it puts first,
    the one flight time alone would choose and the next few by its estimate, and no more; the
    plan kept is one of them and keeps the promise."""
    from flightplan_gis.planning.pipeline import ROUTED_AZIMUTHS

    monkeypatch.setattr(pipeline, "STRIP_SHIFTS", ())  # the strips centred (their moves: below)
    # the plan kept not searched again from perturbations: where that finds another order it
    # is routed once more (Candidate.finished), besides the azimuths compared
    monkeypatch.setattr(pipeline, "KICK", False)
    # nor laid out with a strip the dam parts joined again: that routes the layout kept once
    # more (pipeline._joined_if_cheaper)
    monkeypatch.setattr(pipeline, "JOINED_COMPARED", False)
    # nor with the line a dam parts whole again, for the same reason (pipeline._lines_compared)
    monkeypatch.setattr(pipeline, "WHOLE_COMPARED", False)

    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    cam = db.get("DJI Mavic 3 Enterprise")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    settings = PlanSettings(height_m=60.0, long_side="auto", endurance_min=ONE_FLIGHT)
    _, calls = _walk(area, setup, settings)
    assert calls["_first"] == 2
    routed = calls[(ROUTE, "route")]
    assert 2 < routed <= 2 * (2 + ROUTED_AZIMUTHS), routed  # the paddock's azimuths are compared
    assert plan_survey(area, setup, settings).coverage.promised == 1.0


@pytest.mark.slow
def test_moving_the_strips_routes_each_shift_at_two_azimuths_a_side_at_most(db):
    """With the strips moved across, each sensor side routes, besides its compared azimuths,
    each shift at the azimuth kept and at the one flight time alone would choose, no more."""
    from flightplan_gis.planning.pipeline import ROUTED_AZIMUTHS, STRIP_SHIFTS

    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    cam = db.get("DJI Mavic 3 Enterprise")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    settings = PlanSettings(height_m=60.0, long_side="auto", endurance_min=ONE_FLIGHT)
    _, calls = _walk(area, setup, settings)
    routed = calls[(ROUTE, "route")]
    assert 2 * (2 + len(STRIP_SHIFTS)) <= routed <= 2 * (2 + ROUTED_AZIMUTHS + 2 * len(STRIP_SHIFTS)), routed


@pytest.mark.slow
def test_a_parted_line_routes_the_plan_kept_once_more_with_every_line_whole(db, monkeypatch):
    """Where the plan kept parts a line where an inner stretch went, its layout with every
    line whole is laid out and routed once more, and no other: the walk of the first test
    above, once with the comparison and once without."""
    monkeypatch.setattr(pipeline, "STRIP_SHIFTS", ())
    monkeypatch.setattr(pipeline, "KICK", False)
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    # the side the dam's line is parted on (tests/test_inner_stretches.py), by time alone
    settings = PlanSettings(gsd_m=0.02, long_side="along", endurance_min=ONE_FLIGHT, outside_weight=0.0)
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    assert any("line parted" in n for n in plan_survey(area, setup, settings).notes)
    _, compared = _walk(area, setup, settings)
    monkeypatch.setattr(pipeline, "WHOLE_COMPARED", False)
    _, alone = _walk(area, setup, settings)
    assert alone[(ROUTE, "route")] == 1
    assert compared[(ROUTE, "route")] == 2
    assert compared["_assemble"] == alone["_assemble"] + 1
