"""Render the QGIS plugin's styled result to docs/plugin_result.png, headless, with QGIS's own
map renderer: the paddock sample planned by flightplan:plan_survey and loaded with the
plugin's styles.

    QT_QPA_PLATFORM=offscreen python3 scripts/render_plugin_picture.py [out.png]
"""

import os
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def main(out: Path) -> Path:
    from qgis.core import (
        QgsApplication,
        QgsMapRendererParallelJob,
        QgsMapSettings,
        QgsProject,
        QgsRectangle,
        QgsVectorLayer,
    )
    from qgis.PyQt.QtCore import QSize
    from qgis.PyQt.QtGui import QColor

    app = QgsApplication([], False)
    app.initQgis()
    sys.path.append("/usr/share/qgis/python/plugins")
    from processing.core.Processing import Processing

    Processing.initialize()
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    tmp = Path(tempfile.mkdtemp())
    with zipfile.ZipFile(build(tmp / "flightplan_qgis.zip")) as z:
        z.extractall(tmp / "plugins")
    sys.path.insert(0, str(tmp / "plugins"))
    import processing

    import flightplan_qgis

    plugin = flightplan_qgis.classFactory(None)  # kept: it holds the provider
    plugin.initProcessing()

    area = QgsVectorLayer(str(ROOT / "sample_areas" / "paddock_with_dam.geojson"), "paddock_with_dam", "ogr")
    processing.runAndLoadResults(
        "flightplan:plan_survey",
        {
            "INPUT": area,
            "CAMERA": "DJI Mavic 3 Enterprise",
            "FOCAL_MM": 0,
            "HEIGHT_M": 60,
            "OUTPUT_STATIONS": "TEMPORARY_OUTPUT",
            "OUTPUT_FOOTPRINTS": "TEMPORARY_OUTPUT",
            "OUTPUT_LINES": "TEMPORARY_OUTPUT",
        },
    )
    project = QgsProject.instance()
    names = ["Camera stations", "Flight lines", "Footprints"]
    layers = [project.mapLayersByName(f"{n} – paddock_with_dam")[0] for n in names]
    settings = QgsMapSettings()
    settings.setLayers(layers)
    settings.setDestinationCrs(layers[0].crs())
    extent = QgsRectangle(layers[2].extent())
    extent.scale(1.05)
    settings.setExtent(extent)
    settings.setOutputSize(QSize(1200, 800))
    settings.setBackgroundColor(QColor(250, 250, 245))
    job = QgsMapRendererParallelJob(settings)
    job.start()
    job.waitForFinished()
    out.parent.mkdir(parents=True, exist_ok=True)
    job.renderedImage().save(str(out), "PNG")
    return out


if __name__ == "__main__":
    print(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "plugin_result.png"))
