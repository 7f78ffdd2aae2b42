"""*Survey report* (``flightplan:survey_report``): the plan's HTML and PDF report."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsProcessingException,
    QgsProcessingParameterFolderDestination,
)

from .base import camera_names, cancellable, in_dialog_words
from .plan_alg import PlanSurveyAlgorithm

if TYPE_CHECKING:
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback


class SurveyReportAlgorithm(PlanSurveyAlgorithm):
    """The survey report (HTML and PDF) of the plan the dialog describes."""

    def name(self) -> str:
        return "survey_report"

    def displayName(self) -> str:
        return self.tr("Survey report")

    def shortHelpString(self) -> str:
        return self.tr(
            "Plans the survey as 'Plan survey' does and writes its report: map, summary, options table, "
            "camera settings, georeferencing budget and assumptions, as HTML and PDF (needs matplotlib)."
        )

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        self._cameras = camera_names()
        self._plan_inputs()
        self.addParameter(QgsProcessingParameterFolderDestination(self.OUTPUT_REPORT_DIR, self.tr("Report folder")))

    def _process(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise QgsProcessingException(self.tr("the survey report needs matplotlib in QGIS's Python")) from None
        from flightplan_gis.plan import plan_survey
        from flightplan_gis.report import write_report

        area = self._area(parameters, context, feedback)
        setup = self._setup(parameters, context)
        plan = plan_survey(
            area,
            setup,
            self._settings(parameters, context, feedback, area, setup),
            cancelled=feedback.isCanceled,
        )
        for w in plan.warnings:
            feedback.pushWarning(in_dialog_words(w))
        folder = self.parameterAsString(parameters, self.OUTPUT_REPORT_DIR, context)
        with cancellable(feedback):
            files = write_report(plan, folder)
        for f in files:  # the whole path (QGIS 3.22's feedback has no formatted messages for a link)
            feedback.pushInfo(self.tr("Wrote {file}").format(file=f.resolve()))
        if _in_temporary_folder(folder):
            feedback.pushWarning(
                self.tr(
                    "The report is in QGIS's temporary folder ({folder}), which QGIS deletes when it closes: choose a "
                    "'Report folder' to keep it"
                ).format(folder=folder)
            )
        return {self.OUTPUT_REPORT_DIR: folder}


def _in_temporary_folder(folder: str) -> bool:
    """Whether ``folder`` lies in QGIS's processing temporary folder (deleted on exit)."""
    from pathlib import Path

    from qgis.core import QgsProcessingUtils

    try:
        temp = Path(QgsProcessingUtils.tempFolder()).resolve()
        return Path(folder).resolve().is_relative_to(temp)
    except (OSError, ValueError):
        return False
