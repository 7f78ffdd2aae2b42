"""The weight of the path outside the area in the choice of the strips' azimuth and the
sensor's side (``PlanSettings.outside_weight``, ``--outside-weight``): the distance outside
is measured from the flights' paths by shapely alone, the promise by the independent
counter."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
import shapely

from flightplan_gis import model
from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import pipeline
from tests.helpers import flightplan_in_process
from tests.independent import length_outside, promise_share

SAMPLES = Path(__file__).resolve().parent.parent / "sample_areas"


def _paddock(db):
    """The paddock sample with the Mavic 3 Enterprise at 80 m, the faster sensor side: flown
    by flight time alone, 19 % of its path is outside the paddock's outline (at 60 m the
    lines' order flies the azimuth of least time with the least outside too, and the weight
    has nothing to choose)."""
    cam = db.get("DJI Mavic 3 Enterprise")
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    return area, setup, PlanSettings(height_m=80, long_side="auto")


def _outside_m(plan) -> float:
    outline = shapely.Polygon(plan.area.utm.exterior.coords)  # its holes filled
    legs = [shapely.LineString(f.path) for f in plan.flights]
    return length_outside(legs, outline) / plan.area.scale_factor


def test_a_weight_on_the_path_outside_flies_less_of_it_outside_and_keeps_the_promise(db, monkeypatch):
    # the strips centred, as the weight found them (moving them across flies this paddock's
    # weight 0 a third less outside too: tests/test_strip_shift.py)
    monkeypatch.setattr(pipeline, "STRIP_SHIFTS", ())
    # the plan's figure to the micrometre, as shapely's difference counts it
    monkeypatch.setattr(model, "ON_EDGE_M", 1e-6)
    area, setup, settings = _paddock(db)
    by_time = plan_survey(area, setup, replace(settings, outside_weight=0.0))
    weighed = plan_survey(area, setup, replace(settings, outside_weight=1.0))
    assert by_time.grid_azimuth_deg != pytest.approx(weighed.grid_azimuth_deg, abs=0.1)
    out0, out1 = _outside_m(by_time), _outside_m(weighed)
    assert out1 < 0.8 * out0, (out0, out1)
    # the plan's own figure agrees with the independent one
    assert weighed.outside_figures()[0] == pytest.approx(out1, rel=1e-6, abs=0.01)
    share, bad = promise_share(
        area.utm, weighed.footprints(), weighed.stations.strip, weighed.stations.strip * 0, setup.forward, setup.side
    )
    assert share == 1.0, bad[:5]


def test_the_default_weighs_the_path_outside():
    assert PlanSettings(height_m=60).outside_weight > 0.0


@pytest.mark.parametrize("bad", [-1.0, float("nan"), 1e6])
def test_an_outside_weight_out_of_range_is_refused(bad):
    with pytest.raises(InputError, match="outside"):
        PlanSettings(height_m=60, outside_weight=bad)


def test_the_command_line_takes_the_weight(tmp_path):
    runs = {}
    for w in ("0", "1"):
        r = flightplan_in_process(
            "plan", str(SAMPLES / "paddock_with_dam.geojson"), "--camera", "DJI Mavic 3 Enterprise",
            "--height", "80", "--out", str(tmp_path / w), "--format", "kml", "--outside-weight", w,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        runs[w] = next(ln for ln in r.stdout.splitlines() if ln.startswith("Strips"))
    assert runs["0"] != runs["1"]
    bad = flightplan_in_process(
        "plan", str(SAMPLES / "paddock_with_dam.geojson"), "--camera", "DJI Mavic 3 Enterprise",
        "--height", "60", "--out", str(tmp_path / "bad"), "--outside-weight", "-2",
    )  # fmt: skip
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert "--outside-weight" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_a_short_length_outside_is_said_in_metres():
    from types import SimpleNamespace

    from flightplan_gis.summary_text import _outside

    few = _outside(SimpleNamespace(outside_m=5.2, path_length_m=680.0, farthest_out_m=0.4))
    assert "5 m of it (1 %)" in few and "up to 0.4 m out" in few
    many = _outside(SimpleNamespace(outside_m=1420.0, path_length_m=22570.0, farthest_out_m=12.0))
    assert "1.42 km of it (6 %)" in many and "up to 12 m out" in many


def _dearer(a, b, w):
    """Whether plan ``a`` costs more than plan ``b`` as flown: flight time with each metre
    outside the outline (measured here) counted ``1 + w`` times, at the faster one's speed."""
    v = max(a.speed_ms, b.speed_ms)
    cost = [p.flight_time_s + w * _outside_m(p) / v for p in (a, b)]
    return cost[0] > cost[1] + 0.5  # the summary's own cost is rounded to a tenth of a second


@pytest.mark.parametrize("seed", [53, 59, 61, 67])
def test_the_weight_never_gives_a_plan_dearer_than_flight_time_alone(seed):
    """Stars, some with a hole, and boxes, at random heights: the plan with the weight costs
    no more than the plan by flight time alone, by the weighed cost counted on their flights'
    paths (the azimuth search weighs estimates; the planner routes both and keeps the cheaper).
    The sensor's side is chosen at one speed for both, so the faster side's metres outside
    are not cheaper."""
    import numpy as np
    from shapely import affinity

    from tests.helpers import area_from_metres, imaging_setup
    from tests.test_path_bound import _star

    rng = np.random.default_rng(seed)
    box = shapely.box(0, 0, rng.uniform(50, 600), rng.uniform(20, 200))
    poly = _star(rng) if seed % 2 else affinity.rotate(box, rng.uniform(0, 180))
    height = float(rng.uniform(30, 80))
    area = area_from_metres(poly)
    for side in ("auto", "along", "across"):
        plans = [
            plan_survey(area, imaging_setup(), PlanSettings(height_m=height, long_side=side, outside_weight=w))
            for w in (0.0, 1.0)
        ]
        assert not _dearer(plans[1], plans[0], 1.0), (side, [(p.flight_time_s, _outside_m(p)) for p in plans])


@pytest.mark.parametrize("name,width", [("bend 30", 40.0), ("straight", 250.0)])
def test_the_weight_chooses_nothing_along_a_corridor(name, width):
    """A corridor's legs fix its azimuths: its sensor side is the faster whatever the weight
    (these two corridors' faster sides fly more outside than the others)."""
    from flightplan_gis.corridor import corridor_area
    from tests.test_corridor import LINES, SETUP, lonlat

    area, cor = corridor_area(lonlat(LINES[name]), width, "c")
    plans = [
        plan_survey(area, SETUP, PlanSettings(height_m=100, long_side="auto", corridor=cor, outside_weight=w))
        for w in (0.0, 1.0, 100.0)
    ]
    assert len({(p.setup.long_side, p.images, round(p.flight_time_s, 3)) for p in plans}) == 1


@pytest.mark.parametrize("seed", [48, 53, 59, 70])
def test_auto_takes_no_side_slower_and_more_outside_than_the_other(seed):
    """A metre outside weighs the same on either sensor side (at the faster side's speed):
    on these random areas (Phantom 4 RTK) the faster-flying side takes more time and flies
    more outside, and ``auto`` does not take it."""
    import numpy as np
    from shapely import affinity

    from flightplan_gis.camera import CameraDatabase
    from tests.helpers import area_from_metres
    from tests.test_path_bound import _star

    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    setup = ImagingSetup(cam, 8.8, epoch_s=2.5)
    rng = np.random.default_rng(seed)
    if seed % 2:
        poly = _star(rng)
    else:
        poly = affinity.rotate(shapely.box(0, 0, rng.uniform(50, 600), rng.uniform(20, 200)), rng.uniform(0, 180))
    area = area_from_metres(poly)
    height = float(rng.uniform(30, 80))
    plans = {
        s: plan_survey(area, setup, PlanSettings(height_m=height, long_side=s)) for s in ("along", "across", "auto")
    }
    auto = plans["auto"]
    other = plans["across" if auto.setup.long_side == "along" else "along"]
    assert not (auto.flight_time_s > other.flight_time_s and _outside_m(auto) > _outside_m(other)), [
        (s, p.flight_time_s, _outside_m(p)) for s, p in plans.items()
    ]


def test_a_reflight_weighs_the_path_outside_as_its_plan_did(db):
    """The photo check's reflight is planned with the weight the plan was (its summary's)."""
    import argparse
    from types import SimpleNamespace

    from flightplan_gis.cli.check import _reflight_settings

    cam = db.get("DJI Mavic 3 Enterprise")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    args = argparse.Namespace(home=None)
    for w in (0.0, 3.0):
        plan = SimpleNamespace(summary=SimpleNamespace(outside_weight=w, home_lonlat=None))
        assert _reflight_settings(args, plan, None, None, setup, 60.0, False).outside_weight == w
    old = SimpleNamespace(summary=SimpleNamespace(outside_weight=None, home_lonlat=None))  # written before it was
    assert (
        _reflight_settings(args, old, None, None, setup, 60.0, False).outside_weight
        == PlanSettings(height_m=1).outside_weight
    )


def test_outside_pieces_are_shapely_s_difference_leg_by_leg():
    """The pieces of legs outside a polygon (its edges cut in a tree, not an overlay a leg)
    measure what shapely's difference does: random star polygons, some with a hole, random
    legs, legs along the outline's edges and legs of no length."""
    import numpy as np

    from flightplan_gis import model
    from flightplan_gis.model import outside_pieces

    mp = pytest.MonkeyPatch()
    mp.setattr(model, "ON_EDGE_M", 1e-6)  # to the micrometre, as shapely counts it
    rng = np.random.default_rng(7)
    for _ in range(100):
        k = int(rng.integers(3, 12))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = rng.uniform(50, 300, k)
        poly = shapely.Polygon(np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])).buffer(0)
        poly = max(shapely.get_parts(poly), key=lambda g: g.area)
        hole = shapely.Point(0, 0).buffer(20)
        if rng.random() < 0.5 and poly.buffer(-5).contains(hole):
            poly = shapely.Polygon(poly.exterior.coords, [hole.exterior.coords])
        legs = rng.uniform(-350, 350, (40, 2, 2))
        ring = np.asarray(poly.exterior.coords)
        n = min(5, len(ring) - 1)
        legs[:n] = np.stack([ring[:n], ring[1 : n + 1]], axis=1)  # along the edges: inside
        legs[5:8, 1] = legs[5:8, 0]
        want = shapely.length(shapely.difference(shapely.linestrings(legs), poly)).sum()
        got = shapely.length(outside_pieces(legs, poly)).sum()
        assert got == pytest.approx(want, rel=1e-9, abs=1e-6), mp.undo()
    mp.undo()


def test_a_leg_of_no_length_outside_has_no_piece():
    """Two path points alike outside the outline (a waypoint written twice) give no piece, and
    the farthest point out is measured on the others."""
    import numpy as np

    from flightplan_gis.model import _farthest_out, outside_pieces

    square = shapely.box(0, 0, 100, 100)
    legs = np.array([[[150.0, 50.0], [150.0, 50.0]], [[50.0, 50.0], [130.0, 50.0]]])
    pieces = outside_pieces(legs, square)
    assert len(pieces) == 1 and shapely.length(pieces[0]) == pytest.approx(30.0)
    assert _farthest_out(pieces, square) == pytest.approx(30.0)


def test_an_edge_a_hair_off_north_is_searched_as_north():
    """A strip azimuth a hair below 180 degrees is 0: the search keeps an outline's edge drawn
    0.00003 degrees off north (as a reprojected, densified copy has it) as north, whose
    lattice starts from the same end, not as 179.99997, whose lattice would be mirrored."""
    from shapely import affinity

    from flightplan_gis.planning.azimuth import _key, rank_azimuths_both
    from flightplan_gis.planning.figures import promise_of
    from tests.helpers import imaging_setup

    assert _key(179.99997) == 0.0 and _key(-0.00003) == 0.0 and _key(180.0) == 0.0
    assert _key(90.0000004) == 90.0 and _key(179.9) == 179.9
    setup = imaging_setup()
    pr = promise_of(setup, setup.at(40.0))
    # a trapezoid whose longest edge is north-south: the search lays that edge's direction out
    shape = shapely.Polygon([(0, -300), (150, -300), (60, 300), (0, 300)])
    for turn in (0.0, -0.00003):
        ranked, by_time = rank_azimuths_both(affinity.rotate(shape, turn, origin=(0, 0)), pr, 5.0, 6.0)
        assert all(a < 180.0 - 1e-4 for a in ranked)
        assert any(abs(a) < 1e-3 for a in ranked), ranked


def test_an_azimuth_that_cannot_be_flown_is_no_choice():
    """Of the azimuths compared as flown, one whose route is refused (a no-fly zone in the way)
    or that lays nothing out is passed over; the cheapest of the others is kept, and where the
    first cannot be routed either, another that can."""
    from types import SimpleNamespace

    from flightplan_gis.planning.pipeline import _cheapest_as_flown

    def candidate(cost, promised=1.0):
        def routed():
            if cost is None:
                raise InputError("flight 1 cannot reach every segment without crossing a no-fly zone")
            return SimpleNamespace(cost=cost, settings=SimpleNamespace(reach_of=None))  # no reach to keep within

        return SimpleNamespace(
            plan=SimpleNamespace(coverage=SimpleNamespace(promised=promised)), routed=routed, cost=cost
        )

    laid = {10.0: candidate(None), 20.0: candidate((90.0, 5)), 30.0: candidate((80.0, 5), promised=0.9)}

    def laid_at(az):
        if az == 40.0:
            raise InputError("no photo segment could be laid out")
        return laid[az]

    def key(plan):
        return plan.cost

    first = candidate((100.0, 5))
    assert _cheapest_as_flown(first, 0.0, [10.0, 20.0, 30.0, 40.0], laid_at, key) is laid[20.0]
    refused = candidate(None)
    assert _cheapest_as_flown(refused, 0.0, [10.0, 20.0], laid_at, key) is laid[20.0]
    assert _cheapest_as_flown(refused, 0.0, [10.0, 40.0], laid_at, key) is refused


def test_a_path_a_hair_outside_says_so_in_hundredths_not_as_none_or_zero():
    """Under half a metre outside: not "0 m of it (0 %) ... up to 0.0 m out", which reads
    as none and as some at once."""
    from types import SimpleNamespace

    from flightplan_gis.summary_text import _outside

    hair = _outside(SimpleNamespace(outside_m=0.3, path_length_m=4900.0, farthest_out_m=0.04))
    assert hair == "; under 1 m of it (under 1 %) outside the area's outline, up to 0.04 m out"
    some = _outside(SimpleNamespace(outside_m=42.0, path_length_m=4200.0, farthest_out_m=3.21))
    assert some == "; 42 m of it (1 %) outside the area's outline, up to 3.2 m out"
    assert _outside(SimpleNamespace(outside_m=0.0, path_length_m=4200.0, farthest_out_m=0.0)).startswith("; none")
