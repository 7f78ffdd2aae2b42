"""Line ends slid in off the lattice (:func:`flightplan_gis.planning.dense_ends.slides`): an end
drawn in the most whose outermost photo still lies outside the area has its end stretch moved
in along the line by up to half a base. The promise is counted independently from the plans'
footprints and, as flown, from the photos each mission takes; the path from the flights."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import dense_ends, slides
from flightplan_gis.planning import layout as lay
from tests.conftest import SAMPLES
from tests.independent import length_outside, promise_share


@pytest.fixture(scope="module")
def p4rtk(db):
    return ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)


@pytest.fixture(scope="module")
def paddock():
    return SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")


def _off(plan):
    """Each station off the lattice and off its drawn end stretches (those lie on multiples
    of 1 / (forward - 1) of a base: a stretch of ``forward`` photos ``(m - k) / m`` of a base
    apart from a lattice station)."""
    m = plan.coverage.forward_images - 1
    lat = plan.stations.lattice * m
    return np.abs(lat - np.round(lat)) > 1e-6


def _plans(area, setup, monkeypatch, **kw):
    """The plan as it is, and the same with no end slid in."""
    kw = {"gsd_m": 0.02, **kw}
    slid = plan_survey(area, setup, PlanSettings(**kw))
    with monkeypatch.context() as m:
        m.setattr(dense_ends, "slides", lambda *args: {})
        kept = plan_survey(area, setup, PlanSettings(**kw))
    return slid, kept


def _share(plan, points=200_000):
    share, _ = promise_share(
        plan.area.utm,
        plan.footprints(),
        plan.stations.strip,
        np.ones(len(plan.stations), dtype=int),
        plan.setup.forward,
        plan.setup.side,
        points,
        shrink=0.005,
    )
    return share


def _outside(plan):
    return length_outside([shapely.LineString(f.path) for f in plan.flights], plan.area.utm)


def test_slid_ends_keep_the_promise_with_the_same_images_and_a_shorter_path(paddock, p4rtk, monkeypatch):
    slid, kept = _plans(paddock, p4rtk, monkeypatch, outside_weight=0)
    assert slid.grid_azimuth_deg == pytest.approx(kept.grid_azimuth_deg)  # the same layout, its ends moved
    assert slid.images == kept.images
    assert _off(slid).any() and not _off(kept).any()
    assert _share(slid) == 1.0 and slid.coverage.promised == 1.0
    assert slid.path_length_m < kept.path_length_m - 10.0, (slid.path_length_m, kept.path_length_m)
    assert slid.flight_time_s < kept.flight_time_s
    assert _outside(slid) < _outside(kept)
    assert any("off the lattice" in n for n in slid.notes)


@pytest.mark.parametrize("name,gsd", [("paddock_with_dam.geojson", 0.02), ("quarry_l_shape.kml", 0.03)])
def test_a_slid_stretch_is_its_forward_photos_moved_in_together_by_at_most_half_a_base(name, gsd, p4rtk, monkeypatch):
    """Line by line against the same plan with no end slid: where the photos differ they are
    an end's last ``forward`` photos, each moved in by the same length, at most half a base,
    and never closer than half a base to the photo before them."""
    slid, kept = _plans(SurveyArea.read(SAMPLES / name), p4rtk, monkeypatch, outside_weight=0, gsd_m=gsd)
    assert slid.grid_azimuth_deg == pytest.approx(kept.grid_azimuth_deg) and slid.images == kept.images
    assert slid.path_length_m < kept.path_length_m
    k, f = slid.area.scale_factor, slid.coverage.forward_images
    base = float(slid.figures.base_m) * k

    def lines(plan):
        u, _ = lay.turn(plan.stations.x, plan.stations.y, plan.grid_azimuth_deg, 0.0, 0.0)
        return {int(s): np.sort(u[plan.stations.strip == s]) for s in np.unique(plan.stations.strip)}

    a, b = lines(slid), lines(kept)
    assert a.keys() == b.keys()
    moved = 0
    for s in a:
        assert len(a[s]) == len(b[s])
        d = a[s] - b[s]
        assert np.diff(a[s]).min() >= dense_ends.LEAST_SHARE * base - 1e-6
        if not (np.abs(d) > 1e-6).any():
            continue
        off = np.abs(d) > 1e-6
        first = off[:f].all() and d[0] > 0  # its first end moved on along the line
        last = off[-f:].all() and d[-1] < 0  # its last end moved back
        assert first or last, (s, d)
        kept_in = np.ones(len(d), dtype=bool)
        for on, block in ((first, slice(0, f)), (last, slice(len(d) - f, len(d)))):
            if on:
                moved += 1
                assert np.ptp(d[block]) < 1e-6 and abs(d[block][0]) <= 0.5 * base + 1e-6, (s, d)
                kept_in[block] = False
        assert not off[kept_in].any(), (s, d)  # the rest where it was
    assert moved


def test_the_slide_is_at_most_half_a_base_and_only_of_ends_drawn_the_most(p4rtk):
    """The quarry: some ends slide the most, half a base; none further (the slides proposed
    on every layout the search lays out)."""
    from flightplan_gis.planning import pipeline

    seen = []
    real = dense_ends.slides

    def watched(drawn, draw, area, forward):
        got = real(drawn, draw, area, forward)
        seen.append((dict(draw), dict(got)))
        return got

    with pytest.MonkeyPatch.context() as m:
        m.setattr(dense_ends, "slides", watched)
        plan_survey(SurveyArea.read(SAMPLES / "quarry_l_shape.kml"), p4rtk, PlanSettings(gsd_m=0.02))
    assert pipeline.SLIDE_TRIES >= 1 and seen
    most = dense_ends.MOST_BASES
    assert any(slide for _, slide in seen)
    assert any(s >= 1.0 - dense_ends.LEAST_SHARE - 1e-9 for _, slide in seen for s in slide.values())
    for draw, slide in seen:
        for key, s in slide.items():
            assert draw[key] == most and 0.0 < s <= 1.0 - dense_ends.LEAST_SHARE + 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("name,cam,side", [("paddock_with_dam.geojson", "p4rtk", "across")])
def test_slid_ends_keep_the_promise_as_flown(name, cam, side, db, tmp_path):
    from tests.test_as_flown import _setup, assert_kept_as_flown

    c = db.get({"m3e": "DJI Mavic 3 Enterprise", "p4rtk": "DJI Phantom 4 RTK"}[cam])
    plan = plan_survey(SurveyArea.read(SAMPLES / name), _setup(c, side), PlanSettings(gsd_m=0.02))
    assert _off(plan).any()  # some end slid in: the case this is about
    assert_kept_as_flown(plan, tmp_path)


# --- the slides' own limits, on a pass built by hand ------------------------------------------


def _one_line_pass(runs, narrowed, base=10.0):
    seg = lay.Segment(1, 0.0, runs[0][0] * base, runs[-1][1] * base, runs[0][0], runs[-1][1], tuple(runs), narrowed)
    return lay.Pass(90.0, (0.0, 0.0), 0.0, base, 30.0, 1, (seg,))  # at 90° the strip frame is (x, y)


def test_a_line_of_two_end_stretches_shares_the_gap_between_them():
    """Both ends drawn in the most, their stretches the line's only runs, one base apart, and
    both far outside: slid in, they may not close the gap to under half a base."""
    from flightplan_gis.planning.sequence import station_places

    drawn = [_one_line_pass([(2, 4), (5, 7)], (0.5, 0.5))]
    area = shapely.box(30.0, -50.0, 45.0, 50.0)  # both ends 25 m and more outside
    slide = dense_ends.slides(drawn, {(0, 0, 0): 2, (0, 0, 1): 2}, area, 5)
    assert set(slide) == {(0, 0, 0), (0, 0, 1)}
    assert sum(slide.values()) <= 1.0 - dense_ends.LEAST_SHARE + 1e-9
    u, _, _ = station_places(dense_ends.slid_in(drawn, slide)[0])
    assert np.diff(np.sort(u)).min() >= dense_ends.LEAST_SHARE * 10.0 - 1e-9
    # one end alone slides its whole half base
    alone = dense_ends.slides(drawn, {(0, 0, 1): 2}, area, 5)
    assert alone == {(0, 0, 1): pytest.approx(0.5)}


def _sliver_case():
    """One line, two images a point: photos 10 m apart with 20 m footprints see every point
    twice, edge to edge; the sixth moved 0.3 m on. (pass, promise, area, photos' u, before, moved u)."""
    p = _one_line_pass([(0, 10)], ())
    pr = lay.Promise(forward=2, side=1, base=10.0, spacing=30.0, along=20.0, across=20.0)
    area = shapely.box(10.0, -5.0, 90.0, 5.0)
    u = np.arange(0.0, 101.0, 10.0)
    before = (u, np.zeros(len(u)), np.ones(len(u), dtype=int))
    moved = u.copy()
    moved[5] += 0.3
    return p, pr, area, u, before, moved


def test_the_exact_count_finds_a_sliver_a_moved_photo_opens():
    """One line, two images a point: photos 10 m apart with 20 m footprints see every point
    twice, edge to edge; one moved 0.3 m leaves a 0.3 m sliver seen once."""
    from flightplan_gis.planning import run_ends
    from flightplan_gis.planning.run_ends import lost_cells

    p, pr, area, u, before, moved = _sliver_case()
    assert len(lost_cells(p, before, before, pr, area)) == 0
    lost = lost_cells(p, before, (moved, before[1], before[2]), pr, area)
    # the sliver, at 40 to 40.3 m, and with each footprint the margin smaller the room to spare by it
    margin = max(run_ends.MARGIN_M, run_ends.MARGIN_SHARE * 20.0)
    assert len(lost) and np.all((lost[:, 0] > 40.0) & (lost[:, 0] < 40.3 + margin + 1e-6)), lost
    assert np.any(lost[:, 0] < 40.3)
    closer = u.copy()
    closer[10] -= 0.3  # the last photo moved in: past the area's end, nothing lost
    assert len(lost_cells(p, before, (closer, before[1], before[2]), pr, area)) == 0


def test_the_loss_is_laid_at_the_end_whose_stretch_opened_it():
    """One line, two images a point, its last run slid back 3 m: the area's far end sees one
    photo; the slide is the one named, and none where nothing is lost."""
    pr = lay.Promise(forward=2, side=1, base=10.0, spacing=30.0, along=20.0, across=20.0)
    drawn = [_one_line_pass([(0, 7), (8, 10)], ())]
    area = shapely.box(5.0, -5.0, 100.0, 5.0)
    slide = {(0, 0, 1): 0.3}
    assert slides.sliding_losses(drawn, dense_ends.slid_in(drawn, slide), slide, pr, area) == {(0, 0, 1)}
    inner = shapely.box(5.0, -5.0, 85.0, 5.0)  # the area ends before the moved photos matter
    assert slides.sliding_losses(drawn, dense_ends.slid_in(drawn, slide), slide, pr, inner) == set()


def test_two_end_stretches_keep_a_trigger_interval_between_them_at_their_speed():
    """Five photos' lines at 75 % forward (four images): the stretches two thirds of a base
    apart, flown at two thirds of the speed, so the gap between them keeps two thirds of a
    base, not half, however far both ends lie outside."""
    from flightplan_gis.planning.sequence import station_places

    line = [_one_line_pass([(0, 7)], ())]
    draw = {(0, 0, 0): 1, (0, 0, 1): 1}
    drawn = dense_ends.drawn_in(line, draw, 4)
    assert drawn[0].segments[0].runs == ((1, 3), (4, 6))  # the line's only runs, one base apart
    slide = dense_ends.slides(drawn, draw, shapely.box(16.0, -50.0, 54.0, 50.0), 4)
    assert set(slide) == {(0, 0, 0), (0, 0, 1)}
    u, _, _ = station_places(dense_ends.slid_in(drawn, slide)[0])
    assert np.diff(np.sort(u)).min() >= 10.0 * 2 / 3 - 1e-9, np.diff(np.sort(u))


def test_an_end_run_too_short_to_be_drawn_in_does_not_slide():
    """The first run of three stations has no room for a stretch of its own: it stays on the
    lattice and on the base, and is not slid; the last end is."""
    line = [_one_line_pass([(0, 3), (12, 20)], ())]
    draw = {(0, 0, 0): 2, (0, 0, 1): 2}
    drawn = dense_ends.drawn_in(line, draw, 5)
    sg = drawn[0].segments[0]
    assert sg.runs[0] == (0, 3) and sg.narrowed[0] == 1.0 and sg.narrowed[-1] < 1.0
    slide = dense_ends.slides(drawn, draw, shapely.box(60.0, -50.0, 150.0, 50.0), 5)
    assert set(slide) == {(0, 0, 1)}


def test_the_exact_count_without_its_margin_finds_the_sliver_alone():
    """The sliver of test_the_exact_count_finds_a_sliver_a_moved_photo_opens, counted without
    the room to spare: only the sliver itself, 40 to 40.3 m."""
    from flightplan_gis.planning.run_ends import lost_cells

    p, pr, area, u, before, moved = _sliver_case()
    lost = lost_cells(p, before, (moved, before[1], before[2]), pr, area, margin=False)
    assert len(lost) and np.all((lost[:, 0] > 40.0) & (lost[:, 0] < 40.3)), lost
    with_margin = lost_cells(p, before, (moved, before[1], before[2]), pr, area)
    assert len(with_margin) > len(lost)


def test_ends_drawn_less_lose_a_base_each_and_those_drawn_in_one_go():
    draw = {(0, 0, 1): 2, (0, 1, 0): 1, (1, 3, 1): 2}
    assert dense_ends.drawn_less(draw, [(0, 0, 1), (0, 1, 0)]) == {(0, 0, 1): 1, (1, 3, 1): 2}
    assert dense_ends.drawn_less(draw, []) == draw
