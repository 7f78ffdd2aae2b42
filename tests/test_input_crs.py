"""Area, no-fly and centreline files in any CRS read as their CRS draws them; datum shifts
by the transformation PROJ ranks first for the place, said when lesser, refused when only a
ballpark offset is left; several polygon layers refused; this planner's own outputs given
back as an area read as their survey area; damaged archives refused by member.

The truth is pyproj's own, point by point: points along each straight edge of the file,
interpolated in the file's CRS with numpy, taken to the area's UTM zone by
``pyproj.Transformer`` (no code of the planner), and their distance to the outline read."""

import os
import zipfile
from pathlib import Path

import geopandas as gpd
import numpy as np
import pytest
import shapely
from pyproj import CRS, Geod, Transformer
from shapely.geometry import LineString, Polygon

from flightplan_gis.area import SurveyArea, read_no_fly
from flightplan_gis.corridor import corridor_area, read_centreline
from flightplan_gis.datum import to_wgs84
from flightplan_gis.errors import AreaError
from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process

#: (CRS of the file, a place inside its area of use): a national TM grid, a Lambert conic,
#: Web Mercator, a UTM zone, a UTM zone one zone west of the area's own, a state plane grid
#: in US survey feet.
PROJECTED = [
    (3006, (15.0, 60.0)),  # SWEREF99 TM, Sweden
    (2154, (2.5, 46.5)),  # RGF93 / Lambert-93, France
    (3857, (36.8, -1.3)),  # Web Mercator, Kenya
    (32756, (151.2, -33.9)),  # UTM 56S, Sydney
    (32632, (13.2, 47.5)),  # UTM 32N for a place in zone 33
    (2263, (-73.9, 40.75)),  # NAD83 / New York Long Island (ftUS)
]


def _unit(epsg) -> float:
    return CRS.from_user_input(epsg).axis_info[0].unit_conversion_factor


def _long_block(epsg, lonlat, length_m=30_000.0, width_m=2_000.0):
    """A block with two straight 30 km edges, at 20 degrees to the file's grid, in its units."""
    x, y = Transformer.from_crs(4326, epsg, always_xy=True).transform(*lonlat)
    u = 1.0 / _unit(epsg)
    a = np.radians(20.0)
    d = np.array([np.cos(a), np.sin(a)]) * length_m * u
    n = np.array([-np.sin(a), np.cos(a)]) * width_m * u
    p0 = np.array([x, y]) - d / 2
    return [tuple(p0), tuple(p0 + d), tuple(p0 + d + n), tuple(p0 + n)]


def _edge_points(corners, n=301):
    """Points along each straight edge (interpolated in the file's CRS)."""
    ring = np.array(corners + corners[:1], dtype=float)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.vstack([a + t * (b - a) for a, b in zip(ring[:-1], ring[1:])])


def _worst_offset(epsg, corners, outline_utm, utm_epsg) -> float:
    pts = _edge_points(corners)
    x, y = Transformer.from_crs(epsg, utm_epsg, always_xy=True).transform(pts[:, 0], pts[:, 1])
    return float(shapely.distance(shapely.points(x, y), outline_utm.boundary).max())


@pytest.mark.parametrize("epsg,lonlat", PROJECTED)
def test_a_straight_edge_in_a_projected_crs_stays_straight_in_that_crs(tmp_path, epsg, lonlat):
    corners = _long_block(epsg, lonlat)
    path = tmp_path / "block.gpkg"
    gpd.GeoDataFrame({"name": ["block"]}, geometry=[Polygon(corners)], crs=epsg).to_file(path)
    area = SurveyArea.read(path)
    # before: only the vertices were reprojected and the edges re-drawn straight in lon/lat,
    # 13-57 m off a 30 km edge; now within a centimetre of pyproj's own points of the edge
    assert _worst_offset(epsg, corners, area.utm, area.utm_epsg) < 0.01


def test_a_shapefile_and_a_geojson_with_a_crs_member_read_the_same_way(tmp_path):
    epsg, lonlat = 2154, (2.5, 46.5)
    corners = _long_block(epsg, lonlat)
    frame = gpd.GeoDataFrame({"name": ["block"]}, geometry=[Polygon(corners)], crs=epsg)
    for name, driver in (("block.shp", "ESRI Shapefile"), ("block.geojson", "GeoJSON")):
        frame.to_file(tmp_path / name, driver=driver)
        area = SurveyArea.read(tmp_path / name)
        assert _worst_offset(epsg, corners, area.utm, area.utm_epsg) < 0.01, name


def test_no_fly_zones_in_a_projected_crs_keep_their_straight_edges(tmp_path):
    epsg, lonlat = 3006, (15.0, 60.0)
    corners = _long_block(epsg, lonlat, length_m=24_000.0, width_m=600.0)
    gpd.GeoDataFrame({"name": ["zone"]}, geometry=[Polygon(corners)], crs=epsg).to_file(tmp_path / "nfz.gpkg")
    big = _long_block(epsg, lonlat, length_m=26_000.0, width_m=3_000.0)
    gpd.GeoDataFrame({"name": ["a"]}, geometry=[Polygon(big)], crs=epsg).to_file(tmp_path / "area.gpkg")
    area = SurveyArea.read(tmp_path / "area.gpkg")
    zone = read_no_fly(tmp_path / "nfz.gpkg", area)
    assert _worst_offset(epsg, corners, zone, area.utm_epsg) < 0.01


@pytest.mark.parametrize("epsg,lonlat", [(3006, (15.0, 60.0)), (27700, (-1.5, 52.5))])
def test_a_straight_centreline_in_a_projected_crs_gives_a_corridor_along_it(tmp_path, epsg, lonlat):
    x, y = Transformer.from_crs(4326, epsg, always_xy=True).transform(*lonlat)
    line = [(x - 12_000.0, y - 4_000.0), (x + 12_000.0, y + 4_000.0)]
    path = tmp_path / "line.gpkg"
    gpd.GeoDataFrame({"name": ["line"]}, geometry=[LineString(line)], crs=epsg).to_file(path)
    centre, name, _ = read_centreline(path)
    area, _ = corridor_area(centre, 80.0, name)
    t = np.linspace(0.0, 1.0, 401)[:, None]
    pts = np.array(line[0]) + t * (np.array(line[1]) - np.array(line[0]))
    ux, uy = Transformer.from_crs(epsg, area.utm_epsg, always_xy=True).transform(pts[:, 0], pts[:, 1])
    # every point of the true line is 40 m (the half width, in grid metres) from the sides
    d = shapely.distance(shapely.points(ux, uy)[5:-5], area.utm.boundary)
    k = area.scale_factor
    assert np.abs(d - 40.0 * k).max() < 0.05


# --- datum shifts --------------------------------------------------------------------------


def _square(tmp_path, epsg, lonlat, name, side_m=1000.0):
    x, y = Transformer.from_crs(4326, epsg, always_xy=True).transform(*lonlat)
    s = side_m / 111_000.0 if CRS(epsg).is_geographic else side_m / _unit(epsg)
    path = tmp_path / f"{name}.gpkg"
    poly = Polygon([(x, y), (x + s, y), (x + s, y + s), (x, y + s)])
    gpd.GeoDataFrame({"name": [name]}, geometry=[poly], crs=epsg).to_file(path)
    return path


@pytest.mark.parametrize(
    "epsg,lonlat,grid",
    [
        (26716, (-87.0, 36.0), "us_noaa_conus.tif"),  # NAD27 / UTM 16N, Tennessee
        (4267, (-100.0, 40.0), "us_noaa_conus.tif"),  # NAD27 lon/lat, Nebraska
        (27700, (-1.5, 52.5), "uk_os_OSTN15_NTv2_OSGBtoETRS.tif"),  # British National Grid
        (4202, (145.0, -37.5), "au_icsm_A66_National_13_09_01.tif"),  # AGD66, Victoria
    ],
)
def test_a_datum_whose_best_shift_needs_a_missing_grid_is_shifted_by_the_next_and_says_so(tmp_path, epsg, lonlat, grid):
    if _grid_found(grid):
        pytest.skip(f"{grid} is installed here")
    area = SurveyArea.read(_square(tmp_path, epsg, lonlat, "site"))
    said = [n for n in area.notes if "WGS 84" in n]
    assert len(said) == 1, area.notes
    assert grid in said[0] and "PROJ_NETWORK=ON" in said[0] and "pyproj sync" in said[0]
    # the shift is a datum shift, not PROJ's ballpark offset (which keeps the file's own
    # lon/lat numbers): the corner lies metres to hundreds of metres from those
    x, y = Transformer.from_crs(4326, epsg, always_xy=True).transform(*lonlat)
    own = Transformer.from_crs(epsg, CRS(epsg).geodetic_crs, always_xy=True).transform(x, y)
    got = shapely.get_coordinates(area.wgs84)
    off = Geod(ellps="WGS84").inv(*own, *got[np.argmin(np.hypot(*(got - own).T))])[2]
    assert off > 3.0  # NAD27, OSGB36, DHDN lie metres to hundreds of metres from WGS 84


def _grid_found(name: str) -> bool:
    from pyproj.datadir import get_data_dir, get_user_data_dir

    from flightplan_gis.datum import SYSTEM_PROJ_DIRS

    dirs = [*get_data_dir().split(os.pathsep), get_user_data_dir(), *SYSTEM_PROJ_DIRS]
    return any((Path(d) / name).exists() for d in dirs)


@pytest.mark.skipif(not Path("/usr/share/proj/BETA2007.gsb").exists(), reason="Debian's proj-data is not installed")
def test_a_grid_of_the_systems_proj_data_is_used(tmp_path):
    """DHDN in Germany: Debian's proj-data holds BETA2007.gsb (the grid of 'DHDN to WGS 84
    (4)', 1 m), so that shift is used, without a note, and the corner lands where PROJ's grid
    puts it, not where the 3 m Helmert shift 'DHDN to WGS 84 (2)' would."""
    from pyproj.transformer import TransformerGroup

    path = _square(tmp_path, 31467, (9.5, 50.5), "site")
    area = SurveyArea.read(path)
    assert not [n for n in area.notes if "WGS 84" in n], area.notes
    x, y = Transformer.from_crs(4326, 31467, always_xy=True).transform(9.5, 50.5)
    group = TransformerGroup(31467, 4326, always_xy=True)
    by = {t.description: t for t in group.transformers}
    grid = next(t for d, t in by.items() if "DHDN to WGS 84 (4)" in d)
    helmert = next(t for d, t in by.items() if "DHDN to WGS 84 (2)" in d)
    got = shapely.get_coordinates(area.wgs84)
    corner = got[np.argmin(np.hypot(*(got - grid.transform(x, y)).T))]
    geod = Geod(ellps="WGS84")
    assert geod.inv(*grid.transform(x, y), *corner)[2] < 0.01
    assert geod.inv(*helmert.transform(x, y), *corner)[2] > 0.2


@pytest.mark.parametrize(
    "epsg,lonlat",
    [(3828, (121.0, 23.5)), (4199, (31.0, 27.0)), (4241, (-77.3, 18.1))],  # TWD67 TM2, Egypt 1930, Jamaica 1875
)
def test_a_datum_with_only_a_ballpark_offset_to_wgs84_is_refused_in_one_line(tmp_path, epsg, lonlat):
    path = _square(tmp_path, epsg, lonlat, "site")
    with pytest.raises(AreaError, match="ballpark") as e:
        SurveyArea.read(path)
    assert f"EPSG:{epsg}" in str(e.value) and "\n" not in str(e.value)
    r = flightplan_in_process("plan", path, "--camera", "DJI Mavic 3 Enterprise", "--height", "80")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "ballpark" in r.stderr


def test_a_crs_with_no_datum_on_the_wgs84_or_grs80_ellipsoid_is_taken_as_wgs84_with_a_note():
    for text in ("+proj=longlat +ellps=GRS80 +no_defs", "+proj=utm +zone=33 +ellps=WGS84 +units=m +no_defs"):
        t, notes = to_wgs84(CRS(text), (15.0, 60.0, 15.1, 60.1), "f.shp")
        assert t is not None and len(notes) == 1 and "names no datum" in notes[0], text
    with pytest.raises(AreaError, match="ballpark"):  # another ellipsoid: a datum left out
        to_wgs84(CRS("+proj=longlat +ellps=intl +no_defs"), (15.0, 60.0, 15.1, 60.1), "f.shp")


@pytest.mark.parametrize("epsg,lonlat", [(2154, (2.5, 46.5)), (3006, (15.0, 60.0)), (32633, (15.0, 47.0))])
def test_a_datum_shift_within_a_metre_goes_without_a_note(tmp_path, epsg, lonlat):
    area = SurveyArea.read(_square(tmp_path, epsg, lonlat, "site"))
    assert not [n for n in area.notes if "WGS 84" in n], area.notes


def test_a_local_engineering_crs_is_refused_in_one_line(tmp_path):
    local = CRS.from_wkt(
        'ENGCRS["site grid",EDATUM["site"],CS[Cartesian,2],AXIS["x",east,LENGTHUNIT["metre",1]],'
        'AXIS["y",north,LENGTHUNIT["metre",1]]]'
    )
    path = tmp_path / "local.gpkg"
    gpd.GeoDataFrame({"name": ["a"]}, geometry=[Polygon([(0, 0), (100, 0), (100, 100), (0, 100)])], crs=local).to_file(
        path
    )
    with pytest.raises(AreaError, match="local"):
        SurveyArea.read(path)


# --- layers --------------------------------------------------------------------------------


def _box(lon, lat, d=0.002):
    return Polygon([(lon, lat), (lon + d, lat), (lon + d, lat + d), (lon, lat + d)])


def test_several_polygon_layers_are_refused_with_their_names_unless_one_is_picked(tmp_path):
    path = tmp_path / "fields.gpkg"
    gpd.GeoDataFrame({"name": ["a"]}, geometry=[_box(151.70, -32.90)], crs=4326).to_file(path, layer="north_field")
    gpd.GeoDataFrame({"name": ["b"]}, geometry=[_box(151.71, -32.90)], crs=4326).to_file(path, layer="south_field")
    gpd.GeoDataFrame({"name": ["p"]}, geometry=[shapely.Point(151.7, -32.9)], crs=4326).to_file(path, layer="poles")
    with pytest.raises(AreaError) as e:
        SurveyArea.read(path)
    msg = str(e.value)
    assert "'north_field'" in msg and "'south_field'" in msg and "'poles'" not in msg and "layer NAME" in msg
    one = SurveyArea.read(path, layer="south_field")
    assert one.wgs84.equals_exact(_box(151.71, -32.90), 1e-9)
    r = flightplan_in_process("plan", path, "--camera", "DJI Mavic 3 Enterprise", "--height", "80")
    assert r.returncode == 2 and "--layer NAME" in r.stderr and "Traceback" not in r.stderr


def test_one_polygon_layer_beside_point_and_line_layers_is_the_area(tmp_path):
    path = tmp_path / "site.gpkg"
    gpd.GeoDataFrame({"name": ["a"]}, geometry=[_box(151.70, -32.90)], crs=4326).to_file(path, layer="field")
    gpd.GeoDataFrame({"name": ["p"]}, geometry=[shapely.Point(151.7, -32.9)], crs=4326).to_file(path, layer="poles")
    line = LineString([(151.70, -32.90), (151.71, -32.89)])
    gpd.GeoDataFrame({"name": ["l"]}, geometry=[line], crs=4326).to_file(path, layer="fence")
    assert SurveyArea.read(path).wgs84.equals_exact(_box(151.70, -32.90), 1e-9)


def test_several_line_layers_are_refused_for_a_centreline(tmp_path):
    path = tmp_path / "lines.gpkg"
    for name, lat in (("road", -32.90), ("river", -32.91)):
        line = LineString([(151.70, lat), (151.72, lat)])
        gpd.GeoDataFrame({"name": [name]}, geometry=[line], crs=4326).to_file(path, layer=name)
    with pytest.raises(AreaError, match="'road'.*'river'|'river'.*'road'"):
        read_centreline(path)
    assert read_centreline(path, layer="river").line.coords[0][1] == pytest.approx(-32.91)


@pytest.mark.parametrize("fmt", ["gpkg", "kml", "kmz"])
def test_this_planners_own_plan_given_back_as_an_area_is_its_survey_area(tmp_path, fmt):
    src = SAMPLES / "paddock_with_dam.geojson"
    out = tmp_path / "plan"
    r = flightplan_in_process(
        "plan", src, "--camera", "DJI Mavic 3 Enterprise", "--height", "80", "--out", out, "--format", fmt
    )
    assert r.returncode == 0, r.stderr
    own = SurveyArea.read(next(out.glob(f"*.{fmt}")))
    truth = SurveyArea.read(src)
    # the footprints, flight lines and gaps beside it are not the area
    assert own.area_m2 == pytest.approx(truth.area_m2, rel=1e-6)


def test_the_photo_checks_own_geopackage_given_back_as_an_area_is_its_survey_area(tmp_path):
    from flightplan_gis.export.gpkg import write_layers
    from flightplan_gis.export.layers import Layer

    truth = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    big = truth.utm.buffer(200.0)
    path = tmp_path / "check.gpkg"
    cols = {"name": np.array(["a"])}
    write_layers(
        {
            "survey_area": Layer("survey_area", cols, np.array([truth.utm]), f"EPSG:{truth.utm_epsg}", "Polygon", ""),
            "photo_footprints": Layer(
                "photo_footprints", cols, np.array([big]), f"EPSG:{truth.utm_epsg}", "Polygon", ""
            ),
            "check_summary": Layer(
                "check_summary", {"key": np.array(["k"]), "value": np.array(["v"])}, None, None, None, ""
            ),
        },
        path,
    )
    assert SurveyArea.read(path).area_m2 == pytest.approx(truth.area_m2, rel=1e-4)


# --- damaged archives ----------------------------------------------------------------------


def _damaged(src, dst, how):
    data = bytearray(src.read_bytes())
    info = zipfile.ZipFile(src).infolist()[0]
    start = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra)
    if how == "flipped":
        data[start + info.compress_size // 2] ^= 0xFF
    elif how == "crc":
        cd = data.rfind(b"PK\x01\x02")
        data[cd + 16] ^= 0xFF  # the central directory's CRC-32 of the member
        data[info.header_offset + 14] ^= 0xFF  # and the local header's
    dst.write_bytes(bytes(data))
    return dst


@pytest.mark.parametrize("how", ["flipped", "crc"])
def test_a_damaged_kmz_is_refused_naming_its_member(tmp_path, how):
    out = tmp_path / "plan"
    r = flightplan_in_process(
        "plan", SAMPLES / "football_field.kml", "--camera", "Canon EOS 6D", "--focal", "24", "--height", "20",
        "--out", out, "--format", "kmz",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    bad = _damaged(next(out.glob("*.kmz")), tmp_path / "bad.kmz", how)
    with pytest.raises(AreaError, match="doc.kml") as e:
        SurveyArea.read(bad)
    assert "\n" not in str(e.value)
    r = flightplan_in_process("plan", bad, "--camera", "Canon EOS 6D", "--focal", "24", "--height", "20")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "doc.kml" in r.stderr


@pytest.mark.parametrize("crs", ["OGC:CRS84", "EPSG:4326"])
def test_an_area_in_wgs84_with_longitude_first_reads_as_in_epsg_4326(tmp_path, crs):
    """OGC:CRS84 (WGS 84 with longitude first, GeoJSON's and many GeoPackages' CRS) is WGS 84:
    read as it is, the same area as the sample's, where it failed with an AttributeError."""
    import json

    fc = json.loads((SAMPLES / "paddock_with_dam.geojson").read_text())
    path = tmp_path / "paddock.gpkg"
    gpd.GeoDataFrame.from_features(fc["features"], crs=crs).to_file(path, driver="GPKG")
    got, want = SurveyArea.read(path), SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    assert got.utm_epsg == want.utm_epsg
    assert got.utm.symmetric_difference(want.utm).area < 1e-6 * want.utm.area
    run = flightplan_in_process("plan", path, "--camera", "DJI Phantom 4 RTK", "--gsd", "2", "--json")
    assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr
