"""Progress and cancelling from inside the planner: the stages report in order, a
cancel stops the run with the one exception, and a cancelled write leaves no file."""

import pytest

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import Cancelled, FlightPlanError
from flightplan_gis.export import write_outputs
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import STAGES, PlanSettings, plan_survey
from tests.conftest import SAMPLES


@pytest.fixture(scope="module")
def inputs(db):
    return SurveyArea.read(SAMPLES / "paddock_with_dam.kml"), ImagingSetup(db.get("Canon EOS 6D"), 24)


def test_progress_reports_every_stage_in_order(inputs):
    seen = []
    plan = plan_survey(
        *inputs,
        PlanSettings(height_m=40, long_side="along"),
        progress=lambda stage, done, total: seen.append((stage, done, total)),
    )
    stages = [s for s, _, _ in seen]
    assert stages[0] == "azimuth search"
    first = [stages.index(s) for s in STAGES]
    assert first == sorted(first)  # strips, stations, altitudes, coverage, route
    done = [d for _, d, _ in seen]
    assert done == list(range(1, len(done) + 1)) and all(d < t for _, d, t in seen)
    assert plan.images > 0


@pytest.mark.parametrize("after", [0, 1, 3])
def test_a_cancel_stops_planning_with_one_exception(inputs, after):
    calls = []

    def cancelled():
        calls.append(1)
        return len(calls) > after

    with pytest.raises(Cancelled, match="cancelled during"):
        plan_survey(*inputs, PlanSettings(height_m=40), cancelled=cancelled)
    assert len(calls) == after + 1  # it stopped at the first checkpoint that saw the cancel
    assert issubclass(Cancelled, FlightPlanError)  # the CLI and the plugin report it as one line


def test_a_cancelled_write_leaves_no_file(inputs, tmp_path):
    plan = plan_survey(*inputs, PlanSettings(height_m=40))
    (tmp_path / "keep.txt").write_text("old")
    written = []

    def progress(stage, done, total):
        written.append(stage)

    with pytest.raises(Cancelled):
        write_outputs(
            plan, tmp_path, ["kml", "gpkg", "csv", "qgc"], progress=progress, cancelled=lambda: len(written) >= 2
        )  # after two files were written to their temporaries
    assert written[:2] == ["writing paddock_with_dam.kml", "writing paddock_with_dam.gpkg"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]
    files = write_outputs(plan, tmp_path, ["kml", "csv"], progress=progress, cancelled=lambda: False)
    assert [f.name for f in files] == ["paddock_with_dam.kml", "paddock_with_dam_stations.csv"]
