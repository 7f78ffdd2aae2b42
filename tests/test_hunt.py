"""No silent wrong plan: the cases of the 248-case hunt that exited 0 with a wrong plan,
each checked against an independent computation (pyproj geodesics, the zone rules, areas
on the ellipsoid, coverage counted from footprints)."""

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from pyproj import Geod, Transformer
from shapely.geometry import MultiPolygon, Polygon

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import AreaError, FlightPlanError, InputError
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import area_from_metres, imaging_setup, rotated_rect
from tests.independent import promise_share
from tests.test_properties import areas

GEOD = Geod(ellps="WGS84")


def square(lon, lat, d):
    return Polygon([(lon, lat), (lon + d, lat), (lon + d, lat + d), (lon, lat + d)])


# --- case 2: parts far apart -------------------------------------------------------------


@pytest.mark.parametrize("lon2", [170.0, 60.0])
def test_parts_too_far_apart_for_one_zone_are_refused(lon2):
    """Two 0.001-degree squares at lon 0 and 170 were planned in one zone with 23.7 times
    their area (lon 0/60: +14 %)."""
    with pytest.raises(AreaError, match="too wide for one UTM zone"):
        SurveyArea.from_geometry(MultiPolygon([square(0, 0, 0.001), square(lon2, 0, 0.001)]))


def test_parts_in_neighbouring_zones_keep_their_area():
    g = MultiPolygon([square(5.9, 45, 0.002), square(6.1, 45, 0.002)])
    a = SurveyArea.from_geometry(g)
    geodesic = sum(abs(GEOD.geometry_area_perimeter(p)[0]) for p in g.geoms)
    assert a.area_m2 == pytest.approx(geodesic, rel=0.003)


# --- case 3: --repair never adds area, never drops a hole --------------------------------


def test_repair_keeps_a_hole_on_the_shell_edge():
    shell = square(0, 0, 0.01)
    notch = square(0, 0.003, 0.003)  # shares part of the west edge
    a = SurveyArea.from_geometry(Polygon(shell.exterior.coords, [notch.exterior.coords]), repair=True)
    expected = abs(GEOD.geometry_area_perimeter(shell)[0]) - abs(GEOD.geometry_area_perimeter(notch)[0])
    assert a.area_m2 == pytest.approx(expected, rel=0.003)
    assert not a.wgs84.buffer(-1e-7).intersects(notch.buffer(-1e-7))


@pytest.mark.parametrize(
    "hole",
    [square(-0.005, -0.005, 0.03), square(0.02, 0.02, 0.002)],
    ids=["hole bigger than the shell", "hole outside"],
)
def test_repair_refuses_a_hole_outside_its_ring(hole):
    shell = square(0, 0, 0.01)
    with pytest.raises(AreaError, match="reaches outside its polygon's outer ring"):
        SurveyArea.from_geometry(Polygon(shell.exterior.coords, [hole.exterior.coords]), repair=True)


def test_repair_of_a_bow_tie_adds_no_area():
    bow = Polygon([(0, 0), (0.01, 0.01), (0.01, 0), (0, 0.01)])
    a = SurveyArea.from_geometry(bow, repair=True)
    triangles = shapely.make_valid(bow)
    assert a.area_m2 == pytest.approx(abs(GEOD.geometry_area_perimeter(triangles)[0]), rel=0.003)


# --- case 6: headings from each station's convergence ------------------------------------


@pytest.mark.parametrize("lon0,lon1,lat", [(5.5, 6.5, 45.0), (4.0, 6.0, 60.0)])
def test_station_heading_is_the_geodesic_bearing(lon0, lon1, lat):
    """The heading was the grid heading plus the centroid's convergence: 0.36 deg off the
    bearing between consecutive stations at lon 5.5-6.5, 0.87 deg at lon 4-6, lat 60."""
    d = 0.0008
    band = Polygon([(lon0, lat), (lon1, lat), (lon1, lat + d), (lon0, lat + d)])
    area = SurveyArea.from_geometry(band, utm_epsg=32631 if lon1 <= 6.0 else None)
    p = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, azimuth_deg=90.0))
    st_ = p.stations
    same = st_.segment[1:] == st_.segment[:-1]
    fwd, _, _ = GEOD.inv(st_.lon[:-1][same], st_.lat[:-1][same], st_.lon[1:][same], st_.lat[1:][same])
    off = (st_.heading_deg[:-1][same] - np.asarray(fwd) + 180.0) % 360.0 - 180.0
    assert np.abs(off).max() < 0.01


# --- case 7: the UTM zone exceptions ----------------------------------------------------------


@pytest.mark.parametrize(
    "lat,lon,epsg",
    [(60.0, 5.0, 32632), (78.0, 7.5, 32631), (83.9, 10.05, 32633), (45.0, 5.0, 32631), (-33.0, 151.0, 32756)],
)
def test_utm_zone_exceptions(lat, lon, epsg):
    """32V over south-western Norway and the Svalbard X zones (the UTM grid's exceptions)."""
    a = SurveyArea.from_geometry(square(lon, lat, 0.001))
    assert a.utm_epsg == epsg
    assert any("exception" in n for n in a.notes) == (epsg != 32600 + int((lon + 180) // 6) + 1 and lat > 0)


def test_utm_epsg_chooses_the_zone():
    a = SurveyArea.from_geometry(square(5.0, 60.0, 0.001), utm_epsg=32631)
    assert a.utm_epsg == 32631
    with pytest.raises(AreaError, match="not a WGS84 UTM zone"):
        SurveyArea.from_geometry(square(5.0, 60.0, 0.001), utm_epsg=3857)


# --- case 8: edges straight in lon/lat, not UTM chords ----------------------------------------


def test_long_edges_across_a_zone_edge_are_covered(tmp_path):
    """An area 1.5 km across the zone edge at lon 6: its edges, straight in lon/lat (RFC
    7946), bow in UTM; projected as chords 1.5 % of it lay outside every footprint."""
    lat = 45.0
    g = Polygon([(5.99, lat), (6.01, lat), (6.01, lat + 0.004), (5.99, lat + 0.004)])
    a = SurveyArea.from_geometry(g)
    p = plan_survey(a, imaging_setup(), PlanSettings(height_m=40))
    # the true area: the lon/lat polygon densified independently (1 m steps), projected
    t = Transformer.from_crs(4326, a.utm_epsg, always_xy=True)
    fine = shapely.segmentize(g, 1e-5)
    true = shapely.transform(fine, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
    share, _ = promise_share(true, p.footprints(), p.stations.strip, p.stations.pass_no, 0.8, 0.6)
    assert share == 1.0


# --- case 13: valid inputs that were refused ----------------------------------------------


def test_antimeridian_corners_in_order():
    a = SurveyArea.from_corners("-16.49,179.99;-16.49,-179.99;-16.5,-179.99;-16.5,179.99")
    assert a.area_m2 == pytest.approx(
        abs(
            GEOD.geometry_area_perimeter(
                Polygon([(179.99, -16.49), (180.01, -16.49), (180.01, -16.5), (179.99, -16.5)])
            )[0]
        ),
        rel=0.003,
    )


# --- no-fly zones: the plan loses no more than the zones take --------------------------------


@pytest.mark.slow
@given(areas(), st.floats(-150, 150), st.floats(-150, 150), st.floats(15, 60))
def test_no_fly_zones_take_only_their_share(geom, nx, ny, r):
    """Random areas and no-fly zones: the images fall by no more than the share of the area
    the zone removes plus the edge effect (a footprint around the zone), and the footprints
    keep the promise on the area away from the zone."""
    setup = imaging_setup()
    try:
        area = area_from_metres(geom)
        zone_local = shapely.Point(nx, ny).buffer(r, quad_segs=4)
        nf = area.project(area_from_metres(zone_local).wgs84)
        free = plan_survey(area, setup, PlanSettings(height_m=25, azimuth_deg=90))
        p = plan_survey(area, setup, PlanSettings(height_m=25, azimuth_deg=90, no_fly=nf))
    except FlightPlanError:
        return
    g = p.figures
    reach = float(g.footprint_along_m) + 2 * float(g.line_spacing_m)
    lost = area.utm.intersection(nf.buffer(reach)).area / area.utm.area
    assert p.images >= free.images * (1 - lost) - 2 * p.strips
    away = area.utm.difference(nf.buffer(reach))
    if away.area > 0.05 * area.utm.area:
        share, _ = promise_share(away, p.footprints(), p.stations.strip, p.stations.pass_no, 0.8, 0.6, points=10_000)
        assert share == 1.0


def test_speed_too_low_for_the_trigger_is_refused():
    with pytest.raises(InputError, match="slower than the 0.5 m/s"):
        plan_survey(
            area_from_metres(rotated_rect(300, 200, 0)), imaging_setup(epoch_s=100.0), PlanSettings(height_m=25)
        )


def test_station_count_is_guarded_before_layout():
    with pytest.raises(InputError, match="would take about"):
        plan_survey(
            area_from_metres(rotated_rect(20_000, 20_000, 0)),
            imaging_setup(epoch_s=0.5),
            PlanSettings(height_m=2, position_error_m=0.0),
        )


def test_no_fly_zone_outside_the_area_changes_nothing():
    """A zone wholly outside the area was refused ('no photo segment')."""
    area = area_from_metres(rotated_rect(400, 300, 0))
    nf = area.project(area_from_metres(shapely.box(400, 400, 450, 450)).wgs84)
    free = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, azimuth_deg=90))
    p = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, azimuth_deg=90, no_fly=nf))
    assert p.images == free.images and p.coverage.promised == 1.0
