"""QGIS's layers in and out: a feature source to the library's lon/lat geometry (WKB), the
library's arrays to a sink in one addFeatures."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsCoordinateReferenceSystem,
    QgsCoordinateTransform,
    QgsFeature,
    QgsFeatureRequest,
    QgsFeatureSink,
    QgsField,
    QgsFields,
    QgsGeometry,
    QgsProcessingException,
    QgsProcessingFeatureSource,
    QgsUnitTypes,
    QgsWkbTypes,
)

from .compat import DISTANCE_METRES, FIELD_DOUBLE, FIELD_INT, FIELD_STRING, SKIP_GEOMETRY_CHECKS, WKB_NO_GEOMETRY
from .i18n import tr

if TYPE_CHECKING:
    from qgis.core import QgsFeatureSource, QgsFeedback, QgsProcessingAlgorithm, QgsProcessingContext
    from shapely.geometry.base import BaseGeometry

    from flightplan_gis.export.layers import Layer

WGS84 = QgsCoordinateReferenceSystem("EPSG:4326")


def source_to_wgs84(
    source: QgsFeatureSource,
    context: QgsProcessingContext,
    feedback: QgsFeedback | None = None,
    kind: str = "polygon",
) -> BaseGeometry:
    """A feature source's geometries (``kind`` for the message) as one shapely geometry in
    EPSG:4326 (via WKB)."""
    import shapely

    crs = source.sourceCrs()
    xform = QgsCoordinateTransform(crs, WGS84, context.transformContext())
    step = _densify_step(crs)
    geoms = []
    # the library says what is wrong with an invalid polygon; QGIS 3.22's own validity check
    # of a processing source can crash QGIS on the next run, so it is skipped here
    if isinstance(source, QgsProcessingFeatureSource):
        features = source.getFeatures(QgsFeatureRequest(), SKIP_GEOMETRY_CHECKS)
    else:
        features = source.getFeatures()
    for feat in features:
        if feedback is not None and feedback.isCanceled():
            from flightplan_gis.errors import Cancelled

            raise Cancelled(tr("cancelled while reading the layer"))
        g = QgsGeometry(feat.geometry())
        if g.isNull() or g.isEmpty():
            continue
        if step:  # an edge is straight in the layer's CRS: it keeps its course in lon/lat
            g = g.densifyByDistance(step)
        g.transform(xform)
        geoms.append(shapely.from_wkb(bytes(g.asWkb())))
    if not geoms:
        raise QgsProcessingException(
            tr("the input layer has no {kind} features (or none are selected)").format(kind=tr(kind))
        )
    return shapely.union_all(geoms) if len(geoms) > 1 else geoms[0]


def _densify_step(crs: QgsCoordinateReferenceSystem) -> float | None:
    """The spacing, in the layer's units, at which a projected layer's edges are densified
    before they are taken to lon/lat (the library's ``SOURCE_DENSIFY_M`` for files); None
    for a geographic layer."""
    from flightplan_gis.area_files import SOURCE_DENSIFY_M

    if not crs.isValid() or crs.isGeographic():
        return None
    k = QgsUnitTypes.fromUnitToUnitFactor(crs.mapUnits(), DISTANCE_METRES) or 1.0
    return SOURCE_DENSIFY_M / k


class Sinks:
    """Where one run writes the library's layers: the algorithm's feature sinks for its
    parameters, in one CRS (the layers' UTM geometry turned into it by ``xform`` where the
    output CRS is another), checking ``feedback`` for a cancel."""

    def __init__(
        self,
        alg: QgsProcessingAlgorithm,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        crs: QgsCoordinateReferenceSystem,
        feedback: QgsFeedback | None = None,
        xform: QgsCoordinateTransform | None = None,
    ) -> None:
        self.alg, self.parameters, self.context = alg, parameters, context
        self.crs, self.feedback, self.xform = crs, feedback, xform

    def write(self, name: str, layer: Layer, wkb_type: QgsWkbTypes.Type) -> str:
        """One of the library's layers (flightplan_gis.export.layers: numpy columns and
        shapely geometries, no geopandas) into the sink of parameter ``name``, in one
        addFeatures call; the sink's destination."""
        return _write_sink(self, name, layer, wkb_type)


def _write_sink(sinks: Sinks, name: str, layer: Layer, wkb_type: QgsWkbTypes.Type) -> str:
    alg, parameters, context = sinks.alg, sinks.parameters, sinks.context
    crs, feedback, xform = sinks.crs, sinks.feedback, sinks.xform
    import shapely

    geo = layer.geometry is not None and wkb_type != WKB_NO_GEOMETRY
    fields = QgsFields()
    for col, values in layer.columns.items():
        kind = values.dtype.kind
        qtype = FIELD_INT if kind in "iu" else FIELD_DOUBLE if kind == "f" else FIELD_STRING
        fields.append(QgsField(col, qtype))
    sink, dest = alg.parameterAsSink(parameters, name, context, fields, wkb_type, crs)
    if sink is None:
        raise QgsProcessingException(alg.invalidSinkError(parameters, name))
    wkbs = shapely.to_wkb(layer.geometry, output_dimension=3) if geo else None
    multi = geo and QgsWkbTypes.isMultiType(wkb_type)
    rows = zip(*(v.tolist() for v in layer.columns.values()))
    features = []
    for i, attrs in enumerate(rows):
        if feedback is not None and i % 10000 == 0 and feedback.isCanceled():
            from flightplan_gis.errors import Cancelled

            raise Cancelled(tr("cancelled while writing the outputs"))
        f = QgsFeature(fields)
        if wkbs is not None:  # geo
            g = QgsGeometry()
            g.fromWkb(wkbs[i])
            if xform is not None:
                g.transform(xform)
            if multi:
                g.convertToMultiType()
            f.setGeometry(g)
        f.setAttributes(list(attrs))
        features.append(f)
    sink.addFeatures(features, QgsFeatureSink.Flag.FastInsert)
    return dest
