"""A flight kept inside the area's outline (--stay-inside), and the path outside the outline
counted in every summary.

Each check reads what the run wrote: the QGroundControl .plan's and the WPL's positions and
the GeoPackage's footprints, projected with pyproj and measured with shapely against the
outline read from the input file. The promise is counted from the footprints by
``tests/independent.py``.
"""

from __future__ import annotations

import json
import math

import geopandas as gpd
import numpy as np
import pytest
import shapely
import shapely.ops
from pyproj import Geod, Transformer
from shapely.geometry import LineString, Polygon, shape

from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process
from tests.independent import promise_share

CAMERA = ["--camera", "DJI Phantom 4 RTK", "--focal", "8.8", "--gsd", "2"]
#: A path on the outline is inside it; the files round positions to 1e-8 degree (a millimetre)
ON_THE_EDGE_M = 0.05


def _utm_of(lon: float, lat: float) -> Transformer:
    zone = int((lon + 180) // 6) + 1
    return Transformer.from_crs(4326, (32600 if lat >= 0 else 32700) + zone, always_xy=True)


def _outline(path) -> tuple[Polygon, Transformer]:
    """The input's outline (holes filled), in UTM, and the transformer to it."""
    geoms = [shape(f["geometry"]) for f in json.loads(path.read_text())["features"]]
    rings = [Polygon(p.exterior.coords) for g in geoms for p in shapely.get_parts(g)]
    c = shapely.union_all(rings).centroid
    to = _utm_of(c.x, c.y)
    return shapely.transform(shapely.union_all(rings), lambda xy: np.column_stack(to.transform(*xy.T))), to


def _qgc_path(path, to: Transformer) -> LineString:
    """The .plan as the aircraft flies it: from home, through every item with a position, home."""
    mission = json.loads(path.read_text())["mission"]
    home = mission["plannedHomePosition"]
    pts = [(home[1], home[0])]
    for item in mission["items"]:
        p = item.get("params", [])
        if item.get("command") in (16, 22) and p[4] is not None and p[5] is not None:
            pts.append((p[5], p[4]))
    pts.append(pts[0])
    x, y = to.transform(*np.array(pts).T)
    return LineString(np.column_stack([x, y]))


def _wpl_path(path, to: Transformer) -> LineString:
    """The WPL's home (row 0) and waypoints (command 16), then home again."""
    rows = [r.split("\t") for r in path.read_text().splitlines()[1:]]
    pts = [(float(r[9]), float(r[8])) for r in rows if int(r[0]) == 0 or int(r[3]) == 16]
    pts.append(pts[0])
    x, y = to.transform(*np.array(pts).T)
    return LineString(np.column_stack([x, y]))


def _outside_m(line: LineString, outline: Polygon) -> float:
    return float(shapely.length(shapely.difference(line, outline.buffer(ON_THE_EDGE_M))))


def _run(tmp_path, area, name: str, *extra):
    out = tmp_path / name
    run = flightplan_in_process("plan", area, *CAMERA, "--format", "qgc,wpl,gpkg", "--out", out, "--json", *extra)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout), out


def _promise(out, stem: str, area_file) -> float:
    """The promise counted on the input's area (holes out) from the GeoPackage's footprints."""
    area = gpd.read_file(area_file).to_crs(4326)
    fp = gpd.read_file(out / f"{stem}.gpkg", layer="footprints")
    utm = area.estimate_utm_crs()
    fp = fp.to_crs(utm)
    share, _ = promise_share(area.to_crs(utm).union_all(), list(fp.geometry), fp["strip"], fp["pass"], 0.8, 0.6)
    return share


@pytest.fixture(scope="module")
def paddock(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("paddock")
    area = SAMPLES / "paddock_with_dam.geojson"
    # free: every line's ends on the lattice, past the area's edge (the most flown outside)
    return area, _run(tmp, area, "free", "--no-dense-ends"), _run(tmp, area, "inside", "--stay-inside")


def test_the_flight_stays_inside_the_outline_in_every_mission(paddock, tmp_path):
    area, (free, free_out), (kept, kept_out) = paddock
    outline, to = _outline(area)
    for out, stem in ((free_out, "paddock_with_dam"), (kept_out, "paddock_with_dam")):
        assert (out / f"{stem}.plan").exists() and (out / f"{stem}.waypoints").exists()
    # without it the photo lines run past the ends: the check can fail
    lattice = _outside_m(_qgc_path(free_out / "paddock_with_dam.plan", to), outline)
    assert lattice > 300.0
    # by default the ends are drawn in: most of that is not flown, but some is
    _, dense_out = _run(tmp_path, area, "dense")
    dense = _outside_m(_qgc_path(dense_out / "paddock_with_dam.plan", to), outline)
    assert 0.5 < dense < 0.4 * lattice
    assert _outside_m(_qgc_path(kept_out / "paddock_with_dam.plan", to), outline) < 0.5
    assert _outside_m(_wpl_path(kept_out / "paddock_with_dam.waypoints", to), outline) < 0.5


def test_staying_inside_says_what_the_promise_loses(paddock):
    area, (free, free_out), (kept, kept_out) = paddock
    # counted from the written footprints: the free plan keeps it everywhere, the one inside does not
    assert _promise(free_out, "paddock_with_dam", area) >= 0.999
    counted = _promise(kept_out, "paddock_with_dam", area)
    assert counted < 0.95
    assert abs(counted - kept["coverage"]["promised"]) < 0.01
    note = next(n for n in kept["notes"] if "stays inside" in n)
    assert f"kept on {100 * kept['coverage']['promised']:.1f} %" in note
    # the ground it misses lies along the edge: within half a footprint of it (109 m along the strips)
    deep = float(note.split("lies up to ")[1].split(" m in")[0])
    assert 0 < deep <= kept["footprint_along_m"] / 2 + 1
    assert kept["images"] < free["images"] and kept["path_length_m"] < free["path_length_m"]


def test_the_summary_counts_the_path_outside_the_outline(paddock):
    """The figure is the plan's path's, as its length is (the GeoPackage's flight lines); a
    mission flies a little more outside, its run-ins to the first photo of each line."""
    area, (free, free_out), (kept, _) = paddock
    outline, to = _outline(area)
    flights = gpd.read_file(free_out / "paddock_with_dam.gpkg", layer="flight_lines").to_crs(to.target_crs)
    line = shapely.force_2d(shapely.union_all(list(flights.geometry)))
    out = shapely.difference(line, outline)
    mission = _outside_m(_qgc_path(free_out / "paddock_with_dam.plan", to), outline)
    assert float(out.length) <= mission <= 1.25 * float(out.length)
    k = _scale_factor(outline, to)
    assert free["outside_m"] == pytest.approx(float(out.length) / k, rel=0.02, abs=2.0)
    far = float(shapely.distance(shapely.points(shapely.get_coordinates(shapely.segmentize(out, 0.5))), outline).max())
    assert free["farthest_out_m"] == pytest.approx(far / k, abs=1.0)
    assert kept["outside_m"] == 0.0 and kept["farthest_out_m"] == 0.0


def _scale_factor(outline: Polygon, to: Transformer) -> float:
    """Grid metres a ground metre at the outline's centre, by a pyproj geodesic."""
    c = outline.centroid
    back = Transformer.from_crs(to.target_crs, 4326, always_xy=True)
    (lon0, lon1), (lat0, lat1) = back.transform([c.x, c.x + 1000.0], [c.y, c.y])
    return 1000.0 / Geod(ellps="WGS84").inv(lon0, lat0, lon1, lat1)[2]


def _l_shape_file(tmp_path):
    """A 600 m x 450 m L: its strips cross the notch, so the way between them must go round inside."""
    to_lonlat = Transformer.from_crs(32633, 4326, always_xy=True)
    m = [(0, 0), (600, 0), (600, 200), (200, 200), (200, 450), (0, 450), (0, 0)]
    ring = [to_lonlat.transform(500000 + x, 5000000 + y) for x, y in m]
    fc = {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": "ell"},
          "geometry": {"type": "Polygon", "coordinates": [ring]}}]}  # fmt: skip
    path = tmp_path / "ell.geojson"
    path.write_text(json.dumps(fc))
    return path


@pytest.mark.parametrize("azimuth", ["0", "90", None])
def test_a_concave_area_is_flown_round_on_the_inside(tmp_path, azimuth):
    area = _l_shape_file(tmp_path)
    extra = ["--azimuth", azimuth] if azimuth else []
    kept, out = _run(tmp_path, area, "inside", "--stay-inside", *extra)
    outline, to = _outline(area)
    for line in (_qgc_path(out / "ell.plan", to), _wpl_path(out / "ell.waypoints", to)):
        assert _outside_m(line, outline) < 0.5
    assert kept["coverage"]["promised"] > 0.6


def test_a_take_off_point_outside_keeps_one_straight_way_in(paddock, tmp_path):
    area, *_ = paddock
    outline, to = _outline(area)
    back = Transformer.from_crs(to.target_crs, 4326, always_xy=True)
    x0, y0, x1, y1 = outline.bounds
    home_xy = (x0 - 120.0, (y0 + y1) / 2)  # 120 m west of the westmost point
    lon, lat = back.transform(*home_xy)
    kept, out = _run(tmp_path, area, "home", "--stay-inside", f"--home={lat:.7f},{lon:.7f}")
    line = _qgc_path(out / "paddock_with_dam.plan", to)
    outside = shapely.difference(line, outline.buffer(ON_THE_EDGE_M))
    assert outside.length > 100.0  # out to the take-off point and back
    # every metre outside lies on the way in: near the line from home to the nearest ground
    near = shapely.ops.nearest_points(shapely.Point(home_xy), outline)[1]
    lane = LineString([home_xy, near]).buffer(2 * 15.0 + 1.0)
    assert float(shapely.length(shapely.difference(outside, lane))) < 0.5
    assert math.isclose(kept["outside_m"], outside.length / _scale_factor(outline, to), rel_tol=0.05)
    assert any("take-off point outside it" in n for n in kept["notes"])
    # the way in is flown, never photographed: every station inside the outline
    st = gpd.read_file(out / "paddock_with_dam.gpkg", layer="camera_stations").to_crs(to.target_crs)
    assert shapely.contains_xy(outline.buffer(ON_THE_EDGE_M), st.geometry.x, st.geometry.y).all()
    # the fence lets the aircraft take off and come home: its inclusion polygon holds the lane
    (inclusion, fence), *others = _fence_polygons(out / "paddock_with_dam.plan")
    assert inclusion and not others
    pts = _positions(out / "paddock_with_dam.plan")
    assert shapely.contains_xy(fence, lon, lat) and shapely.contains_xy(fence.buffer(1e-7), pts[:, 0], pts[:, 1]).all()


def _fence_polygons(plan_file) -> list[tuple[bool, Polygon]]:
    """The .plan's geoFence polygons as (inclusion, polygon in lon/lat)."""
    fence = json.loads(plan_file.read_text())["geoFence"]
    return [(p["inclusion"], Polygon([(lon, lat) for lat, lon in p["polygon"]])) for p in fence["polygons"]]


def _wpl_fence(path) -> list[tuple[int, Polygon]]:
    """ArduPilot's fence file: (command, polygon) for each run of vertex rows (param 1 counts them)."""
    rows = [r.split("\t") for r in path.read_text().splitlines()[1:]]
    out, k = [], 0
    while k < len(rows):
        n = int(float(rows[k][4]))
        out.append((int(rows[k][3]), Polygon([(float(r[9]), float(r[8])) for r in rows[k : k + n]])))
        k += n
    return out


def _positions(plan_file) -> np.ndarray:
    """(lon, lat) of the .plan's home and of every item with a position."""
    mission = json.loads(plan_file.read_text())["mission"]
    home = mission["plannedHomePosition"]
    pts = [(home[1], home[0])]
    pts += [(i["params"][5], i["params"][4]) for i in mission["items"] if i.get("command") in (16, 22)]
    return np.array(pts, dtype=float)


def test_the_autopilot_is_fenced_inside_the_area(paddock, tmp_path):
    """PX4 and ArduPilot hold the aircraft inside: one inclusion polygon in the .plan's geoFence
    and ArduPilot's fence file (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, 5001), holding home
    and every waypoint; a free plan writes no fence."""
    area, (_, free_out), (_, kept_out) = paddock
    assert _fence_polygons(free_out / "paddock_with_dam.plan") == []
    assert not (free_out / "paddock_with_dam_fence.waypoints").exists()
    outline, to = _outline(area)
    fences = _fence_polygons(kept_out / "paddock_with_dam.plan")
    assert [inc for inc, _ in fences] == [True]
    inc = fences[0][1]
    pts = _positions(kept_out / "paddock_with_dam.plan")
    assert shapely.contains_xy(inc, pts[:, 0], pts[:, 1]).all()
    # the fence is the outline with room for the position error: 2 m beyond it (the Phantom 4
    # RTK's 0.1 m doubled is less), a metre more at most where ArduPilot's 70 points need it
    fence = shapely.transform(inc, lambda xy: np.column_stack(to.transform(*xy.T)))
    assert fence.contains(outline.buffer(1.9)) and outline.buffer(3.0, join_style="mitre").contains(fence)
    ring = fence.exterior
    x, y = to.transform(pts[:, 0], pts[:, 1])
    assert float(shapely.distance(shapely.points(x, y), ring).min()) > 1.9  # no waypoint on the fence
    ardupilot = _wpl_fence(kept_out / "paddock_with_dam_fence.waypoints")
    assert [cmd for cmd, _ in ardupilot] == [5001]
    assert ardupilot[0][1].equals_exact(inc, 1e-8)


def _fields_file(tmp_path, name, boxes):
    to_lonlat = Transformer.from_crs(32633, 4326, always_xy=True)
    feats = []
    for b in boxes:
        ring = [list(to_lonlat.transform(500000 + x, 5000000 + y)) for x, y in shapely.box(*b).exterior.coords]
        feats.append({"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [ring]}})
    path = tmp_path / f"{name}.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


@pytest.mark.parametrize(
    ("boxes", "said"),
    [
        ([(0, 0, 300, 200), (500, 0, 800, 200)], "the area is 2 pieces apart from each other"),
        ([(0, 0, 30, 20)], "no photo can be taken inside the area's outline"),
    ],
)
def test_a_plan_that_cannot_stay_inside_is_refused_in_one_line(tmp_path, boxes, said):
    area = _fields_file(tmp_path, "fields", boxes)
    run = flightplan_in_process("plan", area, *CAMERA, "--stay-inside", "--out", tmp_path / "out")
    assert run.returncode == 2
    assert run.stderr.startswith(f"flightplan: error: {said}") and run.stderr.count("\n") == 1, run.stderr
    assert "--stay-inside" in run.stderr and "Traceback" not in run.stderr
    assert not (tmp_path / "out").exists()
    # without it both plan
    assert flightplan_in_process("plan", area, *CAMERA, "--out", tmp_path / "free").returncode == 0


def test_a_turnaround_stops_at_the_outline(paddock, tmp_path):
    """The straight run before and after every line (--turnaround) is cut short at the edge:
    the plan is flown inside, with no refusal."""
    area, *_ = paddock
    kept, out = _run(tmp_path, area, "turn", "--stay-inside", "--turnaround", "20")
    outline, to = _outline(area)
    assert _outside_m(_qgc_path(out / "paddock_with_dam.plan", to), outline) < 0.5
    free, free_out = _run(tmp_path, area, "turn_free", "--turnaround", "20")
    assert free["path_length_m"] > kept["path_length_m"]


def test_a_leg_flown_out_and_back_counts_twice(tmp_path):
    """A long thin field and a take-off point off its end: the way in is flown out and back,
    and the summary's metres outside are both ways, as the .plan flies them."""
    area = _fields_file(tmp_path, "thin", [(0, 0, 600, 60)])
    outline, to = _outline(area)
    back = Transformer.from_crs(to.target_crs, 4326, always_xy=True)
    x0, y0, x1, y1 = outline.bounds
    lon, lat = back.transform(x0 - 200.0, (y0 + y1) / 2)
    kept, out = _run(tmp_path, area, "thin", "--stay-inside", f"--home={lat:.7f},{lon:.7f}")
    flown = _outside_m(_qgc_path(out / "thin.plan", to), outline) / _scale_factor(outline, to)
    assert flown > 380.0  # 200 m out and 200 m back, less the ends inside the lane
    assert kept["outside_m"] == pytest.approx(flown, rel=0.03)


def test_the_farthest_point_out_walks_only_the_lines_that_can_hold_it():
    """The farthest point out, found walking only the lines that can hold it, is the farthest
    of every point a metre apart along every line (the definition), on outlines of one and
    two parts, with holes, for random paths."""
    from flightplan_gis.model import _farthest_out

    rng = np.random.default_rng(4)
    for t in range(60):
        shape = shapely.Point(0, 0).buffer(rng.uniform(50, 100), quad_segs=int(rng.integers(2, 16)))
        if t % 2:
            shape = shapely.union(shape, shapely.box(150, -20, 260, 40))
        if t % 3 == 0:
            shape = shapely.difference(shape, shapely.Point(0, 0).buffer(10))
        legs = rng.uniform(-300, 300, (int(rng.integers(1, 30)), 2, 2))
        out = shapely.difference(shapely.linestrings(legs), shape)
        every = shapely.get_coordinates(shapely.segmentize(out, 1.0))
        want = float(shapely.distance(shapely.points(every), shape).max()) if len(every) else 0.0
        assert _farthest_out(out, shape) == want
