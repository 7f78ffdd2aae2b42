"""Run by tests/test_qgis_system.py in QGIS's own Python (/usr/bin/python3 -I: the system's
packages only, never the project's venv): install the built plugin into a fresh profile,
find only install_dependencies, run it from a folder of wheels, then plan a sample and check
that QGIS's own numpy-based parts still work. Prints one JSON line of findings."""

import json
import os
import sys

plugins, profile, wheels, sample, dem, dem_area, no_fly, home = sys.argv[1:9]
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
out = {"numpy_before": None}
import numpy  # noqa: E402  QGIS's own

out["numpy_before"] = numpy.__file__
from qgis.core import QgsApplication, QgsVectorLayer  # noqa: E402

app = QgsApplication([], False, profile)
app.initQgis()
sys.path.append("/usr/share/qgis/python/plugins")
from processing.core.Processing import Processing  # noqa: E402

Processing.initialize()
sys.path.insert(0, plugins)
import flightplan_qgis  # noqa: E402
import processing  # noqa: E402

plugin = flightplan_qgis.classFactory(None)
plugin.initProcessing()
reg = QgsApplication.processingRegistry()
out["before"] = sorted(a.id() for a in reg.providerById("flightplan").algorithms())
res = processing.run("flightplan:install_dependencies", {"WHEELS": wheels, "KML": False, "PHOTO_CHECK": False})
out["folder"] = res["FOLDER"]
out["after"] = sorted(a.id() for a in reg.providerById("flightplan").algorithms())
import shapely  # noqa: E402

out["shapely"] = [shapely.__version__, shapely.__file__]
layer = QgsVectorLayer(sample, "sample", "ogr")
r = processing.run("flightplan:plan_survey", {
    "INPUT": layer, "CAMERA": "Canon EOS 6D", "FOCAL_MM": 24, "HEIGHT_M": 30,
    "OUTPUT_STATIONS": "memory:", "OUTPUT_FOOTPRINTS": "memory:", "OUTPUT_LINES": "memory:"})
st = r["OUTPUT_STATIONS"]
st = st if not isinstance(st, str) else QgsVectorLayer(st, "st", "ogr")
feats = sorted(st.getFeatures(), key=lambda f: f["seq"])
out["images"] = int(r["IMAGES"])
out["stations"] = [[f["seq"], f["lon"], f["lat"], f["height_agl_m"]] for f in feats]
# parity with the command line: DEM, home, endurance and a no-fly zone on the hill sample
from qgis.core import QgsRasterLayer  # noqa: E402

hlon, hlat = (float(v) for v in home.split(","))
r2 = processing.run("flightplan:plan_survey", {
    "INPUT": QgsVectorLayer(dem_area, "hill", "ogr"), "CAMERA": "DJI Phantom 4 RTK",
    "FOCAL_MM": 0, "HEIGHT_M": 60, "EPOCH_S": 2.5, "DEM": QgsRasterLayer(dem, "dem"), "TERRAIN": 0,
    "HOME": f"{hlon},{hlat} [EPSG:4326]", "ENDURANCE_MIN": 12, "NO_FLY": QgsVectorLayer(no_fly, "nf", "ogr"),
    "OUTPUT_STATIONS": "memory:", "OUTPUT_FOOTPRINTS": "memory:", "OUTPUT_LINES": "memory:",
    "OUTPUT_MISSION_DIR": os.path.join(profile, "missions"), "MISSION_FORMATS": [0]})
st2 = r2["OUTPUT_STATIONS"]
st2 = st2 if not isinstance(st2, str) else QgsVectorLayer(st2, "st2", "ogr")
out["terrain_stations"] = [[f["seq"], f["flight"], f["lon"], f["lat"], f["alt_amsl_m"]]
                           for f in sorted(st2.getFeatures(), key=lambda f: f["seq"])]
out["terrain_missions"] = sorted(os.listdir(os.path.join(profile, "missions")))
# QGIS's own numpy-based parts after the install
from osgeo import gdal_array  # noqa: E402, F401

out["gdal_array"] = True
h = processing.run("qgis:hypsometriccurves", {"INPUT_DEM": dem, "BOUNDARY_LAYER": dem_area, "STEP": 10,
                                              "USE_PERCENTAGE": False, "OUTPUT_DIRECTORY": os.path.join(profile, "hyps")})
out["hypsometric_files"] = sorted(os.listdir(h["OUTPUT_DIRECTORY"]))
out["numpy_after"] = sys.modules["numpy"].__file__
print(json.dumps(out))
