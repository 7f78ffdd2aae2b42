"""The plugin's default styles, applied when an output layer is loaded, and its names.

Footprints as translucent outlines, camera stations as small points numbered by their
sequence, flight lines with arrows in the flying direction, no-fly zones hatched. Each output
loaded into the project is named after its area ("Footprints – paddock_with_dam").
"""

from qgis.core import (
    QgsArrowSymbolLayer,
    QgsFillSymbol,
    QgsLinePatternFillSymbolLayer,
    QgsLineSymbol,
    QgsMarkerSymbol,
    QgsPalLayerSettings,
    QgsProcessingLayerPostProcessorInterface,
    QgsSimpleLineSymbolLayer,
    QgsSingleSymbolRenderer,
    QgsTextFormat,
    QgsVectorLayerSimpleLabeling,
)
from qgis.PyQt.QtGui import QColor


def footprints_renderer():
    return QgsSingleSymbolRenderer(QgsFillSymbol.createSimple(
        {"color": "0,0,0,0", "outline_color": "46,125,50,140", "outline_width": "0.2"}))


def stations_renderer():
    return QgsSingleSymbolRenderer(QgsMarkerSymbol.createSimple(
        {"name": "circle", "size": "1.6", "color": "255,235,59,255", "outline_color": "33,33,33,255",
         "outline_width": "0.2"}))


def stations_labels():
    pal = QgsPalLayerSettings()
    pal.fieldName = "seq"
    fmt = QgsTextFormat()
    fmt.setSize(6)
    fmt.setColor(QColor(33, 33, 33))
    pal.setFormat(fmt)
    return QgsVectorLayerSimpleLabeling(pal)


def lines_renderer():
    arrow = QgsArrowSymbolLayer()
    arrow.setIsCurved(False)
    arrow.setIsRepeated(True)
    arrow.setArrowWidth(0.6)
    arrow.setArrowStartWidth(0.6)
    arrow.setHeadLength(2.0)
    arrow.setHeadThickness(1.5)
    arrow.subSymbol().setColor(QColor(211, 47, 47))
    symbol = QgsLineSymbol()
    symbol.changeSymbolLayer(0, arrow)
    return QgsSingleSymbolRenderer(symbol)


def no_fly_renderer():
    symbol = QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "198,40,40,255", "outline_width": "0.5"})
    hatch = QgsLinePatternFillSymbolLayer()
    hatch.setLineAngle(45)
    hatch.setDistance(2.0)
    hatch.setSubSymbol(QgsLineSymbol([QgsSimpleLineSymbolLayer(QColor(198, 40, 40), 0.3)]))
    symbol.appendSymbolLayer(hatch)
    return QgsSingleSymbolRenderer(symbol)


def gaps_renderer():
    return QgsSingleSymbolRenderer(QgsFillSymbol.createSimple(
        {"color": "214,39,40,150", "outline_color": "120,20,20,255", "outline_width": "0.4"}))


def flown_renderer():
    """Photo footprints as flown: outlines, the flagged ones filled orange."""
    from qgis.core import QgsRuleBasedRenderer

    root = QgsRuleBasedRenderer.Rule(None)
    for expr, props in (("\"faults\" <> ''", {"color": "255,165,0,70", "outline_color": "224,128,0,255",
                                              "outline_width": "0.3"}),
                        ("ELSE", {"color": "0,0,0,0", "outline_color": "46,125,50,140", "outline_width": "0.2"})):
        rule = QgsRuleBasedRenderer.Rule(QgsFillSymbol.createSimple(props), filterExp=expr if expr != "ELSE" else "")
        if expr == "ELSE":
            rule.setIsElse(True)
        root.appendChild(rule)
    return QgsRuleBasedRenderer(root)


#: The photo check's outputs (flightplan:check_photos).
CHECK_STYLES = {
    "OUTPUT_FOOTPRINTS": ("Photo footprints as flown", flown_renderer, None),
    "OUTPUT_GAPS": ("Gaps", gaps_renderer, None),
}

#: output parameter -> (the layer's title, its renderer, its labels or None)
STYLES = {
    "OUTPUT_STATIONS": ("Camera stations", stations_renderer, stations_labels),
    "OUTPUT_FOOTPRINTS": ("Footprints", footprints_renderer, None),
    "OUTPUT_LINES": ("Flight lines", lines_renderer, None),
    "OUTPUT_NO_FLY": ("No-fly zones", no_fly_renderer, None),
}


class Styler(QgsProcessingLayerPostProcessorInterface):
    """Applies one output's style when QGIS loads it."""

    def __init__(self, renderer, labels):
        super().__init__()
        self.renderer, self.labels = renderer, labels

    def postProcessLayer(self, layer, context, feedback):  # noqa: N802
        layer.setRenderer(self.renderer())
        if self.labels is not None:
            layer.setLabeling(self.labels())
            layer.setLabelsEnabled(True)
        layer.triggerRepaint()


_keep = []  # the post-processors must outlive the algorithm's run


def style_outputs(context, outputs: dict, area_name: str, styles: dict | None = None) -> None:
    """Name every output that will be loaded after its area, and style it when it is."""
    styles = STYLES if styles is None else styles
    for key, dest in outputs.items():
        if key not in styles or not isinstance(dest, str) or not context.willLoadLayerOnCompletion(dest):
            continue
        title, renderer, labels = styles[key]
        details = context.layerToLoadOnCompletionDetails(dest)
        details.name = f"{title} – {area_name}"
        styler = Styler(renderer, labels)
        _keep.append(styler)
        details.setPostProcessor(styler)
