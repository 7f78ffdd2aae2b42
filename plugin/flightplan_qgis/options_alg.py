"""*Flight options* (``flightplan:flight_options``): the WADE options table."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
)

from .base import BaseAlgorithm, camera_names
from .compat import NUMBER_DOUBLE, NUMBER_INTEGER, TYPE_VECTOR_ANY, TYPE_VECTOR_POLYGON, WKB_NO_GEOMETRY
from .qgis_io import Sinks

if TYPE_CHECKING:
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback


class FlightOptionsAlgorithm(BaseAlgorithm):
    # the parameters' and outputs' names (saved models and scripts keep them)
    COUNT = "COUNT"
    MIN_HEIGHT_M = "MIN_HEIGHT_M"
    OUTPUT = "OUTPUT"
    STEP_M = "STEP_M"

    def name(self) -> str:
        return "flight_options"

    def displayName(self) -> str:
        return self.tr("Flight options table (WADE_flight2014)")

    def shortHelpString(self) -> str:
        return self.tr(
            "The WADE_flight2014 options table for the layer's area: eight flying heights side by side with "
            "GSD, footprint, base, strips, images, accuracies, speed, shutter and flight time."
        )

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        self._cameras = camera_names()
        self.addParameter(
            QgsProcessingParameterFeatureSource(self.INPUT, self.tr("Survey area (polygons)"), [TYPE_VECTOR_POLYGON])
        )
        self._imaging_params()
        self.addParameter(
            QgsProcessingParameterNumber(
                self.MIN_HEIGHT_M, self.tr("Lowest flying height (m)"), NUMBER_DOUBLE, 20.0, minValue=0.1
            )
        )
        self.addParameter(
            QgsProcessingParameterNumber(self.STEP_M, self.tr("Height step (m)"), NUMBER_DOUBLE, 5.0, minValue=0.1)
        )
        self.addParameter(
            QgsProcessingParameterNumber(
                self.COUNT, self.tr("Number of heights"), NUMBER_INTEGER, 8, minValue=1, maxValue=100
            )
        )
        self.addParameter(QgsProcessingParameterFeatureSink(self.OUTPUT, self.tr("Options table"), TYPE_VECTOR_ANY))
        self.addParameter(
            QgsProcessingParameterFileDestination(
                self.OUTPUT_HTML,
                self.tr("Options table (HTML)"),
                self.tr("HTML files (*.html)"),
                optional=True,
                createByDefault=False,
            )
        )

    def _process(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        import numpy as np

        from flightplan_gis.atomic import atomic_write_text
        from flightplan_gis.export.layers import Layer
        from flightplan_gis.options import to_html
        from flightplan_gis.plan import area_options

        area = self._area(parameters, context, feedback)
        setup = self._setup(parameters, context)
        table = area_options(
            area,
            setup,
            self.parameterAsDouble(parameters, self.MIN_HEIGHT_M, context),
            self.parameterAsDouble(parameters, self.STEP_M, context),
            self.parameterAsInt(parameters, self.COUNT, context),
        )
        rows = list(table.rows)
        columns = {k: np.array([r[k] for r in rows]) for k in rows[0]}
        sinks = Sinks(self, parameters, context, QgsCoordinateReferenceSystem(), feedback)
        table_layer = Layer("options", columns, None, None, None, "the options table")
        out = {self.OUTPUT: sinks.write(self.OUTPUT, table_layer, WKB_NO_GEOMETRY)}
        if parameters.get(self.OUTPUT_HTML) not in (None, ""):
            path = self.parameterAsFileOutput(parameters, self.OUTPUT_HTML, context)
            atomic_write_text(path, to_html(table, self.tr("Flight options: {area}").format(area=area.name)))
            out[self.OUTPUT_HTML] = path
        return out
