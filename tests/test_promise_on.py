"""The dense ends judge each draw by the promise counted on its stations alone, over flat
ground (``pipeline._promise_on``: in the order laid out, at the flying height, no plan
built). That count must be the one the sequenced plan's own count gives on the same passes:
checked on every draw the planner tries, for one pass, a crosshatch's two, a position error,
and a multirotor's crab in the wind."""

from __future__ import annotations

import pytest

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import pipeline
from flightplan_gis.wind import parse_wind
from tests.conftest import SAMPLES


@pytest.mark.parametrize(
    "kw",
    [
        {"gsd_m": 0.02},
        {"gsd_m": 0.03, "crosshatch": True},
        {"gsd_m": 0.02, "position_error_m": 1.5},
        {"gsd_m": 0.02, "wind": "6@270"},
    ],
    ids=["one pass", "crosshatch", "position error", "wind"],
)
def test_the_draws_promise_is_the_sequenced_plans(kw, db, monkeypatch):
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    seen = []
    real = pipeline._dense_ends

    def both(passes, pr, area, counted, checked):
        def compared(ps):
            alone = checked(ps)
            plan = counted(ps).plan
            seen.append((alone.coverage, plan.coverage, alone.gaps, plan.promise_gaps))
            return alone

        return real(passes, pr, area, counted, compared)

    monkeypatch.setattr(pipeline, "_dense_ends", both)
    settings = PlanSettings(
        **{k: v for k, v in kw.items() if k != "wind"}, wind=parse_wind(kw["wind"]) if "wind" in kw else None
    )
    plan_survey(SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"), setup, settings)
    assert seen, "no draw was counted"
    for alone, planned, gaps_alone, gaps_planned in seen:
        assert alone == planned
        if gaps_planned is None:
            assert gaps_alone is None
        else:
            assert gaps_alone.symmetric_difference(gaps_planned).area < 1e-6 * max(gaps_planned.area, 1.0)
