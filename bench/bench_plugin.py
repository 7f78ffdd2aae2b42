"""Plugin benchmark: writing the plan's layers into Processing sinks against planning.

Plans a ~25 km² concave site with holes (bench_scale's, at a quarter of its size) once with
the library and once through flightplan:plan_survey with memory-layer outputs and the
dialog's defaults (the best azimuth, the faster sensor side), in the same run, and prints the time
the plugin adds (reading the layer, writing the stations, footprints
and lines into memory layers) over the library's planning time. Needs QGIS's Python bindings.

    QT_QPA_PLATFORM=offscreen python bench/bench_plugin.py
"""

import json
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def main():
    import shapely
    from bench_scale import site
    from qgis.core import QgsApplication, QgsVectorLayer

    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = site(0.25)
    tmp = Path(tempfile.mkdtemp())
    (tmp / "site.geojson").write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [{"type": "Feature", "properties": {}, "geometry": shapely.geometry.mapping(area.wgs84)}],
            }
        )
    )
    app = QgsApplication([], False)
    app.initQgis()
    sys.path.append("/usr/share/qgis/python/plugins")
    from processing.core.Processing import Processing

    Processing.initialize()
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    with zipfile.ZipFile(build(tmp / "flightplan_qgis.zip")) as z:
        z.extractall(tmp / "plugins")
    sys.path.insert(0, str(tmp / "plugins"))
    import processing

    import flightplan_qgis

    plugin = flightplan_qgis.classFactory(None)
    plugin.initProcessing()
    from flightplan_gis.camera import CameraDatabase

    # the bench camera is not in the database: the nearest full-frame body with a 35 mm lens
    cam = "Nikon D800"
    setup = ImagingSetup(CameraDatabase.load().get(cam), 35)
    layer = QgsVectorLayer(str(tmp / "site.geojson"), "site", "ogr")
    print(f"area {area.area_m2 / 1e6:.1f} km² ({cam} 35 mm at 120 m)")
    cases = (
        ("the dialog's defaults (best azimuth, faster side)", {"long_side": "auto"}, {}),
        (
            "azimuth and sensor side given (no search)",
            {"long_side": "along", "azimuth_deg": 0},
            {"LONG_SIDE": 1, "AZIMUTH": 0},
        ),
    )
    for label, lib, dialog in cases:
        t0 = time.perf_counter()
        plan = plan_survey(area, setup, PlanSettings(height_m=120, **lib))
        t_plan = time.perf_counter() - t0
        t0 = time.perf_counter()
        res = processing.run(
            "flightplan:plan_survey",
            {
                "INPUT": layer,
                "CAMERA": cam,
                "FOCAL_MM": 35,
                "HEIGHT_M": 120,
                **dialog,
                "OUTPUT_STATIONS": "memory:",
                "OUTPUT_FOOTPRINTS": "memory:",
                "OUTPUT_LINES": "memory:",
            },
        )
        t_alg = time.perf_counter() - t0
        assert int(res["IMAGES"]) == plan.images, (res["IMAGES"], plan.images)
        extra = t_alg - t_plan
        print(
            f"{label}: {plan.images:,} stations; library plan {t_plan:.2f} s, plugin run {t_alg:.2f} s, "
            f"its reading and writing {extra:.2f} s = {extra / t_plan:.2f} x the planning (target <= 1.5)"
        )


if __name__ == "__main__":
    main()
