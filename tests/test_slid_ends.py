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
from flightplan_gis.planning import dense_ends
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
