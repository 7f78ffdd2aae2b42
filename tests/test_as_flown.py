"""The promise as flown: every mission file, executed the way its flight software executes it
(``flightplan_gis.flown``, which reads only the written file), keeps the promise on the photos
it takes, each photo up to the plan's position error off.

The photos' footprints are drawn here from the camera's sensor, lens and each photo's height and
heading, and counted by ``tests.independent.promise_share``: neither is the planner's code, nor
the photo check's. A photo's strip is found from where it lies (its offset across its pass's
direction, or from a corridor's centreline), not from the plan.
"""

from __future__ import annotations

import json
import math
import re
import zipfile
from dataclasses import replace

import numpy as np
import pytest
import shapely
from pyproj import Proj, Transformer

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import MissionOptions
from flightplan_gis.flown import air_of, fly_file
from flightplan_gis.flown.program import Air
from flightplan_gis.flown.readers import read_plan
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.conftest import SAMPLES
from tests.helpers import area_from_metres
from tests.independent import promise_share

SUFFIXES = (".plan", ".waypoints", "_litchi.csv", "_wpml.kmz")


def footprints(plan, flown_list, epsg: int, slack: float):
    """Each photo's nadir footprint (UTM polygons), ``slack`` smaller on every side: the image's
    long side across the aircraft's heading, its size the sensor over the focal length times the
    height (ground metres, times the grid's scale factor), turned by the heading less the grid
    convergence; and each photo's grid heading and position."""
    cam, f = plan.setup.camera, plan.setup.focal_mm
    to_utm = Transformer.from_crs(4326, epsg, always_xy=True)
    proj = Proj(f"EPSG:{epsg}")
    polys, headings, xs, ys = [], [], [], []
    for fl in flown_list:
        if not len(fl):
            continue
        x, y = to_utm.transform(fl.lon, fl.lat)
        fac = proj.get_factors(fl.lon, fl.lat)
        k = np.asarray(fac.meridional_scale)
        grid = (np.asarray(fl.heading_deg) - np.asarray(fac.meridian_convergence)) % 360.0
        h = np.asarray(fl.alt_rel_m)
        half_along = 0.5 * h * cam.sensor_height_mm / f * k - slack * k  # along the aircraft: the short side
        half_across = 0.5 * h * cam.sensor_width_mm / f * k - slack * k
        a = np.radians(grid)
        s, c = np.sin(a), np.cos(a)
        for i in range(len(x)):
            u, v = (s[i], c[i]), (c[i], -s[i])  # along, across (to the right)
            corners = [
                (
                    x[i] + du * half_along[i] * u[0] + dv * half_across[i] * v[0],
                    y[i] + du * half_along[i] * u[1] + dv * half_across[i] * v[1],
                )
                for du, dv in ((1, 1), (1, -1), (-1, -1), (-1, 1))
            ]
            polys.append(shapely.Polygon(corners))
        headings.append(grid)
        xs.append(np.asarray(x))
        ys.append(np.asarray(y))
    return np.array(polys, dtype=object), np.concatenate(headings), np.concatenate(xs), np.concatenate(ys)


def track_of(x, y):
    """Each photo's grid track, from the shorter of its legs to the photos before and after it
    (along a strip they are a base long, the turns' longer)."""
    dx, dy = np.diff(x), np.diff(y)
    ang, length = np.degrees(np.arctan2(dx, dy)) % 360.0, np.hypot(dx, dy)
    before = np.concatenate([[np.inf], length])
    after = np.concatenate([length, [np.inf]])
    return np.where(after <= before, np.concatenate([ang, ang[-1:]]), np.concatenate([ang[:1], ang]))


def strips_by_offset(x, y, spacing: float, centreline=None):
    """Strip and pass labels from where the photos lie: a pass per track direction (mod 180,
    within 45 degrees), a strip per offset across it (or from the corridor's centreline),
    offsets more than a third of the spacing apart starting a new one."""
    d = track_of(x, y) % 180.0
    # a photo alone on its line (a single shot) has only transits to the photos beside it: it
    # takes the track of the nearest photo in a run (its legs a base, the median's order)
    leg = np.hypot(np.diff(x), np.diff(y))
    near = np.minimum(np.concatenate([[np.inf], leg]), np.concatenate([leg, [np.inf]]))
    alone = near > 3.0 * np.median(near)
    if alone.any() and not alone.all():
        runs = np.flatnonzero(~alone)
        for i in np.flatnonzero(alone):
            d[i] = d[runs[np.argmin(np.abs(runs - i))]]
    first = d[0]
    passes = np.where(np.abs((d - first + 90.0) % 180.0 - 90.0) < 45.0, 1, 2)
    if centreline is not None:  # a corridor's legs are one pass, each strip an offset line
        passes[:] = 1
    strips = np.zeros(len(x), dtype=int)
    label = 0
    for p in (1, 2):
        sel = np.flatnonzero(passes == p)
        if not len(sel):
            continue
        if centreline is not None:  # each run (photos in sequence) at its median offset
            off = np.array([_signed_offset(centreline, x[i], y[i]) for i in sel])
            gap = np.hypot(np.diff(x[sel]), np.diff(y[sel]))
            run = np.concatenate([[0], np.cumsum(gap > 3.0 * np.median(gap))])
            off = np.array([np.median(off[run == r]) for r in run])
        else:
            a = math.radians(float(np.median(d[sel])))
            off = -x[sel] * math.cos(a) + y[sel] * math.sin(a)
        order = np.argsort(off)
        new = np.concatenate([[True], np.diff(off[order]) > spacing / 3.0])
        strips[sel[order]] = label + np.cumsum(new)
        label = int(strips[sel].max())
    return strips, passes


def _signed_offset(line, x, y) -> float:
    p = shapely.Point(x, y)
    t = line.project(p)
    a, b = line.interpolate(max(0.0, t - 1.0)), line.interpolate(min(line.length, t + 1.0))
    side = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x)
    return math.copysign(line.distance(p), side)


def written_missions(plan, folder, firmware="px4", formats=None):
    """The plan's mission files by format, written by the command line's writer."""
    if formats is None:
        formats = ["qgc", "wpl", "litchi"] + (["wpml"] if plan.setup.camera.dji_payload else [])
    files = write_outputs(plan, folder, formats, mission=MissionOptions(firmware=firmware))
    return {
        suf: sorted(f for f in files if f.name.endswith(suf))
        for suf in SUFFIXES
        if any(f.name.endswith(suf) for f in files)
    }


def camera_air(plan, file_speed_ms):
    """The air a mission meets, its camera held to its trigger interval (a photo due sooner
    after the last is not taken): the plan's wind (``flown.air_of``), or in calm air each
    leg at its commanded speed."""
    air = air_of(plan, file_speed_ms)
    if air is not None:
        return air
    speed = float(file_speed_ms or plan.speed_ms)
    return Air(lambda track: np.full(np.shape(track), speed), None, float(plan.setup.epoch_s))


def flown_share(plan, files, slack=None, centreline=None, accept_m=None, points=40_000):
    """The share of the area that keeps the promise on the photos ``files`` take."""
    e = plan.settings.position_error_m if slack is None else slack
    flown = [fly_file(f, accept_m=accept_m, air_for=lambda v: camera_air(plan, v)) for f in files]
    fps, heading, x, y = footprints(plan, flown, plan.area.utm_epsg, e)
    spacing = float(plan.figures.line_spacing_m)
    strips, passes = strips_by_offset(x, y, spacing, centreline)
    share, _ = promise_share(plan.area.utm, fps, strips, passes, plan.setup.forward, plan.setup.side, points)
    return share, sum(len(f) for f in flown)


@pytest.fixture(scope="module")
def cams(db):
    return {"p4rtk": db.get("DJI Phantom 4 RTK"), "m3e": db.get("DJI Mavic 3 Enterprise")}


def _setup(cam, side):
    return ImagingSetup(cam, cam.focal_mm[0], epoch_s=cam.default_interval_s, long_side=side)


SAMPLE_CASES = [
    ("paddock_with_dam.geojson", "p4rtk", "across"),
    ("paddock_with_dam.geojson", "m3e", "along"),
    ("quarry_l_shape.geojson", "m3e", "across"),
    ("quarry_l_shape.geojson", "p4rtk", "along"),
    ("football_field.geojson", "m3e", "across"),
]


@pytest.mark.slow
@pytest.mark.parametrize("name,cam,side", SAMPLE_CASES)
def test_every_format_keeps_the_promise_as_flown_on_the_samples(name, cam, side, cams, tmp_path):
    plan = plan_survey(SurveyArea.read(SAMPLES / name), _setup(cams[cam], side), PlanSettings(height_m=100))
    assert plan.coverage.promised == 1.0
    assert_kept_as_flown(plan, tmp_path)


def assert_kept_as_flown(plan, folder, centreline=None):
    """Every mission format, PX4's and ArduPilot's ``.plan`` both, keeps the promise on the
    photos it takes as flown, with at most two photos more a segment than the plan's
    (``centreline``: a corridor's, UTM, its photos' strips found from it)."""
    for fw in ("px4", "ardupilot"):
        by = written_missions(plan, folder / fw, fw, None if fw == "px4" else ["qgc"])
        for suf, files in by.items():
            share, photos = flown_share(plan, files, centreline=centreline)
            assert share >= 0.999, (fw, suf, share)
            assert plan.images <= photos <= plan.images + 2 * len(plan.segments) + 2, (fw, suf, photos)


def _random_area(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 9))
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(150, 450, n)
    outer = shapely.Polygon(np.column_stack([r * np.cos(ang), r * np.sin(ang)])).buffer(0)
    hole = shapely.Point(rng.uniform(-40, 40), rng.uniform(-40, 40)).buffer(rng.uniform(20, 50))
    return area_from_metres(outer.difference(hole), f"random{seed}")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [3, 11, 29])
def test_random_areas_keep_the_promise_as_flown(seed, cams, tmp_path):
    plan = plan_survey(_random_area(seed), _setup(cams["m3e"], "across"), PlanSettings(height_m=80))
    by = written_missions(plan, tmp_path)
    for suf, files in by.items():
        share, _ = flown_share(plan, files)
        assert share >= 0.999, (suf, share)


def test_a_corridor_keeps_the_promise_as_flown(cams, tmp_path):
    from flightplan_gis.corridor import corridor_area, read_centreline

    line, name, _ = read_centreline(SAMPLES / "road_centreline.geojson")
    area, cor = corridor_area(line, 80.0, name)
    plan = plan_survey(area, _setup(cams["m3e"], "across"), PlanSettings(height_m=80, corridor=cor))
    to_utm = Transformer.from_crs(4326, area.utm_epsg, always_xy=True)
    centre = shapely.LineString(np.column_stack(to_utm.transform(*np.asarray(line.coords).T)))
    by = written_missions(plan, tmp_path)
    for suf, files in by.items():
        share, _ = flown_share(plan, files, centreline=centre)
        assert share >= 0.999, (suf, share)


@pytest.mark.slow
@pytest.mark.parametrize("accept", [0.0, 0.7, 2.0, 10.0])
def test_any_acceptance_radius_up_to_the_overrun_keeps_it(accept, cams, tmp_path):
    """ArduPilot's Copter counts a waypoint reached within WPNAV_RADIUS (2 m by default; it
    ignores param 2): any radius up to the 2 m overrun keeps the promise. PX4 takes each
    waypoint's param 2 (2 m as written) over NAV_ACC_RAD (10 m by default): it keeps it with
    any NAV_ACC_RAD."""
    plan = plan_survey(
        SurveyArea.read(SAMPLES / "quarry_l_shape.geojson"), _setup(cams["p4rtk"], "across"), PlanSettings(height_m=100)
    )
    for fw in ("px4", "ardupilot") if accept <= 2.0 else ("px4",):
        files = written_missions(plan, tmp_path / fw, fw, ["qgc"])[".plan"]
        share, _ = flown_share(plan, files, accept_m=accept)
        assert share >= 0.999, (fw, accept, share)


# --- mutations: each one the missions were fixed for fails the count -----------------------


@pytest.fixture(scope="module")
def along_plan(cams):
    """The Phantom 4 RTK's: its 0.1 m position error leaves the runs' ends no other slack (at
    the azimuth flight time alone chooses)."""
    return plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"),
        _setup(cams["p4rtk"], "along"),
        PlanSettings(height_m=100, outside_weight=0.0),
    )


def _mutate_plan_file(path, change):
    doc = json.loads(path.read_text())
    for it in doc["mission"]["items"]:
        change(it)
    path.write_text(json.dumps(doc))


@pytest.fixture(scope="module")
def wpml_plan(cams):
    """A plan DJI Pilot 2 flies (the Mavic 3 Enterprise's)."""
    return plan_survey(
        SurveyArea.read(SAMPLES / "football_field.geojson"), _setup(cams["m3e"], "along"), PlanSettings(height_m=40)
    )


@pytest.mark.parametrize("tag", ["actionGroupEndIndex", "actionTriggerParam", "index", "executeHeight"])
def test_a_wpml_file_without_an_element_the_aircraft_needs_is_said(wpml_plan, tag, tmp_path):
    """A DJI WPML mission missing one of the elements its waypoints or photo groups are flown
    by is the project's one-line input error naming the file and the element, not a bare
    TypeError."""
    f = written_missions(wpml_plan, tmp_path, formats=["wpml"])["_wpml.kmz"][0]
    with zipfile.ZipFile(f) as z:
        files = {n: z.read(n) for n in z.namelist()}
    wpml, n = re.subn(rf"<wpml:{tag}>[^<]*</wpml:{tag}>".encode(), b"", files["wpmz/waylines.wpml"])
    assert n > 0
    files["wpmz/waylines.wpml"] = wpml
    with zipfile.ZipFile(f, "w") as z:
        for name, data in files.items():
            z.writestr(name, data)
    with pytest.raises(InputError) as e:
        fly_file(f)
    message = str(e.value)
    assert f"wpml:{tag}" in message and f.name in message and "\n" not in message


@pytest.mark.slow
def test_dropping_the_exit_photo_breaks_the_promise(along_plan, tmp_path):
    f = written_missions(along_plan, tmp_path, "px4", ["qgc"])[".plan"][0]
    assert flown_share(along_plan, [f])[0] >= 0.999

    def no_exit(it):
        if it["command"] == 206 and it["params"][0] == 0:
            it["params"][2] = 0

    _mutate_plan_file(f, no_exit)
    assert flown_share(along_plan, [f])[0] < 0.999  # below the bar every mission is held to


def test_a_trigger_distance_rounded_up_breaks_the_promise(along_plan, tmp_path):
    f = written_missions(along_plan, tmp_path, "px4", ["qgc"])[".plan"][0]
    base = float(along_plan.figures.base_m)

    def rounded_up(it):
        if it["command"] == 206 and it["params"][0] > 0:
            assert it["params"][0] < base  # as written: below the base
            it["params"][0] = math.ceil(base * 10) / 10 + 0.1

    _mutate_plan_file(f, rounded_up)
    assert flown_share(along_plan, [f])[0] < 0.99


@pytest.mark.slow
def test_dropping_the_heading_breaks_the_promise(along_plan, tmp_path):
    """The sensor's long side along the strip needs the aircraft turned 90 degrees to its track:
    without the yaw (param 4 for PX4, CONDITION_YAW for ArduPilot) it faces its path."""
    for fw in ("px4", "ardupilot"):
        f = written_missions(along_plan, tmp_path / fw, fw, ["qgc"])[".plan"][0]
        assert flown_share(along_plan, [f])[0] >= 0.999

        def no_yaw(it):
            if it["command"] == 16:
                it["params"][3] = None

        doc = json.loads(f.read_text())
        doc["mission"]["items"] = [it for it in doc["mission"]["items"] if it["command"] != 115]
        f.write_text(json.dumps(doc))
        _mutate_plan_file(f, no_yaw)
        assert flown_share(along_plan, [f])[0] < 0.9, fw


def test_the_written_trigger_distance_leaves_room_for_the_trigger_checks(along_plan, tmp_path):
    """PX4's camera_trigger checks the distance every 50 ms, and each photo resets the count where
    it was taken: the distance written is the base less what the aircraft flies in 50 ms, and the
    speed is slowed so that the trigger interval still passes between two photos."""
    f = written_missions(along_plan, tmp_path, "px4", ["qgc"])[".plan"][0]
    m = read_plan(f)
    d = [a.value for s in m.steps for a in s.actions if a.camera.value == "distance" and a.value > 0]
    base = float(along_plan.figures.base_m)
    assert d and all(v <= base - m.speed_ms * 0.05 + 1e-6 for v in d)
    # every leg flown with the trigger on, at its own speed (a line end's closer base slower)
    on, legs = 0.0, []
    for a, b in zip(m.steps[:-1], m.steps[1:]):
        for act in a.actions:
            if act.camera.value == "distance":
                on = act.value
        if on > 0:
            legs.append(on / (m.speed_ms if b.speed_ms is None else b.speed_ms))
    assert len(legs) > len(d) and min(legs) >= along_plan.setup.epoch_s - 1e-3
    assert m.speed_ms <= along_plan.speed_ms


def test_the_position_error_is_kept_and_said(cams):
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    exact = plan_survey(area, _setup(cams["m3e"], "across"), PlanSettings(height_m=100, position_error_m=0.0))
    default = plan_survey(area, _setup(cams["m3e"], "across"), PlanSettings(height_m=100))
    rtk = plan_survey(area, _setup(cams["p4rtk"], "across"), PlanSettings(height_m=100))
    assert default.settings.position_error_m == 1.5  # a standalone GNSS's: DJI's ±1.5 m hovering accuracy
    assert rtk.settings.position_error_m == 0.1  # the Phantom 4 RTK's RTK hovering accuracy, ±0.1 m
    assert any("1.5 m from its station" in n for n in default.summary().notes)
    # 80 % forward: 5 images of a strip in the footprint's length less twice the error
    along = float(exact.figures.footprint_along_m)
    assert float(default.figures.base_m) == pytest.approx((along - 3.0) / 5, rel=1e-9)
    assert float(exact.figures.base_m) == pytest.approx(along / 5, rel=1e-9)
    assert default.images >= exact.images


@pytest.mark.slow
def test_without_the_slack_a_small_error_breaks_the_promise(cams, tmp_path):
    """The issue's finding: at exactly 80 % forward a plan with no slack loses the promise to
    footprints 10 cm short on every side; with the position error in the plan it keeps it.
    Litchi flies the distances exactly (no slack of its own from trigger checks)."""
    area = SurveyArea.read(SAMPLES / "quarry_l_shape.geojson")
    # the lattice's ends (drawn in, the ends' closer photos see the edges with some slack of their own)
    lattice = PlanSettings(height_m=100, dense_ends=False)
    exact = plan_survey(area, _setup(cams["p4rtk"], "across"), replace(lattice, position_error_m=0.0))
    files = written_missions(exact, tmp_path / "exact", "px4", ["litchi"])["_litchi.csv"]
    assert flown_share(exact, files, slack=0.0)[0] >= 0.999
    assert flown_share(exact, files, slack=0.1)[0] < 0.999
    kept = plan_survey(area, _setup(cams["p4rtk"], "across"), replace(lattice, position_error_m=0.1))
    files = written_missions(kept, tmp_path / "kept", "px4", ["litchi"])["_litchi.csv"]
    assert flown_share(kept, files, slack=0.1)[0] >= 0.999


@pytest.mark.slow
def test_a_plan_over_a_dem_keeps_it_as_flown(hill_plans, tmp_path):
    """Over the hill in both terrain modes, counted by the photo check's counter over the DEM
    (the footprints cast onto the ground)."""
    from flightplan_gis.flown import as_flown

    for mode, plan in hill_plans.items():
        files = write_outputs(plan, tmp_path / mode, ["qgc"], mission=MissionOptions(alt_frame="amsl"))
        r = as_flown(plan, files, "qgc")
        assert r.promised >= 0.999, (mode, r)


def test_qgroundcontrols_survey_item_flies_its_stored_items(cams, tmp_path):
    """QGroundControl flies a Survey item's stored items until the survey is edited: the same
    photos as the plain waypoints."""
    plan = plan_survey(  # one trigger distance, as QGC's survey holds (the command line plans so for it)
        SurveyArea.read(SAMPLES / "quarry_l_shape.geojson"),
        _setup(cams["p4rtk"], "across"),
        PlanSettings(height_m=100, dense_ends=False),
    )
    plain = write_outputs(plan, tmp_path / "plain", ["qgc"])
    survey = write_outputs(plan, tmp_path / "survey", ["qgc"], mission=MissionOptions(qgc_survey=True))
    assert json.loads(survey[0].read_text())["mission"]["items"][2]["type"] == "ComplexItem"
    a, b = fly_file(plain[0]), fly_file(survey[0])
    assert len(a) == len(b) > plan.images
    assert np.allclose(a.lon, b.lon) and np.allclose(a.lat, b.lat)
    assert flown_share(plan, survey)[0] >= 0.999


def test_the_simulator_reads_only_the_files():
    """flightplan_gis.flown's reading and flying import nothing of the planner or the writers:
    a mission is judged by what is in its file (read from the modules' import statements)."""
    import ast

    from tests.conftest import ROOT

    for name in ("program.py", "readers.py", "terrain_grid.py"):
        tree = ast.parse((ROOT / "flightplan_gis" / "flown" / name).read_text())
        used = {
            n.module
            for n in ast.walk(tree)
            if isinstance(n, ast.ImportFrom)
            and n.level > 0
            or (isinstance(n, ast.ImportFrom) and "flightplan_gis" in (n.module or ""))
        }
        assert used <= {"errors", "program", "terrain_grid", None}, (name, used)


def test_the_summary_says_what_a_camera_held_to_its_interval_for_every_photo_keeps(cams, tmp_path):
    """PX4 flies a run's trigger distance a little short of the base (its checks come late), so
    the run's last photo, asked for at its last station, comes a fraction of a second after
    the trigger's last. A camera that takes no photo sooner than its interval after the last
    takes fewer photos, and the summary says how many and what they keep: as counted here,
    independently (tests/independent.py), on the photos such a camera takes."""
    from flightplan_gis.flown import as_flown, camera_held
    from flightplan_gis.summary_text import as_flown_lines

    plan = plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"), _setup(cams["m3e"], "along"), PlanSettings(height_m=100)
    )
    files = written_missions(plan, tmp_path, "px4", ["qgc"])[".plan"]
    r = as_flown(plan, files, "QGroundControl .plan (PX4)")
    assert r.held_photos is not None and r.held_promised is not None
    held = [fly_file(f, air_for=lambda v: camera_held(plan, v)) for f in files]
    assert r.held_photos == sum(len(f) for f in held) < r.photos
    fps, _, x, y = footprints(plan, held, plan.area.utm_epsg, plan.settings.position_error_m)
    strips, passes = strips_by_offset(x, y, float(plan.figures.line_spacing_m))
    share, _ = promise_share(plan.area.utm, fps, strips, passes, plan.setup.forward, plan.setup.side, 40_000)
    assert abs(share - r.held_promised) <= 0.003, (share, r.held_promised)
    assert share < r.promised  # here the run ends lose it
    line = as_flown_lines([r])[0]
    assert f"takes {r.held_photos}, and they keep it on" in line and "2 s after the last" in line


@pytest.mark.slow
@pytest.mark.parametrize("case", ["quarry", "random 29"])
def test_every_format_leaves_no_ground_short_as_flown_counted_exactly(case, cams, tmp_path):
    """The photos each mission takes as flown, counted face by face
    (``tests.independent.shortfall``), not at grid points: no ground of the area short of
    the promise, each photo the position error off (its footprint that much smaller), but
    faces thinner than a centimetre (the quarry's Litchi photos, their places and headings
    rounded as its CSV writes them, leave a 3 mm sliver along an edge where the position
    error's room is used up)."""
    from tests.independent import shortfall

    if case == "quarry":
        plan = plan_survey(
            SurveyArea.read(SAMPLES / "quarry_l_shape.geojson"),
            _setup(cams["p4rtk"], "along"),
            PlanSettings(height_m=100),
        )
    else:
        plan = plan_survey(_random_area(29), _setup(cams["m3e"], "across"), PlanSettings(height_m=80))
    e = plan.settings.position_error_m
    for fw in ("px4", "ardupilot"):
        by = written_missions(plan, tmp_path / fw, fw, None if fw == "px4" else ["qgc"])
        for suf, files in by.items():
            flown = [fly_file(f, air_for=lambda v: camera_air(plan, v)) for f in files]
            fps, _, x, y = footprints(plan, flown, plan.area.utm_epsg, e)
            strips, passes = strips_by_offset(x, y, float(plan.figures.line_spacing_m))
            short, gaps = shortfall(
                plan.area.utm, fps, strips, passes, plan.setup.forward, plan.setup.side, thinnest_m=0.01
            )
            assert short == 0.0, (fw, suf, short, gaps.wkt[:200])
