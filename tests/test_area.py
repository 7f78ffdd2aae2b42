"""Reading survey areas: formats, CRSs, several polygons, corners, validation."""

import json
import zipfile

import geopandas as gpd
import pytest
import shapely
from shapely.geometry import Polygon

from flightplan_gis.area import SurveyArea, utm_epsg_for
from flightplan_gis.coords import parse_angle, parse_point
from flightplan_gis.errors import AreaError, InputError
from tests.conftest import SAMPLES


@pytest.mark.parametrize("name", ["football_field", "quarry_l_shape", "paddock_with_dam"])
def test_kml_and_geojson_samples_agree(name):
    k = SurveyArea.read(SAMPLES / f"{name}.kml")
    g = SurveyArea.read(SAMPLES / f"{name}.geojson")
    assert k.utm_epsg == g.utm_epsg == 32756
    assert k.area_m2 == pytest.approx(g.area_m2, rel=1e-9)


def test_football_field_is_100_by_60():
    """The sample was drawn 100 x 60 m on the UTM grid; on the ground (the ellipsoid, pyproj's
    geodesic area of its corners) it is 6000 / k² with the zone's scale factor k there."""
    from pyproj import Geod

    a = SurveyArea.read(SAMPLES / "football_field.kml")
    assert a.utm.area == pytest.approx(6000, rel=1e-4)
    lon, lat = a.wgs84.exterior.coords.xy
    geodesic = abs(Geod(ellps="WGS84").polygon_area_perimeter(lon, lat)[0])
    assert a.area_m2 == pytest.approx(geodesic, rel=1e-9)
    assert a.area_m2 == pytest.approx(6000 / a.scale_factor**2, rel=1e-5) and a.area_m2 > 6002


def test_hole_is_kept():
    a = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    assert len(a.utm.interiors) == 1


def test_gpkg_shapefile_kmz_in_other_crs(tmp_path):
    src = gpd.read_file(SAMPLES / "quarry_l_shape.geojson")
    ref = SurveyArea.read(SAMPLES / "quarry_l_shape.geojson").area_m2
    src.to_crs(3857).to_file(tmp_path / "q.gpkg", layer="site", engine="pyogrio")
    src.to_crs(28356).to_file(tmp_path / "q.shp", engine="pyogrio")
    for f in ("q.gpkg", "q.shp"):
        # the same vertices; each edge is now straight in the file's CRS (a rhumb line in Web
        # Mercator), not in lon/lat, so the area differs by the edges' bows (7e-6 here);
        # test_input_crs holds the edges themselves to a centimetre
        assert SurveyArea.read(tmp_path / f).area_m2 == pytest.approx(ref, rel=5e-5)
    with zipfile.ZipFile(tmp_path / "q.kmz", "w") as z:
        z.write(SAMPLES / "quarry_l_shape.kml", "doc.kml")
    assert SurveyArea.read(tmp_path / "q.kmz").area_m2 == pytest.approx(ref, rel=1e-6)


GOOGLE_EARTH_KML = """<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2" xmlns:gx="http://www.google.com/kml/ext/2.2">
<Document><name>site.kml</name>
<Style id="s"><PolyStyle><color>7f00ff00</color></PolyStyle></Style>
<Folder><name>Blocks</name>
 <Placemark><name>North</name><styleUrl>#s</styleUrl>
  <MultiGeometry>
   <Polygon><outerBoundaryIs><LinearRing><coordinates>
    151.70,-32.890,12 151.702,-32.890,12 151.702,-32.889,12 151.70,-32.889,12 151.70,-32.890,12
   </coordinates></LinearRing></outerBoundaryIs></Polygon>
   <Point><coordinates>151.701,-32.8895,0</coordinates></Point>
  </MultiGeometry></Placemark>
 <Folder><name>Sub</name>
 <Placemark><name>South</name><styleUrl>#s</styleUrl>
   <Polygon><outerBoundaryIs><LinearRing><coordinates>
    151.70,-32.892,5 151.702,-32.892,5 151.702,-32.891,5 151.70,-32.891,5 151.70,-32.892,5
   </coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>
 </Folder>
 <Placemark><name>Pin</name><Point><coordinates>151.71,-32.89,0</coordinates></Point></Placemark>
</Folder></Document></kml>"""


def test_google_earth_kml_folders_multigeometry_3d(tmp_path):
    f = tmp_path / "site.kml"
    f.write_text(GOOGLE_EARTH_KML)
    both = SurveyArea.read(f)
    north = SurveyArea.read(f, feature="North")
    south = SurveyArea.read(f, feature="South")
    assert both.area_m2 == pytest.approx(north.area_m2 + south.area_m2, rel=1e-9)
    assert north.name == "North"
    with pytest.raises(AreaError, match="North"):
        SurveyArea.read(f, feature="Nord")


def test_corners_decimal_and_dms_agree():
    dd = "-32.8933,151.7028;-32.8933,151.7039;-32.8939,151.7039;-32.8939,151.7028"
    a = SurveyArea.from_corners(dd)
    assert a.utm_epsg == 32756
    lat, hemi = parse_angle("32°53'35.88\"S")
    assert hemi == "S" and lat == pytest.approx(-32.8933)
    assert parse_point("32°53'35.88\"S 151°42'10.08\"E") == pytest.approx((151.7028, -32.8933))
    assert parse_point("151°42'10.08\"E, 32°53'35.88\"S") == pytest.approx((151.7028, -32.8933))
    with pytest.raises(InputError):
        parse_angle("32°61'00\"S")


def test_utm_zone_north_and_south():
    assert utm_epsg_for(151.7, -32.9) == 32756
    assert utm_epsg_for(8.55, 47.4) == 32632
    assert utm_epsg_for(-0.1, 51.5) == 32630


def test_area_across_two_zones_is_planned_in_one_and_stays_right():
    # a 2 km x 1 km block straddling 12 E (zones 32 and 33)
    g = Polygon([(11.987, 47.0), (12.013, 47.0), (12.013, 47.009), (11.987, 47.009)])
    a = SurveyArea.from_geometry(g)
    assert a.utm_epsg in (32632, 32633)
    geod_area = abs(__import__("pyproj").Geod(ellps="WGS84").geometry_area_perimeter(g)[0])
    assert a.area_m2 == pytest.approx(geod_area, rel=2e-3)
    assert any("zones" in n for n in a.notes)


def test_antimeridian_is_planned():
    g = Polygon([(179.995, -16.0), (-179.995, -16.0), (-179.995, -16.005), (179.995, -16.005)])
    a = SurveyArea.from_geometry(g)
    assert a.area_m2 == pytest.approx(1070 * 553, rel=0.02)
    assert a.lon_shift == 360


@pytest.mark.parametrize(
    "geom,needle",
    [
        (Polygon([(0, 0), (1, 1), (1, 0), (0, 1)]), "self-intersection"),
        (Polygon([(-32.9, 151.7), (-32.9, 151.71), (-32.91, 151.71)]), "swapped"),
        (Polygon([(10, 84.1), (10.1, 84.1), (10.1, 84.2)]), "beyond UTM"),
        (Polygon([(151.7, -32.9), (151.700001, -32.9), (151.700001, -32.900001)]), "too small"),
        (Polygon([(100, 10), (130, 10), (130, 40), (100, 40)]), "larger than"),
        (shapely.LineString([(0, 0), (1, 1)]), "no polygon"),
    ],
)
def test_validation(geom, needle):
    with pytest.raises(AreaError, match=needle):
        SurveyArea.from_geometry(geom)


def test_repair_fixes_a_bow_tie():
    bow = Polygon([(151.70, -32.89), (151.71, -32.90), (151.71, -32.89), (151.70, -32.90)])
    with pytest.raises(AreaError, match="--repair"):
        SurveyArea.from_geometry(bow)
    assert SurveyArea.from_geometry(bow, repair=True).area_m2 > 0


def test_points_only_geojson(tmp_path):
    f = tmp_path / "pts.geojson"
    f.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {"type": "Feature", "properties": {}, "geometry": {"type": "Point", "coordinates": [151.7, -32.9]}}
                ],
            }
        )
    )
    with pytest.raises(AreaError, match="no polygon"):
        SurveyArea.read(f)


@pytest.mark.parametrize(
    "path",
    [p for p in sorted(SAMPLES.glob("*.kml")) + sorted(SAMPLES.glob("*.geojson")) if "centreline" not in p.name],
    ids=lambda p: p.name,
)
def test_plain_reader_agrees_with_gdal(path, monkeypatch):
    """Plain KML and GeoJSON are read without GDAL (start-up time); the same file through GDAL
    gives the same polygons and name."""
    from flightplan_gis import area_files as area_mod

    assert area_mod._read_plain(path, path.suffix) is not None
    fast_geom, fast_name, _ = area_mod.read_polygons(path)
    monkeypatch.setattr(area_mod, "_read_plain", lambda *a: None)
    gdal_geom, gdal_name, _ = area_mod.read_polygons(path)
    assert fast_name == gdal_name
    assert shapely.equals_exact(fast_geom, shapely.force_2d(gdal_geom), 1e-12)


def test_a_small_plan_imports_no_pandas():
    """`flightplan plan --json` on a KML area needs numpy, shapely and pyproj only."""
    import subprocess
    import sys

    code = (
        "import sys, io, contextlib; from flightplan_gis import cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    cli.main(['plan', r'{SAMPLES / 'football_field.kml'}', '--camera', 'Canon EOS 6D', '--focal', '24',"
        " '--height', '30', '--json'])\n"
        "print(sorted(m for m in ('pandas', 'geopandas', 'pyogrio', 'fiona', 'rasterio', 'matplotlib')"
        " if m in sys.modules))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


@pytest.mark.parametrize("lon0,lat0,span", [(15.0, 45.0, 0.2), (17.9, 60.0, 2.0), (12.1, -70.0, 1.0)])
def test_convergence_of_many_stations_is_projs(lon0, lat0, span):
    """Past a few thousand stations the meridian convergence is interpolated on a grid of
    PROJ's values: within 1e-6 degrees of PROJ's own at each, even 2.9 degrees off the central
    meridian at 60 N over 4 x 2 degrees (PROJ's factors at 267,000 stations took 0.3 s of a
    2 s plan)."""
    import numpy as np

    from flightplan_gis.area import CONVERGENCE_EXACT_UP_TO, proj_of, utm_epsg_for

    rng = np.random.default_rng(7)
    lon = lon0 + rng.uniform(-span, span, 4 * CONVERGENCE_EXACT_UP_TO)
    lat = lat0 + rng.uniform(-span / 2, span / 2, len(lon))
    epsg = utm_epsg_for(lon0, lat0)
    area = SurveyArea.__new__(SurveyArea)
    object.__setattr__(area, "utm_epsg", epsg)
    exact = np.asarray(proj_of(epsg).get_factors(lon, lat).meridian_convergence)
    assert np.abs(area.convergence_at(lon, lat) - exact).max() < 1e-6
    assert np.abs(exact).max() > 0.1  # the control: far from zero, so the test can fail
