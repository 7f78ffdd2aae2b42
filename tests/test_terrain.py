"""Planning over a DEM: heights above the real ground, coverage on the terrain, exports."""

import csv
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pyogrio
import pytest
import rasterio
from pymavlink import mavwp
from rasterio.transform import from_origin

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError, TerrainError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import MissionOptions
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.terrain import Dem, douglas_peucker
from tests.conftest import SAMPLES
from tests.helpers import EPSG, ORIGIN, area_from_metres, imaging_setup, rotated_rect


def slope_dem(path, grade=0.15, crs=EPSG, nodata_box=None, with_crs=True):
    """A plane rising `grade` to the east around the helpers' origin, 5 m cells, 2 km square."""
    res, n = 5.0, 400
    x0, y0 = ORIGIN[0] - 1000, ORIGIN[1] + 1000
    gx, gy = np.meshgrid(x0 + (np.arange(n) + 0.5) * res, y0 - (np.arange(n) + 0.5) * res)
    z = (300.0 + grade * (gx - ORIGIN[0])).astype("float32")
    if nodata_box is not None:
        z[nodata_box] = -9999
    kw = dict(crs=f"EPSG:{crs}") if with_crs else {}
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=n,
        height=n,
        count=1,
        dtype="float32",
        transform=from_origin(x0, y0, res, res),
        nodata=-9999,
        **kw,
    ) as dst:
        dst.write(z, 1)
    return path


def plan_over(area, dem_path, **kw):
    dem = Dem.open(dem_path, area.utm, area.utm_epsg)
    return plan_survey(area, imaging_setup(), PlanSettings(height_m=kw.pop("height", 40.0), dem=dem, **kw))


@pytest.mark.slow
def test_slope_follow_keeps_height_within_tolerance(tmp_path):
    area = area_from_metres(rotated_rect(600, 300, 0))
    p = plan_over(area, slope_dem(tmp_path / "slope.tif"), terrain="follow", terrain_tolerance_m=3.0)
    assert np.all(np.abs(p.stations.height_agl_m - 40.0) <= 3.0 + 1e-6)
    assert p.stations.ground_m.max() - p.stations.ground_m.min() > 80  # the slope is really there
    assert p.coverage.seen_2 == 1.0


@pytest.mark.slow
def test_slope_strip_never_below_target(tmp_path):
    area = area_from_metres(rotated_rect(600, 300, 0))
    p = plan_over(area, slope_dem(tmp_path / "slope.tif"), terrain="strip", azimuth_deg=0.0)  # strips up the slope
    assert np.all(p.stations.height_agl_m >= 40.0 - 1e-6)
    for s in np.unique(p.stations.strip):  # one altitude a strip
        assert np.ptp(p.stations.alt_amsl_m[p.stations.strip == s]) < 1e-9
    assert p.coverage.seen_2 == 1.0


@pytest.mark.slow
def test_hill_follow_and_strip(hill_plans):
    f, s = hill_plans["follow"], hill_plans["strip"]
    assert np.all(np.abs(f.stations.height_agl_m - 60) <= 4 + 1e-6)
    assert np.all(s.stations.height_agl_m >= 60 - 1e-6)
    assert f.coverage.seen_2 == 1.0 and s.coverage.seen_2 == 1.0
    sf, ss = f.summary().to_dict(), s.summary().to_dict()
    assert sf["gsd_within_10pct"] == 1.0 and ss["gsd_within_10pct"] < 0.5  # following keeps the GSD
    assert ss["gsd_cm_max"] > 2 * ss["gsd_cm_min"]
    # follow mode lays out for the smallest footprint (height - tolerance), and both modes then
    # narrow base and spacing by what the real ground needs (tests/test_ground_overlap.py)
    kf_f, _ = f.coverage.ground_narrowed
    kf_s, _ = s.coverage.ground_narrowed
    assert float(f.figures.base_m) == pytest.approx(float(f.target.base_m) * 56 / 60 * kf_f, rel=1e-3)
    assert float(s.figures.base_m) == pytest.approx(float(s.target.base_m) * kf_s, rel=1e-3)


def test_douglas_peucker_bound():
    s = np.linspace(0, 1000, 501)
    z = 50 * np.sin(s / 90.0) + 0.02 * s
    keep = douglas_peucker(s, z, 2.0)
    assert keep[0] == 0 and keep[-1] == 500 and len(keep) < 100
    assert np.max(np.abs(np.interp(s, s[keep], z[keep]) - z)) <= 2.0 + 1e-9


@pytest.mark.slow
def test_heights_round_trip_through_every_export(hill_plans, tmp_path, db):
    p = hill_plans["follow"]
    st = p.stations
    files = write_outputs(p, tmp_path, ["kml", "gpkg", "csv", "qgc", "wpl", "litchi"])
    home = p.home_ground_m
    # KML: absolute, the DEM's elevations
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(tmp_path / "hill_site.kml").getroot()
    pts = root.findall(".//k:Folder[k:name='Camera stations']//k:Point", ns)
    assert {pt.find("k:altitudeMode", ns).text for pt in pts} == {"absolute"}
    z = np.array([float(pt.find("k:coordinates", ns).text.split(",")[2]) for pt in pts])
    assert np.allclose(z, st.alt_amsl_m, atol=1e-6)
    # GeoPackage
    g = pyogrio.read_dataframe(tmp_path / "hill_site.gpkg", layer="camera_stations")
    assert np.allclose(g["alt_amsl_m"], st.alt_amsl_m) and np.allclose(g["ground_m"], st.ground_m)
    assert np.allclose(g["alt_amsl_m"] - g["ground_m"], g["height_agl_m"])
    assert np.allclose(g["alt_rel_home_m"], st.alt_amsl_m - home)
    # CSV
    rows = list(csv.DictReader(Path(tmp_path / "hill_site_stations.csv").read_text().splitlines()))
    assert np.allclose([float(r["alt_amsl_m"]) for r in rows], st.alt_amsl_m, atol=0.006)
    # .plan relative to home: the first waypoint is the first station
    items = json.loads((tmp_path / "hill_site.plan").read_text())["mission"]["items"]
    nav = [it for it in items if it["command"] == 16]
    assert nav[0]["frame"] == 3 and nav[0]["params"][6] == pytest.approx(st.alt_amsl_m[0] - home, abs=0.01)
    # WPL: home row at the ground's elevation, items relative to home
    loader = mavwp.MAVWPLoader()
    loader.load(str(tmp_path / "hill_site.waypoints"))
    assert loader.wp(0).z == pytest.approx(home, abs=1e-3)
    first = next(loader.wp(i) for i in range(1, loader.count()) if loader.wp(i).command == 16)
    assert first.z == pytest.approx(st.alt_amsl_m[0] - home, abs=1e-3)
    # Litchi above take-off, WPML relative to the start point
    lit = sorted(f for f in files if f.name.endswith("_litchi.csv"))
    assert float(list(csv.reader(Path(lit[0]).read_text().splitlines()))[1][2]) == pytest.approx(
        st.alt_amsl_m[0] - home, abs=0.01
    )
    # WPML (the Phantom 4 RTK flies none: the same plan with the Mavic 3 Enterprise)
    from flightplan_gis.imaging import ImagingSetup as Setup

    m3e = plan_survey(p.area, Setup(db.get("DJI Mavic 3 Enterprise"), 12.29, epoch_s=2.5), p.settings)
    write_outputs(m3e, tmp_path / "dji", ["wpml"])
    with zipfile.ZipFile(tmp_path / "dji" / "hill_site_wpml.kmz") as zf:
        w = ET.fromstring(zf.read("wpmz/waylines.wpml"))
    wns = {"wpml": "http://www.dji.com/wpmz/1.0.2"}
    heights = [float(e.text) for e in w.iter("{http://www.dji.com/wpmz/1.0.2}executeHeight")]
    assert heights[0] == pytest.approx(m3e.stations.alt_amsl_m[0] - m3e.home_ground_m, abs=0.01)
    assert len(set(heights)) > 3  # the terrain-following waypoints keep their own heights
    assert w.find(".//wpml:takeOffRefPoint", wns).text.endswith(f",{m3e.home_ground_m:.2f}")
    # AMSL and terrain frames on request
    write_outputs(p, tmp_path / "amsl", ["qgc", "wpl"], mission=MissionOptions(alt_frame="amsl"))
    a = [
        it
        for it in json.loads((tmp_path / "amsl" / "hill_site.plan").read_text())["mission"]["items"]
        if it["command"] == 16
    ]
    assert a[0]["frame"] == 0 and a[0]["AltitudeMode"] == 2
    assert a[0]["params"][6] == pytest.approx(st.alt_amsl_m[0], abs=0.01)
    write_outputs(p, tmp_path / "terr", ["qgc"], mission=MissionOptions(firmware="ardupilot", alt_frame="terrain"))
    items = json.loads((tmp_path / "terr" / "hill_site.plan").read_text())["mission"]["items"]
    on = next(k for k, it in enumerate(items) if it["command"] == 206 and it["params"][0] > 0)
    start = items[on - 1]  # the first run's first waypoint, at its first station (an approach before it)
    assert start["command"] == 16 and start["frame"] == 10 and start["params"][6] == 60


@pytest.mark.slow
def test_follow_waypoints_between_strip_ends(hill_plans):
    p = hill_plans["follow"]
    assert max(len(s.profile) for s in p.segments) > 2  # waypoints inserted over the hill


@pytest.mark.slow
def test_home_elevation_from_the_dem(db):
    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg)
    c = area.wgs84.centroid
    p = plan_survey(
        area,
        ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5),
        PlanSettings(height_m=60, dem=dem, home_lonlat=(c.x, c.y)),
    )
    hx, hy = p.home_xy
    assert p.home_ground_m == pytest.approx(float(dem.sample([hx], [hy], area.utm_epsg)[0]))


def test_dem_that_misses_part_of_the_area(tmp_path):
    """The slope DEM spans 2 km around the origin; an area 900 m east sticks out of it."""
    import shapely

    path = slope_dem(tmp_path / "s.tif")
    inside = area_from_metres(rotated_rect(600, 300, 0))
    assert Dem.open(path, inside.utm, inside.utm_epsg).data.size > 0
    moved = area_from_metres(shapely.affinity.translate(rotated_rect(600, 300, 0), 900, 0))
    with pytest.raises(TerrainError, match=r"does not cover the area: [\d,]+ m² \(\d+\.\d %\)"):
        Dem.open(path, moved.utm, moved.utm_epsg)


@pytest.mark.slow
def test_dem_without_crs_and_with_nodata(tmp_path):
    area = area_from_metres(rotated_rect(600, 300, 0))
    with pytest.raises(TerrainError, match="no CRS"):
        Dem.open(slope_dem(tmp_path / "n.tif", with_crs=False), area.utm, area.utm_epsg)
    # a hole (nodata enclosed by data: a lake, a gap between tiles) is planned over from its
    # rim's highest ground, and said; nodata at the DEM's own border that leaves part of the
    # area without ground is refused
    holes = slope_dem(tmp_path / "h.tif", nodata_box=(slice(190, 210), slice(190, 210)))
    p = plan_over(area, holes)
    assert any("no data over 10,000 m²" in n and "rim" in n for n in p.notes), p.notes
    raw = Dem.open(holes, area.utm, area.utm_epsg)
    filled, m2 = raw.with_holes_filled()
    gap = ~np.isfinite(raw.data)
    assert m2 == pytest.approx(10_000.0) and np.isfinite(filled.data).all()
    ring = np.zeros_like(gap)  # the hole's rim: the data cells next to it
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            ring |= np.roll(np.roll(gap, di, 0), dj, 1)
    ring &= ~gap
    # from the rim inwards with the highest neighbour: never below the shore's lowest, never
    # above its highest
    assert raw.data[ring].min() - 1e-9 <= filled.data[gap].min() and filled.data[gap].max() <= raw.data[ring].max()
    # each rim's edge cell takes its highest neighbour: the hole's cells next to the east rim
    # (the slope's highest) stand at that rim's height
    east = gap & ~np.roll(gap, -1, 1)
    assert np.allclose(filled.data[east], np.roll(raw.data, -1, 1)[east])
    border = slope_dem(tmp_path / "b.tif", nodata_box=(slice(0, 400), slice(0, 230)))  # the west half and more
    with pytest.raises(TerrainError, match="no data under"):
        plan_over(area, border)


def test_tolerance_that_reaches_the_ground(tmp_path):
    area = area_from_metres(rotated_rect(600, 300, 0))
    with pytest.raises(InputError, match="tolerance"):
        plan_over(area, slope_dem(tmp_path / "s.tif"), height=10, terrain="follow", terrain_tolerance_m=10)


@pytest.mark.slow
def test_cli_terrain_and_bad_dem(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis.cli",
            "plan",
            str(SAMPLES / "hill_site.geojson"),
            "--camera",
            "DJI Phantom 4 RTK",
            "--epoch",
            "2.5",
            "--height",
            "60",
            "--dem",
            str(SAMPLES / "hill_dem.tif"),
            "--terrain",
            "follow",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["terrain"] == "follow" and d["gsd_cm_min"] < d["gsd_cm"] < d["gsd_cm_max"]
    bad = tmp_path / "nocrs.tif"
    slope_dem(bad, with_crs=False)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis.cli",
            "plan",
            str(SAMPLES / "football_field.kml"),
            "--camera",
            "Canon EOS 6D",
            "--focal",
            "24",
            "--height",
            "30",
            "--dem",
            str(bad),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "no CRS" in r.stderr


def _dem_at(lon, lat):
    """Ground elevations from the sample DEM at lon/lat points: rasterio reads the raster,
    the test interpolates bilinearly between cell centres itself (not the planner's code)."""
    from pyproj import Transformer

    with rasterio.open(SAMPLES / "hill_dem.tif") as src:
        x, y = Transformer.from_crs(4326, src.crs.to_epsg(), always_xy=True).transform(lon, lat)
        z = src.read(1).astype(float)
        col, row = ~src.transform * (np.asarray(x), np.asarray(y))
    col, row = col - 0.5, row - 0.5  # from cell corners to cell centres
    c0, r0 = np.floor(col).astype(int), np.floor(row).astype(int)
    fc, fr = col - c0, row - r0
    return (
        z[r0, c0] * (1 - fc) * (1 - fr)
        + z[r0, c0 + 1] * fc * (1 - fr)
        + z[r0 + 1, c0] * (1 - fc) * fr
        + z[r0 + 1, c0 + 1] * fc * fr
    )


@pytest.mark.slow
def test_strip_mode_warns_when_the_terrain_lifts_it_above_the_limit(hill_plans):
    """Strip mode gave no warning although its stations reach 172.5 m above the ground (a
    flat plan at 130 m warns): the warning comes from the highest height above the ground
    any station reaches under its footprint."""
    s, f = hill_plans["strip"], hill_plans["follow"]
    st = s.stations
    top = np.max(st.alt_amsl_m - _dem_at(st.lon, st.lat))
    assert top > 120  # the test's own DEM reading: the hill really lifts the strips that high
    said = [w for w in s.warnings if "above the lowest ground its photos see" in w]
    assert len(said) == 1
    # measured on the real footprints, not on rectangles: at least as high as the camera is
    # above the lowest ground where its border rays (tests/raycast.py) land
    import re

    import shapely

    from tests.raycast import from_raster, plan_footprints

    fps = plan_footprints(s, from_raster(SAMPLES / "hill_dem.tif", s.area.utm_epsg))
    xy = shapely.get_coordinates(fps).reshape(len(fps), -1, 2)
    lon, lat = s.area.lonlat(xy[..., 0].ravel(), xy[..., 1].ravel())
    border = _dem_at(np.asarray(lon), np.asarray(lat)).reshape(len(fps), -1).min(axis=1)
    seen = float(np.max(st.alt_amsl_m - np.minimum(border, _dem_at(st.lon, st.lat))))
    printed = float(re.search(r"reaches (\d+) m above the lowest ground", said[0]).group(1))
    assert seen - 1.0 <= printed <= seen + 15.0, (printed, seen)
    assert not any("above the lowest ground its photos see" in w for w in f.warnings)  # follow holds 60 +- 4 m


@pytest.mark.slow
def test_terrain_frame_gives_each_waypoint_its_own_height_above_ground(hill_plans, tmp_path):
    """--alt-frame terrain wrote 60.0 m on every waypoint of a strip-mode plan whose stations
    are 63.5-172.5 m above the ground. For PX4 (QGC's "calculated above terrain") each
    waypoint carries its height above the ground under it: plus the DEM's ground there it
    gives the strip's altitude. ArduPilot's terrain frame would hold that height between the
    waypoints, flying another plan; refused, with the way out."""
    from flightplan_gis.export import write_outputs

    s = hill_plans["strip"]
    with pytest.raises(InputError, match="strip-mode plan flies one altitude a strip: use --alt-frame amsl"):
        write_outputs(s, tmp_path / "ap", ["qgc"], mission=MissionOptions(firmware="ardupilot", alt_frame="terrain"))
    with pytest.raises(InputError, match="WPL's frame 10"):
        write_outputs(s, tmp_path / "wpl", ["wpl"], mission=MissionOptions(alt_frame="terrain"))
    assert not (tmp_path / "ap").exists() and not (tmp_path / "wpl").exists()
    write_outputs(s, tmp_path, ["qgc"], mission=MissionOptions(firmware="px4", alt_frame="terrain"))
    items = json.loads((tmp_path / "hill_site.plan").read_text())["mission"]["items"]
    wps = [i for i in items if i["command"] == 16 and i["AltitudeMode"] == 3]
    lat = np.array([w["params"][4] for w in wps])
    lon = np.array([w["params"][5] for w in wps])
    alt = np.array([w["Altitude"] for w in wps])
    amsl = alt + _dem_at(lon, lat)
    levels = np.unique(np.round(s.stations.alt_amsl_m, 3))
    nearest = levels[np.abs(amsl[:, None] - levels[None, :]).argmin(axis=1)]
    assert np.abs(amsl - nearest).max() < 0.05  # QGC's altitudes are rounded to cm
    assert alt.min() >= 60 - 0.05 and alt.max() > 100  # not 60.0 everywhere


@pytest.mark.slow
def test_geopackage_lines_carry_every_waypoint_in_the_stations_frame(hill_plans, tmp_path):
    """Over a DEM the flight lines stayed at the flying height while the stations were AMSL,
    and a terrain-follow line had 60 vertices for 143 waypoints. Now each line passes through
    every station at the station's own altitude, and through every waypoint."""
    import shapely

    from flightplan_gis.export.common import strip_waypoints

    f = hill_plans["follow"]
    write_outputs(f, tmp_path, ["gpkg"])
    lines = pyogrio.read_dataframe(tmp_path / "hill_site.gpkg", layer="flight_lines")
    st = pyogrio.read_dataframe(tmp_path / "hill_site.gpkg", layer="camera_stations")
    line = lines.geometry.iloc[0]
    assert shapely.get_num_coordinates(line) >= len(strip_waypoints(f, 1)) + 2  # + home, out and back
    st = st[shapely.distance(st.geometry.values, shapely.Point(f.home_xy)) > 1e-6]  # home: the climb is vertical
    # every station is passed at its own altitude: some vertex or point of the line at its
    # position has its Z (the path may cross itself, so each crossing is tried)
    xyz = shapely.get_coordinates(line, include_z=True)
    seg_a, seg_b = xyz[:-1], xyz[1:]
    pts = shapely.get_coordinates(st.geometry.values)
    for (px, py), z in zip(pts, st["alt_amsl_m"]):
        d = seg_b[:, :2] - seg_a[:, :2]
        t = np.clip(
            ((px - seg_a[:, 0]) * d[:, 0] + (py - seg_a[:, 1]) * d[:, 1]) / np.maximum((d**2).sum(1), 1e-12), 0, 1
        )
        near = np.hypot(seg_a[:, 0] + t * d[:, 0] - px, seg_a[:, 1] + t * d[:, 1] - py) < 1e-6
        zs = seg_a[near, 2] + t[near] * (seg_b[near, 2] - seg_a[near, 2])
        assert np.abs(zs - z).min() < 0.01
    assert "above mean sea level" in lines["z_reference"].iloc[0]
    nf = pyogrio.read_dataframe(tmp_path / "hill_site.gpkg", layer="no_fly")
    assert len(nf) == 0  # the layer is always there


def test_a_ray_stops_at_the_first_ground_it_meets():
    """A wall 2 m thick and 80 m high stands on level ground: a ray from 150 m that reaches
    the wall at 100 m of descent stops there (the march finds the first crossing), where a
    bisection between the highest and the lowest ground's depths, run here as the control,
    passes through the wall to the ground beyond it at 150 m."""
    from pyproj import CRS

    from flightplan_gis.terrain import ray_depths

    z = np.zeros((20, 400))
    z[:, 100:102] = 80.0  # the wall, columns 100 and 101 of a 1 m grid (x from 0 to 400)
    dem = Dem.from_array(z, (1.0, 0, 0.0, 0, -1.0, 20.0), CRS.from_epsg(EPSG).to_wkt())
    xc, yc, ac = np.array([[0.5]]), np.array([[10.0]]), np.array([[150.0]])
    dx, dy = np.array([[1.0, 0.0, 0.5]]), np.array([[0.0, 0.0, 0.0]])
    t = ray_depths(dem, EPSG, xc, yc, ac, dx, dy)
    # the wall's face at x = 100 (1 m cells: the ground steps up between the cell centres 99.5
    # and 100.5, bilinear), nadir level ground, and a ray that lands before the wall
    assert t[0, 0] == pytest.approx(99.5, abs=1.0)
    assert t[0, 1] == pytest.approx(150.0, abs=1e-3)
    assert t[0, 2] == pytest.approx(150.0, abs=1e-3) and 0.5 + 0.5 * 150 < 99.5
    lo, hi = 150.0 - 80.0, 151.0
    for _ in range(40):  # the control: bisection alone
        mid = 0.5 * (lo + hi)
        ground = dem.sample(np.array([0.5 + mid]), np.array([10.0]), EPSG)[0]
        lo, hi = (mid, hi) if 150.0 - mid > ground else (lo, mid)
    assert lo == pytest.approx(149.5, abs=1.0)
