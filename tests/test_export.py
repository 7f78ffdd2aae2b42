"""Every output format read back by a real reader; counts, order and coordinates match the plan."""

import csv
import json
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pyogrio
import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import ExportError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import LayerOptions, MissionOptions
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.conftest import SAMPLES

ALL = ["kml", "kmz", "gpkg", "csv", "qgc", "wpl", "litchi", "wpml"]  # DJI Fly's: tests/test_djifly.py
NOT_DJI = [f for f in ALL if f != "wpml"]  # the Canon flies no DJI WPML mission


@pytest.fixture(scope="module")
def plans(db):
    out = {}
    for name in ("football_field", "paddock_with_dam"):
        area = SurveyArea.read(SAMPLES / f"{name}.kml")
        # the lattice's ends: one segment a line, switched on and off once (a line's runs at
        # several bases, joined in the missions, have tests of their own: tests/test_joined_runs.py)
        settings = PlanSettings(height_m=30, dense_ends=False)
        out[name] = plan_survey(area, ImagingSetup(db.get("Canon EOS 6D"), 24), settings)
    return out


@pytest.fixture(scope="module")
def written(plans, tmp_path_factory, db):
    """Every format of the two samples: WPML with the DJI camera it needs, the rest with the
    thesis's Canon."""
    res = {}
    for name, plan in plans.items():
        d = tmp_path_factory.mktemp(name)
        res[name] = (plan, d, write_outputs(plan, d, NOT_DJI))
        dji = plan_survey(plan.area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29), PlanSettings(height_m=30))
        res[name + "_dji"] = (dji, d, write_outputs(dji, d, ["wpml"]))
    return res


@pytest.mark.parametrize("name", ["football_field", "paddock_with_dam"])
def test_gpkg_layers_and_stations(written, name):
    plan, d, _ = written[name]
    f = d / f"{name}.gpkg"
    layers = {row[0] for row in pyogrio.list_layers(f)}
    assert {"survey_area", "flight_lines", "camera_stations", "footprints", "plan_summary"} <= layers
    st = pyogrio.read_dataframe(f, layer="camera_stations")
    assert len(st) == plan.images
    for col in ("seq", "strip", "flight", "lon", "lat", "height_agl_m", "alt_rel_home_m", "heading_deg", "gsd_cm"):
        assert col in st.columns
    assert np.allclose(st["lon"], plan.stations.lon, atol=1e-7) and np.allclose(st["lat"], plan.stations.lat, atol=1e-7)
    assert st.crs.to_epsg() == plan.area.utm_epsg
    fp = pyogrio.read_dataframe(f, layer="footprints")
    assert len(fp) == plan.images and list(fp["seq"]) == list(plan.stations.seq)
    summary = pyogrio.read_dataframe(f, layer="plan_summary")
    assert dict(zip(summary["key"], summary["value"]))["images"] == str(plan.images)


@pytest.mark.parametrize("name", ["football_field", "paddock_with_dam"])
def test_footprints_read_back_cover_the_area(written, name):
    """Rasterise the area on a 1 m grid and count the GeoPackage's footprints over each cell."""
    plan, d, _ = written[name]
    fp = pyogrio.read_dataframe(d / f"{name}.gpkg", layer="footprints")
    area = plan.area.utm
    minx, miny, maxx, maxy = area.bounds
    gx, gy = np.meshgrid(np.arange(minx + 0.5, maxx, 2.0), np.arange(miny + 0.5, maxy, 2.0))
    inside = shapely.contains_xy(area, gx, gy)
    px, py = gx[inside], gy[inside]
    tree = shapely.STRtree(fp.geometry.values)
    pts = shapely.points(px, py)
    pairs = tree.query(pts, predicate="within")
    counts = np.bincount(pairs[0], minlength=len(pts))
    assert (counts >= 2).all()


@pytest.mark.parametrize("ext", ["kml", "kmz"])
def test_kml_read_by_gdal(written, ext):
    plan, d, _ = written["football_field"]
    f = d / f"football_field.{ext}"
    layers = [row[0] for row in pyogrio.list_layers(f)]
    assert {"Survey area", "Flight lines", "Camera stations", "Footprints"} <= set(layers)
    st = pyogrio.read_dataframe(f, layer="Camera stations")
    assert len(st) == plan.images
    xy = shapely.get_coordinates(st.geometry.values, include_z=True)
    assert np.allclose(xy[:, 0], plan.stations.lon, atol=1e-7)
    assert np.allclose(xy[:, 1], plan.stations.lat, atol=1e-7)
    assert np.allclose(xy[:, 2], plan.height_m)
    assert len(pyogrio.read_dataframe(f, layer="Footprints")) == plan.images


def test_kml_styles_shared_and_modes(written):
    plan, d, _ = written["football_field"]
    root = ET.parse(d / "football_field.kml").getroot()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    doc = root.find("k:Document", ns)
    assert len(doc.findall("k:Style", ns)) == 6  # one a kind (area, lines, stations, footprints, no-fly, home)
    pts = root.findall(".//k:Folder[k:name='Camera stations']//k:Point", ns)
    assert len(pts) == plan.images
    assert len(root.findall(".//k:Point", ns)) == plan.images + 1  # and the home
    assert all(
        p.find("k:altitudeMode", ns).text == "relativeToGround" and p.find("k:extrude", ns).text == "1" for p in pts
    )
    assert "relativeToGround" in doc.find("k:description", ns).text


def _runs(commands):
    """(command, param 1, param 3) rows -> the positions (among the waypoints, command 16) of
    each photo run's first and last waypoint: the one before a trigger on (206, param 1 > 0)
    and the one before the trigger off (206, param 1 = 0, one last photo: param 3 = 1). A new
    distance while the trigger is on (a line's run going on at another base) goes on with it."""
    n, runs, start = -1, [], None
    for c, p1, p3 in commands:
        if c == 16:
            n += 1
        elif c == 206 and p1 > 0:
            start = n if start is None else start
            assert p3 == 1  # the first photo at once
        elif c == 206:
            assert p3 == 1 and start is not None  # the run's last photo
            runs.append((start, n))
            start = None
    return runs


def _check_run_waypoints(plan, lat, lon):
    """The runs' first waypoints at their first stations; their last at most the overrun (2 m)
    past their last stations, along the run (pyproj geodesics)."""
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    st = plan.stations
    first = [s.first for s in plan.segments]
    last = [s.last for s in plan.segments]
    assert np.allclose([a for a, _ in lat], st.lat[first], atol=1e-7)
    assert np.allclose([a for a, _ in lon], st.lon[first], atol=1e-7)
    _, _, d = geod.inv(st.lon[last], st.lat[last], np.array([b for _, b in lon]), np.array([b for _, b in lat]))
    assert np.all(np.asarray(d) <= 2.0 + 1e-3) and np.all(np.asarray(d) >= 0.5)


def test_wpl_by_pymavlink(written):
    from pymavlink import mavwp

    plan, d, _ = written["paddock_with_dam"]
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(d / "paddock_with_dam.waypoints"))
    wps = [loader.wp(i) for i in range(n)]
    assert wps[0].seq == 0 and wps[0].frame == 0  # home row
    nav = [w for w in wps[1:] if w.command == 16]
    runs = _runs([(w.command, w.param1, w.param3) for w in wps[1:]])
    assert len(runs) == len(plan.segments)
    _check_run_waypoints(
        plan, [(nav[a].x, nav[b].x) for a, b in runs], [(nav[a].y, nav[b].y) for a, b in runs]
    )  # x is latitude
    assert all(w.frame == 3 for w in nav)
    trig = [w for w in wps if w.command == 206]
    # the base less what the aircraft flies between two of ArduPilot's trigger checks (50 Hz)
    speed = next(w.param2 for w in wps if w.command == 178)
    base = float(plan.figures.base_m)
    assert base - speed / 50 - 1e-3 <= trig[0].param1 <= base - speed / 50 and trig[1].param1 == 0
    for line in (d / "paddock_with_dam.waypoints").read_text().splitlines()[1:]:
        assert len(line.split("\t")) == 12


def test_qgc_plan_loading_rules(written):
    plan, d, _ = written["paddock_with_dam"]
    doc = json.loads((d / "paddock_with_dam.plan").read_text())
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    m = doc["mission"]
    assert m["version"] == 2 and len(m["plannedHomePosition"]) == 3
    items = m["items"]
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))
    for it in items:
        assert it["type"] == "SimpleItem" and len(it["params"]) == 7
        assert it["frame"] in (2, 3)
        if it["command"] in (16, 22):
            assert it["frame"] == 3 and it["AltitudeMode"] == 1 and it["Altitude"] == it["params"][6]
    nav = [it for it in items if it["command"] == 16]
    runs = _runs([(it["command"], it["params"][0], it["params"][2]) for it in items])
    assert len(runs) == len(plan.segments)
    _check_run_waypoints(
        plan,
        [(nav[a]["params"][4], nav[b]["params"][4]) for a, b in runs],
        [(nav[a]["params"][5], nav[b]["params"][5]) for a, b in runs],
    )
    assert all(it["params"][1] == 2.0 for it in nav)  # PX4's acceptance radius (param 2), not NAV_ACC_RAD's 10 m
    assert items[-1]["command"] == 20
    # stations triggered: sum over segments of segment length / base + 1 equals the images
    base = float(plan.figures.base_m)
    total = sum(round(np.hypot(s.end[0] - s.start[0], s.end[1] - s.start[1]) / base) + 1 for s in plan.segments)
    assert total == plan.images


def test_litchi_columns(written):
    plan, d, _ = written["football_field"]
    rows = list(csv.reader(Path(d / "football_field_litchi.csv").read_text().splitlines()))
    assert len(rows[0]) == 46 and all(len(r) == 46 for r in rows)
    assert rows[0][0] == "latitude" and rows[0][-1] == "photo_distinterval"
    # a waypoint at each run's first and last station, one for a run of one station
    assert len(rows) - 1 == sum(1 if s.first == s.last else 2 for s in plan.segments) <= 99
    first = 1 if plan.segments[0].first == plan.segments[0].last else 0
    assert rows[1][-1] == "-1" and rows[1][8] == "1" if first else True  # a run of one: one photo
    k = 1 + first
    base = float(plan.figures.base_m)
    assert base - 1e-3 <= float(rows[k][-1]) <= base and rows[k + 1][-1] == "-1"  # the base, rounded down
    assert rows[k + 1][8] == "1"  # the run's last photo: take photo (action type 1)


def test_litchi_splits_over_99_waypoints(plans, tmp_path):
    plan = plans["paddock_with_dam"]
    files = write_outputs(plan, tmp_path, ["litchi"])
    n_wp = sum(1 if s.first == s.last else 2 for s in plan.segments)
    if n_wp > 99:
        assert len(files) > 1
    total = sum(len(Path(f).read_text().splitlines()) - 1 for f in files)
    assert total == n_wp and all(len(Path(f).read_text().splitlines()) - 1 <= 99 for f in files)


def test_wpml_kmz(written):
    plan, d, _ = written["football_field_dji"]
    with zipfile.ZipFile(d / "football_field_wpml.kmz") as z:
        assert sorted(z.namelist()) == ["wpmz/template.kml", "wpmz/waylines.wpml"]
        root = ET.fromstring(z.read("wpmz/waylines.wpml"))
    ns = {"k": "http://www.opengis.net/kml/2.2", "wpml": "http://www.dji.com/wpmz/1.0.2"}
    pms = root.findall(".//k:Placemark", ns)
    # each run approached along its line, then its first and last station (a run of one: its station)
    single = sum(s.first == s.last for s in plan.segments)
    assert len(pms) == 3 * len(plan.segments) - single
    lonlat = [tuple(map(float, p.find("k:Point/k:coordinates", ns).text.split(","))) for p in pms]
    assert [int(p.find("wpml:index", ns).text) for p in pms] == list(range(len(pms)))
    assert root.find(".//wpml:executeHeightMode", ns).text == "relativeToStartPoint"
    ids = [int(e.text) for e in root.findall(".//wpml:actionGroupId", ns)]
    # a photo group a run of several stations, one last photo a run, the gimbal to nadir
    assert len(ids) == len(set(ids)) == 2 * len(plan.segments) - single + 1
    starts = [
        int(g.findtext("wpml:actionGroupStartIndex", namespaces=ns))
        for g in root.iter("{http://www.dji.com/wpmz/1.0.2}actionGroup")
        if g.findtext("wpml:actionTrigger/wpml:actionTriggerType", namespaces=ns) == "multipleDistance"
    ]
    firsts = [s.first for s in plan.segments if s.first != s.last]
    assert np.allclose([lonlat[i][0] for i in starts], plan.stations.lon[firsts], atol=1e-7)


def test_csv_station_list(written):
    plan, d, _ = written["football_field"]
    rows = list(csv.DictReader(Path(d / "football_field_stations.csv").read_text().splitlines()))
    assert list(rows[0])[:4] == ["seq", "lon", "lat", "height_m"]
    assert len(rows) == plan.images
    assert np.allclose([float(r["lon"]) for r in rows], plan.stations.lon, atol=1e-7)


def test_battery_split_writes_one_mission_a_flight(db, tmp_path):
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.kml")
    plan = plan_survey(area, ImagingSetup(db.get("Canon EOS 6D"), 24), PlanSettings(height_m=30, endurance_min=10))
    assert len(plan.flights) > 1
    files = write_outputs(plan, tmp_path, ["qgc", "wpl"])
    assert len(files) == 2 * len(plan.flights)
    first = json.loads((tmp_path / "paddock_with_dam_f2.plan").read_text())["mission"]["items"]
    nav = [it for it in first if it["command"] == 16]
    s2 = plan.stations.flight == 2
    start = _runs([(it["command"], it["params"][0], it["params"][2]) for it in first])[0][0]
    assert nav[start]["params"][4] == pytest.approx(plan.stations.lat[s2][0], abs=1e-7)  # resumes there


def test_unwritable_output_is_one_error(plans, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ExportError):
        write_outputs(plans["football_field"], blocker, ["csv"])


@pytest.fixture(scope="module")
def dji_plan(db):
    area = SurveyArea.read(SAMPLES / "football_field.kml")
    return plan_survey(area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29), PlanSettings(height_m=30))


def test_failed_run_leaves_no_partial_files(dji_plan, tmp_path, monkeypatch):
    from flightplan_gis.export import wpml

    def boom(*a, **k):
        raise ExportError("simulated failure")

    monkeypatch.setattr(wpml, "write", boom)
    (tmp_path / "keep.txt").write_text("old")
    with pytest.raises(ExportError):
        write_outputs(dji_plan, tmp_path, ALL)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_outputs_are_byte_identical_across_runs(dji_plan, tmp_path):
    a = write_outputs(dji_plan, tmp_path / "a", ALL)
    b = write_outputs(dji_plan, tmp_path / "b", ALL)
    assert len(a) == len(ALL)
    for x, y in zip(a, b):
        assert x.read_bytes() == y.read_bytes(), x.name


def test_turnaround_waypoints_in_missions(db, tmp_path):
    from pymavlink import mavwp

    area = SurveyArea.read(SAMPLES / "football_field.kml")
    plan = plan_survey(
        area,
        ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29),
        PlanSettings(height_m=30, turnaround_m=20, dense_ends=False),  # a segment a line
    )
    write_outputs(plan, tmp_path, ["wpl", "litchi", "wpml"])
    loader = mavwp.MAVWPLoader()
    loader.load(str(tmp_path / "football_field.waypoints"))
    nav = [loader.wp(i) for i in range(1, loader.count()) if loader.wp(i).command == 16]
    assert len(nav) == 4 * len(plan.segments)  # run-in, start, end, run-out
    trig = [loader.wp(i) for i in range(1, loader.count()) if loader.wp(i).command == 206]
    assert len(trig) == 2 * len(plan.segments)  # trigger only between start and end
    rows = list(csv.reader(Path(tmp_path / "football_field_litchi.csv").read_text().splitlines()))[1:]
    assert [r[-1] != "-1" for r in rows[:4]] == [False, True, False, False]
    with zipfile.ZipFile(tmp_path / "football_field_wpml.kmz") as z:
        root = ET.fromstring(z.read("wpmz/waylines.wpml"))
    ns = {"wpml": "http://www.dji.com/wpmz/1.0.2"}
    groups = [
        g
        for g in root.iter("{http://www.dji.com/wpmz/1.0.2}actionGroup")
        if g.findtext("wpml:actionTrigger/wpml:actionTriggerType", namespaces=ns) == "multipleDistance"
    ]
    starts = [int(g.findtext("wpml:actionGroupStartIndex", namespaces=ns)) for g in groups]
    ends = [int(g.findtext("wpml:actionGroupEndIndex", namespaces=ns)) for g in groups]
    assert starts[0] == 1 and ends[0] == 2  # the run-in waypoint 0 takes no photos


def test_gpkg_in_wgs84(plans, tmp_path):
    plan = plans["football_field"]
    write_outputs(plan, tmp_path, ["gpkg"], LayerOptions(crs="wgs84"))
    st = pyogrio.read_dataframe(tmp_path / "football_field.gpkg", layer="camera_stations")
    assert st.crs.to_epsg() == 4326
    xy = shapely.get_coordinates(st.geometry.values)
    assert np.allclose(xy[:, 0], plan.stations.lon, atol=1e-9) and np.allclose(xy[:, 1], plan.stations.lat, atol=1e-9)
    fp = pyogrio.read_dataframe(tmp_path / "football_field.gpkg", layer="footprints")
    assert fp.crs.to_epsg() == 4326 and fp.total_bounds[0] > 151


@pytest.mark.parametrize("side", ["along", "across"])
def test_missions_turn_the_aircraft_for_the_planned_sensor_side(side, tmp_path, db):
    """A drone's nadir image has its long side across the aircraft: flying forward lays it
    across the strip. A plan with the long side along the strip (its base and spacing
    computed so) must turn the aircraft 90 degrees to its track, in every mission format;
    checked against the geodesic bearing of each photo line (pyproj)."""
    from pyproj import Geod

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    p = plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.kml"),
        ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29, epoch_s=2.5),
        PlanSettings(gsd_m=0.02, long_side=side, dense_ends=False),  # a segment a line
    )
    write_outputs(p, tmp_path, ["qgc", "litchi", "wpml"])
    turn = 90.0 if side == "along" else 0.0
    geod = Geod(ellps="WGS84")
    items = json.loads((tmp_path / "paddock_with_dam.plan").read_text())["mission"]["items"]
    nav = [i for i in items if i["command"] == 16]
    yaws = [i for i in items if i["command"] == 115]
    runs = _runs([(i["command"], i["params"][0], i["params"][2]) for i in items])
    multi = [(a, b) for a, b in runs if b - a == 1]
    bearing = [
        geod.inv(nav[a]["params"][5], nav[a]["params"][4], nav[b]["params"][5], nav[b]["params"][4])[0] % 360
        for a, b in multi
    ]  # start and end of each photo line
    # PX4 rejects a mission with a CONDITION_YAW in it ("Mission rejected: unsupported command",
    # PX4-Autopilot's navigator FeasibilityChecker): its .plan turns the aircraft by param 4 alone
    assert not yaws
    if side == "across":
        assert all(i["params"][3] is None for i in nav)
    else:
        for (a, _), b in zip(multi, bearing):
            assert abs((nav[a]["params"][3] - (b + turn) + 180) % 360 - 180) < 0.05
        # ArduPilot: a CONDITION_YAW after each waypoint, the next leg's heading, after the
        # camera's command (ArduPilot holds the commands after a yaw)
        write_outputs(p, tmp_path / "ardupilot", ["qgc"], mission=MissionOptions(firmware="ardupilot"))
        items = json.loads((tmp_path / "ardupilot" / "paddock_with_dam.plan").read_text())["mission"]["items"]
        nav = [i for i in items if i["command"] == 16]
        yaws = [i for i in items if i["command"] == 115]
        assert len(yaws) == len(nav) - 1
        after = []
        for k, it in enumerate(items):
            if it["command"] == 16 and nav.index(it) in [a for a, _ in multi]:
                nxt = next(i for i in items[k + 1 :] if i["command"] in (115, 16))
                assert items[k + 1]["command"] == 206 and nxt["command"] == 115
                after.append(nxt["params"][0])
        for y, (a, _), b in zip(after, multi, bearing):
            assert abs((y - (b + turn) + 180) % 360 - 180) < 0.05
            assert abs((nav[a]["params"][3] - (b + turn) + 180) % 360 - 180) < 0.05
    rows = list(csv.reader((tmp_path / "paddock_with_dam_litchi.csv").read_text().splitlines()))[1:]
    on = [k for k, r in enumerate(rows) if r[-1] != "-1"]  # the runs' first waypoints (Litchi: no approach)
    heads = [float(rows[k][3]) for k in on]
    assert len(heads) == len(bearing)
    for h, b in zip(heads, bearing):
        assert abs((h - (b + turn) + 180) % 360 - 180) < 0.1
    with zipfile.ZipFile(tmp_path / "paddock_with_dam_wpml.kmz") as z:
        wpml = z.read("wpmz/waylines.wpml").decode()
    assert ("smoothTransition" in wpml) == (side == "along")
    if side == "along":
        import re

        angles = [float(a) for a in re.findall(r"<wpml:waypointHeadingAngle>([-0-9.]+)<", wpml)]
        for k, b in enumerate(bearing):  # each photo line's approach, start and end waypoints
            assert abs((angles[3 * k + 1] - (b + turn) + 180) % 360 - 180) < 0.1


def test_one_mission_item_list_serialised_by_every_mission_format(dji_plan, tmp_path):
    """The .plan, WPL, Litchi and WPML writers serialise the same format-neutral items: the
    .plan's commands are the items one for one, WPL's rows too (after its home row), and
    Litchi's and WPML's photo runs are the items' trigger spans."""
    from flightplan_gis.export.common import (
        ARDUPILOT_STYLE,
        DJI_STYLE,
        LITCHI_STYLE,
        PX4_STYLE,
        Do,
        mission_items,
        photo_spans,
    )

    items = mission_items(dji_plan, None, PX4_STYLE)
    command = {
        Do.TAKE_OFF: 22,
        Do.SPEED: 178,
        Do.WAYPOINT: 16,
        Do.YAW: 115,
        Do.TRIGGER_ON: 206,
        Do.TRIGGER_OFF: 206,
        Do.PHOTO: 206,
        Do.RETURN: 20,
    }
    write_outputs(dji_plan, tmp_path, ["qgc", "wpl", "litchi", "wpml"])
    qgc = json.loads((tmp_path / "football_field.plan").read_text())["mission"]["items"]
    assert [i["command"] for i in qgc] == [command[it.do] for it in items]
    wpl = [int(r.split("\t")[3]) for r in (tmp_path / "football_field.waypoints").read_text().splitlines()[2:]]
    assert wpl == [command[it.do] for it in mission_items(dji_plan, None, ARDUPILOT_STYLE)]
    spans = photo_spans(mission_items(dji_plan, None, LITCHI_STYLE))
    assert len(spans) == sum(s.first != s.last for s in dji_plan.segments)
    rows = list(csv.reader(Path(tmp_path / "football_field_litchi.csv").read_text().splitlines()))[1:]
    on = [k for k, r in enumerate(rows) if r[-1] != "-1"]
    assert on == [k for a, b, _ in spans for k in range(a, b)]
    with zipfile.ZipFile(tmp_path / "football_field_wpml.kmz") as z:
        root = ET.fromstring(z.read("wpmz/waylines.wpml"))
    ns = {"w": "http://www.dji.com/wpmz/1.0.2"}
    groups = [
        (
            int(g.findtext("w:actionGroupStartIndex", namespaces=ns)),
            int(g.findtext("w:actionGroupEndIndex", namespaces=ns)),
        )
        for g in root.iter("{http://www.dji.com/wpmz/1.0.2}actionGroup")
        if g.findtext("w:actionTrigger/w:actionTriggerType", namespaces=ns) == "multipleDistance"
    ]
    assert groups == [(a, b) for a, b, _ in photo_spans(mission_items(dji_plan, None, DJI_STYLE))]


def test_gpkg_is_version_1_2_with_each_layers_style(written):
    """The GeoPackage QGIS 3.22 reads without a version warning (1.2: application
    id GPKG, user_version 10200), its layers' default styles in QGIS's own layer_styles table
    as QML (QGIS loads them with the layers: a QGIS test checks it)."""
    import sqlite3
    import xml.etree.ElementTree as ET

    plan, d, _ = written["paddock_with_dam"]
    con = sqlite3.connect(d / "paddock_with_dam.gpkg")
    try:
        assert con.execute("pragma application_id").fetchone()[0] == 0x47504B47  # "GPKG"
        assert con.execute("pragma user_version").fetchone()[0] == 10200
        rows = con.execute(
            "select f_table_name, f_geometry_column, styleQML, useAsDefault from layer_styles"
        ).fetchall()
        spatial = {r[0] for r in con.execute("select table_name from gpkg_contents where data_type = 'features'")}
        geom_col = dict(con.execute("select table_name, column_name from gpkg_geometry_columns").fetchall())
    finally:
        con.close()
    styled = {r[0]: r for r in rows}
    assert set(styled) == spatial  # every feature layer, and no table
    for name, (_, col, qml, default) in styled.items():
        assert col == geom_col[name] and default == 1
        root = ET.fromstring(qml.split("'SYSTEM'>", 1)[1])
        assert root.tag == "qgis" and root.find("renderer-v2") is not None, name
    # the footprints drawn as outlines (no fill: they hide nothing beneath), the area bold
    fill = ET.fromstring(styled["footprints"][2].split("'SYSTEM'>", 1)[1]).find(".//layer[@class='SimpleFill']")
    props = {p.get("k"): p.get("v") for p in fill.findall("prop")}
    assert props["style"] == "no" and props["color"].endswith(",0")
