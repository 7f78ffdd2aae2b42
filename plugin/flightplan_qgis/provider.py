"""The Processing provider ``flightplan``: every algorithm when the packages are there,
else only ``install_dependencies``."""

from qgis.core import QgsProcessingProvider

from . import deps
from .install import InstallDependenciesAlgorithm


class FlightplanProvider(QgsProcessingProvider):
    def id(self):
        return "flightplan"

    def name(self):
        return "Flight Plan GIS"

    def longName(self):
        return "Flight Plan GIS: photogrammetric UAV survey planning"

    def loadAlgorithms(self):
        self.addAlgorithm(InstallDependenciesAlgorithm())
        if deps.missing():
            return
        from .check_alg import CheckPhotosAlgorithm
        from .corridor_alg import PlanCorridorAlgorithm
        from .georef_alg import GeorefBudgetAlgorithm
        from .options_alg import FlightOptionsAlgorithm
        from .plan_alg import PlanSurveyAlgorithm
        from .report_alg import SurveyReportAlgorithm

        for alg in (
            PlanSurveyAlgorithm(),
            PlanCorridorAlgorithm(),
            SurveyReportAlgorithm(),
            FlightOptionsAlgorithm(),
            GeorefBudgetAlgorithm(),
            CheckPhotosAlgorithm(),
        ):
            self.addAlgorithm(alg)
