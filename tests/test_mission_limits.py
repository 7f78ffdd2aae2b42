"""No written mission breaks its target's published limits (a test per limit), and the no-fly
zones reach the autopilot as its own fence. The files are read back here with json, csv,
zipfile and ElementTree, and measured with pyproj's geodesics, not with the writers' code."""

from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import replace

import numpy as np
import pytest
import shapely
from pyproj import Geod, Transformer

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import MissionOptions
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.conftest import SAMPLES
from tests.helpers import ONE_FLIGHT

GEOD = Geod(ellps="WGS84")
W = "{http://www.dji.com/wpmz/1.0.2}"
K = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture(scope="module")
def m3e(db):
    cam = db.get("DJI Mavic 3 Enterprise")
    return ImagingSetup(cam, cam.focal_mm[0], epoch_s=cam.default_interval_s, long_side="across")


def _legs(lonlat):
    a = np.asarray(lonlat, dtype=float)
    _, _, d = GEOD.inv(a[:-1, 0], a[:-1, 1], a[1:, 0], a[1:, 1])
    return np.asarray(d)


def _wpml_points(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("wpmz/waylines.wpml"))
    pts = [
        tuple(float(v) for v in pm.find(f"{K}Point/{K}coordinates").text.split(",")[:2])
        for pm in root.iter(f"{K}Placemark")
    ]
    speeds = [float(e.text) for e in root.iter(f"{W}waypointSpeed")] + [
        float(e.text) for e in root.iter(f"{W}autoFlightSpeed")
    ]
    return pts, speeds


def _litchi_rows(path):
    with open(path, encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_dji_and_litchi_refuse_a_speed_above_15_ms(m3e, tmp_path):
    """DJI's waypoint missions (and Litchi's, flown by DJI's SDK) fly at most 15 m/s (DJI Mobile
    SDK, DJIWaypointMission: maxFlightSpeed 2 to 15 m/s)."""
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    fast = plan_survey(area, m3e, PlanSettings(height_m=200, max_speed_ms=20))
    assert fast.speed_ms > 15
    for fmt in ("wpml", "litchi"):
        with pytest.raises(InputError, match="at most 15 m/s"):
            write_outputs(fast, tmp_path / fmt, [fmt])
        assert not (tmp_path / fmt).exists() or not any((tmp_path / fmt).iterdir())
    ok = plan_survey(area, m3e, PlanSettings(height_m=200, max_speed_ms=15))
    files = write_outputs(ok, tmp_path / "ok", ["wpml", "litchi"])
    pts, speeds = _wpml_points(next(f for f in files if f.name.endswith("_wpml.kmz")))
    assert max(speeds) <= 15.0
    rows = _litchi_rows(next(f for f in files if f.name.endswith("_litchi.csv")))
    assert max(float(r["speed(m/s)"]) for r in rows) <= 15.0


@pytest.fixture(scope="module")
def far_home_plan(m3e):
    """Taken off 3 km from the area: a transit longer than DJI's 2 km between two waypoints."""
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    c = area.wgs84.centroid
    lon, _, _ = GEOD.fwd(c.x, c.y, 90.0, 3000.0)
    return plan_survey(area, m3e, PlanSettings(height_m=80, home_lonlat=(lon, c.y)))


def test_no_wpml_leg_is_longer_than_2000_m_or_shorter_than_half_a_metre(far_home_plan, tmp_path):
    """DJI's waypoint limits: 0.5 to 2000 m between neighbouring waypoints (DJI Mobile SDK,
    DJIWaypointMission.addWaypoint); the WPML reference publishes none, so the SDK's are kept."""
    f = write_outputs(far_home_plan, tmp_path, ["wpml"])[0]
    pts, _ = _wpml_points(f)
    legs = _legs(pts)
    assert legs.max() <= 2000.0 and legs.min() >= 0.5
    # the take-off point is 3 km off: the transit was cut, not flown as one 3 km leg
    _, _, home_to_first = GEOD.inv(*far_home_plan.home_lonlat, *pts[0])
    assert home_to_first > 2000.0 or legs.max() > 1000.0


def test_no_litchi_leg_breaks_its_limits_and_no_file_holds_more_than_99(far_home_plan, tmp_path):
    """Litchi: 2 to 99 waypoints a mission, 0.6 to 1999 m between them, -200 to 500 m height,
    15 actions a waypoint (Litchi's "DJI SDK limits", forum.flylitchi.com/t/903)."""
    files = write_outputs(far_home_plan, tmp_path, ["litchi"])
    for f in files:
        rows = _litchi_rows(f)
        assert 2 <= len(rows) <= 99
        legs = _legs([(float(r["longitude"]), float(r["latitude"])) for r in rows])
        assert legs.max() <= 1999.0 and legs.min() >= 0.6
        assert all(-200 <= float(r["altitude(m)"]) <= 500 for r in rows)


def _plan_items(path):
    return json.loads(path.read_text())["mission"]["items"]


def test_mavlink_missions_longer_than_the_autopilot_stores_are_refused(db, tmp_path):
    """PX4 stores 500 mission items (NUM_MISSIONS_SUPPORTED), ArduPilot's Copter 650 on a board
    with 16 KB of storage: a one-flight plan beyond them is refused with the way out, and with
    shorter flights every file is within them."""
    from tests.helpers import area_from_metres

    cam = db.get("DJI Phantom 4 RTK")
    setup = ImagingSetup(cam, 8.8, epoch_s=2.5, long_side="across")
    area = area_from_metres(shapely.box(0, 0, 4000, 300), "long")  # 167 short strips across it
    c = area.wgs84.centroid
    one = plan_survey(area, setup, PlanSettings(height_m=40, azimuth_deg=0, endurance_min=ONE_FLIGHT))
    assert len(one.segments) > len({s.line for s in one.segments})  # its lines' ends drawn in
    for fmt, fw, limit in (("qgc", "px4", 500), ("wpl", "ardupilot", 650)):
        with pytest.raises(InputError, match=rf"more than the {limit}.*endurance.*dense.ends off"):
            write_outputs(one, tmp_path / fmt, [fmt], mission=MissionOptions(firmware=fw))
    # on the lattice a line is one segment: the refusal has no dense ends to name
    lattice = replace(one, settings=replace(one.settings, dense_ends=False))
    with pytest.raises(InputError, match=r"flights$"):
        write_outputs(lattice, tmp_path / "lattice", ["qgc"])
    split = plan_survey(area, setup, PlanSettings(height_m=40, azimuth_deg=0, endurance_min=45, home_lonlat=(c.x, c.y)))
    files = write_outputs(split, tmp_path / "split", ["qgc", "wpl"])
    for f in files:
        n = len(_plan_items(f)) + 1 if f.suffix == ".plan" else len(f.read_text().splitlines()) - 1
        assert n <= (500 if f.suffix == ".plan" else 650), f.name


@pytest.fixture(scope="module")
def no_fly_plan(m3e):
    """The paddock with a round no-fly zone of 200 vertices over part of it."""
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    c = area.utm.centroid
    zone = shapely.Point(c.x + 60, c.y).buffer(70, quad_segs=50)
    return plan_survey(area, m3e, PlanSettings(height_m=80, no_fly=zone)), zone


def test_the_no_fly_zones_are_the_plans_geofence(no_fly_plan, tmp_path):
    plan, zone = no_fly_plan
    f = write_outputs(plan, tmp_path, ["qgc"])[0]
    fence = json.loads(f.read_text())["geoFence"]
    assert fence["version"] == 2 and len(fence["polygons"]) == 1
    poly = fence["polygons"][0]
    assert poly["inclusion"] is False and poly["version"] == 1
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    lat, lon = np.asarray(poly["polygon"]).T
    fenced = shapely.Polygon(np.column_stack(to_utm.transform(lon, lat)))
    assert len(poly["polygon"]) <= 70  # ArduPilot's polygon fence holds 70 points
    assert fenced.buffer(1e-3).contains(zone)  # the whole zone, drawn around where simplified
    assert fenced.area < zone.area * 1.2


def test_arduPilot_gets_a_fence_file_beside_its_mission(no_fly_plan, tmp_path):
    plan, zone = no_fly_plan
    files = write_outputs(plan, tmp_path, ["wpl"])
    fence = tmp_path / "paddock_with_dam_fence.waypoints"
    assert fence in files
    rows = [r.split("\t") for r in fence.read_text().splitlines()[1:]]
    assert {int(r[3]) for r in rows} == {5002}  # MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    assert {int(r[4]) for r in rows} == {len(rows)}  # param 1: the polygon's vertex count
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    fenced = shapely.Polygon(
        np.column_stack(to_utm.transform([float(r[9]) for r in rows], [float(r[8]) for r in rows]))
    )
    assert fenced.buffer(1e-3).contains(zone)
    # a plan without the zone, written into the same folder, leaves no stale fence behind
    bare = plan_survey(plan.area, plan.setup, PlanSettings(height_m=80))
    write_outputs(bare, tmp_path, ["wpl"])
    assert not fence.exists()


def test_no_mission_leg_enters_a_no_fly_zone(no_fly_plan, tmp_path):
    """The runs' approaches and overruns are kept out of the zones as the route is."""
    plan, zone = no_fly_plan
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    files = write_outputs(plan, tmp_path, ["qgc", "wpml", "litchi"])
    for f in files:
        if f.suffix == ".plan":
            pts = [(it["params"][5], it["params"][4]) for it in _plan_items(f) if it["command"] == 16]
        elif f.name.endswith("_wpml.kmz"):
            pts = _wpml_points(f)[0]
        else:
            pts = [(float(r["longitude"]), float(r["latitude"])) for r in _litchi_rows(f)]
        x, y = to_utm.transform(*np.asarray(pts).T)
        line = shapely.LineString(np.column_stack([x, y]))
        assert line.intersection(zone).length < 1e-6, f.name
        assert math.isfinite(line.length)
