"""The strips moved across within the room their count leaves (``planning.layout.strip_room``,
``pipeline.STRIP_SHIFTS``): the outer strips still within the inset of the edges, the promise
counted independently from the footprints, and the plan kept no dearer as flown than the one
centred on the area."""

from __future__ import annotations

import numpy as np
import pytest

from bench.quality import comb
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import pipeline
from tests.helpers import area_from_metres, rotated_rect
from tests.independent import promise_share


@pytest.fixture(scope="module")
def p4():
    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    return ImagingSetup(cam, 8.8, epoch_s=2.5)


PR = lay.Promise(forward=5, side=2, base=20.0, spacing=30.0, along=100.0, across=75.0)


@pytest.mark.parametrize("width", [80.0, 123.4, 300.0, 613.0, 1000.0])
def test_the_outer_strips_stay_within_the_inset_of_the_edges_however_far_they_move(width):
    centred = lay.strip_lines((0.0, width), PR)
    room = lay.strip_room((0.0, width), PR)
    assert room >= 0.0
    for shift in (-1.0, -0.5, 0.5, 1.0):
        vs = lay.strip_lines((0.0, width), PR, shift=shift)
        assert np.allclose(vs - centred, shift * room)
        assert vs[0] <= PR.inset + 1e-9 and width - vs[-1] <= PR.inset + 1e-9, (width, shift, vs[0], vs[-1])
    # the room is all there is: a hair more and an outer strip lies beyond the inset
    if room > 0.0:
        beyond = centred + room + 2 * PR.tol
        assert beyond[0] > PR.inset or width - beyond[-1] > PR.inset


def test_an_extent_narrower_than_a_footprint_has_no_room():
    assert lay.strip_room((0.0, 50.0), PR) == 0.0  # side strips close together, as they are
    assert np.allclose(lay.strip_lines((0.0, 50.0), PR, shift=1.0), lay.strip_lines((0.0, 50.0), PR))


def _centred(area, setup, monkeypatch, **kw):
    with monkeypatch.context() as m:
        m.setattr(pipeline, "STRIP_SHIFTS", ())
        return plan_survey(area, setup, PlanSettings(gsd_m=0.02, **kw))


def test_the_comb_is_flown_with_its_strips_moved_no_dearer_and_the_promise_kept(p4, monkeypatch):
    """The comb: centred, a strip lies a hair from each outer tooth's inner edge and must fly
    the tooth for a sliver; moved across, it need not. (The lines nearest first, and every end
    near a gap drawn in a base less at once, as the sliver was found: the order's search and
    the least drawn ends taken back first take much of its cost out of the centred plan too.)"""
    from flightplan_gis.planning import line_order

    monkeypatch.setattr(line_order, "SEARCH_LINES", 0)
    monkeypatch.setattr(pipeline, "LEAST_FIRST", 0)
    area = area_from_metres(comb())
    moved = plan_survey(area, p4, PlanSettings(gsd_m=0.02))
    centred = _centred(area, p4, monkeypatch)
    key = pipeline.cost_key(centred.speed_ms)
    assert key(moved) < key(centred)
    assert moved.path_length_m < 0.97 * centred.path_length_m, (moved.path_length_m, centred.path_length_m)
    assert any("strips moved" in str(n) for n in moved.notes)
    assert not any("strips moved" in str(n) for n in centred.notes)
    share, _ = promise_share(
        area.utm, moved.footprints(), moved.stations.strip, np.ones(len(moved.stations)), 0.8, 0.6, 200_000, 0.005
    )
    assert share == 1.0 and moved.coverage.promised == 1.0


def test_a_rectangle_whose_strips_fill_it_is_not_moved(p4, monkeypatch):
    area = area_from_metres(rotated_rect(1000, 100, 30))
    plan = plan_survey(area, p4, PlanSettings(gsd_m=0.02))
    centred = _centred(area, p4, monkeypatch)
    assert plan.path_length_m == pytest.approx(centred.path_length_m) and plan.images == centred.images
    assert not any("strips moved" in str(n) for n in plan.notes)


def test_a_large_plan_keeps_its_strips_centred(p4, monkeypatch):
    tried = []
    real = pipeline._cheapest_shift

    def watched(*args):
        tried.append(True)
        return real(*args)

    monkeypatch.setattr(pipeline, "_cheapest_shift", watched)
    monkeypatch.setattr(pipeline, "SHIFT_STATIONS", 10)
    plan_survey(area_from_metres(comb()), p4, PlanSettings(gsd_m=0.02))
    assert not tried  # more than 10 stations
    monkeypatch.setattr(pipeline, "SHIFT_STATIONS", 5_000)
    plan_survey(area_from_metres(comb()), p4, PlanSettings(gsd_m=0.02))
    assert tried
