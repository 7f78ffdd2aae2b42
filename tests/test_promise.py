"""The overlap promise (shared/DESIGN.md, "The promise"): kept everywhere at the least cost,
measured per strip, and where it is not kept, said so. Every check counts the promise
independently (tests/independent.py) from the footprints the plan wrote."""

import dataclasses
import math

import numpy as np
import pyogrio
import pytest
import shapely

from flightplan_gis.export import write_outputs
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, coverage, plan_survey, promise_of
from tests.conftest import SAMPLES
from tests.helpers import area_from_metres, imaging_setup, rotated_rect
from tests.independent import length_outside, needed, promise_share


@pytest.fixture(scope="module")
def p4rtk():
    from flightplan_gis.camera import CameraDatabase

    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    return ImagingSetup(cam, 8.8, epoch_s=2.5)


def written_promise(plan, tmp_path, points=40_000):
    write_outputs(plan, tmp_path, ["gpkg"])
    gpkg = tmp_path / f"{plan.area.name}.gpkg"
    fp = pyogrio.read_dataframe(gpkg, layer="footprints")
    return promise_share(
        plan.area.utm, fp.geometry.values, fp["strip"], fp["pass"], plan.setup.forward, plan.setup.side, points=points
    )


def test_needed_views_are_floor_of_the_overlap():
    # 1 / (1 - 0.8) is 4.999... in floating point: the promise is still 5
    assert (needed(0.8), needed(0.6), needed(0.75), needed(0.3)) == (5, 2, 4, 1)
    from flightplan_gis import photogrammetry as pg

    assert [pg.promised_views(o) for o in (0.8, 0.6, 0.75, 0.3)] == [5, 2, 4, 1]  # the planner's own


def _fewest_on_a_lattice(length, footprint, spacing, views, step=0.25, phases=64):
    """By brute force: the fewest points of a lattice ``spacing`` apart (best of ``phases``
    phases) such that every sample of [0, length] has ``views`` of them within half a
    footprint. Samples every ``step`` m; the needed points of an interval are consecutive."""
    pts = np.arange(0.0, length + step / 2, step)
    best = None
    for ph in np.arange(phases) * spacing / phases:
        lattice = ph + spacing * np.arange(
            -int(footprint / spacing) - 3, int(length / spacing) + int(footprint / spacing) + 4
        )
        seen = np.abs(pts[:, None] - lattice[None, :]) <= footprint / 2
        lo, hi = 0, len(lattice) - 1
        while lo < hi and (seen[:, lo + 1 : hi + 1].sum(axis=1) >= views).all():
            lo += 1
        while hi > lo and (seen[:, lo:hi].sum(axis=1) >= views).all():
            hi -= 1
        n = hi - lo + 1
        best = n if best is None else min(best, n)
    return best


@pytest.mark.slow
@pytest.mark.parametrize("deg", [0, 30, 45])
def test_rectangle_1000_by_100_four_strips_at_the_bound(deg, p4rtk, tmp_path):
    """The 1000 x 100 m rectangle at GSD 2 cm had 5 strips, 255 images and 2.75 km flown
    outside the area (bench/quality_before.json); with the outer strips inset by the
    side-overlap slack it needs 4, and stations run past the ends only as far as the forward
    promise needs."""
    area = area_from_metres(rotated_rect(1000, 100, deg))
    p = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, long_side="along"))
    assert p.strips == 4
    assert p.images <= 1.03 * p.images_own_bands
    # the bound against brute force: the fewest strips, and stations a strip, that give every
    # point 2 strips and 5 images of one strip within half a footprint
    g = p.figures
    strips = _fewest_on_a_lattice(100.0, float(g.footprint_across_m), float(g.line_spacing_m), 2)
    per_strip = _fewest_on_a_lattice(1000.0, float(g.footprint_along_m), float(g.base_m), 5)
    assert p.strips == strips and p.images_own_bands == strips * per_strip
    share, _ = written_promise(p, tmp_path)
    assert share == 1.0 and p.coverage.promised == 1.0
    outside = length_outside([shapely.LineString(f.path) for f in p.flights], area.utm)
    assert outside <= 0.5 * 2747.0
    # flown along its sides: the long edge's grid direction
    long_axis = (90.0 - deg) % 180.0
    assert abs((p.grid_azimuth_deg - long_axis + 90) % 180 - 90) < 0.01


def test_outer_strips_sit_inside_the_edges_by_the_slack():
    """With 60 % side overlap an edge point needs 2 strips within half a footprint: the
    outer strip may lie W/2 - spacing inside the edge (test camera: 12.5 - 10 = 2.5 m)."""
    p = plan_survey(
        area_from_metres(rotated_rect(400, 93, 0)),
        imaging_setup(),
        PlanSettings(height_m=25, azimuth_deg=None, long_side="along", position_error_m=0.0),
    )
    g = p.figures
    w, s = float(g.footprint_across_m), float(g.line_spacing_m)
    y = p.stations.y - 5_000_000.0  # strips run east-west (the edges, straight in lon/lat, bow by < 1 cm)
    assert len(np.unique(np.round((y - y.min()) / s))) == p.strips == math.ceil((93 - 2 * (w / 2 - s)) / s) + 1 == 10
    assert y.min() >= -46.5 and y.max() <= 46.5  # inside the edges, not ceil(93 / 10) + 1 = 11 strips on them
    assert y.min() - (-46.5) <= w / 2 - s + 0.01


def test_the_measure_counts_strips_not_images():
    """Two images of one strip are not two strips: drop every other strip of a plan and the
    share seen by two images stays 100 % while the promise (2 strips) breaks; the planner's
    figure agrees with the independent count."""
    # the strips as laid out, each seeing its whole band (dropped run ends would leave less)
    p = plan_survey(
        area_from_metres(rotated_rect(300, 200, 0)), imaging_setup(), PlanSettings(height_m=25, stagger_ends=False)
    )
    keep = p.stations.strip % 2 == 1
    st = dataclasses.replace(
        p.stations,
        **{
            f.name: getattr(p.stations, f.name)[keep]
            for f in dataclasses.fields(p.stations)
            if getattr(p.stations, f.name) is not None
        },
    )
    thin = dataclasses.replace(p, stations=st)
    counted = coverage(thin.shots, p.grid_azimuth_deg, promise_of(p.setup, p.figures, p.area.scale_factor))
    cov, gaps = counted.coverage, counted.gaps
    assert cov.seen_2 == 1.0
    assert cov.promised < 0.9 and cov.strips_min == 1
    share, _ = promise_share(p.area.utm, thin.footprints(), st.strip, st.pass_no, 0.8, 0.6)
    # one raster cell at each edge of the 5 m bands two strips share, every 20 m
    assert cov.promised == pytest.approx(share, abs=2 * cov.cell_m / 20)
    assert gaps is not None and gaps.area == pytest.approx((1 - share) * p.area.utm.area, rel=0.05)


@pytest.mark.slow
def test_a_gap_is_reported_and_written(tmp_path):
    """A no-fly zone over part of the area: the plan says where the promise is missed (the
    warning, the summary, a promise_gaps layer and a KML folder), and the share it reports
    matches the independent count from the written footprints."""
    area = area_from_metres(rotated_rect(400, 300, 0))
    nf = area.project(area_from_metres(shapely.box(-40, -40, 40, 40)).wgs84)
    p = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, no_fly=nf))
    assert p.coverage.promised < 1.0
    assert any("promise" in w for w in p.warnings)
    share, _ = written_promise(p, tmp_path)
    assert p.coverage.promised == pytest.approx(share, abs=0.005)
    gaps = pyogrio.read_dataframe(tmp_path / "test.gpkg", layer="promise_gaps")
    assert gaps.geometry.iloc[0].area == pytest.approx((1 - share) * area.utm.area, rel=0.1)
    write_outputs(p, tmp_path / "k", ["kml"])
    assert "Promise gaps" in (tmp_path / "k" / "test.kml").read_text()


def test_no_fly_corner_keeps_the_rest_of_the_plan():
    """A 40 m no-fly square in one corner of a 400 x 300 m area took the plan from 1274
    images to 45 (an empty intersection read as a blocked strip). The zone may remove its
    own stations, never the strips that miss it."""
    area = area_from_metres(rotated_rect(400, 300, 0))
    free = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, azimuth_deg=90))
    nf = area.project(area_from_metres(shapely.box(160, 110, 200, 150)).wgs84)
    p = plan_survey(area, imaging_setup(), PlanSettings(height_m=25, azimuth_deg=90, no_fly=nf))
    assert p.images >= 0.95 * free.images
    assert not shapely.contains_xy(nf, p.stations.x, p.stations.y).any()
    assert p.coverage.promised > 0.95


def test_auto_azimuth_on_the_football_field_is_its_edge(p4rtk, tmp_path):
    """The field was planned at 95.7° (its own time estimate) where the promise broke at
    the corners (92.5 %); an edge direction within 1 % of the best time wins."""
    from flightplan_gis.area import SurveyArea

    area = SurveyArea.read(SAMPLES / "football_field.kml")
    p = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    edges = []
    c = np.asarray(area.utm.exterior.coords)
    for (x0, y0), (x1, y1) in zip(c[:-1], c[1:]):
        edges.append(math.degrees(math.atan2(x1 - x0, y1 - y0)) % 180)
    share, _ = written_promise(p, tmp_path)
    assert share == 1.0
    if min(abs((p.grid_azimuth_deg - e + 90) % 180 - 90) for e in edges) < 0.01:
        return
    # narrower than a footprint, two strips closer together see the whole field at other
    # azimuths too; an azimuth off the edges is chosen only when it is more than 1 %
    # faster than every edge direction, with no more images: on the layouts the azimuth is
    # chosen on, before run ends are left to the neighbouring strips
    laid = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, stagger_ends=False))
    for e in sorted(set(round(v, 6) for v in edges)):
        at_edge = plan_survey(
            area, p4rtk, PlanSettings(gsd_m=0.02, azimuth_deg=(e + area.convergence_deg) % 180, stagger_ends=False)
        )
        assert laid.flight_time_s < 0.99 * at_edge.flight_time_s and laid.images <= at_edge.images


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paddock_with_dam", "quarry_l_shape"])
def test_samples_keep_the_promise_from_the_written_footprints(name, p4rtk, tmp_path):
    from flightplan_gis.area import SurveyArea

    p = plan_survey(SurveyArea.read(SAMPLES / f"{name}.kml"), p4rtk, PlanSettings(gsd_m=0.02, crosshatch=True))
    share, missed = written_promise(p, tmp_path)
    assert share == 1.0, missed[:3]
    assert set(np.unique(p.stations.pass_no)) == {1, 2}


def test_no_photo_over_a_pond_that_no_point_needs():
    """Over a pond wider than the forward reach the camera is off: no station lies deeper
    inside the pond than the promise of its shores needs, and the line is flown
    straight across (one line, two runs, no turn between)."""
    outer = rotated_rect(800, 400, 0)
    pond = shapely.Point(0, 0).buffer(120, quad_segs=16)
    geom = shapely.Polygon(outer.exterior.coords, [pond.exterior.coords])
    p = plan_survey(area_from_metres(geom), imaging_setup(), PlanSettings(height_m=25, azimuth_deg=90))
    g = p.figures
    # a station serves points within the forward reach along and the strip's band across
    reach = math.hypot(5 * float(g.base_m) - 0.5 * float(g.footprint_along_m), float(g.line_spacing_m))
    deep = shapely.Point(500000, 5000000).buffer(120 - reach - 0.1)
    assert not shapely.contains_xy(deep, p.stations.x, p.stations.y).any()
    by_line = {}
    for s in p.segments:
        by_line.setdefault(s.line, set()).add(s.strip)
    assert any(len([s for s in p.segments if s.line == k]) == 2 for k in by_line)
    assert all(len(v) == 1 for v in by_line.values())  # a line never changes strip
    assert p.coverage.promised == 1.0


def test_long_side_auto_takes_the_faster(p4rtk):
    from flightplan_gis.area import SurveyArea

    area = SurveyArea.read(SAMPLES / "quarry_l_shape.kml")
    plans = {side: plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, long_side=side)) for side in ("along", "across")}
    auto = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02, long_side="auto"))
    fastest = min(plans.values(), key=lambda q: q.flight_time_s)
    assert auto.flight_time_s == pytest.approx(fastest.flight_time_s)
    assert auto.setup.long_side == fastest.setup.long_side
    assert auto.summary().long_side_auto is True


def test_turns_are_counted_per_line_not_per_run(monkeypatch):
    from flightplan_gis.planning import layout

    # the strips the pond parts flown on across it, each a line of two runs (apart, its
    # pieces are lines of their own)
    monkeypatch.setattr(layout, "LINES_APART", False)
    outer = rotated_rect(800, 400, 0)
    pond = shapely.Point(0, 0).buffer(120, quad_segs=16)
    geom = shapely.Polygon(outer.exterior.coords, [pond.exterior.coords])
    # the lattice's ends, flown at one speed: the time is the path's and the turns' alone
    settings = PlanSettings(height_m=25, azimuth_deg=90, dense_ends=False)
    p = plan_survey(area_from_metres(geom), imaging_setup(), settings)
    lines = len({s.line for s in p.segments})
    assert lines < len(p.segments)
    fl = p.flights[0]
    assert fl.time_s == pytest.approx(fl.length_m / p.speed_ms + 6.0 * (lines - 1))


def test_the_exact_independent_count_finds_a_sliver_the_grid_points_miss():
    """tests/independent.shortfall, on footprints drawn by hand: one strip of 20 m squares
    10 m apart (two images each point, 50 % forward) over a 60 m x 10 m area, all seen twice
    but a 4 cm sliver where one square stops short; and a second strip's squares, at 50 %
    side, where the two strips' bands do not both reach. The faces find the sliver's 0.4 m²
    exactly (a grid of points sees it or not as its points fall), and nothing where the
    square reaches."""
    import shapely

    from tests.independent import shortfall

    area = shapely.box(0.0, 0.0, 60.0, 10.0)
    xs = np.arange(0.0, 61.0, 10.0)
    one = [shapely.box(x - 10.0, -10.0, x + 10.0, 20.0) for x in xs]
    one[3] = shapely.box(20.0, -10.0, 39.96, 20.0)  # stops 4 cm short of 40
    passes = np.ones(len(one), dtype=int)
    area_short, gaps = shortfall(area, one, np.ones(len(one), dtype=int), passes, 0.5, 0.0)
    assert area_short == pytest.approx(0.04 * 10.0, rel=1e-6)
    assert gaps.bounds == pytest.approx((39.96, 0.0, 40.0, 10.0))
    whole = shortfall(
        area, [*one[:3], shapely.box(20.0, -10.0, 40.0, 20.0), *one[4:]], np.ones(len(one)), passes, 0.5, 0.0
    )
    assert whole[0] == 0.0 and whole[1].is_empty
    # two strips asked (50 % side): the first strip's squares reach y = 20, a second strip's
    # from y = 5 up: the ground below y = 5 is seen from one strip; above it the sliver is
    # seen twice by the second strip, and from two strips
    two = one + [shapely.box(x - 10.0, 5.0, x + 10.0, 35.0) for x in xs]
    strips = np.array([1] * len(one) + [2] * len(xs))
    area_short, gaps = shortfall(area, two, strips, np.ones(len(two), dtype=int), 0.5, 0.5)
    assert area_short == pytest.approx(60.0 * 5.0, rel=1e-9)
    assert gaps.bounds == pytest.approx((0.0, 0.0, 60.0, 5.0))


@pytest.mark.parametrize(
    "name",
    [
        "star 0",
        pytest.param("star 4", marks=pytest.mark.slow),
        pytest.param("star 9", marks=pytest.mark.slow),
        pytest.param("paddock_with_dam", marks=pytest.mark.slow),
        pytest.param("quarry_l_shape", marks=pytest.mark.slow),
        pytest.param("hill_site", marks=pytest.mark.slow),
    ],
)
def test_the_written_footprints_leave_no_ground_short_of_the_promise_counted_exactly(name, p4rtk, tmp_path):
    """bench/quality.py's areas at GSD 2 cm, the footprints read back from the GeoPackage and
    counted face by face (tests/independent.shortfall): no ground short of the promise. Its
    random areas 1, 5 and 10 (stars 0, 4 and 9) had 2.17, 0.03 and 2.99 m² short where a
    neighbour's drawn-in end left a sliver between the raster's cells, the planner's count
    and the table's 40,000 points 100 %."""
    from flightplan_gis.area import SurveyArea
    from tests.independent import shortfall
    from tests.test_within_reach import _star

    kml = SAMPLES / f"{name}.kml"
    if name.startswith("star"):
        area = _star(int(name.split()[1]))
    else:
        area = SurveyArea.read(kml if kml.exists() else kml.with_suffix(".geojson"))
    p = plan_survey(area, p4rtk, PlanSettings(gsd_m=0.02))
    write_outputs(p, tmp_path, ["gpkg"])
    fp = pyogrio.read_dataframe(tmp_path / f"{p.area.name}.gpkg", layer="footprints")
    short, gaps = shortfall(p.area.utm, fp.geometry.values, fp["strip"], fp["pass"], p.setup.forward, p.setup.side)
    assert short == 0.0, gaps.wkt[:200]
