"""Run by tests/test_qgis_system.py in QGIS's own Python (/usr/bin/python3 -I: the system's
packages only, never the project's venv): install the built plugin into a fresh profile,
find only install_dependencies, run it from a folder of wheels, then plan a sample and check
that QGIS's own numpy-based parts still work. Prints one JSON line of findings."""

import json
import os
import sys

plugins, profile, wheels, sample, dem, dem_area = sys.argv[1:7]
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
res = processing.run("flightplan:install_dependencies", {"WHEELS": wheels, "KML": False})
out["folder"] = res["FOLDER"]
out["after"] = sorted(a.id() for a in reg.providerById("flightplan").algorithms())
import shapely  # noqa: E402

out["shapely"] = [shapely.__version__, shapely.__file__]
from flightplan_gis.camera import CameraDatabase  # noqa: E402

layer = QgsVectorLayer(sample, "sample", "ogr")
r = processing.run("flightplan:plan_survey", {
    "INPUT": layer, "CAMERA": CameraDatabase.load().names().index("Canon EOS 6D"), "FOCAL_MM": 24, "HEIGHT_M": 30,
    "OUTPUT_STATIONS": "memory:", "OUTPUT_FOOTPRINTS": "memory:", "OUTPUT_LINES": "memory:"})
st = r["OUTPUT_STATIONS"]
st = st if not isinstance(st, str) else QgsVectorLayer(st, "st", "ogr")
feats = sorted(st.getFeatures(), key=lambda f: f["seq"])
out["images"] = int(r["IMAGES"])
out["stations"] = [[f["seq"], f["lon"], f["lat"], f["height_agl_m"]] for f in feats]
# QGIS's own numpy-based parts after the install
from osgeo import gdal_array  # noqa: E402, F401

out["gdal_array"] = True
h = processing.run("qgis:hypsometriccurves", {"INPUT_DEM": dem, "BOUNDARY_LAYER": dem_area, "STEP": 10,
                                              "USE_PERCENTAGE": False, "OUTPUT_DIRECTORY": os.path.join(profile, "hyps")})
out["hypsometric_files"] = sorted(os.listdir(h["OUTPUT_DIRECTORY"]))
out["numpy_after"] = sys.modules["numpy"].__file__
print(json.dumps(out))
