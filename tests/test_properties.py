"""Property tests over random areas and settings (fixed seed in CI; `make test-long` runs more)."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import Polygon

from flightplan_gis.errors import FlightPlanError
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import area_from_metres, imaging_setup


@st.composite
def areas(draw):
    """Random star-shaped polygons (convex or concave), sometimes with a hole."""
    n = draw(st.integers(3, 12))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n, unique=True))))
    radii = np.array(draw(st.lists(st.floats(60, 400), min_size=n, max_size=n)))
    pts = np.column_stack([np.cos(angles) * radii, np.sin(angles) * radii])
    poly = Polygon(pts)
    if not poly.is_valid or poly.area < 2000:
        poly = shapely.convex_hull(shapely.MultiPoint(pts)).buffer(0)
    if poly.area < 2000:
        poly = shapely.box(0, 0, 120, 80)
    if draw(st.booleans()):
        hole = poly.centroid.buffer(draw(st.floats(10, 40)), quad_segs=4)
        if poly.buffer(-5).contains(hole):
            poly = Polygon(poly.exterior.coords, [hole.exterior.coords])
    return poly


SETTINGS = st.fixed_dictionaries(
    {
        "height_m": st.floats(20, 80),
        "azimuth_deg": st.one_of(st.none(), st.floats(0, 180)),
        "crosshatch": st.booleans(),
    }
)


@pytest.mark.slow
@given(areas(), SETTINGS, st.floats(0.6, 0.9), st.floats(0.2, 0.8), st.sampled_from(["along", "across", "auto"]))
def test_random_areas_keep_the_promise_from_the_written_footprints(geom, kw, forward, side, long_side):
    """The overlap promise on random polygons with holes, counted independently from the
    footprints read back from the GeoPackage (tests/independent.py), not by the planner."""
    import tempfile
    from pathlib import Path

    import pyogrio

    from flightplan_gis.export import write_outputs
    from tests.independent import promise_share

    setup = imaging_setup(forward=forward, side=side)
    try:
        area = area_from_metres(geom)
        p = plan_survey(area, setup, PlanSettings(long_side=long_side, **kw))
    except FlightPlanError:
        return  # a clear user error is allowed; anything else fails the test
    with tempfile.TemporaryDirectory() as d:
        write_outputs(p, d, ["gpkg"])
        fp = pyogrio.read_dataframe(Path(d) / "test.gpkg", layer="footprints")
        layers = [name for name, _ in pyogrio.list_layers(Path(d) / "test.gpkg")]
    share, missed = promise_share(p.area.utm, fp.geometry.values, fp["strip"], fp["pass"], forward, side, points=20_000)
    assert share == 1.0, f"{len(missed)} points miss the promise, e.g. {missed[:3].tolist()}"
    assert p.coverage.promised == 1.0 and "promise_gaps" not in layers
    assert p.images_laid_out >= p.images >= (p.images_promise_bound or 0)
    assert p.images_laid_out >= p.images_own_bands  # the layout: each strip's least on its band, at least
    # no station further out than the promise needs: along, the forward images past the end
    # (a short piece: one block of them about its middle); across, half a footprint (an edge
    # point's farthest needed strip)
    g = p.figures
    nf = math.floor(1 / (1 - forward) + 1e-9)
    along = max(nf * float(g.base_m) - 0.5 * float(g.footprint_along_m), 0.5 * nf * float(g.base_m))
    grown = p.area.utm.buffer(math.hypot(max(along, 0.0), 0.5 * float(g.footprint_across_m)) + 0.05)
    assert shapely.contains_xy(grown, p.stations.x, p.stations.y).all()
    assert p.images == len(
        np.unique(
            np.column_stack([p.stations.x.round(3), p.stations.y.round(3), p.stations.heading_deg.round(0) % 180]),
            axis=0,
        )
    )


@pytest.mark.slow
@given(areas(), st.floats(20, 60), st.floats(-150, 150), st.floats(-150, 150), st.floats(20, 80))
def test_no_fly_zone_never_entered(geom, height, nx, ny, r):
    try:
        area = area_from_metres(geom)
        nf_local = shapely.Point(nx, ny).buffer(r, quad_segs=3)
        nf = area.project(area_from_metres(nf_local).wgs84)
        p = plan_survey(area, imaging_setup(), PlanSettings(height_m=height, no_fly=nf))
    except FlightPlanError:
        return
    assert not shapely.contains_xy(nf, p.stations.x, p.stations.y).any()
    for fl in p.flights:
        assert nf.intersection(shapely.LineString(fl.path)).length < 1e-3


@pytest.mark.slow
@given(areas(), st.floats(25, 70), st.booleans())
def test_exports_always_read_back(geom, height, split):
    import json
    import tempfile
    from pathlib import Path

    import pyogrio
    from pymavlink import mavwp

    from flightplan_gis.export import write_outputs

    try:
        area = area_from_metres(geom)
        p = plan_survey(area, imaging_setup(), PlanSettings(height_m=height, endurance_min=6 if split else None))
    except FlightPlanError:
        return
    with tempfile.TemporaryDirectory() as d:
        files = write_outputs(p, d, ["gpkg", "kmz", "qgc", "wpl"])
        assert len(pyogrio.read_dataframe(Path(d) / "test.gpkg", layer="camera_stations")) == p.images
        assert len(pyogrio.read_dataframe(Path(d) / "test.kmz", layer="Camera stations")) == p.images
        n_nav = n_on = n_off = 0
        for f in files:
            if f.suffix == ".waypoints":
                loader = mavwp.MAVWPLoader()
                loader.load(str(f))
                wps = [loader.wp(i) for i in range(loader.count())]
                n_nav += sum(1 for w in wps if w.command == 16) - 1  # minus home
                n_on += sum(1 for w in wps if w.command == 206 and w.param1 > 0)
                n_off += sum(1 for w in wps if w.command == 206 and w.param1 == 0 and w.param3 == 1)
            if f.suffix == ".plan":
                json.loads(f.read_text())
        # each segment's run switched on at its first waypoint; off, with a last photo, at the end
        # of each line, and of each segment not joined on into the next at another base
        lines = len({(s.flight, s.line) for s in p.segments})
        assert n_on == len(p.segments) and lines <= n_off <= len(p.segments) and n_nav >= 2 * lines
