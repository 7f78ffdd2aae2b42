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
