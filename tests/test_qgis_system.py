"""The plugin in QGIS's own Python, the way a QGIS user has it (issue #13).

/usr/bin/python3 -I with a clean environment: the system's packages only (Debian 12: QGIS
3.22, numpy 1.24, pyproj 3.4, no shapely 2), never the project's venv. The built ZIP is
installed into a fresh profile; only install_dependencies is offered; it installs shapely
from a folder of wheels (downloaded here by the venv's pip) into the profile; every algorithm
appears; plan_survey gives the stations the library gives; QGIS's own numpy, gdal_array and
a numpy-based QGIS algorithm still work.
"""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT, SAMPLES

QGIS_PYTHON = "/usr/bin/python3"


def _skip_or_fail(reason):
    if os.environ.get("CI") == "true":
        pytest.fail("CI=true: the QGIS plugin tests may not be skipped: " + reason)
    pytest.skip(reason)


def _hill_extras(base):
    """A no-fly zone inside the hill sample (GeoJSON) and a home point south-west of it."""
    import shapely

    from flightplan_gis.area import SurveyArea

    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    c = area.utm.centroid
    zone = shapely.Point(c.x + 100, c.y + 50).buffer(40)
    lon, lat = area.lonlat(*np.asarray(zone.exterior.coords).T)
    ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
    path = base / "no_fly.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    hlon, hlat = (float(v[0]) for v in area.lonlat([c.x - 300], [c.y - 250]))
    return path, f"{hlon!r},{hlat!r}"


@pytest.fixture(scope="module")
def system_run(tmp_path_factory):
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path_factory.mktemp("home")), "QT_QPA_PLATFORM": "offscreen"}
    probe = subprocess.run([QGIS_PYTHON, "-I", "-c", "import qgis.core"], capture_output=True, text=True, env=env)
    if probe.returncode != 0:
        _skip_or_fail(f"QGIS's Python ({QGIS_PYTHON}) cannot import qgis.core; install python3-qgis (make test does "
                      "on Debian)")
    base = tmp_path_factory.mktemp("system")
    wheels = base / "wheels"
    dl = subprocess.run([sys.executable, "-m", "pip", "download", "--disable-pip-version-check", "-q",
                         "--only-binary", ":all:", "--no-deps", "-d", str(wheels), "shapely>=2,<3"],
                        capture_output=True, text=True)
    if dl.returncode != 0 or not list(wheels.glob("shapely-*.whl")):
        _skip_or_fail("cannot download the shapely wheel for the offline install: " + dl.stderr[-300:])
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    with zipfile.ZipFile(build(base / "dist" / "flightplan_qgis.zip")) as z:
        z.extractall(base / "plugins")
    no_fly, home = _hill_extras(base)
    r = subprocess.run([QGIS_PYTHON, "-I", str(ROOT / "tests" / "qgis_system_check.py"), str(base / "plugins"),
                        str(base / "profile"), str(wheels), str(SAMPLES / "paddock_with_dam.geojson"),
                        str(SAMPLES / "hill_dem.tif"), str(SAMPLES / "hill_site.geojson"), str(no_fly), home],
                       capture_output=True, text=True, env=env, cwd=base)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1]), base


def test_only_the_installer_until_the_dependencies_are_there(system_run):
    found, base = system_run
    assert found["before"] == ["flightplan:install_dependencies"]  # Debian's QGIS has no shapely 2
    assert found["after"] == ["flightplan:check_photos", "flightplan:flight_options", "flightplan:georef_budget",
                              "flightplan:install_dependencies", "flightplan:plan_survey",
                              "flightplan:survey_report"]
    version, where = found["shapely"]
    assert int(version.split(".")[0]) >= 2
    assert Path(where).is_relative_to(base / "profile") and found["folder"].startswith(str(base / "profile"))
    assert not (Path(found["folder"]) / "numpy").exists()  # QGIS's numpy is never shadowed


def test_qgis_own_numpy_parts_still_work(system_run):
    found, _ = system_run
    assert found["numpy_before"] == found["numpy_after"] and found["numpy_after"].startswith("/usr/lib/python3")
    assert found["gdal_array"] is True
    assert found["hypsometric_files"]  # qgis:hypsometriccurves (numpy) wrote its table


def test_plan_in_stock_qgis_equals_the_library(system_run, db):
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.plan import PlanSettings, plan_survey
    from flightplan_gis.setup import ImagingSetup

    found, _ = system_run
    plan = plan_survey(SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"), ImagingSetup(db.get("Canon EOS 6D"), 24),
                       PlanSettings(height_m=30, long_side="auto"))
    st = np.array(found["stations"], dtype=float)
    assert found["images"] == plan.images == len(st)
    assert np.array_equal(st[:, 0], plan.stations.seq)
    assert np.allclose(st[:, 1], plan.stations.lon, atol=1e-9) and np.allclose(st[:, 2], plan.stations.lat, atol=1e-9)
    assert np.allclose(st[:, 3], plan.stations.height_agl_m)


def test_plan_with_dem_home_endurance_and_no_fly_equals_the_library(system_run, db):
    """Parity with ``flightplan plan``: the dialog's DEM (read by QGIS's GDAL), home point,
    endurance and no-fly layer give the stations, flights and altitudes the library gives."""
    from flightplan_gis.area import SurveyArea, read_no_fly
    from flightplan_gis.plan import PlanSettings, plan_survey
    from flightplan_gis.setup import ImagingSetup
    from flightplan_gis.terrain import Dem

    found, base = system_run
    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    hlon, hlat = (float(v) for v in _hill_extras(base)[1].split(","))
    plan = plan_survey(area, ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5), PlanSettings(
        height_m=60, dem=Dem.open(SAMPLES / "hill_dem.tif", area.utm, area.utm_epsg), terrain="strip",
        home_lonlat=(hlon, hlat), endurance_min=12, no_fly=read_no_fly(base / "no_fly.geojson", area),
        long_side="auto"))
    st = np.array(found["terrain_stations"], dtype=float)
    assert len(plan.flights) > 1 and len(st) == plan.images
    assert np.array_equal(st[:, 1], plan.stations.flight)
    assert np.allclose(st[:, 2], plan.stations.lon, atol=1e-9) and np.allclose(st[:, 3], plan.stations.lat, atol=1e-9)
    assert np.allclose(st[:, 4], plan.stations.alt_amsl_m, atol=1e-6)
    # the plugin names the files after the layer ("hill")
    assert found["terrain_missions"] == sorted(f"hill_f{k}.plan" for k in range(1, len(plan.flights) + 1))
