"""Run by the QGIS desktop at start-up (``qgis.bin --code``) under Xvfb, in a fresh profile:
what a new user does, through QGIS's own GUI code paths.

1. Plugins > Install from ZIP (``pyplugin_installer``'s own installFromZipFile);
2. the message bar's *Install dependencies* button, clicked: its dialog opens and is run
   with its defaults (the package index), or with the wheels folder given in the job;
3. *Plan survey* in its dialog with the area only (every other parameter its default), run
   and its layers loaded as the dialog loads them;
4. *Plan corridor survey* in its dialog over the road centreline, and *Check flight photos*
   in its dialog over the job's photos: each run's layers as loaded, in their order, with
   their styles (renderer, legend, fill and outline, labels) as found;
5. *Survey report* through ``processing.run``;
6. optionally, the loaded map rendered through a print layout (legend, scale bar) to PNG, and
   screenshots of the desktop (the main window after each algorithm, each dialog as filled
   in) into the job's "screens" folder.

The job comes as JSON in the file named by $FLIGHTPLAN_E2E; the findings go, as JSON, to the
job's "out" file; then QGIS quits. Any failure is written there too, with its traceback.
"""

import json
import os
import time
import traceback

from qgis.core import QgsApplication, QgsProject, QgsVectorLayer
from qgis.PyQt.QtCore import QTimer
from qgis.PyQt.QtWidgets import QApplication, QPushButton
from qgis.utils import iface

with open(os.environ["FLIGHTPLAN_E2E"], encoding="utf-8") as _fh:
    JOB = json.load(_fh)
found = {"steps": []}


def wait_for(test, seconds=600.0):
    end = time.monotonic() + seconds
    while not test():
        if time.monotonic() > end:
            raise TimeoutError("timed out")
        QApplication.processEvents()
        time.sleep(0.05)


def run_dialog(opener, parameters, shot=None):
    """Call ``opener``, which opens a modal algorithm dialog (a button's click, the toolbox's
    execAlgorithmDialog) and returns when it is closed; run the dialog with ``parameters`` set
    on top of its defaults; close it when it has results; return them. ``shot``: a file the
    dialog's screenshot is saved to, as filled in before its run."""
    done = {}

    def drive():
        from processing.gui.AlgorithmDialog import AlgorithmDialog

        dlg = None
        try:
            dialogs = [w for w in QApplication.topLevelWidgets() if isinstance(w, AlgorithmDialog) and w.isVisible()]
            if not dialogs:
                raise RuntimeError(
                    "the button opened no algorithm dialog: "
                    + repr([type(w).__name__ for w in QApplication.topLevelWidgets() if w.isVisible()])
                )
            dlg = dialogs[0]
            done["title"] = dlg.windowTitle()
            if parameters:
                current = dlg.createProcessingParameters()
                current.update(parameters)
                dlg.setParameters(current)
            if shot:
                dlg.resize(900, 760)
                QApplication.processEvents()
                dlg.grab().save(shot)
            dlg.runAlgorithm()
            wait_for(lambda: bool(dlg.results()))
            done["results"] = dict(dlg.results())
        except Exception:
            done["error"] = traceback.format_exc()
        finally:
            if dlg is not None:
                dlg.close()
            for w in QApplication.topLevelWidgets():  # whatever else opened, so exec_() returns
                if w.isModal() and w.isVisible():
                    w.close()

    QTimer.singleShot(1000, drive)
    opener()  # returns when the dialog is closed
    if "error" in done:
        raise RuntimeError(done["error"])
    return done


def main():
    import pyplugin_installer
    import qgis.utils

    pyplugin_installer.instance().installFromZipFile(JOB["zip"])
    found["active"] = "flightplan_qgis" in qgis.utils.active_plugins
    reg = QgsApplication.processingRegistry()
    found["before"] = sorted(a.id() for a in reg.providerById("flightplan").algorithms())
    found["before_titles"] = sorted(a.displayName() for a in reg.providerById("flightplan").algorithms())
    buttons = [b for b in iface.messageBar().findChildren(QPushButton) if b.text() == "Install dependencies"]
    found["buttons"] = len(buttons)
    install = run_dialog(buttons[0].click, {"WHEELS": JOB["wheels"]} if JOB.get("wheels") else {})
    found["install_title"] = install["title"]
    found["install"] = install["results"]
    found["after"] = sorted(a.id() for a in reg.providerById("flightplan").algorithms())
    found["after_titles"] = sorted(a.displayName() for a in reg.providerById("flightplan").algorithms())
    # the "needs packages" message with its button is gone once they are installed
    found["buttons_after"] = len(
        [
            b
            for b in iface.messageBar().findChildren(QPushButton)
            if b.text() == "Install dependencies" and b.isVisible()
        ]
    )
    found["steps"].append("install")

    import processing

    area = QgsVectorLayer(JOB["area"], os.path.splitext(os.path.basename(JOB["area"]))[0], "ogr")
    outline(area)  # as a user styles an area to see what lies in it
    QgsProject.instance().addMapLayer(area)
    # the toolbox's way: the dialog with the area chosen, every other parameter its default
    plan = run_dialog(
        lambda: processing.execAlgorithmDialog("flightplan:plan_survey", {"INPUT": area.id()}),
        {},
        shot=shot_path("plan_survey_dialog"),
    )
    plan = {k: v for k, v in plan["results"].items() if isinstance(v, (int, float))}
    found["plan"] = plan
    found["layer_order"] = [n.name() for n in QgsProject.instance().layerTreeRoot().findLayers()]
    found["loaded"] = {"plan_survey": loaded_since({area.id()})}
    screen("plan_survey", found["loaded"]["plan_survey"])
    found["steps"].append("plan")
    if JOB.get("picture"):
        found["picture"] = render(JOB["picture"], area)

    seen = {n.layerId() for n in QgsProject.instance().layerTreeRoot().findLayers()}
    line = QgsVectorLayer(JOB["centreline"], "road_centreline", "ogr")
    QgsProject.instance().addMapLayer(line)
    seen.add(line.id())
    corridor = run_dialog(
        lambda: processing.execAlgorithmDialog("flightplan:plan_corridor", {"INPUT": line.id()}),
        {},
        shot=shot_path("plan_corridor_dialog"),
    )
    found["corridor"] = {k: v for k, v in corridor["results"].items() if isinstance(v, (int, float))}
    found["loaded"]["plan_corridor"] = loaded_since(seen)
    screen("plan_corridor", found["loaded"]["plan_corridor"])
    found["steps"].append("corridor")

    report = processing.run("flightplan:survey_report", {"INPUT": area, "OUTPUT_REPORT_DIR": JOB["report_dir"]})
    found["report"] = sorted(os.listdir(report["OUTPUT_REPORT_DIR"]))
    found["steps"].append("report")

    if JOB.get("photos"):
        seen = {n.layerId() for n in QgsProject.instance().layerTreeRoot().findLayers()}
        check = run_dialog(
            lambda: processing.execAlgorithmDialog(
                "flightplan:check_photos", {"PHOTOS_DIR": JOB["photos"], "INPUT": area.id()}
            ),
            {},
            shot=shot_path("check_photos_dialog"),
        )
        found["check"] = {k: v for k, v in check["results"].items() if isinstance(v, (int, float))}
        found["loaded"]["check_photos"] = loaded_since(seen)
        screen("check_photos", found["loaded"]["check_photos"], keep=[area.id()])
        found["steps"].append("check")
    # the whole layer tree at the end: each layer with the plugin run that loaded it (or none)
    found["tree"] = [
        [n.name(), str(n.layer().customProperty("flightplan/rank", "")).split(":")[0]]
        for n in QgsProject.instance().layerTreeRoot().findLayers()
    ]


def outline(layer):
    from qgis.core import QgsFillSymbol, QgsSingleSymbolRenderer

    layer.setRenderer(
        QgsSingleSymbolRenderer(
            QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "80,80,80,255", "outline_width": "0.5"})
        )
    )


def loaded_since(seen):
    """The layers loaded since ``seen`` (their ids), top to bottom, each as QGIS draws it."""
    return [describe(n.layer()) for n in QgsProject.instance().layerTreeRoot().findLayers() if n.layerId() not in seen]


def _rgba(text):
    """QGIS's "r,g,b,a" colour property (an optional ",rgb:..." tail ignored) as four ints."""
    return [int(float(v)) for v in str(text).split(",")[:4]] if text else None


def describe(layer):
    """A loaded layer's name, feature count and style: the renderer's type, its legend's
    labels, and each symbol's layers with their fill and outline colours."""
    from qgis.core import QgsRenderContext

    renderer = layer.renderer()
    symbols = []
    for sym in renderer.symbols(QgsRenderContext()):
        parts = []
        for sl in sym.symbolLayers():
            props = sl.properties()
            parts.append(
                {
                    "type": sl.layerType(),
                    "fill": _rgba(props.get("color")),
                    "outline": _rgba(props.get("outline_color") or props.get("line_color")),
                }
            )
        symbols.append(parts)
    return {
        "id": layer.id(),
        "name": layer.name(),
        "features": layer.featureCount(),
        "renderer": renderer.type(),
        "legend": [item.label() for item in renderer.legendSymbolItems()],
        "symbols": symbols,
        "labels": bool(layer.labelsEnabled()),
    }


def shot_path(name):
    return os.path.join(JOB["screens"], f"plugin_{name}.png") if JOB.get("screens") else None


def screen(name, layers, keep=()):
    """The desktop as the user sees it after an algorithm: only its layers (and ``keep``)
    shown, the map on their extent, the window grabbed once the map has rendered."""
    path = shot_path(name)
    if not path:
        return
    from qgis.core import QgsCoordinateTransform, QgsRectangle

    ids = {d["id"] for d in layers} | set(keep)
    project = QgsProject.instance()
    for node in project.layerTreeRoot().findLayers():
        node.setItemVisibilityChecked(node.layerId() in ids)
    from qgis.PyQt.QtWidgets import QDockWidget

    window = iface.mainWindow()
    window.resize(1500, 940)
    docks = {d.objectName(): d for d in window.findChildren(QDockWidget)}
    if "Browser" in docks:
        docks["Browser"].hide()  # the layers panel the whole height: the run's layers readable
    if "Layers" in docks:
        from qgis.PyQt.QtCore import Qt

        window.resizeDocks([docks["Layers"]], [420], Qt.Orientation.Horizontal)
    canvas = iface.mapCanvas()
    extent = QgsRectangle()
    extent.setMinimal()
    for lid in ids:
        layer = project.mapLayer(lid)
        xform = QgsCoordinateTransform(layer.crs(), canvas.mapSettings().destinationCrs(), project)
        extent.combineExtentWith(xform.transformBoundingBox(layer.extent()))
    extent.scale(1.1)
    canvas.setExtent(extent)
    canvas.refresh()
    QApplication.processEvents()
    canvas.waitWhileRendering()
    for _ in range(20):
        QApplication.processEvents()
        time.sleep(0.05)
    window.grab().save(path)


def render(path, area):
    """The loaded result through a print layout: the map, a legend and a scale bar."""
    from qgis.core import (
        QgsLayout,
        QgsLayoutExporter,
        QgsLayoutItemLegend,
        QgsLayoutItemMap,
        QgsLayoutItemScaleBar,
        QgsLayoutPoint,
        QgsLayoutSize,
        QgsRectangle,
        QgsUnitTypes,
    )

    project = QgsProject.instance()
    layout = QgsLayout(project)
    layout.initializeDefaults()
    page = layout.pageCollection().page(0)
    page.setPageSize(QgsLayoutSize(265, 150, QgsUnitTypes.LayoutMillimeters))
    fmap = QgsLayoutItemMap(layout)
    fmap.attemptMove(QgsLayoutPoint(5, 5, QgsUnitTypes.LayoutMillimeters))
    fmap.attemptResize(QgsLayoutSize(165, 140, QgsUnitTypes.LayoutMillimeters))
    footprints = next(lyr for lyr in project.mapLayers().values() if lyr.name().startswith("Footprints"))
    fmap.setCrs(footprints.crs())
    extent = QgsRectangle(footprints.extent())
    extent.scale(1.08)
    fmap.setExtent(extent)
    layout.addLayoutItem(fmap)
    legend = QgsLayoutItemLegend(layout)
    legend.setTitle("Plan survey")
    legend.setLinkedMap(fmap)
    legend.attemptMove(QgsLayoutPoint(172, 5, QgsUnitTypes.LayoutMillimeters))
    layout.addLayoutItem(legend)
    bar = QgsLayoutItemScaleBar(layout)
    bar.setStyle("Single Box")
    bar.setLinkedMap(fmap)
    bar.applyDefaultSize()
    bar.attemptMove(QgsLayoutPoint(10, 130, QgsUnitTypes.LayoutMillimeters))
    layout.addLayoutItem(bar)
    settings = QgsLayoutExporter.ImageExportSettings()
    settings.dpi = 110
    result = QgsLayoutExporter(layout).exportToImage(path, settings)
    return {
        "ok": result == QgsLayoutExporter.Success,
        "legend": [n.name() for n in project.layerTreeRoot().findLayers()],
    }


def finish():
    try:
        main()
    except Exception:
        found["error"] = traceback.format_exc()
    with open(JOB["out"], "w", encoding="utf-8") as fh:
        json.dump(found, fh)
    # QGIS 3.22 can crash at exit after a dialog's run loaded temporary layers (native:buffer
    # does too): the project is cleared first, as closing it in the GUI does
    QgsProject.instance().clear()
    QTimer.singleShot(0, QgsApplication.instance().quit)


QTimer.singleShot(0, finish)
