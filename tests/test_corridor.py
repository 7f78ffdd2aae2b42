"""Corridor mapping from a centreline and a width.

The camera of tests/test_narrow_areas.py (a footprint 150 m across and 100 m along at 100 m,
80/60 %), a corridor 100 m wide about: a straight line, polylines with a 30°, 90° and 150°
bend, and an S-curve whose arms come within 40 m of each other. The promise is counted by
tests/independent.py on the footprints the plan writes to its GeoPackage, over the buffered
centreline computed here (shapely, not the planner's area), with a footprint's strip being
its offset line: the same flight line on both sides of a bend.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pyogrio
import pytest
import shapely
from pyproj import Transformer
from shapely.geometry import LineString

from flightplan_gis.corridor import corridor_area
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import EPSG, ORIGIN, area_from_metres, rotated_rect
from tests.independent import promise_share
from tests.test_narrow_areas import SETUP

WIDTH = 100.0
INV = Transformer.from_crs(EPSG, 4326, always_xy=True)


def lonlat(pts) -> LineString:
    a = np.asarray(pts, dtype=float)
    lon, lat = INV.transform(a[:, 0] + ORIGIN[0], a[:, 1] + ORIGIN[1])
    return LineString(np.column_stack([lon, lat]))


def bend(deg: float, leg: float = 600.0):
    t = math.radians(deg)
    return [(0.0, 0.0), (leg, 0.0), (leg + leg * math.cos(t), leg * math.sin(t))]


def s_curve(r: float = 70.0):
    """Straight in, two half circles of radius r the other way round each, straight out:
    the arms of each half circle are 2r = 140 m apart, 40 m between the corridor's edges."""
    a = np.radians(np.arange(0, 181, 5))
    first = np.column_stack([r - r * np.cos(a), r * np.sin(a)])
    second = np.column_stack([3 * r - r * np.cos(a), -r * np.sin(a)])
    return np.vstack([[[-300.0, 0.0]], first, second[1:], [[4 * r + 300.0, 0.0]]])


LINES = {
    "straight": [(0.0, 0.0), (1000.0, 0.0)],
    "bend 30": bend(30),
    "bend 90": bend(90),
    "bend 150": bend(150),
    "S-curve": s_curve(),
}


def corridor_plan(pts):
    area, cor = corridor_area(lonlat(pts), WIDTH, "corridor")
    return plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across", corridor=cor)), cor


@pytest.fixture(scope="module")
def plans():
    return {name: corridor_plan(pts) for name, pts in LINES.items()}


def written(plan, tmp_path):
    write_outputs(plan, tmp_path, ["gpkg"])
    return pyogrio.read_dataframe(tmp_path / "corridor.gpkg", layer="footprints")


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LINES))
def test_the_promise_holds_through_every_bend(name, plans, tmp_path):
    plan, _ = plans[name]
    fp = written(plan, tmp_path)
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    line = shapely.transform(lonlat(LINES[name]), lambda xy: np.column_stack(to_utm.transform(xy[:, 0], xy[:, 1])))
    k = plan.area.scale_factor
    corridor = line.buffer(WIDTH / 2 * k, cap_style="flat", join_style="round", quad_segs=16)
    share, missed = promise_share(corridor, fp.geometry.values, fp["strip"], np.zeros(len(fp)), 0.8, 0.6)
    assert share >= 0.999, (name, share, missed[:3].tolist())
    assert plan.coverage.promised == 1.0
    # the corridor is what was buffered: its area within 0.1 % of the one computed here
    assert plan.area.utm.area == pytest.approx(corridor.area, rel=1e-3)


def least_for_a_straight_part(length: float) -> int:
    """The planner's images for a straight corridor piece alone: a rectangle along it."""
    area = area_from_metres(rotated_rect(length, WIDTH, 0))
    return plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across", azimuth_deg=90.0)).images


@pytest.mark.slow
@pytest.mark.parametrize("name", ["straight", "bend 30", "bend 90", "bend 150", "S-curve"])
def test_a_bend_costs_little_beyond_its_straight_parts(name, plans):
    plan, cor = plans[name]
    straight = sum(least_for_a_straight_part(leg.length) for leg in cor.legs)
    assert plan.images <= 1.15 * straight, (plan.images, straight)
    assert plan.strips == 2  # 100 m wide, a 150 m footprint: the two strips a narrow area takes


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bend 30", "bend 90", "bend 150"])
def test_the_offset_lines_are_flown_in_order(name, plans, tmp_path):
    """Strip 1 along the centreline through both legs, then strip 2 back: in the stations'
    order and in the written QGroundControl mission's waypoints."""
    plan, cor = plans[name]
    st = plan.stations
    strips = np.asarray(st.strip)
    assert (np.diff(strips) >= 0).all() and len(np.unique(strips)) == 2  # one offset line, then the other
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    line = shapely.transform(lonlat(LINES[name]), lambda xy: np.column_stack(to_utm.transform(xy[:, 0], xy[:, 1])))
    along = shapely.line_locate_point(line, shapely.points(st.x, st.y))
    first = strips == strips[0]
    assert along[first][-1] - along[first][0] > 1000 and along[~first][0] - along[~first][-1] > 1000
    # what going back along the centreline is left: the one leg's run past the crossing, a
    # quarter of a footprint's length (22 m at 30° with no position error; it was 98 m with
    # both legs' runs past it), 28 m with the 1.5 m position error's footprints 3 m shorter
    back = np.concatenate([-np.diff(along[first]), np.diff(along[~first])])
    assert back.max() <= 0.3 * 100.0, back.max()
    legs = [leg for leg in cor.legs if not leg.part.is_empty]
    for strip_no, sign in ((strips[0], 1.0), (strips[-1], -1.0)):
        for k, leg in enumerate(legs, start=1):
            sel = (strips == strip_no) & (st.pass_no == k)
            a = math.radians(leg.azimuth_deg)
            u = (st.x[sel] - leg.centre[0]) * math.sin(a) + (st.y[sel] - leg.centre[1]) * math.cos(a)
            assert (sign * np.diff(u) > 0).all()  # along its own leg, one way
    # the mission's waypoints are the stations' runs, in the same order
    write_outputs(plan, tmp_path, ["qgc"])
    items = json.loads((tmp_path / "corridor.plan").read_text())["mission"]["items"]
    nav = [it["params"][4:6] for it in items if it["command"] == 16]
    x, y = to_utm.transform([p[1] for p in nav], [p[0] for p in nav])
    nearest = np.argmin(
        np.hypot(st.x[None, :] - np.asarray(x)[:, None], st.y[None, :] - np.asarray(y)[:, None]), axis=1
    )
    assert (np.diff(nearest) >= 0).all() and nearest[0] == 0 and nearest[-1] == len(st) - 1


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LINES))
def test_no_offset_line_loops_back_through_a_bend(name, plans):
    """Each offset line is flown without crossing itself: where one leg hands over to the
    next, only one of them runs past the crossing of their two lines (the other stops short
    of it), so the line never loops back through it. (Laid out leg by leg, both run past it.)"""
    plan, _ = plans[name]
    st = plan.stations
    strips = np.asarray(st.strip)
    for strip_no in np.unique(strips):
        sel = strips == strip_no
        path = LineString(np.column_stack([st.x[sel], st.y[sel]]))
        assert shapely.is_simple(path), (name, strip_no)


def random_centrelines(seed: int, n: int):
    """Polylines of 2 to 5 legs, 150-700 m each, turning up to 150° at each bend, whose
    non-adjacent legs stay 1.5 corridor widths apart (where a corridor overlaps itself its
    offset lines must cross)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        pts, az = [(0.0, 0.0)], rng.uniform(0, 2 * math.pi)
        for _ in range(int(rng.integers(2, 6))):
            length = rng.uniform(150, 700)
            az += rng.uniform(-2.6, 2.6)
            pts.append((pts[-1][0] + length * math.sin(az), pts[-1][1] + length * math.cos(az)))
        width = float(rng.choice([40.0, 100.0, 180.0]))
        legs = [LineString(pts[i : i + 2]) for i in range(len(pts) - 1)]
        apart = [legs[i].distance(legs[j]) for i in range(len(legs)) for j in range(i + 2, len(legs))]
        if min(apart, default=math.inf) >= 1.5 * width:
            out.append((pts, width))
    return out


#: A centreline whose footprints meet edge to edge and corner to corner about its first bend:
#: the arrangement's polygonizer dropped the face between them, the count let a gap of 111 m²
#: through, and the plan fell back to its loops (the arrangement is now noded on a 1 mm grid).
CORNER_TO_CORNER = (
    [
        (0.0, 0.0),
        (-138.7461705265632, 57.00635565900412),
        (-406.60726443566773, 46.72590590055248),
        (-32.276192046830886, 348.563736847322),
    ],
    100.0,
)


@pytest.mark.slow
@pytest.mark.parametrize("pts,width", random_centrelines(7, 6) + [CORNER_TO_CORNER])
def test_random_centrelines_keep_the_promise_without_loops(pts, width, tmp_path):
    """Bends of any angle and legs of any length: the promise counted on the written
    footprints, and every offset line flown without crossing itself."""
    area, cor = corridor_area(lonlat(pts), width, "corridor")
    plan = plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across", corridor=cor))
    fp = written(plan, tmp_path)
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    line = shapely.transform(lonlat(pts), lambda xy: np.column_stack(to_utm.transform(xy[:, 0], xy[:, 1])))
    corridor = line.buffer(width / 2 * plan.area.scale_factor, cap_style="flat", join_style="round", quad_segs=16)
    share, missed = promise_share(corridor, fp.geometry.values, fp["strip"], np.zeros(len(fp)), 0.8, 0.6)
    assert share >= 0.999, (share, missed[:3].tolist())
    st = plan.stations
    strips = np.asarray(st.strip)
    for strip_no in np.unique(strips):
        sel = strips == strip_no
        assert shapely.is_simple(LineString(np.column_stack([st.x[sel], st.y[sel]]))), strip_no


@pytest.mark.slow
def test_a_curve_coming_back_near_itself_keeps_each_arm_apart(plans):
    """The S-curve's arms 40 m apart at their edges: each point belongs to its nearest leg,
    so no leg's share reaches across to the other arm (wider than the corridor)."""
    _, cor = plans["S-curve"]
    for leg in cor.legs:
        xy = shapely.get_coordinates(leg.part)
        a = math.radians(leg.azimuth_deg)
        across = -(xy[:, 0] - leg.centre[0]) * math.cos(a) + (xy[:, 1] - leg.centre[1]) * math.sin(a)
        assert np.ptp(across) <= WIDTH * 1.25, np.ptp(across)


@pytest.mark.slow
def test_the_command_line_plans_a_corridor_from_a_line_file(tmp_path):
    f = tmp_path / "road.geojson"
    f.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {"name": "road"},
                        "geometry": json.loads(shapely.to_geojson(lonlat(bend(90)))),
                    }
                ],
            }
        )
    )
    run = [sys.executable, "-m", "flightplan_gis.cli", "plan", str(f), "--camera", "DJI Mavic 3 Enterprise"]
    ok = subprocess.run(run + ["--height", "80", "--corridor-width", "100", "--json"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    s = json.loads(ok.stdout)
    assert s["coverage"]["promised"] == 1.0 and any("a corridor 100 m wide" in n for n in s["notes"])
    # a line without a width, and a width over a polygon: one line each, exit 2, nothing written
    for extra, said in (([], "--corridor-width"), (["--corridor-width", "100", "--crosshatch"], "crosshatch")):
        bad = subprocess.run(
            run + ["--height", "80", "--out", str(tmp_path / "o")] + extra, capture_output=True, text=True
        )
        assert bad.returncode == 2 and said in bad.stderr and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_a_corridor_is_written_as_qgroundcontrols_corridor_scan(plans, tmp_path):
    """--qgc-survey writes a corridor as QGroundControl's own Corridor Scan item, with the keys
    its loader requires (CorridorScanComplexItem::_loadWorker: version 2, CorridorWidth,
    EntryPoint, polyline) and the plan's photo lines as its stored items, which fly as the plain
    waypoints do."""
    from flightplan_gis.export.common import MissionOptions
    from flightplan_gis.flown import fly_file

    plan, cor = plans["bend 90"]
    [f] = write_outputs(plan, tmp_path / "q", ["qgc"], mission=MissionOptions(qgc_survey=True))
    [plain] = write_outputs(plan, tmp_path / "p", ["qgc"])
    item = json.loads(f.read_text())["mission"]["items"][2]
    assert item["type"] == "ComplexItem" and item["complexItemType"] == "CorridorScan" and item["version"] == 2
    assert item["CorridorWidth"] == WIDTH and item["EntryPoint"] == 0
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    lat, lon = np.asarray(item["polyline"]).T
    centre = shapely.LineString(np.column_stack(to_utm.transform(lon, lat)))
    want = shapely.transform(lonlat(LINES["bend 90"]), lambda xy: np.column_stack(to_utm.transform(*xy.T)))
    assert centre.hausdorff_distance(want) < 0.1 * WIDTH  # the simplified centreline
    t = item["TransectStyleComplexItem"]
    assert t["version"] == 2 and t["CameraCalc"]["version"] == 2 and t["Items"]
    a, b = fly_file(f), fly_file(plain)
    assert len(a) == len(b) and np.allclose(a.lon, b.lon) and np.allclose(a.lat, b.lat)


def test_a_corridor_is_refused_what_it_cannot_fly():
    area, cor = corridor_area(lonlat(bend(90)), WIDTH)
    with pytest.raises(InputError, match="crosshatch"):
        PlanSettings(height_m=100, corridor=cor, crosshatch=True)
    with pytest.raises(InputError, match="corridor width must be"):
        corridor_area(lonlat(bend(90)), 0.5)
