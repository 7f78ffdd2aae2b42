"""The Processing provider ``flightplan``: every algorithm when the packages are there,
else only ``install_dependencies``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsProcessingAlgorithm,
    QgsProcessingException,
    QgsProcessingProvider,
)

from . import deps, resources
from .i18n import tr
from .install import InstallDependenciesAlgorithm

if TYPE_CHECKING:
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback
    from qgis.PyQt.QtGui import QIcon


class FlightplanProvider(QgsProcessingProvider):
    def id(self) -> str:
        return "flightplan"

    def name(self) -> str:
        return tr("Flight Plan GIS")

    def longName(self) -> str:
        return tr("Flight Plan GIS: photogrammetric UAV survey planning")

    def icon(self) -> QIcon:
        return resources.icon("provider")

    def loadAlgorithms(self) -> None:
        self.addAlgorithm(InstallDependenciesAlgorithm())
        if deps.missing():
            # each algorithm stands in the toolbox and answers ``qgis_process run`` with what to
            # install, rather than "Algorithm not found"
            for name, title in ALGORITHMS:
                self.addAlgorithm(NeedsDependencies(name, title))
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


#: The algorithms the provider offers once the packages are there: (name, title), the titles
#: as each algorithm's displayName() has them (translated when shown).
ALGORITHMS = (
    ("plan_survey", "Plan survey"),
    ("plan_corridor", "Plan corridor survey"),
    ("survey_report", "Survey report"),
    ("flight_options", "Flight options table (WADE_flight2014)"),
    ("georef_budget", "Direct georeferencing budget"),
    ("check_photos", "Check flight photos"),
)


class NeedsDependencies(QgsProcessingAlgorithm):
    """An algorithm whose packages are not installed yet: its help and its run say which and
    how to install them."""

    def __init__(self, name: str, title: str) -> None:
        super().__init__()
        self._name, self._title = name, title

    def createInstance(self) -> NeedsDependencies:
        return NeedsDependencies(self._name, self._title)

    def name(self) -> str:
        return self._name

    def displayName(self) -> str:
        return tr("{title} (install dependencies first)").format(title=tr(self._title))

    def shortHelpString(self) -> str:
        return deps.install_hint(deps.missing())

    def icon(self) -> QIcon:
        return resources.icon(self._name)

    def helpUrl(self) -> str:
        return resources.help_url(self._name)

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        pass

    def processAlgorithm(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        raise QgsProcessingException(deps.install_hint(deps.missing()))
