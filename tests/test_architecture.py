"""The design's arrows: the library never imports QGIS; the plugin plans nothing itself."""

import subprocess
import sys

import pytest

from tests.conftest import ROOT
from tests.helpers import BLOCK_GDAL_STACK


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
    """The plugin's imports of the library (read from its import statements): the planner, the
    writers and the data it hands over (the area, the camera, a DEM array), never the layout,
    the photogrammetric formulas or the terrain modes."""
    import ast

    used = set()
    for p in (ROOT / "plugin" / "flightplan_qgis").glob("*.py"):
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.ImportFrom) and (n.module or "").startswith("flightplan_gis"):
                used |= {f"{n.module}.{a.name}" for a in n.names}
    assert {"flightplan_gis.plan.plan_survey", "flightplan_gis.plan.area_options"} <= used
    assert not [u for u in used if u.startswith(("flightplan_gis.planning.layout", "flightplan_gis.photogrammetry"))]
    # the DEM reader and how much of the DEM to read: I/O, not planning
    assert sorted(u for u in used if u.startswith("flightplan_gis.terrain")) == [
        "flightplan_gis.terrain.Dem",
        "flightplan_gis.terrain.margin_for",
    ]


def test_the_core_plans_without_the_gdal_stack(tmp_path):
    """With geopandas, pandas, pyogrio, fiona, rasterio and matplotlib unimportable, a sample
    area (plain KML) is read, planned and written as KML, KMZ and every mission format."""
    import subprocess
    import sys

    from tests.conftest import SAMPLES

    code = (
        BLOCK_GDAL_STACK
        + f"""
from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.export import write_outputs
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.imaging import ImagingSetup
cam = CameraDatabase.load(use_user_file=False).get("DJI Mavic 3 Enterprise")
p = plan_survey(SurveyArea.read(r"{SAMPLES / "paddock_with_dam.kml"}"), ImagingSetup(cam, 12.29, epoch_s=2.5),
                PlanSettings(gsd_m=0.02, endurance_min=12))
files = write_outputs(p, r"{tmp_path}", ["kml", "kmz", "csv", "qgc", "wpl", "litchi", "wpml"])
print(p.images, len(files))
"""
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    images, files = map(int, r.stdout.split())
    assert images > 200 and files >= 7


def _import_graph():
    """Every flightplan_gis module and the flightplan_gis modules it imports (top-level and
    inside functions alike), read from the source's import statements."""
    import ast

    root = ROOT / "flightplan_gis"
    mods = {}
    for p in root.rglob("*.py"):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = p
    graph = {}
    for m, p in mods.items():
        pkg = m.split(".") if p.name == "__init__.py" else m.split(".")[:-1]
        deps = set()
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.ImportFrom):
                base = (
                    ".".join(pkg[: len(pkg) - n.level + 1] + ([n.module] if n.module else [])) if n.level else n.module
                )
                subs = {f"{base}.{a.name}" for a in n.names} & set(mods)
                deps |= subs or ({base} & set(mods))  # "from . import x" needs x, not the package
            elif isinstance(n, ast.Import):
                deps |= {a.name for a in n.names} & set(mods)
        graph[m] = deps - {m}
    return graph


def test_no_import_cycle():
    graph = _import_graph()
    assert len(graph) > 25 and "flightplan_gis.cli.plan" in graph
    state, path, cycles = {}, [], []

    def visit(u):
        state[u] = "open"
        path.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == "open":
                cycles.append(" -> ".join(path[path.index(v) :] + [v]))
            elif v not in state:
                visit(v)
        path.pop()
        state[u] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert cycles == []


def test_only_the_package_imports_the_entry_point():
    graph = _import_graph()
    users = sorted(m for m, deps in graph.items() if "flightplan_gis.cli.app" in deps)
    assert users == ["flightplan_gis.cli", "flightplan_gis.cli.__main__"]
    # the core never reaches the command line
    core = (
        "flightplan_gis.plan",
        "flightplan_gis.planning.layout",
        "flightplan_gis.area",
        "flightplan_gis.terrain",
        "flightplan_gis.imaging",
        "flightplan_gis.photogrammetry",
        "flightplan_gis.export",
    )
    for m in core:
        assert not any(d.startswith("flightplan_gis.cli") for d in graph[m]), m


@pytest.mark.slow
def test_the_core_plans_over_a_dem_array_without_rasterio(tmp_path):
    """The terrain modes need only the DEM's array and its affine transform: with rasterio
    (and the rest of the GDAL stack) unimportable, a Dem built from a numpy array plans the
    hill sample in follow mode and writes its missions."""
    import subprocess
    import sys

    from tests.conftest import SAMPLES

    code = (
        BLOCK_GDAL_STACK
        + f"""
import numpy as np
from pyproj import CRS
from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import MissionOptions
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.terrain import Dem
area = SurveyArea.read(r"{SAMPLES / "hill_site.geojson"}")
x0, y0, x1, y1 = area.utm.buffer(300).bounds
res = 5.0
cols, rows = int((x1 - x0) / res) + 1, int((y1 - y0) / res) + 1
gx, gy = np.meshgrid(x0 + (np.arange(cols) + 0.5) * res, y1 - (np.arange(rows) + 0.5) * res)
c = area.utm.centroid
z = 100.0 + 60.0 * np.exp(-((gx - c.x) ** 2 + (gy - c.y) ** 2) / 2 / 250.0 ** 2)
dem = Dem("array", z, (res, 0.0, x0, 0.0, -res, y1), CRS.from_epsg(area.utm_epsg).to_wkt(), res)
cam = CameraDatabase.load(use_user_file=False).get("DJI Mavic 3 Enterprise")
p = plan_survey(area, ImagingSetup(cam, 12.29), PlanSettings(height_m=60, dem=dem, terrain="follow", endurance_min=600))
files = write_outputs(p, r"{tmp_path}", ["kml", "qgc", "wpml"], mission=MissionOptions(alt_frame="amsl"))
cov = p.coverage
print(p.images, len(files), cov.promised if cov.on_ground else -1, round(float(p.stations.alt_amsl_m.max()), 1))
"""
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    images, files, fwd, top = r.stdout.split()
    # the promise counted on the ground, kept
    assert int(images) > 500 and int(files) == 3 and float(fwd) >= 0.999 and float(top) > 200  # 160 m hill + 60 m


def test_no_private_name_is_imported_across_modules():
    """A module's underscored names are its own; what another module needs is public.
    The library and the plugin, every `from X import _name`."""
    import ast

    found = []
    files = sorted((ROOT / "flightplan_gis").rglob("*.py")) + sorted((ROOT / "plugin" / "flightplan_qgis").glob("*.py"))
    for p in files:
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                found += [
                    f"{p.relative_to(ROOT)}: {node.module}.{a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    assert found == []


def test_the_command_lines_choices_are_the_librarys():
    """Each choice is one enum (flightplan_gis.choices); the command line offers its words,
    and the plugin's lists are built from it (read from the plugin's source)."""
    import argparse
    import ast

    from flightplan_gis.choices import AltFrame, Firmware, TerrainMode
    from flightplan_gis.cli.app import build_parser

    parser = build_parser()
    plan = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices["plan"]
    offered = {a.dest: tuple(a.choices) for a in plan._actions if a.choices}
    assert offered["terrain"] == TerrainMode.words()
    assert offered["alt_frame"] == AltFrame.words() and offered["firmware"] == Firmware.words()
    src = (ROOT / "plugin" / "flightplan_qgis" / "base.py").read_text(encoding="utf-8")
    lists = {
        t.id: ast.unparse(n.value)
        for n in ast.walk(ast.parse(src))
        if isinstance(n, ast.Assign)
        for t in n.targets
        if isinstance(t, ast.Name) and t.id in ("TERRAIN_MODES", "ALT_FRAMES", "FIRMWARES", "PLAN_LONG_SIDES")
    }
    assert lists == {
        "PLAN_LONG_SIDES": "list(LongSide.words())",
        "TERRAIN_MODES": "list(TerrainMode.words())",
        "ALT_FRAMES": "list(AltFrame.words())",
        "FIRMWARES": "list(Firmware.words())",
    }
