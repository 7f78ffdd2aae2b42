"""The weight of the path outside the area in the choice of the strips' azimuth and the
sensor's side (``PlanSettings.outside_weight``, ``--outside-weight``): the distance outside
is measured from the flights' paths by shapely alone, the promise by the independent
counter."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import flightplan_in_process
from tests.independent import length_outside, promise_share

SAMPLES = Path(__file__).resolve().parent.parent / "sample_areas"


def _paddock(db):
    """The paddock sample with the Mavic 3 Enterprise at 60 m, the faster sensor side: flown
    by flight time alone, 14 % of its path is outside the paddock's outline."""
    cam = db.get("DJI Mavic 3 Enterprise")
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    return area, setup, PlanSettings(height_m=60, long_side="auto")


def _outside_m(plan) -> float:
    outline = shapely.Polygon(plan.area.utm.exterior.coords)  # its holes filled
    legs = [shapely.LineString(f.path) for f in plan.flights]
    return length_outside(legs, outline) / plan.area.scale_factor


def test_a_weight_on_the_path_outside_flies_less_of_it_outside_and_keeps_the_promise(db):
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
            "--height", "60", "--out", str(tmp_path / w), "--format", "kml", "--outside-weight", w,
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
