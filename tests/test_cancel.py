"""A cancel stops every long stage from within: cancelled at the first poll inside a stage,
the run raises Cancelled at that poll, before the stage returns, with a message that names
the stage; a cancelled write leaves no file. And every long stage polls at bounded work (a
strip, a photo, a waypoint, a block of pairs), not once a stage. How soon, in seconds, is
bench/bench_cancel.py's to measure, not a test's."""

from __future__ import annotations

import dataclasses
import datetime as dt
import sys
from collections import Counter

import numpy as np
import pytest

from flightplan_gis import check, flown, ground_control, hooks, photos, report, terrain
from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import Cancelled
from flightplan_gis.export import kml, write_outputs
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import ground_fit, ground_promise, pipeline
from flightplan_gis.terrain import Dem
from tests.conftest import ROOT, SAMPLES


@pytest.fixture(scope="module")
def flat(db):
    """The paddock planned flat, with ground control, and its inputs."""
    area, setup = SurveyArea.read(SAMPLES / "paddock_with_dam.kml"), ImagingSetup(db.get("Canon EOS 6D"), 24)
    settings = PlanSettings(height_m=40, long_side="along")
    plan = plan_survey(area, setup, settings)
    return dataclasses.replace(plan, ground_control=ground_control.place(plan))


@pytest.fixture(scope="module")
def missions(flat, tmp_path_factory):
    files = write_outputs(flat, tmp_path_factory.mktemp("missions"), ["qgc", "wpl", "litchi"])
    return [f for f in files if f.name.endswith((".plan", ".waypoints", "_litchi.csv"))]


@pytest.fixture(scope="module")
def flown_photos(flat, missions):
    """The photos the .plan mission takes (the photo check's input)."""
    return flown._photos([flown.fly_file(p) for p in missions if p.suffix == ".plan"])


@pytest.fixture(scope="module")
def hill(hill_plans):
    return hill_plans["strip"]


def _corridor(db):
    from flightplan_gis.corridor import corridor_area, read_centreline

    line, name, _ = read_centreline(SAMPLES / "road_centreline.geojson")
    area, corridor = corridor_area(line, 60.0, name, "test")
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    return area, setup, PlanSettings(height_m=40, corridor=corridor)


def _holed(hill):
    """The hill's DEM with a lake of nodata inside it (a hole to fill)."""
    dem = hill.settings.dem
    z = dem.data.copy()
    rows, cols = z.shape
    z[rows // 2 - 4 : rows // 2 + 4, cols // 2 - 4 : cols // 2 + 4] = np.nan
    return dataclasses.replace(hill.settings, dem=Dem(dem.path, z, dem.transform, dem.crs_wkt, dem.resolution_m))


def _photo_folder(flat, folder):
    sys.path.insert(0, str(ROOT / "scripts"))
    from simulate_photos import write_dji_photo

    st = flat.stations
    t0 = dt.datetime(2026, 1, 1, 9)
    for i in range(6):
        write_dji_photo(
            folder / f"DJI_{i:04d}.JPG", float(st.lat[i]), float(st.lon[i]), 40.0, float(st.heading_deg[i]), when=t0
        )
    return folder


#: stage -> (where it is, how a run reaches it, the stage its cancel names)
STAGES = {
    "azimuth search": (pipeline, "rank_azimuths_both", "flat plan", "azimuth search"),
    "strips": (pipeline, "_passes", "flat plan", "strips"),
    "stations": (pipeline, "sequence_stations", "flat plan", "stations"),
    "coverage": (pipeline, "coverage", "flat plan", "coverage"),
    "DEM holes": (Dem, "with_holes_filled", "holed DEM plan", "filling the DEM's holes"),
    "ray cast": (terrain, "ray_depths", "DEM plan", "the ray cast onto the DEM"),
    "promise on the ground": (ground_fit, "promise_on_the_ground", "DEM plan", "the promise on the ground"),
    "ground fit": (pipeline, "_fitted", "DEM plan", "the promise on the ground"),
    "corridor bends": (pipeline.joints, "prune_joints", "corridor plan", "the corridor's bends"),
    "corridor stations": (pipeline, "sequence_corridor", "corridor plan", "stations"),
    "corridor coverage": (pipeline.joints, "corridor_coverage", "corridor plan", "coverage"),
    "ground control": (ground_control, "place", "ground control", "placing ground control"),
    "ground control picks": (ground_control, "_cover", "ground control", "placing ground control"),
    "writing a file": (kml, "write", "write", "writing paddock_with_dam.kml"),
    "missions as flown": (flown, "fly_file", "as flown", "the missions as flown"),
    "a mission flown": (flown, "fly", "as flown", "the missions as flown"),
    "the check of the missions": (check, "check_photos", "as flown", "the photo check (the missions as flown)"),
    "reading the photos": (photos, "read_photos", "read photos", "reading the photos"),
    "photo check": (check.verdict, "_count_pass", "check photos", "the photo check"),
    "report": (report, "write_report", "report", "the report"),
    "report pages": (report, "render_pdf", "report", "the report"),
}


def _runs(name, db, flat, hill, missions, flown_photos, folder):
    """The run named ``name``, given the ``cancelled`` hook."""
    out = folder / "out"
    return {
        "flat plan": lambda c: plan_survey(flat.area, flat.setup, flat.settings, cancelled=c),
        "DEM plan": lambda c: plan_survey(hill.area, hill.setup, hill.settings, cancelled=c),
        "holed DEM plan": lambda c: plan_survey(hill.area, hill.setup, _holed(hill), cancelled=c),
        "corridor plan": lambda c: plan_survey(*_corridor(db), cancelled=c),
        "ground control": lambda c: ground_control.place(flat),
        "write": lambda c: write_outputs(flat, out, ["csv", "kml", "gpkg"], cancelled=c),
        "as flown": lambda c: flown.as_flown_by_format(flat, missions),
        "read photos": lambda c: photos.read_photos(_photo_folder(flat, folder)),
        "check photos": lambda c: check.check_photos(flown_photos, flat.area, flat.setup, 40.0),
        "report": lambda c: report.write_report(flat, out),
    }[name]


@pytest.mark.slow
@pytest.mark.parametrize("stage", STAGES)
def test_a_cancel_stops_each_stage_from_within(stage, db, flat, hill, missions, flown_photos, tmp_path, monkeypatch):
    owner, attr, run_name, said = STAGES[stage]
    real = owner.__dict__[attr] if isinstance(owner, type) else getattr(owner, attr)
    state = {"inside": False, "returned": False, "polls": 0}

    def inside(*a, **kw):
        state["inside"] = True
        out = real(*a, **kw)
        state["returned"] = True
        return out

    monkeypatch.setattr(owner, attr, inside)

    def cancelled():
        state["polls"] += state["inside"]
        return state["inside"]

    run = _runs(run_name, db, flat, hill, missions, flown_photos, tmp_path)
    with pytest.raises(Cancelled) as e, hooks.running(cancelled=cancelled):
        run(cancelled)
    assert state["inside"] and not state["returned"], "the stage ran to its end before the cancel stopped it"
    assert state["polls"] == 1  # the first poll inside the stage stopped the run
    assert str(e.value) == f"cancelled during {said}; nothing was written"
    out = tmp_path / "out"
    assert not out.exists() or not any(out.iterdir())  # nothing half-written


def _polls(run):
    """Each stage's polls in ``run`` (by the stage the poll names)."""
    seen: Counter = Counter()

    def cancelled():
        seen[hooks.stage()] += 1
        return False

    with hooks.running(cancelled=cancelled):
        out = run()
    return seen, out


def test_the_planning_stages_poll_a_strip_at_a_time(flat):
    seen, plan = _polls(lambda: plan_survey(flat.area, flat.setup, flat.settings))
    assert plan.images == flat.images
    assert seen["coverage"] >= plan.strips  # the count, a strip at a time
    assert seen["strips"] >= 4  # the layout polls between its steps
    assert seen["azimuth search"] >= 10  # each azimuth laid out exactly


@pytest.mark.slow
def test_the_ground_count_polls_a_block_of_pairs_at_a_time(hill, monkeypatch):
    """The ground count tests its (footprint, cell) pairs in blocks, a poll each, and the
    blocks count what all the pairs at once do."""
    fps = ground_promise.ground_footprints(hill)
    whole = ground_promise.promise_on_the_ground(hill, fps, sight=True)
    monkeypatch.setattr(ground_promise, "PAIRS_A_POLL", 10_000)
    seen, blocks = _polls(lambda: ground_promise.promise_on_the_ground(hill, fps, sight=True))
    assert blocks.measured == whole.measured
    assert blocks.in_sight is not None and whole.in_sight is not None  # the line of sight in blocks too
    assert blocks.in_sight[0] == whole.in_sight[0] and blocks.in_sight[2] == whole.in_sight[2]
    assert blocks.highest_above_m == whole.highest_above_m
    assert np.array_equal(blocks.short_along_xy, whole.short_along_xy)
    boxes = ground_promise.shapely.bounds(fps)
    cell = whole.measured["cell_m"]
    pairs = np.sum(((boxes[:, 2] - boxes[:, 0]) * 1.4 / cell) * ((boxes[:, 3] - boxes[:, 1]) * 1.4 / cell))
    assert seen["the promise on the ground"] >= 0.5 * pairs / 10_000


@pytest.mark.slow
def test_the_ray_cast_polls_a_step_at_a_time(hill):
    seen, _ = _polls(lambda: ground_promise.ground_footprints(hill))
    assert seen["the ray cast onto the DEM"] >= 20  # the march's steps and the bisection's


def test_the_missions_as_flown_poll_a_waypoint_at_a_time(flat, missions):
    seen, out = _polls(lambda: flown.as_flown_by_format(flat, missions))
    waypoints = sum(flown.fly_file(p).waypoints for p in missions if "fence" not in p.name)
    assert seen["the missions as flown"] >= waypoints
    assert seen["the photo check"] >= sum(r.photos for r in out)  # the check of their photos, a photo each


def test_the_photo_check_and_reading_poll_a_photo_at_a_time(flat, flown_photos, tmp_path):
    seen, result = _polls(lambda: check.check_photos(flown_photos, flat.area, flat.setup, 40.0))
    assert seen["the photo check"] >= int(result.usable.sum())
    seen, (read, _) = _polls(lambda: photos.read_photos(_photo_folder(flat, tmp_path)))
    assert seen["reading the photos"] == len(read) == 6


@pytest.mark.slow
def test_ground_control_and_the_report_poll_as_they_go(flat, tmp_path):
    seen, gc = _polls(lambda: ground_control.place(flat))
    assert seen["placing ground control"] >= len(gc.points)  # a pick at a time
    seen, _ = _polls(lambda: report.write_report(flat, tmp_path))
    assert seen["the report"] >= 6  # between the figures and the pages


def test_a_file_is_written_a_chunk_at_a_time(flat, tmp_path):
    seen, _ = _polls(lambda: write_outputs(flat, tmp_path, ["kml"]))
    assert seen["writing paddock_with_dam.kml"] >= 4  # the file's start, its stations, footprints and end


def test_outside_a_run_a_poll_is_nothing_and_a_stage_run_by_another_says_so():
    assert hooks.stage() is None
    hooks.poll()
    hooks.checkpoint("anything", counts=False)
    flag = {"cancel": False}
    with hooks.running(cancelled=lambda: flag["cancel"]):
        hooks.checkpoint("coverage", counts=False)
        assert hooks.stage() == "coverage"
        with hooks.part_of("the missions as flown"):
            flag["cancel"] = True
            with pytest.raises(Cancelled, match=r"^cancelled during the photo check \(the missions as flown\);"):
                hooks.checkpoint("the photo check", counts=False)
            with pytest.raises(Cancelled, match=r"^cancelled during the photo check \(the missions as flown\);"):
                hooks.poll()  # in the stage the last checkpoint named
        with pytest.raises(Cancelled, match=r"^cancelled during the missions as flown;"):
            hooks.checkpoint("the missions as flown", counts=False)
