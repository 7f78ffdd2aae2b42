"""Readers that trusted a name, a count or a letter, checked as classes on inputs of their
own: every feature of a name is kept, every ring of a KML polygon is kept or the polygon
refused, the planner's own GeoPackage reads as its survey area, and a hemisphere letter is
never taken for a unit. Areas are measured with pyproj's geodesic, independently of the code
under test."""

import json
import zipfile

import numpy as np
import pytest
from pyproj import Geod

from flightplan_gis.area import SurveyArea
from flightplan_gis.coords import parse_angle, parse_point
from flightplan_gis.errors import AreaError, InputError
from tests.conftest import SAMPLES

GEOD = Geod(ellps="WGS84")


def square(lon0, lat0, d=0.002):
    return [[lon0, lat0], [lon0 + d, lat0], [lon0 + d, lat0 + d], [lon0, lat0 + d], [lon0, lat0]]


def geodesic_m2(ring):
    lons, lats = zip(*ring)
    return abs(GEOD.polygon_area_perimeter(lons, lats)[0])


PARCELS = [
    ("Block A", square(146.10, -41.20)),
    ("Block B", square(146.11, -41.20)),
    ("Block A", square(146.12, -41.205, 0.003)),
]


def _geojson(path):
    path.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "properties": {"name": n}, "geometry": {"type": "Polygon", "coordinates": [r]}}
                    for n, r in PARCELS
                ],
            }
        )
    )
    return path


def _kml(path, polygons_xml):
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
        + polygons_xml
        + "</Document></kml>"
    )
    return path


def _ring_xml(ring, outer=True):
    tag = "outerBoundaryIs" if outer else "innerBoundaryIs"
    coords = " ".join(f"{a},{b},0" for a, b in ring)
    return f"<{tag}><LinearRing><coordinates>{coords}</coordinates></LinearRing></{tag}>"


@pytest.mark.parametrize("kind", ["geojson", "kml", "gpkg"])
def test_every_feature_of_the_name_is_planned(tmp_path, kind):
    if kind == "geojson":
        path = _geojson(tmp_path / "parcels.geojson")
    elif kind == "kml":
        marks = "".join(f"<Placemark><name>{n}</name><Polygon>{_ring_xml(r)}</Polygon></Placemark>" for n, r in PARCELS)
        path = _kml(tmp_path / "parcels.kml", marks)
    else:
        import geopandas as gpd
        import shapely

        path = tmp_path / "parcels.gpkg"
        gpd.GeoDataFrame(
            {"name": [n for n, _ in PARCELS]}, geometry=[shapely.Polygon(r) for _, r in PARCELS], crs=4326
        ).to_file(path, engine="pyogrio")
    want = sum(geodesic_m2(r) for n, r in PARCELS if n == "Block A")
    area = SurveyArea.read(path, feature="Block A")
    assert area.area_m2 == pytest.approx(want, rel=2e-3)
    assert area.name == "Block_A"


def test_a_kml_polygon_with_several_outer_rings_is_refused_never_cut(tmp_path):
    rings = [square(8.40, 47.30), square(8.41, 47.30), square(8.42, 47.30)]
    body = "".join(_ring_xml(r) for r in rings)
    path = _kml(tmp_path / "three.kml", f"<Placemark><name>x</name><Polygon>{body}</Polygon></Placemark>")
    with pytest.raises(AreaError, match="3 outer boundaries"):
        SurveyArea.read(path)
    # the same inside a KMZ, and with a namespace prefix, which GDAL would read as one ring
    prefixed = path.read_text().replace("<kml xmlns=", "<kml:kml xmlns:kml=").replace("</kml>", "</kml:kml>")
    for tag in ("Document", "Placemark", "name", "Polygon", "outerBoundaryIs", "LinearRing", "coordinates"):
        prefixed = prefixed.replace(f"<{tag}>", f"<kml:{tag}>").replace(f"</{tag}>", f"</kml:{tag}>")
    kmz = tmp_path / "three.kmz"
    with zipfile.ZipFile(kmz, "w") as z:
        z.writestr("doc.kml", prefixed)
    with pytest.raises(AreaError, match="3 outer boundaries"):
        SurveyArea.read(kmz)
    # one outer ring with two holes is an ordinary polygon, kept whole
    hole1, hole2 = square(8.4005, 47.3005, 0.0004), square(8.4012, 47.3012, 0.0004)
    ok = _kml(
        tmp_path / "holes.kml",
        "<Placemark><name>y</name><Polygon>"
        + _ring_xml(rings[0])
        + _ring_xml(hole1, False)
        + _ring_xml(hole2, False)
        + "</Polygon></Placemark>",
    )
    want = geodesic_m2(rings[0]) - geodesic_m2(hole1) - geodesic_m2(hole2)
    assert SurveyArea.read(ok).area_m2 == pytest.approx(want, rel=2e-3)


def test_the_planners_own_geopackage_reads_as_its_survey_area(tmp_path, db):
    from flightplan_gis.export import write_outputs
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = SurveyArea.read(SAMPLES / "quarry_l_shape.geojson")
    plan = plan_survey(area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29), PlanSettings(height_m=70))
    (gpkg,) = write_outputs(plan, tmp_path, ["gpkg"])
    again = SurveyArea.read(gpkg)
    assert again.area_m2 == pytest.approx(area.area_m2, rel=1e-4)  # not the footprints' union (+47 %)
    assert again.utm.symmetric_difference(area.utm).area < 1e-4 * area.area_m2


@pytest.mark.parametrize(
    "text, lat, lon",
    [
        ("45 30 15 S, 170 10 5 E", -45.504167, 170.168056),
        ("45:30:15S, 170:10:05E", -45.504167, 170.168056),
        ("S 45 30 15, W 70 0 0", -45.504167, -70.0),
        ("2 0 0 S 30 0 0 W", -2.0, -30.0),
        ("45°30'15\"S 170°10'05\"E", -45.504167, 170.168056),
    ],
)
def test_a_south_or_west_letter_is_a_hemisphere(text, lat, lon):
    got_lon, got_lat = parse_point(text)
    assert got_lat == pytest.approx(lat, abs=1e-6) and got_lon == pytest.approx(lon, abs=1e-6)


def test_an_s_that_could_be_seconds_or_south_is_refused():
    with pytest.raises(InputError, match="seconds or south"):
        parse_angle("45d30m15s")
    assert parse_angle('45d30m15"S')[0] == pytest.approx(-45.504167, abs=1e-6)
    assert parse_angle("45d30m15sec")[0] == pytest.approx(45.504167, abs=1e-6)


def test_southern_corners_in_dms_read_in_order():
    from flightplan_gis.coords import parse_corners

    pts = parse_corners(
        "33 51 00 S, 151 12 00 E; 33 51 00 S, 151 13 00 E; 33 52 00 S, 151 13 00 E; 33 52 00 S, 151 12 00 E"
    )
    assert np.allclose([p[1] for p in pts], [-33.85, -33.85, -33.866667, -33.866667], atol=1e-6)


@pytest.mark.parametrize("w_px, h_px, ok", [(6000, 4000, True), (6000, 3376, False), (4000, 6000, None)])
def test_a_camera_whose_pixels_are_not_square_is_refused(tmp_path, w_px, h_px, ok):
    """One pixel size serves both sides of the footprint: a 16:9 image size given for a 3:2
    APS-C sensor would print a GSD the short side misses by 19 %."""
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.errors import CameraError

    f = tmp_path / "mine.toml"
    f.write_text(
        f'[[camera]]\nname = "APS-C test"\nsensor_width_mm = 23.5\nsensor_height_mm = 15.6\n'
        f'image_width_px = {w_px}\nimage_height_px = {h_px}\nfocal_mm = [16]\nsource = "test"\n'
    )
    if ok:
        cam = CameraDatabase.load(extra_files=[f], use_user_file=False).get("APS-C test")
        assert cam.pixel_pitch_mm == pytest.approx(23.5 / 6000)
        return
    with pytest.raises(CameraError, match="not square" if ok is False else "long side"):
        CameraDatabase.load(extra_files=[f], use_user_file=False)


def test_the_summary_counts_the_strips_the_files_hold(tmp_path, db):
    """Two parcels 600 m apart: the lattice strips between them are empty and no file holds
    them; the summary's strip count is the stations'."""
    import geopandas as gpd

    from flightplan_gis.export import write_outputs
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    path = tmp_path / "two.geojson"
    a, b = square(-71.50, 42.30, 0.003), square(-71.50, 42.3084, 0.003)  # ~600 m apart north-south
    path.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {"type": "MultiPolygon", "coordinates": [[a], [b]]},
                    }
                ],
            }
        )
    )
    area = SurveyArea.read(path)
    plan = plan_survey(
        area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29), PlanSettings(height_m=60, azimuth_deg=90.0)
    )
    (gpkg,) = write_outputs(plan, tmp_path / "out", ["gpkg"])
    st = gpd.read_file(gpkg, layer="camera_stations", engine="pyogrio")
    assert plan.strips == st["strip"].nunique() == plan.summary().strips
    assert st["strip"].max() - st["strip"].min() + 1 > st["strip"].nunique()  # empty lattice strips between


@pytest.mark.slow
def test_an_overlap_given_as_a_fraction_is_refused_and_all_combines(tmp_path):
    import subprocess
    import sys

    run = [
        sys.executable,
        "-m",
        "flightplan_gis",
        "plan",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        "40",
    ]
    r = subprocess.run(run + ["--side", "0.65"], capture_output=True, text=True)
    assert r.returncode == 2 and "looks like a fraction" in r.stderr and "65" in r.stderr
    r = subprocess.run(
        run + ["--format", "kml,all", "--out", str(tmp_path / "o"), "--json"], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert len(json.loads(r.stdout)["outputs"]) >= 7  # every format, WPML included for this camera


@pytest.mark.slow
@pytest.mark.parametrize("long_side", ["along", "across"])
def test_every_output_states_the_aircrafts_yaw_the_mission_flies(tmp_path, long_side):
    """heading_deg is the track; yaw_deg in the CSV and the GeoPackage is the heading the
    .plan commands (CONDITION_YAW), a quarter turn off the track for a long-side-along plan
    (the files said 90 where the .plan yawed to 180)."""
    import csv
    import subprocess
    import sys

    out = tmp_path / long_side
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis",
            "plan",
            str(SAMPLES / "quarry_l_shape.geojson"),
            "--camera",
            "DJI Phantom 4 RTK",
            "--height",
            "70",
            "--long-side",
            long_side,
            "--out",
            str(out),
            "--format",
            "csv,gpkg,qgc",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "quarry_l_shape_stations.csv").read_text().splitlines()))
    yaw = np.array([float(r["yaw_deg"]) for r in rows])
    track = np.array([float(r["heading_deg"]) for r in rows])
    turn = (yaw - track) % 360
    assert np.allclose(turn, 90.0 if long_side == "along" else 0.0, atol=0.02)
    mission = json.loads((out / "quarry_l_shape.plan").read_text())
    items = [it for it in mission["mission"]["items"] if it.get("type") == "SimpleItem"]
    commanded = {round(it["params"][0]) % 360 for it in items if it["command"] == 115}  # CONDITION_YAW
    commanded |= {
        round(it["params"][3]) % 360
        for it in items  # a waypoint's yaw (PX4)
        if it["command"] == 16 and it["params"][3] is not None
    }
    if long_side == "along":
        assert commanded and commanded <= {round(v) % 360 for v in yaw}
    import geopandas as gpd

    st = gpd.read_file(out / "quarry_l_shape.gpkg", layer="camera_stations", engine="pyogrio")
    assert np.allclose(st.sort_values("seq")["yaw_deg"].to_numpy(), yaw, atol=0.01)


def _fiji(lon_w, lon_e, lat0=-16.80, lat1=-16.79):
    """A ring from lon_w east to lon_e across 180 (lon_e < 0), in -180..180."""
    return [[lon_w, lat0], [180.0, lat0], [180.0, lat1], [lon_w, lat1], [lon_w, lat0]], [
        [-180.0, lat0],
        [lon_e, lat0],
        [lon_e, lat1],
        [-180.0, lat1],
        [-180.0, lat0],
    ]


def test_a_geojson_cut_at_the_antimeridian_reads_as_one_area(tmp_path):
    """RFC 7946 section 3.1.9: a geometry crossing 180 is cut into parts there."""
    west, east = _fiji(179.994, -179.993)
    path = tmp_path / "cut.geojson"
    path.write_text(
        json.dumps(
            {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPolygon", "coordinates": [[west], [east]]}}
        )
    )
    area = SurveyArea.read(path)
    assert area.area_m2 == pytest.approx(geodesic_m2(west) + geodesic_m2(east), rel=2e-3)
    assert area.utm.geom_type == "Polygon"  # one piece, the cut closed


def test_a_no_fly_zone_across_the_antimeridian_stays_small(tmp_path, db):
    import shapely

    from flightplan_gis.area import read_no_fly

    ring = [[179.994, -16.80], [-179.993, -16.80], [-179.993, -16.79], [179.994, -16.79], [179.994, -16.80]]
    area = SurveyArea.from_geometry(shapely.Polygon(ring), name="fiji")
    zone = [[179.999, -16.797], [-179.999, -16.797], [-179.999, -16.795], [179.999, -16.795], [179.999, -16.797]]
    path = tmp_path / "zone.geojson"
    path.write_text(
        json.dumps({"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [zone]}})
    )
    nf = read_no_fly(path, area)
    assert shapely.get_num_coordinates(nf) < 2000  # densified before the shift it had 720,003
    assert nf.area == pytest.approx(
        abs(Geod(ellps="WGS84").polygon_area_perimeter([p[0] for p in zone], [p[1] for p in zone])[0])
        * area.scale_factor**2,
        rel=0.02,
    )


@pytest.mark.slow
def test_a_rerun_names_an_earlier_plans_mission_files_and_a_wrong_zone(tmp_path):
    import subprocess
    import sys

    run = [
        sys.executable,
        "-m",
        "flightplan_gis",
        "plan",
        str(SAMPLES / "quarry_l_shape.geojson"),
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--out",
        str(tmp_path),
    ]
    first = subprocess.run(
        run + ["--height", "60", "--endurance-min", "5", "--format", "qgc"], capture_output=True, text=True
    )
    assert first.returncode == 0, first.stderr
    flights = sorted(p.name for p in tmp_path.glob("*.plan"))
    assert len(flights) > 1
    again = subprocess.run(run + ["--height", "90", "--format", "gpkg"], capture_output=True, text=True)
    assert again.returncode == 0 and "earlier plan of this area" in again.stderr and flights[0] in again.stderr
    wrong = subprocess.run(run + ["--height", "90", "--utm-epsg", "32610"], capture_output=True, text=True)
    assert wrong.returncode == 2 and "is not this area's zone" in wrong.stderr and "32756" in wrong.stderr


def test_each_station_names_its_own_segment_when_a_flight_splits_a_run(db):
    """Stations.segment indexes FlightPlan.segments (it held the run's index: a run the battery
    split cut in two put its second half's stations in the wrong segment). A 3 min battery:
    some of its flights start mid-strip."""
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    plan = plan_survey(
        area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29), PlanSettings(height_m=60, endurance_min=3)
    )
    assert len(plan.flights) > 1
    split = sum(1 for f in plan.flights[1:] if plan.stations.strip[f.first] == plan.stations.strip[f.first - 1])
    assert split >= 1  # a flight starts mid-strip: the case that was wrong
    for i, k in enumerate(plan.stations.segment):
        seg = plan.segments[k]
        assert seg.first <= i <= seg.last and seg.flight == plan.stations.flight[i]
