"""A corridor's offset lines flown through its bends: the path as the plan writes it.

Each offset line is flown from the corridor's first end to its last, leg after leg, and the
aircraft turns around only at the two ends. Measured here on the flights' paths
(``plan.flights[*].path``, UTM grid) and the stations, with no planner code:

- *Turnarounds.* The path is cut into the photo segments (each flown straight from its first
  station to its last) and the joins between consecutive ones (a chord across a bend, a hop
  over a gap, the crossing from one offset line to the next at an end, with any run-in and
  run-out). A join's *swing* is the heading's total turning through it: the sum of the
  absolute turns at its vertices, from the segment before to the segment after (pieces under
  0.5 m skipped). It counts ``floor((swing + 30°) / 180°)`` turnarounds: a U-turn at an end
  is one, a bend of up to 150° crossed by turning one way onto the next leg's offset line is
  none, and a back-and-forth leg at a bend (out past the bend, then back to the next leg's
  line) is one or two. A turnaround is *at a bend* when its join lies nearer a bend's vertex
  than either end of the centreline.
- *Path.* The path from the first photo to the last (the legs out from home and back are the
  take-off's, not the corridor's) against the offset lines' own length plus the end turns:
  each offset line i the legs' lines at its offset meeting at their intersections (the
  mitred offset of the legs), from its first photo to its last, and each end turn the
  straight hop from one line's last photo to the next line's first. The path is within 5 %
  of that: the bends cost no more than their chords.
- *Promise.* tests/independent.py counts it on the footprints the plan writes to its
  GeoPackage (a footprint's strip being its offset line), over the centreline buffered here.

The corridors: the bundled road (60 m wide, a Phantom 4 RTK at 60 m with its long side
along the strips: 4 offset lines over three legs), and, with the camera of
tests/test_narrow_areas.py (150 m x 100 m at 100 m, 80/60 %) 100 m wide, an L with a 90°
bend, a gentle 20° bend and a river's meander (a sine of 1.2 km wavelength, 120 m amplitude).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyogrio
import pytest
from pyproj import Transformer
from shapely.geometry import LineString

from tests.independent import promise_share

ROOT = Path(__file__).resolve().parents[1]
SWING_ALLOWANCE_DEG = 30.0
MIN_PIECE_M = 0.5


# --- the corridors --------------------------------------------------------------------------


def meander(length: float = 2400.0, wavelength: float = 1200.0, amplitude: float = 120.0, step: float = 20.0):
    x = np.arange(0.0, length + step / 2, step)
    return np.column_stack([x, amplitude * np.sin(2 * math.pi * x / wavelength)])


def _bend(deg: float, leg: float = 600.0):
    t = math.radians(deg)
    return [(0.0, 0.0), (leg, 0.0), (leg + leg * math.cos(t), leg * math.sin(t))]


#: name -> centreline in metres about tests.helpers.ORIGIN (the camera of test_narrow_areas)
LINES = {"L 90°": _bend(90.0), "bend 20°": _bend(20.0), "meander": meander()}
WIDTH = 100.0


@dataclass
class Case:
    plan: object
    centreline_utm: LineString  # as given, on the plan's UTM grid
    width_m: float
    forward: float
    side: float


def road_case() -> Case:
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.corridor import corridor_area, read_centreline
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    line, name, _ = read_centreline(ROOT / "sample_areas" / "road_centreline.geojson")
    area, cor = corridor_area(line, 60.0, name)
    setup = ImagingSetup(cam, cam.focal_mm[0], epoch_s=cam.default_interval_s)
    plan = plan_survey(area, setup, PlanSettings(height_m=60, corridor=cor, long_side="along"))
    to_utm = Transformer.from_crs(4326, area.utm_epsg, always_xy=True)
    centre = LineString(np.column_stack(to_utm.transform(*np.asarray(line.coords).T)))
    return Case(plan, centre, 60.0, setup.forward, setup.side)


def metres_case(pts, width: float = WIDTH) -> Case:
    from flightplan_gis.corridor import corridor_area
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.test_corridor import lonlat
    from tests.test_narrow_areas import SETUP

    line = lonlat(pts)
    area, cor = corridor_area(line, width, "corridor")
    plan = plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="across", corridor=cor))
    to_utm = Transformer.from_crs(4326, area.utm_epsg, always_xy=True)
    centre = LineString(np.column_stack(to_utm.transform(*np.asarray(line.coords).T)))
    return Case(plan, centre, width, SETUP.forward, SETUP.side)


def all_cases() -> dict[str, Case]:
    return {"road 60 m": road_case(), **{name: metres_case(pts) for name, pts in LINES.items()}}


# --- the measures ---------------------------------------------------------------------------


def _heading(a, b) -> float | None:
    d = np.subtract(b, a)
    return None if math.hypot(*d) < MIN_PIECE_M else math.degrees(math.atan2(d[0], d[1]))


def _turn(h0: float, h1: float) -> float:
    return (h1 - h0 + 180.0) % 360.0 - 180.0


@dataclass
class Join:
    at: tuple[float, float]  # the middle of the join (grid)
    swing_deg: float
    turnarounds: int


def joins(plan) -> list[Join]:
    """Every join between consecutive photo segments of a flight, from the flights' paths."""
    out = []
    grid_h = np.asarray(plan.stations.grid_heading_deg, dtype=float)
    for fl in plan.flights:
        path = [tuple(p) for p in fl.path]
        segs = [s for s in plan.segments if s.flight == fl.number]
        where, k = [], 1
        for s in segs:  # each segment's first and last station on the path, in order
            i = next(j for j in range(k, len(path)) if path[j] == tuple(s.start))
            e = next(j for j in range(i, len(path)) if path[j] == tuple(s.end))
            where.append((i, e))
            k = e
        for n in range(len(segs) - 1):
            (_, e), (i, _) = where[n], where[n + 1]
            heads = [float(grid_h[segs[n].last])]
            for a, b in zip(path[e:i], path[e + 1 : i + 1]):
                h = _heading(a, b)
                if h is not None:
                    heads.append(h)
            heads.append(float(grid_h[segs[n + 1].first]))
            swing = sum(abs(_turn(a, b)) for a, b in zip(heads[:-1], heads[1:]))
            mid = np.mean(np.asarray(path[e : i + 1], dtype=float), axis=0)
            out.append(Join((float(mid[0]), float(mid[1])), swing, int((swing + SWING_ALLOWANCE_DEG) // 180.0)))
    return out


def turnarounds(case: Case) -> tuple[int, list[int]]:
    """(turnarounds at the corridor's ends, turnarounds at each bend of the legs)."""
    legs = [leg for leg in case.plan.settings.corridor.legs if not leg.part.is_empty]
    vertices = [leg.end for leg in legs[:-1]]
    ends = [legs[0].start, legs[-1].end]
    at_ends, at_bends = 0, [0] * len(vertices)
    for j in joins(case.plan):
        if not j.turnarounds:
            continue
        d_end = min(math.dist(j.at, e) for e in ends)
        d_bend = [math.dist(j.at, v) for v in vertices]
        if not d_bend or d_end <= min(d_bend):
            at_ends += j.turnarounds
        else:
            at_bends[int(np.argmin(d_bend))] += j.turnarounds
    return at_ends, at_bends


def photo_path_m(plan) -> float:
    """Grid metres of the flights' paths from each flight's first photo to its last."""
    total = 0.0
    for fl in plan.flights:
        path = [tuple(p) for p in fl.path]
        segs = [s for s in plan.segments if s.flight == fl.number]
        i = path.index(tuple(segs[0].start))
        e = len(path) - 1 - path[::-1].index(tuple(segs[-1].end))
        total += float(LineString(path[i : e + 1]).length) if e > i else 0.0
    return total


def _meet(p, d, q, e):
    """Where the line through p along d meets the one through q along e (None: parallel)."""
    m = np.column_stack([d, -np.asarray(e)])
    if abs(np.linalg.det(m)) < 1e-9:
        return None
    t = np.linalg.solve(m, np.subtract(q, p))[0]
    return np.asarray(p, dtype=float) + t * np.asarray(d, dtype=float)


def offset_lines_m(plan) -> tuple[float, float]:
    """(the offset lines' length, each from its first photo to its last along the legs'
    lines at its offset meeting at their intersections; the end turns' hops), grid metres."""
    st = plan.stations
    strips, legs_of = np.asarray(st.strip), np.asarray(st.pass_no)
    x, y = np.asarray(st.x, dtype=float), np.asarray(st.y, dtype=float)
    order = list(dict.fromkeys(strips.tolist()))  # in flight order
    lines, hops = 0.0, 0.0
    for n, s in enumerate(order):
        mine = np.flatnonzero(strips == s)
        pieces = []  # (a point on the leg's line at this offset, its direction), leg by leg
        for k in sorted(set(legs_of[mine].tolist())):
            sel = mine[legs_of[mine] == k]
            h = math.radians(float(st.grid_heading_deg[sel[0]]))
            d = np.array([math.sin(h), math.cos(h)])
            pieces.append((np.array([x[sel[0]], y[sel[0]]]), d))
        first, last = np.array([x[mine[0]], y[mine[0]]]), np.array([x[mine[-1]], y[mine[-1]]])
        if pieces and legs_of[mine[0]] > legs_of[mine[-1]]:
            pieces.reverse()  # flown from the last leg to the first
        pts = [first]
        for (p, d), (q, e) in zip(pieces[:-1], pieces[1:]):
            m = _meet(p, d, q, e)
            if m is not None:
                pts.append(m)
        pts.append(last)
        # along each leg's line in its flight direction, signed: a line that overran its
        # meeting point still counts only what the offset line has
        for (a, b), (_, d) in zip(zip(pts[:-1], pts[1:]), pieces):
            lines += float(np.dot(b - a, d))
        if n + 1 < len(order):
            nxt = np.flatnonzero(strips == order[n + 1])[0]
            hops += math.dist(last, (x[nxt], y[nxt]))
    return lines, hops


def promise(case: Case, tmp_path: Path) -> float:
    from flightplan_gis.export import write_outputs

    plan = case.plan
    [gpkg] = [f for f in write_outputs(plan, tmp_path, ["gpkg"]) if f.suffix == ".gpkg"]
    fp = pyogrio.read_dataframe(gpkg, layer="footprints")
    k = plan.area.scale_factor
    corridor = case.centreline_utm.buffer(case.width_m / 2 * k, cap_style="flat", join_style="round", quad_segs=16)
    share, _ = promise_share(corridor, fp.geometry.values, fp["strip"], np.zeros(len(fp)), case.forward, case.side)
    return share


# --- the tests ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cases():
    return all_cases()


NAMES = ["road 60 m", *LINES]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_aircraft_turns_around_at_most_twice_at_a_bend(name, cases):
    """At most 2 turnarounds at each bend (a line's pieces that must overlap for the promise
    turn back there; every other line flies on), and one at each end turn."""
    case = cases[name]
    ends, bends = turnarounds(case)
    assert all(n <= 2 for n in bends), (name, bends)
    assert ends == case.plan.strips - 1, (name, ends)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_path_is_within_5_percent_of_the_offset_lines(name, cases):
    """The path from the first photo to the last is within 5 % of the offset lines' own
    length plus the end turns."""
    plan = cases[name].plan
    lines, hops = offset_lines_m(plan)
    assert photo_path_m(plan) <= 1.05 * (lines + hops), (name, photo_path_m(plan), lines + hops)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_promise_holds_counted_independently(name, cases, tmp_path):
    case = cases[name]
    assert promise(case, tmp_path) >= 0.999
    assert case.plan.coverage.promised == 1.0


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_each_offset_line_is_one_flight_line_but_where_it_turns_back(name, cases):
    """Runs on one offset line flown on one into the next are one flight line (no
    turnaround lead between them): a new flight line starts only at a turnaround, so there
    are no more flight lines than the offset lines and the bends' turnarounds."""
    plan = cases[name].plan
    segs = plan.segments
    js = joins(plan)  # one a pair of consecutive segments (one flight here)
    assert len(plan.flights) == 1 and len(js) == len(segs) - 1
    for a, b, j in zip(segs[:-1], segs[1:], js):
        if a.line == b.line:
            assert j.turnarounds == 0, (name, a.line, j)
    _, bends = turnarounds(cases[name])
    assert len({s.line for s in segs}) <= plan.strips + sum(bends), (name, len({s.line for s in segs}))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_promise_holds_on_the_photos_each_mission_takes(name, cases, tmp_path):
    """The lines flown on through the bends, as PX4 and ArduPilot fly the ``.plan``, and as
    Mission Planner, Litchi and DJI Pilot 2 fly theirs (``flightplan_gis.flown``): the promise
    counted on the photos they take (tests/test_as_flown.py), each up to the position error off."""
    from tests.test_as_flown import assert_kept_as_flown

    case = cases[name]
    assert_kept_as_flown(case.plan, tmp_path, centreline=case.centreline_utm)


def _outer_and_inner(plan) -> tuple[int, int]:
    """The strips of the outer and the inner offset line at the first bend."""
    legs = [leg for leg in plan.settings.corridor.legs if not leg.part.is_empty]
    a, b = np.subtract(legs[0].end, legs[0].start), np.subtract(legs[1].end, legs[1].start)
    left = np.sign(a[0] * b[1] - a[1] * b[0])  # the turn's way (grid x east, y north)
    st = plan.stations
    first = np.asarray(st.pass_no) == 1
    side = {}
    for s in np.unique(np.asarray(st.strip)):
        mine = first & (np.asarray(st.strip) == s)
        dx, dy = np.asarray(st.x)[mine] - legs[0].start[0], np.asarray(st.y)[mine] - legs[0].start[1]
        side[int(s)] = float(np.mean(a[0] * dy - a[1] * dx)) * left  # > 0: inside the bend
    return min(side, key=side.get), max(side, key=side.get)


@pytest.mark.slow
def test_at_the_right_angle_the_outer_line_turns_back_and_the_inner_flies_on(cases):
    """The L's outer corner needs one line's runs to overlap past their meeting (the corner's
    forward images of one strip): the outer line's, whose hop back to the next leg is short,
    not the inner line's, which would fly out across the corner and back. The inner line
    flies on through the bend."""
    plan = cases["L 90°"].plan
    outer, inner = _outer_and_inner(plan)
    turned = {}
    for a, b, j in zip(plan.segments[:-1], plan.segments[1:], joins(plan)):
        if a.strip == b.strip:  # on one offset line: at the bend (the end turns change line)
            turned[a.strip] = turned.get(a.strip, 0) + j.turnarounds
    assert turned == {outer: 1, inner: 0}, (turned, outer, inner)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_shortest_way_through_the_bends_costs_no_path_images_or_turnarounds(name, cases, monkeypatch):
    """Each corridor planned again without the search for the shortest way through its bends
    (:func:`flightplan_gis.planning.bends._shortest`): with it, the path is no longer, the
    images no more, the turnarounds at the bends no more, and the promise counted without the
    photos a camera may skip at a bend (:func:`_skippable`) holds on no less of the corridor."""
    from flightplan_gis.planning import bends

    monkeypatch.setattr(bends, "_shortest", lambda passes, *args: passes)
    before = road_case() if name == "road 60 m" else metres_case(LINES[name])
    after = cases[name]
    assert photo_path_m(after.plan) <= photo_path_m(before.plan) + 0.01, name
    assert after.plan.images <= before.plan.images, name
    assert sum(turnarounds(after)[1]) <= sum(turnarounds(before)[1]), name
    # nor relies on a photo the camera may skip: the promise without them holds no less
    assert unskipped_share(after) >= unskipped_share(before) - 1e-9, name


def _skippable(plan) -> list[int]:
    """The stations a camera held to its trigger interval may skip: the first of each photo
    segment flown on from the one before it on its flight line (no turnaround) closer than a
    base (Litchi restarts its distance interval at each waypoint with a photo at once)."""
    base = float(plan.figures.base_m)
    segs = plan.segments
    return [
        b.first
        for a, b in zip(segs[:-1], segs[1:])
        if a.line == b.line and a.flight == b.flight and math.dist(a.end, b.start) < base - 1e-3
    ]


def unskipped_share(case: Case) -> float:
    """The promise counted independently on the plan's footprints (a strip its offset line)
    without the photos a camera may skip (:func:`_skippable`)."""
    plan = case.plan
    keep = np.ones(len(plan.stations), dtype=bool)
    keep[_skippable(plan)] = False
    k = plan.area.scale_factor
    corridor = case.centreline_utm.buffer(case.width_m / 2 * k, cap_style="flat", join_style="round", quad_segs=16)
    fps = plan.footprints()[keep]
    share, _ = promise_share(
        corridor, fps, np.asarray(plan.stations.strip)[keep], np.zeros(len(fps)), case.forward, case.side
    )
    return share
