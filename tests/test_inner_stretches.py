"""Inner stretches of a run that the promise does not need: dropped where the strips each side
see to that ground, a footprint's length of stations or more, and the line parted into two
lines there (flightplan_gis.planning.run_ends.pruned_both), kept only where the plan flies
cheaper so.

The paddock's dam lies across one strip's line but not across its whole band: the line was
flown over the dam with its camera on, and eleven lines flown out and back end at the far side
of the field, a leg of its length home. Parted, its two pieces are flown from the lines beside
them and the path ends near home. The promise is counted here on the written footprints
(tests/independent.py), not by the planner's own count."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import run_ends
from tests.conftest import SAMPLES
from tests.independent import promise_share
from tests.test_promise import written_promise

SETUP = ImagingSetup(CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)


@pytest.fixture(scope="module")
def paddock():
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.kml")
    parted = plan_survey(area, SETUP, PlanSettings(gsd_m=0.02))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run_ends, "INNER_STRETCHES", False)
        whole = plan_survey(area, SETUP, PlanSettings(gsd_m=0.02))
    return area, parted, whole


def _along(plan):
    """Each station's place along the strips (grid metres)."""
    az = math.radians(plan.grid_azimuth_deg)
    return plan.stations.x * math.sin(az) + plan.stations.y * math.cos(az)


def _widest_gaps(plan):
    """Each strip's widest gap between its neighbouring photos along it (grid metres)."""
    u, strip = _along(plan), plan.stations.strip
    return {int(k): float(np.diff(np.sort(u[strip == k])).max(initial=0.0)) for k in np.unique(strip)}


def test_the_line_across_the_dam_is_parted_and_the_plan_flies_shorter(paddock, tmp_path):
    area, parted, whole = paddock
    found, missed = written_promise(parted, tmp_path)
    assert found == 1.0, missed[:3]
    along = float(parted.figures.footprint_along_m) * area.scale_factor
    gaps = _widest_gaps(parted)
    apart = [k for k, g in gaps.items() if g > along]
    assert len(apart) == 1, gaps  # the dam's strip, and no other
    (k,) = apart
    assert max(_widest_gaps(whole).values()) < along  # flown over the dam before
    # its two pieces are lines of their own, flown each from the lines beside it
    pieces = [s for s in parted.segments if s.strip == k]
    lines = {s.line for s in pieces}
    assert len(lines) == 2, pieces
    # fewer photos and a shorter flight: the measured 212 -> 205 images, 690 -> 655 s
    assert parted.images < whole.images
    assert parted.flight_time_s < 0.97 * whole.flight_time_s
    assert parted.path_length_m < 0.95 * whole.path_length_m
    assert parted.path_promise_bound_m <= parted.path_length_m


def test_the_pieces_end_where_the_promise_needs_them(paddock):
    """The control: the stretch went as far as the promise lets it. Without either photo beside
    the gap, some point of the paddock loses the promise (counted independently)."""
    area, parted, _ = paddock
    u, st = _along(parted), parted.stations
    along = float(parted.figures.footprint_along_m) * area.scale_factor
    (k,) = [k for k, g in _widest_gaps(parted).items() if g > along]
    mine = np.flatnonzero(st.strip == k)
    mine = mine[np.argsort(u[mine])]
    i = int(np.argmax(np.diff(u[mine])))
    fps = np.asarray(parted.footprints(), dtype=object)
    pass_no = st.pass_no if st.pass_no is not None else np.ones(len(st))
    for s in (mine[i], mine[i + 1]):
        keep = np.ones(len(fps), dtype=bool)
        keep[s] = False
        share, _ = promise_share(area.utm, fps[keep], st.strip[keep], pass_no[keep], SETUP.forward, SETUP.side)
        assert share < 1.0, s


def _count(stations: int, width: int) -> tuple[run_ends._Count, np.ndarray]:
    """One strip of ``stations`` stations, station ``s`` seeing cells ``s .. s + width - 1`` of
    one row, one image the promise (one strip, seen once)."""
    cols = stations + width - 1
    i0 = np.arange(stations)
    ranges = (i0, i0 + width, np.zeros(stations, dtype=np.int64), np.ones(stations, dtype=np.int64))
    pr = lay.Promise(forward=1, side=1, base=1.0, spacing=1.0, along=float(width), across=1.0)
    return run_ends._Count(np.ones((1, cols), dtype=bool), ranges, np.zeros(stations, dtype=np.int64), 1, pr), i0


def _seen(i0: np.ndarray, kept: np.ndarray, width: int, cols: int) -> np.ndarray:
    """Each cell's images from the stations ``kept``, counted here."""
    seen = np.zeros(cols, dtype=np.int64)
    for s in np.flatnonzero(kept):
        seen[i0[s] : i0[s] + width] += 1
    return seen


def test_an_inner_stretch_goes_a_stretch_at_a_time_and_each_short_one_is_put_back():
    # ten stations each seeing three cells: a cell sees up to three; dropped from the first
    # inner station on, two go before the third would leave a cell unseen, then the next
    # stretch begins after that station
    count, i0 = _count(10, 3)
    drop = np.zeros(10, dtype=bool)
    run_ends._drop_inner([count], np.zeros(10, dtype=np.int64), drop, 0, 9, 2)
    assert np.flatnonzero(drop).tolist() == [1, 2, 4, 5, 7, 8]
    seen = _seen(i0, ~drop, 3, 12)
    assert seen.min() >= 1
    assert (count.grid[0][0] == seen).all()  # the count kept in step with what is left
    # stretches of at least three: none is, and every one put back leaves the count as it was
    count, i0 = _count(10, 3)
    before = (count.grid[0].copy(), count.nkf.copy(), count.nd.copy())
    drop = np.zeros(10, dtype=bool)
    run_ends._drop_inner([count], np.zeros(10, dtype=np.int64), drop, 0, 9, 3)
    assert not drop.any()
    for a, b in zip(before, (count.grid[0], count.nkf, count.nd)):
        assert (a == b).all()


def test_the_run_ends_alone_are_pruned_as_before_and_a_convex_field_has_no_inner_stretch():
    from tests.helpers import area_from_metres

    area = area_from_metres(shapely.box(0, 0, 400, 300))
    with_inner = plan_survey(area, SETUP, PlanSettings(gsd_m=0.02))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run_ends, "INNER_STRETCHES", False)
        ends_only = plan_survey(area, SETUP, PlanSettings(gsd_m=0.02))
    assert with_inner.images == ends_only.images
    assert (with_inner.stations.x == ends_only.stations.x).all()
    assert with_inner.flight_time_s == ends_only.flight_time_s


def _two_strips(rng, n: int, span: int, offset: int, pr: lay.Promise):
    """Two strips of ``n / 2`` stations each, their footprints 3 to 8 cells along from random
    places within ``span``, four rows of cells across, the second strip's ``offset`` rows
    below the first's, nine cells in ten in the area: (a maker of their count with every
    station, each station's strip)."""
    strip_of = np.repeat([0, 1], n // 2)
    i0 = np.concatenate([np.sort(rng.integers(0, span, n // 2)) for _ in range(2)])
    i1 = i0 + rng.integers(3, 9, n)
    k0 = np.where(strip_of == 0, 0, offset)
    inside = rng.random((offset + 4, int(i1.max()))) < 0.9
    return (lambda: run_ends._Count(inside, (i0, i1, k0, k0 + 4), strip_of, 2, pr)), strip_of


@pytest.mark.parametrize("seed", range(6))
def test_the_stations_that_go_alone_are_found_at_once_as_one_at_a_time(seed):
    # two strips whose rows overlap, random footprints along, a promise of 2 images of one
    # strip seen from 2 strips: each station's answer at once equals its own count's
    rng = np.random.default_rng(seed)
    n = 24
    pr = lay.Promise(forward=2, side=2, base=1.0, spacing=1.0, along=5.0, across=4.0)
    made, strip_of = _two_strips(rng, n, 30, 2, pr)
    count = made()
    for s in rng.permutation(n)[:8].tolist():  # some stations dropped first, as the ends are
        ch = count.without(s, int(strip_of[s]))
        if ch is not None:
            count.drop(s, int(strip_of[s]), ch)
    for k in (0, 1):
        ss = np.flatnonzero(strip_of == k)
        one_at_a_time = [count.without(int(s), k) is not None for s in ss.tolist()]
        assert count.alone(ss, k).tolist() == one_at_a_time
    assert any(count.without(int(s), int(strip_of[s])) is None for s in range(n))  # the control: some cannot go


@pytest.mark.parametrize(("seed", "forward", "side"), [(101, 1, 1), (124, 2, 1), (121, 1, 2), (153, 1, 2)])
def test_the_stretches_that_go_at_once_are_those_that_go_one_at_a_time(seed, forward, side):
    # one strip's run over cells the other strip also sees: whether each window of three
    # stations can go at once equals dropping them one after the other on a copy of the count
    import copy

    rng = np.random.default_rng(seed)
    n, least = 20, 3
    pr = lay.Promise(forward=forward, side=side, base=1.0, spacing=1.0, along=5.0, across=4.0)
    made, strip_of = _two_strips(rng, n, 24, 1, pr)
    count = made()
    ss = np.flatnonzero(strip_of == 0)
    at_once = count.stretches(ss, 0, least).tolist()
    one_by_one = []
    for a in range(len(ss) - least + 1):
        trial, ok = copy.deepcopy(count), True
        for s in ss[a : a + least].tolist():
            ch = trial.without(s, 0)
            if ch is None:
                ok = False
                break
            trial.drop(s, 0, ch)
        one_by_one.append(ok)
    assert at_once == one_by_one
    assert 0 < sum(one_by_one) < len(one_by_one)  # the control: some windows can go, some cannot


def test_a_station_put_back_leaves_the_count_as_it_was():
    # drop stations one after the other, then put them back the other way round: every
    # strip's images, the strips with their forward images and the strips that see each cell
    # are those of a count made afresh with every station
    rng = np.random.default_rng(7)
    n = 24
    pr = lay.Promise(forward=2, side=1, base=1.0, spacing=1.0, along=5.0, across=4.0)
    fresh, strip_of = _two_strips(rng, n, 30, 2, pr)
    count, gone = fresh(), []
    for s in rng.permutation(n).tolist():
        ch = count.without(s, int(strip_of[s]))
        if ch is not None:
            count.drop(s, int(strip_of[s]), ch)
            gone.append(s)
    assert len(gone) >= 3  # the control: some went, and the count moved
    assert not (count.nkf == fresh().nkf).all() or not (count.nd == fresh().nd).all()
    for s in reversed(gone):
        count.add(s, int(strip_of[s]))
    again = fresh()
    for k in (0, 1):
        assert (count.grid[k] == again.grid[k]).all()
    assert (count.nkf == again.nkf).all() and (count.nd == again.nd).all()


@pytest.mark.parametrize("lot", [1, 2, 5])
def test_the_windows_counted_a_lot_at_a_time_give_the_same_answer(lot, monkeypatch):
    # a long run's windows are counted a few at a time on their own columns: the answer is
    # that of counting them all at once
    rng = np.random.default_rng(124)
    n, least = 40, 3
    pr = lay.Promise(forward=1, side=1, base=1.0, spacing=1.0, along=5.0, across=4.0)
    made, strip_of = _two_strips(rng, n, 48, 1, pr)
    count = made()
    ss = np.flatnonzero(strip_of == 0)
    whole = count.stretches(ss, 0, least)
    assert 0 < whole.sum() < len(whole)  # the control: both answers occur
    monkeypatch.setattr(run_ends, "WINDOWS_AT_ONCE", lot)
    assert (count.stretches(ss, 0, least) == whole).all()
