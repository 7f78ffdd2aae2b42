import os
from pathlib import Path

import pytest

from tests.helpers import ONE_FLIGHT

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT / "sample_areas"

try:  # the property tests' profiles; QGIS's own Python runs the plugin tests without hypothesis
    from hypothesis import HealthCheck, settings
except ImportError:
    settings = None
if settings is not None:
    settings.register_profile(
        "ci", max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
    )
    settings.register_profile("long", max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def db():
    from flightplan_gis.camera import CameraDatabase

    return CameraDatabase.load(use_user_file=False)


@pytest.fixture(autouse=True)
def _no_user_cameras(tmp_path, monkeypatch):
    """Tests never see the developer's own camera file."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


@pytest.fixture(scope="session")
def hill_plans(db):
    """The hill sample planned over its DEM in both terrain modes: Phantom 4 RTK, 60 m,
    a 4 m terrain tolerance."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from flightplan_gis.terrain import Dem

    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    dem = Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg)
    return {
        mode: plan_survey(
            area,
            setup,
            PlanSettings(height_m=60, dem=dem, terrain=mode, terrain_tolerance_m=4, endurance_min=ONE_FLIGHT),
        )
        for mode in ("strip", "follow")
    }
