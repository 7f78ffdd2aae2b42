"""Messages that say what was wrong in the user's terms and how to fix it: one line, exit 2,
no traceback; each case was a message that named the wrong cause, the wrong option, an
internal of GDAL or GEOS, or said nothing at all (exit 0 with a wrong result)."""

import json
import zipfile

import geopandas as gpd
import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process

FIELD = str(SAMPLES / "football_field.geojson")
MINI = ["--camera", "DJI Mini 4 Pro", "--height", "60"]


def refused(r, *needles):
    assert r.returncode == 2, (r.returncode, r.stdout[-500:], r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for n in needles:
        assert n.lower() in lines[0].lower(), lines[0]
    return lines[0]


# --- exit 0 with a wrong result, or a traceback --------------------------------------------


def test_a_battery_reserve_written_as_a_fraction_is_refused():
    # 0.2 was planned as 0.2 % and printed "0 % kept in reserve"
    refused(flightplan_in_process("plan", FIELD, *MINI, "--reserve", "0.2"), "--reserve", "fraction", "20")


@pytest.mark.parametrize("focal,hint", [("24", "35 mm-equivalent"), ("50", "6.72 mm")])
def test_a_focal_length_that_a_fixed_lens_camera_does_not_have_is_refused(focal, hint):
    # 24 mm (the Mini 4 Pro's 35 mm-equivalent) was planned as a 24 mm lens: GSD 3.5x too fine
    refused(flightplan_in_process("plan", FIELD, *MINI, "--focal", focal), "fixed 6.72 mm lens", hint, "--focal")


def test_a_focal_length_within_the_exif_rounding_of_a_fixed_lens_is_taken():
    r = flightplan_in_process("plan", FIELD, *MINI, "--focal", "6.7", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["focal_mm"] == pytest.approx(6.7)


def test_a_centreline_of_one_repeated_point_is_refused():
    r = flightplan_in_process(
        "plan", *MINI, "--corridor-width", "50", "--centreline", "-32.894,151.703;-32.894,151.703"
    )
    refused(r, "no length", "distinct points")


def test_a_centreline_in_the_southern_hemisphere_is_read_after_a_space():
    r = flightplan_in_process(
        "plan", *MINI, "--corridor-width", "50", "--centreline", "-32.894,151.703;-32.896,151.706"
    )
    assert r.returncode == 0, r.stderr


def test_terrain_follow_without_a_dem_is_refused():
    refused(flightplan_in_process("plan", FIELD, *MINI, "--terrain", "follow"), "--dem")


def test_formats_without_an_output_folder_say_nothing_was_written():
    r = flightplan_in_process("plan", FIELD, *MINI, "--format", "kml,qgc")
    assert r.returncode == 0 and "no file was written" in r.stderr and "--out" in r.stderr
    r = flightplan_in_process("plan", FIELD, *MINI)
    assert "no file was written" not in r.stderr


def _dem(path, values, crs="EPSG:32756", count=1, dtype="float32"):
    import rasterio
    from pyproj import Transformer
    from rasterio.transform import from_origin

    x, y = Transformer.from_crs(4326, 32756, always_xy=True).transform(151.7037, -32.8939)
    data = np.broadcast_to(np.asarray(values, dtype=dtype), (count, 40, 40))
    with rasterio.open(
        path, "w", driver="GTiff", width=40, height=40, count=count, dtype=dtype, crs=crs,
        transform=from_origin(x - 200, y + 200, 10, 10),
    ) as d:  # fmt: skip
        d.write(data)
    return path


@pytest.mark.parametrize("value", [11_908.0 * 100, 1e6, -1200.0])
def test_a_dem_with_elevations_no_terrain_has_is_refused(tmp_path, value):
    # a DEM in centimetres put the missions' altitudes at 13,955 m, blaming the airspace
    dem = _dem(tmp_path / "dem.tif", value)
    refused(flightplan_in_process("plan", FIELD, *MINI, "--dem", dem), "no terrain has", "centimetres")


def test_an_image_given_as_a_dem_is_refused(tmp_path):
    dem = _dem(tmp_path / "ortho.tif", 128, count=3, dtype="uint8")
    refused(flightplan_in_process("plan", FIELD, *MINI, "--dem", dem), "image", "not a dem")


# --- the wrong cause, or an option the command does not have -------------------------------


def test_a_no_fly_file_without_polygons_is_named_as_the_no_fly_file(tmp_path):
    path = tmp_path / "nfz.geojson"
    gpd.GeoDataFrame(geometry=[LineString([(151.703, -32.894), (151.704, -32.893)])], crs=4326).to_file(path)
    line = refused(flightplan_in_process("plan", FIELD, *MINI, "--no-fly", path), "--no-fly", "must be polygons")
    assert "corridor" not in line


def test_a_corner_in_the_wrong_hemisphere_is_named():
    corners = "32°53'30\"S,151°42'11\"E;32°53'30\"S,151°42'15\"E;32°53'35\"S,151°42'15\"E;32°53'35\"S,151°42'11\"W"
    line = refused(flightplan_in_process("plan", *MINI, "--corners", corners), "corner 4", "hemisphere")
    assert "order" not in line
    refused(flightplan_in_process("plan", *MINI, "--corners", "-32.89,151.70;" * 3 + "-32.89,151.70"), "same point")


def test_the_check_takes_its_area_from_the_plan_and_asks_for_area_by_its_option(tmp_path):
    r = flightplan_in_process("check", tmp_path, "--camera", "DJI Mini 4 Pro")
    refused(r, "--area FILE")
    r = flightplan_in_process("options", FIELD, "--camera", "DJI Mini 4 Pro", "--min-height", "50")
    refused(r, "flightplan options", "--area")


def test_an_unknown_argument_is_said_by_the_command_that_got_it():
    refused(flightplan_in_process("plan", FIELD, *MINI, "--bogus", "3"), "flightplan plan:", "--bogus")


def test_the_gpkg_altitude_frame_is_named_as_given(tmp_path):
    out = tmp_path / "out"
    r = flightplan_in_process("plan", FIELD, *MINI, "--out", out, "--format", "gpkg", "--gpkg-frame", "amsl")
    line = refused(r, "--gpkg-frame amsl", "--dem")
    assert "--alt-frame" not in line and not out.exists()


# --- GDAL's and GEOS's words ---------------------------------------------------------------


def _write(path, data):
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


@pytest.mark.parametrize(
    "name,content,needles",
    [
        ("garbage.geojson", "this is not json {", ("not a readable geojson",)),
        ("page.kml", "<!DOCTYPE html><html><body>Sign in</body></html>", ("web page", "download")),
        ("page2.kml", "<html><head></head><body>x</body></html>", ("web page",)),
        ("ff.kml", '{"type": "FeatureCollection", "features": []}', ("is geojson", ".geojson")),
    ],
)
def test_a_file_that_is_not_what_its_extension_says(tmp_path, name, content, needles):
    line = refused(flightplan_in_process("plan", _write(tmp_path / name, content), *MINI), *needles)
    assert "driver" not in line.lower() and "doctype" not in line.lower()


def test_a_kml_with_comma_decimals_is_explained(tmp_path):
    kml = (
        '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon><outerBoundaryIs><LinearRing>'
        "<coordinates>151,703 -32,894 151,704 -32,894 151,704 -32,893 151,703 -32,894</coordinates>"
        "</LinearRing></outerBoundaryIs></Polygon></Placemark></kml>"
    )
    line = refused(flightplan_in_process("plan", _write(tmp_path / "c.kml", kml), *MINI), "not closed", "decimal")
    assert "IllegalArgumentException" not in line


def test_a_shapefile_missing_its_index_and_a_zip_missing_its_parts(tmp_path):
    poly = Polygon([(151.703, -32.894), (151.704, -32.894), (151.704, -32.893)])
    gpd.GeoDataFrame(geometry=[poly], crs=4326).to_file(tmp_path / "a.shp")
    with zipfile.ZipFile(tmp_path / "a.zip", "w") as z:
        z.write(tmp_path / "a.shp", "a.shp")
    (tmp_path / "a.shx").unlink()
    line = refused(flightplan_in_process("plan", tmp_path / "a.shp", *MINI), ".shx", "all its files")
    assert "SHAPE_RESTORE_SHX" not in line
    refused(flightplan_in_process("plan", tmp_path / "a.zip", *MINI), "lacks its .shx and .dbf")


def test_a_layer_that_is_not_there_lists_the_layers(tmp_path):
    path = tmp_path / "two.gpkg"
    for name in ("north", "south"):
        poly = Point(151.703, -32.894).buffer(0.001)
        gpd.GeoDataFrame({"name": [name]}, geometry=[poly], crs=4326).to_file(path, layer=name)
    refused(flightplan_in_process("plan", path, "--layer", "east", *MINI), "no layer 'east'", "north, south")


def test_a_geojson_in_projected_coordinates_is_said_to_be_projected(tmp_path):
    doc = {
        "type": "Feature",
        "properties": {},
        "geometry": {"type": "Polygon", "coordinates": [[[378706, 6359706], [378806, 6359706], [378806, 6359806],
                                                          [378706, 6359706]]]},
    }  # fmt: skip
    path = _write(tmp_path / "utm.geojson", json.dumps(doc))
    line = refused(flightplan_in_process("plan", path, *MINI), "look projected", "EPSG:4326")
    assert "latitude" not in line


def test_an_area_over_a_small_limit_is_not_said_to_be_0_km2():
    line = refused(flightplan_in_process("plan", FIELD, *MINI, "--max-area-km2", "0.001"), "0.006 km²")
    assert " 0 km²" not in line


def test_features_without_geometry_are_said_so(tmp_path):
    doc = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": None}]}
    refused(flightplan_in_process("plan", _write(tmp_path / "n.geojson", json.dumps(doc)), *MINI), "without geometry")


def test_a_home_point_with_its_coordinates_swapped_is_said_so():
    """Typed the command line's way (LAT,LON) into a dialog's x,y point, the home was "inf km
    from the area"; now the swap is named, with both orders."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.errors import InputError
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = SurveyArea.read(FIELD)
    setup = ImagingSetup(CameraDatabase.load().get("DJI Mini 4 Pro"), 6.72)
    with pytest.raises(InputError) as e:
        plan_survey(area, setup, PlanSettings(height_m=60, home_lonlat=(-32.894, 151.703)))
    msg = str(e.value)
    assert "wrong way round" in msg and "LAT,LON" in msg and "LON,LAT" in msg and "inf" not in msg
