"""The Processing provider ``flightplan``."""

from qgis.core import QgsProcessingProvider

from .algorithms import FlightOptionsAlgorithm, GeorefBudgetAlgorithm, PlanSurveyAlgorithm


class FlightplanProvider(QgsProcessingProvider):
    def id(self):
        return "flightplan"

    def name(self):
        return "Flight Plan GIS"

    def longName(self):  # noqa: N802
        return "Flight Plan GIS: photogrammetric UAV survey planning"

    def loadAlgorithms(self):  # noqa: N802
        for alg in (PlanSurveyAlgorithm(), FlightOptionsAlgorithm(), GeorefBudgetAlgorithm()):
            self.addAlgorithm(alg)
