"""The plugin's default styles, applied when an output layer is loaded, and its names.

Footprints as translucent outlines, camera stations as small points numbered by their
sequence, flight lines with arrows in the flying direction, no-fly zones hatched. Each output
loaded into the project is named after its area ("Footprints – paddock_with_dam").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

from qgis.core import (
    QgsArrowSymbolLayer,
    QgsFillSymbol,
    QgsLinePatternFillSymbolLayer,
    QgsLineSymbol,
    QgsMarkerSymbol,
    QgsPalLayerSettings,
    QgsProcessingLayerPostProcessorInterface,
    QgsProject,
    QgsSimpleLineSymbolLayer,
    QgsSingleSymbolRenderer,
    QgsTextFormat,
    QgsVectorLayerSimpleLabeling,
)
from qgis.PyQt.QtCore import QT_TRANSLATE_NOOP
from qgis.PyQt.QtGui import QColor

from .i18n import tr

if TYPE_CHECKING:
    from collections.abc import Callable

    from qgis.core import (
        QgsAbstractVectorLayerLabeling,
        QgsCategorizedSymbolRenderer,
        QgsFeatureRenderer,
        QgsLayerTreeGroup,
        QgsLayerTreeNode,
        QgsMapLayer,
        QgsProcessingContext,
        QgsProcessingFeedback,
        QgsRuleBasedRenderer,
        QgsVectorLayer,
    )

    #: an output's style: the layer's title, its renderer, its labels or None
    Style = tuple[str, Callable[[], QgsFeatureRenderer], Callable[[], QgsAbstractVectorLayerLabeling] | None]


def footprints_renderer() -> QgsSingleSymbolRenderer:
    return QgsSingleSymbolRenderer(
        QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "46,125,50,140", "outline_width": "0.2"})
    )


def stations_renderer() -> QgsSingleSymbolRenderer:
    return QgsSingleSymbolRenderer(
        QgsMarkerSymbol.createSimple(
            {
                "name": "circle",
                "size": "1.6",
                "color": "255,235,59,255",
                "outline_color": "33,33,33,255",
                "outline_width": "0.2",
            }
        )
    )


#: station numbers are drawn from this scale on (1:2,500 and closer): at the scale a whole
#: survey is shown, hundreds of numbers would only crowd the map
LABEL_SCALE = 2500


def stations_labels() -> QgsVectorLayerSimpleLabeling:
    pal = QgsPalLayerSettings()
    pal.fieldName = "seq"
    pal.scaleVisibility = True
    pal.minimumScale = LABEL_SCALE  # "minimum" is the most zoomed-out scale the labels show at
    pal.maximumScale = 0
    fmt = QgsTextFormat()
    fmt.setSize(6)
    fmt.setColor(QColor(33, 33, 33))
    pal.setFormat(fmt)
    return QgsVectorLayerSimpleLabeling(pal)


def lines_renderer() -> QgsSingleSymbolRenderer:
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


def area_renderer() -> QgsSingleSymbolRenderer:
    """The survey area's outline, bold, drawn above the footprints so it stays readable."""
    return QgsSingleSymbolRenderer(
        QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "21,101,192,255", "outline_width": "0.7"})
    )


def no_fly_renderer() -> QgsSingleSymbolRenderer:
    symbol = QgsFillSymbol.createSimple({"color": "0,0,0,0", "outline_color": "198,40,40,255", "outline_width": "0.5"})
    hatch = QgsLinePatternFillSymbolLayer()
    hatch.setLineAngle(45)
    hatch.setDistance(2.0)
    hatch.setSubSymbol(QgsLineSymbol([QgsSimpleLineSymbolLayer(QColor(198, 40, 40), 0.3)]))
    symbol.appendSymbolLayer(hatch)
    return QgsSingleSymbolRenderer(symbol)


def gcps_renderer() -> QgsCategorizedSymbolRenderer:
    """Ground control points red, checkpoints blue: crosses by their role."""
    from qgis.core import QgsCategorizedSymbolRenderer, QgsRendererCategory

    cats = []
    for value, label, colour in (
        ("control", tr("control point"), "214,39,40,255"),
        ("check", tr("checkpoint"), "31,78,156,255"),
    ):
        symbol = QgsMarkerSymbol.createSimple(
            {"name": "cross_fill", "size": "4", "color": colour, "outline_color": "255,255,255,255"}
        )
        cats.append(QgsRendererCategory(value, symbol, label))
    return QgsCategorizedSymbolRenderer("role", cats)


def gcps_labels() -> QgsVectorLayerSimpleLabeling:
    pal = QgsPalLayerSettings()
    pal.fieldName = "id"
    fmt = QgsTextFormat()
    fmt.setSize(7)
    pal.setFormat(fmt)
    return QgsVectorLayerSimpleLabeling(pal)


def gaps_renderer() -> QgsSingleSymbolRenderer:
    return QgsSingleSymbolRenderer(
        QgsFillSymbol.createSimple({"color": "214,39,40,150", "outline_color": "120,20,20,255", "outline_width": "0.4"})
    )


def flown_renderer() -> QgsRuleBasedRenderer:
    """Photo footprints as flown: outlines, the flagged ones filled orange."""
    from qgis.core import QgsRuleBasedRenderer

    root = QgsRuleBasedRenderer.Rule(None)  # type: ignore[arg-type]  # a rule without a symbol: QGIS's stubs want one
    for expr, props, label in (
        (
            "\"faults\" <> ''",
            {"color": "255,165,0,70", "outline_color": "224,128,0,255", "outline_width": "0.3"},
            tr("flagged: too high, tilted or blurred"),
        ),
        ("ELSE", {"color": "0,0,0,0", "outline_color": "46,125,50,140", "outline_width": "0.2"}, tr("usable")),
    ):
        rule = QgsRuleBasedRenderer.Rule(
            QgsFillSymbol.createSimple(props), filterExp=expr if expr != "ELSE" else "", label=label
        )
        if expr == "ELSE":
            rule.setIsElse(True)
        root.appendChild(rule)
    return QgsRuleBasedRenderer(root)


#: The photo check's outputs (flightplan:check_photos), top to bottom: the gaps above the
#: footprints, whose flagged fill would otherwise cover the gaps blamed on them
CHECK_STYLES: dict[str, Style] = {
    "OUTPUT_GAPS": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Gaps"), gaps_renderer, None),
    "OUTPUT_FOOTPRINTS": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Photo footprints as flown"), flown_renderer, None),
}

#: output parameter -> (the layer's title, its renderer, its labels or None), top to bottom:
#: the order they are stacked in the layer tree (the footprints at the bottom, where their
#: hundreds of outlines hide nothing)
STYLES: dict[str, Style] = {
    "OUTPUT_GCPS": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Ground control"), gcps_renderer, gcps_labels),
    "OUTPUT_STATIONS": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Camera stations"), stations_renderer, stations_labels),
    "OUTPUT_LINES": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Flight lines"), lines_renderer, None),
    "OUTPUT_NO_FLY": (QT_TRANSLATE_NOOP("FlightPlanGIS", "No-fly zones"), no_fly_renderer, None),
    "OUTPUT_AREA": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Survey area"), area_renderer, None),
    "OUTPUT_FOOTPRINTS": (QT_TRANSLATE_NOOP("FlightPlanGIS", "Footprints"), footprints_renderer, None),
}
RANK = "flightplan/rank"  # a loaded output's place in that order (a layer custom property)


class Styler(QgsProcessingLayerPostProcessorInterface):
    """Applies one output's style when QGIS loads it, and puts it in its place among the
    run's other outputs."""

    def __init__(
        self,
        renderer: Callable[[], QgsFeatureRenderer],
        labels: Callable[[], QgsAbstractVectorLayerLabeling] | None,
        rank: int,
        run: str,
    ) -> None:
        super().__init__()
        self.renderer, self.labels, self.rank, self.run = renderer, labels, rank, run

    def postProcessLayer(
        self, layer: QgsMapLayer, context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> None:
        layer = cast("QgsVectorLayer", layer)  # the outputs styled are the algorithms' feature sinks
        layer.setRenderer(self.renderer())
        if self.labels is not None:
            layer.setLabeling(self.labels())
            layer.setLabelsEnabled(True)
        layer.setCustomProperty(RANK, f"{self.run}:{self.rank}")
        project = context.project() or QgsProject.instance()
        stack_run(project, self.run)
        layer.triggerRepaint()


def _run_tag(node: QgsLayerTreeNode) -> str:
    """A layer-tree node's "run:rank" tag: the run of this plugin that loaded it, else ''."""
    layer = node.layer() if hasattr(node, "layer") else None
    return str(layer.customProperty(RANK, "")) if layer is not None else ""


def stack_run(project: QgsProject, run: str) -> None:
    """Reorder one run's loaded outputs in their layer-tree group: by rank, where the first of
    them stands (each output is loaded on top of the last, so footprints would hide the rest),
    and as one block above an earlier run's, never inside it (QGIS loads a layer above the one
    selected, which may be in the middle of the last run's outputs)."""
    root = project.layerTreeRoot()
    ours = []
    for node in root.findLayers():
        tag = _run_tag(node)
        if tag.startswith(run + ":"):
            ours.append((int(tag.split(":")[1]), node))
    if not ours:
        return
    parent = cast("QgsLayerTreeGroup", ours[0][1].parent())  # a layer's parent: a group, or the root
    ours = [(r, n) for r, n in ours if n.parent() is parent]
    children = parent.children()
    mine = {id(n) for _, n in ours}
    first = min(children.index(n) for _, n in ours)
    spans: dict[str, list[int]] = {}  # another run's outputs: where they stand among the children
    for i, child in enumerate(children):
        other = _run_tag(child).split(":")[0]
        if other and other != run and id(child) not in mine:
            spans.setdefault(other, []).append(i)
    moved = True
    while moved:  # above every run whose outputs stand both above and below this one's
        moved = False
        for where in spans.values():
            if min(where) < first < max(where):
                first, moved = min(where), True
    for k, (_, node) in enumerate(sorted(ours, key=lambda rn: rn[0])):
        if children.index(node) == first + k:
            continue
        clone = node.clone()
        parent.insertChildNode(first + k, clone)
        parent.removeChildNode(node)
        children = parent.children()


_keep: list[Styler] = []  # the post-processors must outlive the algorithm's run


def style_outputs(
    context: QgsProcessingContext, outputs: dict[str, Any], area_name: str, styles: dict[str, Style] | None = None
) -> None:
    """Name every output that will be loaded after its area, and style it when it is."""
    import uuid

    styles = STYLES if styles is None else styles
    run = uuid.uuid4().hex[:8]
    order = list(styles)
    for key, dest in outputs.items():
        if key not in styles or not isinstance(dest, str) or not context.willLoadLayerOnCompletion(dest):
            continue
        title, renderer, labels = styles[key]
        details = context.layerToLoadOnCompletionDetails(dest)
        details.name = f"{tr(title)} – {area_name}"
        styler = Styler(renderer, labels, order.index(key), run)
        _keep.append(styler)
        details.setPostProcessor(styler)
