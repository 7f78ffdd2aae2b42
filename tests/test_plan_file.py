"""A written plan reads back typed, as it was planned.

The GeoPackage's plan_summary table holds every figure as text; read_plan gives the same
PlanSummary the plan printed (equal field by field, floats exactly), for flat, DEM,
crosshatch and corridor plans, and `flightplan check --plan` reads the plan through it.
"""

from __future__ import annotations

import pytest

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.plan_file import read_plan
from flightplan_gis.results import PlanSummary
from tests.conftest import SAMPLES
from tests.helpers import ONE_FLIGHT


@pytest.fixture(scope="module")
def p4(db):
    return ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)


def _plans(p4, hill_plans):
    paddock = SurveyArea.read(SAMPLES / "paddock_with_dam.kml")
    yield "flat", plan_survey(paddock, p4, PlanSettings(gsd_m=0.02, home_lonlat=(151.5555, -32.7385)))
    yield "crosshatch", plan_survey(paddock, p4, PlanSettings(gsd_m=0.03, crosshatch=True, endurance_min=ONE_FLIGHT))
    yield "follow", hill_plans["follow"]
    from tests.test_corridor import LINES, corridor_plan

    yield "corridor", corridor_plan(LINES["bend 90"])[0]


@pytest.mark.slow
def test_a_written_plan_reads_back_as_it_was_planned(p4, hill_plans, tmp_path):
    for name, plan in _plans(p4, hill_plans):
        write_outputs(plan, tmp_path / name, ["gpkg"])
        got = read_plan(tmp_path / name / f"{plan.area.name}.gpkg")
        assert got.summary == plan.summary(), name
        assert list(got.strip) == list(plan.stations.strip) and len(got.lon) == plan.images


def test_text_fields_and_nulls():
    """An area called "null" stays a name; a DEM-less plan's terrain "null" is None."""
    rows = [("area_name", "null"), ("terrain", "null"), ("home_ground_m", "null"), ("images", "12")]
    s = PlanSummary.from_rows(rows)
    assert s.area_name == "null" and s.terrain is None and s.home_ground_m is None and s.images == 12


def test_a_plan_of_an_older_version_reads_with_its_own_keys():
    """0.1 wrote images_lower_bound and no images_laid_out or images_promise_bound."""
    s = PlanSummary.from_rows([("images", "260"), ("images_lower_bound", "258"), ("crosshatch", "false")])
    assert s.images_own_bands == 258 and s.images_laid_out is None and s.images_promise_bound is None
    assert s.crosshatch is False and s.warnings == () and s.coverage.promised == 0.0


def test_not_a_plan_is_one_line(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_plan(tmp_path / "none.gpkg")
    (tmp_path / "x.gpkg").write_bytes(b"not a geopackage")
    with pytest.raises(InputError, match="is not a plan GeoPackage"):
        read_plan(tmp_path / "x.gpkg")
