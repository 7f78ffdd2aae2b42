"""*Plan corridor survey* (``flightplan:plan_corridor``): a line layer and a width."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsProcessingException,
    QgsProcessingParameterFeatureSource,
)
from qgis.PyQt.QtCore import QT_TRANSLATE_NOOP

from .base import field_parameter, param_name, safe_name, source_name
from .compat import TYPE_VECTOR_LINE
from .plan_alg import PlanSurveyAlgorithm
from .qgis_io import source_to_wgs84

if TYPE_CHECKING:
    from qgis.core import QgsFeedback, QgsProcessingContext

    from flightplan_gis.area import SurveyArea


class PlanCorridorAlgorithm(PlanSurveyAlgorithm):
    """'Plan survey' along a centreline: a line layer and a width (flightplan_gis.corridor)."""

    # the parameters' and outputs' names (saved models and scripts keep them)
    CORRIDOR_WIDTH_M = param_name("corridor_width_m")

    corridor = True
    own_help = {
        PlanSurveyAlgorithm.INPUT: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The corridor's centreline: one line in any CRS (pieces that meet end to end are "
            "joined); selected features only, when any are selected.",
        )
    }

    def name(self) -> str:
        return "plan_corridor"

    def displayName(self) -> str:
        return self.tr("Plan corridor survey")

    def shortHelpString(self) -> str:
        return self.tr(
            "Plans a corridor survey (a road, river, pipeline or power line) from its centreline and a width: "
            "the corridor is shared between the centreline's straight legs, each flown with strips parallel to "
            "it, the offset lines in order, and the overlap promise kept on each leg's share through every bend. "
            "The outputs are those of 'Plan survey'.\n\n"
            "Example: a 2.3 km road centreline and a width of 80 m with a Mavic 3 Enterprise at 80 m gives "
            "2 offset lines of 210 camera stations."
        )

    def _area_inputs(self) -> None:
        self.addParameter(
            QgsProcessingParameterFeatureSource(
                self.INPUT, self.tr("Corridor centreline (one line)"), [TYPE_VECTOR_LINE]
            )
        )
        self.addParameter(field_parameter("corridor_width_m", 60.0))

    def _area(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsFeedback | None
    ) -> SurveyArea:
        import shapely

        from flightplan_gis.corridor import corridor_area

        source = self.parameterAsSource(parameters, self.INPUT, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.INPUT))
        geom = source_to_wgs84(source, context, feedback, kind="line")
        name = source_name(source, "corridor", geom)
        line = shapely.line_merge(geom)
        if line.geom_type != "LineString":
            raise QgsProcessingException(
                self.tr(
                    "the centreline is {count} separate lines; a corridor follows one: join them, or select one"
                ).format(count=len(shapely.get_parts(line)))
            )
        width = self.parameterAsDouble(parameters, self.CORRIDOR_WIDTH_M, context)
        area, self._corridor = corridor_area(line, width, safe_name(name))
        return area
