"""The design's arrows: the library never imports QGIS; the plugin plans nothing itself."""

import subprocess
import sys

from tests.conftest import ROOT


def test_library_never_imports_qgis():
    code = (
        "import importlib, pkgutil, sys, flightplan_gis\n"
        "for m in pkgutil.walk_packages(flightplan_gis.__path__, 'flightplan_gis.'):\n"
        "    importlib.import_module(m.name)\n"
        "bad = sorted(k for k in sys.modules if k == 'qgis' or k.startswith('qgis.'))\n"
        "print(len([k for k in sys.modules if k.startswith('flightplan_gis')]), bad)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    count, bad = r.stdout.split(" ", 1)
    assert int(count) > 15 and bad.strip() == "[]"


def test_plugin_uses_the_planner_not_its_parts():
    src = (ROOT / "plugin" / "flightplan_qgis" / "algorithms.py").read_text()
    for part in ("flightplan_gis.layout", "flightplan_gis.photogrammetry", "flightplan_gis.terrain"):
        assert part not in src
    assert "plan_survey(" in src and "area_options(" in src


def test_the_core_plans_without_the_gdal_stack(tmp_path):
    """With geopandas, pandas, pyogrio, fiona, rasterio and matplotlib unimportable, a sample
    area (plain KML) is read, planned and written as KML, KMZ and every mission format."""
    import subprocess
    import sys

    from tests.conftest import SAMPLES

    code = f"""
import importlib.abc, sys
BLOCKED = {{"geopandas", "pandas", "pyogrio", "fiona", "rasterio", "matplotlib"}}
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{{name}} is blocked")
sys.meta_path.insert(0, Block())
from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.export import write_outputs
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.setup import ImagingSetup
cam = CameraDatabase.load(use_user_file=False).get("DJI Mavic 3 Enterprise")
p = plan_survey(SurveyArea.read(r"{SAMPLES / 'paddock_with_dam.kml'}"), ImagingSetup(cam, 12.29, epoch_s=2.5),
                PlanSettings(gsd_m=0.02, endurance_min=12))
files = write_outputs(p, r"{tmp_path}", ["kml", "kmz", "csv", "qgc", "wpl", "litchi", "wpml"])
print(p.images, len(files))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    images, files = map(int, r.stdout.split())
    assert images > 200 and files >= 7
