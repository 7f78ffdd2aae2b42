"""Over a DEM the base is fitted per run, where the real ground needs it, and every mission
carries each segment's own trigger distance.

The plan is follow mode at 60 m over tests/test_terrain_promise.py's 150 m of fractal relief
(Phantom 4 RTK, 80/60 %), where the flat ground's base leaves cells short of images along the
strips. Checked independently: the stations' spacing on the ellipsoid (pyproj's geodesics),
the promise on the ground by tests/raycast.py and tests/independent.py, and the trigger
distances read back from the written .plan, WPL and Litchi files."""

from __future__ import annotations

import csv
import json
from dataclasses import replace

import numpy as np
import pytest
import shapely
from pyproj import CRS, Geod

from flightplan_gis.camera import CameraDatabase
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import MissionOptions
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.terrain import Dem
from tests.helpers import EPSG, ONE_FLIGHT
from tests.independent import promise_share
from tests.raycast import Grid, plan_footprints, promise_by_projection
from tests.test_terrain_promise import AREA, RES, SURFACES, X0, Y0

GEOD = Geod(ellps="WGS84")


@pytest.fixture(scope="module")
def fitted():
    z = SURFACES["fractal"] + 300.0
    dem = Dem.from_array(z, (RES, 0, X0, 0, -RES, Y0), CRS.from_epsg(EPSG).to_wkt())
    setup = ImagingSetup(CameraDatabase.load().get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5, long_side="across")
    settings = PlanSettings(height_m=60, dem=dem, terrain="follow", long_side="across", endurance_min=ONE_FLIGHT)
    return plan_survey(AREA, setup, settings), z


@pytest.mark.slow
def test_only_the_runs_that_need_it_are_narrowed(fitted):
    plan, z = fitted
    base = float(plan.figures.base_m)
    trig = np.array([s.trigger_distance_m for s in plan.segments])
    narrowed = trig < base * (1 - 1e-9)
    assert np.all(trig[~narrowed] == base)
    # stretches of the lines, not the whole plan: most stations keep the flat ground's base
    photos = np.array([s.last - s.first + 1 for s in plan.segments])
    assert 0 < photos[narrowed].sum() < 0.5 * photos.sum(), (photos[narrowed].sum(), photos.sum())
    assert plan.coverage.ground_narrowed[0] == pytest.approx(trig.min() / base, abs=1e-4)
    assert any("a narrower base" in n for n in plan.notes)
    # the promise on the ground, counted independently, is kept
    st = plan.stations
    share, _ = promise_share(
        AREA.utm, plan_footprints(plan, Grid(z, X0, Y0, RES, RES)), st.strip, np.ones(len(st)), 0.8, 0.6
    )
    assert plan.coverage.promised == 1.0 and share >= 0.999, share


@pytest.mark.slow
def test_each_segment_is_photographed_at_its_own_trigger_distance(fitted):
    """Along each segment the stations lie the segment's trigger distance apart on the
    ellipsoid, and each segment's speed lets the camera keep up on it: the narrowed ones
    flown slower, the rest at the survey speed."""
    plan, _ = fitted
    st = plan.stations
    for s in plan.segments:
        lon, lat = st.lon[s.first : s.last + 1], st.lat[s.first : s.last + 1]
        if len(lon) < 2:
            continue
        _, _, d = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
        assert np.allclose(d, s.trigger_distance_m, atol=0.005), (s.key, d.min(), d.max(), s.trigger_distance_m)
    for s in plan.segments:
        fastest = max(s.speeds) if s.speeds else plan.speed_ms
        assert fastest <= s.trigger_distance_m / plan.setup.epoch_s + 1e-9, (s.key, fastest, s.trigger_distance_m)
    assert any(not s.speeds for s in plan.segments)  # not slow everywhere


@pytest.mark.slow
def test_every_mission_carries_each_segments_trigger_distance(fitted, tmp_path):
    """Each segment's trigger distance in every format, less what the aircraft flies between
    two of ArduPilot's trigger checks (50 Hz) at the fastest it flies that segment as written:
    no two photos more than the segment's base apart, and none written shorter than the
    mission's top speed needs."""
    plan, _ = fitted
    want = np.array([s.trigger_distance_m for s in plan.segments])
    assert len(set(want.round(3))) > 1
    # the plan split into flights of 15 minutes: ArduPilot stores 650 items a mission
    plan = replace(plan, settings=replace(plan.settings, endurance_min=15))
    plan = plan_survey(plan.area, plan.setup, plan.settings)
    want = np.array([s.trigger_distance_m for s in plan.segments])
    written = write_outputs(plan, tmp_path, ["qgc", "wpl", "litchi"], mission=MissionOptions(firmware="ardupilot"))

    def distances(rows):
        """(trigger distance, fastest speed in effect while it is on, the mission's top speed)
        of each segment, from a mission's (command, p1, p2) rows in order."""
        out, now, top, on = [], None, 0.0, None
        for command, p1, p2 in rows:
            if command == 178:
                now = p2
                top = max(top, p2)
                if on is not None:
                    on[1] = max(on[1], p2)
            elif command == 206 and p1 > 0:
                on = [p1, now]
            elif command == 206 and on is not None:
                out.append(on)
                on = None
        return [(d, v, top) for d, v in out]

    plan_rows, wpl_rows = [], []
    for f in sorted(written):
        if f.suffix == ".plan":
            items = json.loads(f.read_text())["mission"]["items"]
            plan_rows += distances([(it.get("command"), *it["params"][:2]) for it in items if "params" in it])
        elif f.suffix == ".waypoints":
            rows = [line.split("\t") for line in f.read_text().splitlines()[1:]]
            wpl_rows += distances([(int(r[3]), float(r[4]), float(r[5])) for r in rows])
    for got in (plan_rows, wpl_rows):
        assert len(got) == len(want)
        d, v, top = (np.array(c) for c in zip(*got))
        assert np.all(d <= want - v / 50.0 + 1e-9)  # the photos no more than a base apart
        assert np.all(d >= want - top / 50.0 - 1e-3)  # and not needlessly closer
        assert (v < top - 0.01).any()  # the narrowed segments flown slower than the rest
    litchi = []  # each part file's trigger distance at each waypoint; a segment starts where it turns on
    for f in written:
        if f.name.endswith("_litchi.csv"):
            litchi.append([float(r["photo_distinterval"]) for r in csv.DictReader(f.open())])
    starts = np.array([d for part in litchi for k, d in enumerate(part) if d > 0 and (k == 0 or part[k - 1] <= 0)])
    runs = np.array([s.first != s.last for s in plan.segments])  # Litchi: a run of one station is one photo
    assert np.all(starts <= want[runs] + 1e-9) and np.all(starts >= want[runs] - 1e-3)  # rounded down to the mm


@pytest.mark.slow
def test_the_survey_item_of_one_trigger_distance_is_refused(fitted, tmp_path):
    """QGroundControl's Survey item holds one trigger distance and re-plans with it when
    edited: a plan with stretches of their own is refused before any file is written."""
    plan, _ = fitted
    with pytest.raises(InputError, match="trigger distances .* leave out --qgc-survey"):
        write_outputs(plan, tmp_path / "q", ["kml", "qgc"], mission=MissionOptions(qgc_survey=True))
    assert not (tmp_path / "q").exists() or not any((tmp_path / "q").iterdir())


@pytest.fixture(scope="module")
def ridged():
    """Sharp ridges 50 m high every 45 m along the strips (east-west), flown following the
    terrain at 100 m: over a valley the aircraft flies low, and the ridge beside it narrows
    the photos' reach across the strip."""
    from tests.test_terrain_promise import GY

    z = 50.0 * np.maximum(0.0, np.cos(2 * np.pi * GY / 45.0)) ** 10 + 300.0
    dem = Dem.from_array(z, (RES, 0, X0, 0, -RES, Y0), CRS.from_epsg(EPSG).to_wkt())
    setup = ImagingSetup(CameraDatabase.load().get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5, long_side="across")
    # no position error: with one the fit on these ridges stops 0.03 % short of the promise, and says so
    settings = PlanSettings(
        height_m=100,
        dem=dem,
        terrain="follow",
        long_side="across",
        endurance_min=ONE_FLIGHT,
        azimuth_deg=90.0,
        position_error_m=0.0,
    )
    return plan_survey(AREA, setup, settings), z


@pytest.mark.slow
def test_only_the_strip_pairs_that_need_it_are_closer(ridged):
    plan, z = ridged
    st = plan.stations
    # each strip's offset across the strips (north, for east-west strips), from its stations
    strips = np.unique(st.strip)
    across = np.array([np.median(st.y[st.strip == k]) for k in strips])
    gaps = np.diff(np.sort(across))
    spacing = float(plan.figures.line_spacing_m) * plan.area.scale_factor
    closer = gaps < spacing * (1 - 1e-3)
    assert 0 < closer.sum() < len(gaps), (gaps.round(2), spacing)
    assert np.allclose(gaps[~closer], spacing, atol=0.01)
    assert any("flown closer" in n for n in plan.notes)
    # the promise in the frames counted independently: every ground point projected into every
    # image; the planner's in the frames is its promise in sight and the share hidden together
    share = promise_by_projection(plan, Grid(z, X0, Y0, RES, RES))
    cov = plan.coverage
    assert share >= 0.999 and cov.promised + (cov.hidden or 0.0) == pytest.approx(1.0, abs=1e-6), (share, cov)


@pytest.mark.slow
def test_the_ridges_hide_their_valleys_as_an_independent_counter_sees(ridged, tmp_path):
    """Ridges 50 m high every 45 m hide the floor of the valleys between them from the
    cameras of the neighbouring strips: tests/los.py, its own line of sight, counts what the
    written stations see on the DEM written out, and the planner's promise in sight and its
    hidden share agree with it, within what the planner's 2 m cells make of hidden bands a
    few metres wide every 45 m (its count on cells of 1 m and of 2 m differs by 1.3 points)."""
    import rasterio
    from rasterio.transform import from_origin

    from tests import los

    plan, z = ridged
    dem = tmp_path / "ridges.tif"
    with rasterio.open(
        dem,
        "w",
        driver="GTiff",
        width=z.shape[1],
        height=z.shape[0],
        count=1,
        dtype="float64",
        crs=f"EPSG:{EPSG}",
        transform=from_origin(X0, Y0, RES, RES),
    ) as out:
        out.write(z, 1)
    area = tmp_path / "area.geojson"
    area.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": shapely.geometry.mapping(AREA.wgs84)}))
    write_outputs(plan, tmp_path / "plan", ["gpkg"])
    count = los.count(tmp_path / "plan" / "test.gpkg", dem, area, cell_m=1.0)
    cov = plan.coverage
    assert count.hidden > 0.05  # the control: the ridges do hide ground
    assert abs(cov.promised - count.promised_sight) < 0.01, (cov.promised, count.promised_sight)
    assert abs(cov.hidden - count.hidden) < 0.01, (cov.hidden, count.hidden)


@pytest.mark.slow
def test_the_ray_cast_meets_each_crest(ridged):
    """A ray that passes a crest narrower than a DEM cell between two of its march's samples
    would land on the ground beyond it: the march steps a quarter cell, and the footprints
    equal tests/raycast.py's (which steps a quarter cell too) everywhere; at one cell a step,
    112 of 377 footprints here differed by more than 1 %."""
    from flightplan_gis.planning.ground_promise import ground_footprints

    plan, z = ridged
    ours = ground_footprints(plan, edge=9)
    theirs = plan_footprints(plan, Grid(z, X0, Y0, RES, RES))
    off = shapely.area(shapely.symmetric_difference(ours, theirs)) / shapely.area(theirs)
    assert off.max() < 1e-3, off.max()
