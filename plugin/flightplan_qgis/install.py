"""The ``flightplan:install_dependencies`` algorithm: the packages QGIS lacks, into the
profile's private folder, and every other algorithm registered at once."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsApplication,
    QgsProcessingAlgorithm,
    QgsProcessingException,
    QgsProcessingOutputString,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterFile,
)

from . import deps, resources
from .compat import FOLDER, NO_THREADING
from .i18n import tr

if TYPE_CHECKING:
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback
    from qgis.PyQt.QtGui import QIcon


class InstallDependenciesAlgorithm(QgsProcessingAlgorithm):
    # the parameters' and outputs' names (saved models and scripts keep them)
    FOLDER = "FOLDER"
    KML = "KML"
    PHOTO_CHECK = "PHOTO_CHECK"
    WHEELS = "WHEELS"

    def name(self) -> str:
        return "install_dependencies"

    def displayName(self) -> str:
        return tr("Install dependencies")

    def group(self) -> str:
        return tr("Set-up")

    def groupId(self) -> str:
        return "setup"

    def shortHelpString(self) -> str:
        return tr(
            "Installs the Python packages Flight Plan GIS needs and QGIS lacks (shapely 2, simplekml for KML "
            "mission files, defusedxml and Pillow for the photo check) into a folder of your QGIS profile: "
            "nothing of QGIS's is replaced, numpy is never installed. It uses pip where QGIS's Python has it, "
            "and otherwise installs the wheels itself, from the package index over QGIS's network settings. "
            "Offline, give a folder of wheels downloaded elsewhere; a failed run's message gives the command."
        )

    def createInstance(self) -> InstallDependenciesAlgorithm:
        return type(self)()

    def flags(self) -> QgsProcessingAlgorithm.Flags:
        # on QGIS's main thread: it re-registers the provider's algorithms, which the
        # Processing toolbox shows, and QGIS's GUI objects live on that thread
        return super().flags() | NO_THREADING

    def helpUrl(self) -> str:
        return resources.help_url(self.name())

    def icon(self) -> QIcon:
        return resources.icon(self.name())

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        wheels = QgsProcessingParameterFile(
            self.WHEELS,
            tr("Folder of downloaded wheels (offline install)"),
            behavior=FOLDER,
            optional=True,
        )
        wheels.setHelp(
            tr(
                "A folder of wheel files (.whl) downloaded on a machine with internet, for an offline "
                "install; leave it empty to install from the package index (PyPI). The log of a failed online "
                "run prints the download command."
            )
        )
        kml = QgsProcessingParameterBoolean(self.KML, tr("Also simplekml (KML and KMZ mission files)"), True)
        kml.setHelp(tr("simplekml is needed only to write KML and KMZ files from the plugin's mission folder."))
        photo = QgsProcessingParameterBoolean(
            self.PHOTO_CHECK, tr("Also defusedxml and Pillow (the photo check)"), True
        )
        photo.setHelp(
            tr(
                "defusedxml reads DJI's XMP safely and Pillow the EXIF, for 'Check flight photos'; QGIS "
                "usually has Pillow already."
            )
        )
        self.addParameter(wheels)
        self.addParameter(kml)
        self.addParameter(photo)
        self.addOutput(QgsProcessingOutputString(self.FOLDER, tr("Package folder")))

    def processAlgorithm(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        wheels = self.parameterAsFile(parameters, self.WHEELS, context) or None
        names = list(deps.REQUIRED) + (["simplekml"] if self.parameterAsBool(parameters, self.KML, context) else [])
        if self.parameterAsBool(parameters, self.PHOTO_CHECK, context):
            names += list(deps.PHOTO_CHECK)
        wanted = [deps.PACKAGES[n][0] for n in names if not deps._usable(n)]
        if not wanted:
            feedback.pushInfo(tr("Every package is there already."))
        else:
            try:
                how = deps.install(wanted, wheels, log=feedback.pushInfo)
                feedback.pushInfo(
                    tr("Installed with pip") if how == "pip" else tr("Installed with the plugin's own wheel installer")
                )
            except RuntimeError as exc:
                raise QgsProcessingException(str(exc)) from None
        still = deps.missing()
        if still:
            raise QgsProcessingException(
                tr("still missing after the install: {packages}; {hint}").format(
                    packages=", ".join(still), hint=deps.offline_hint(still)
                )
            )
        provider = QgsApplication.processingRegistry().providerById("flightplan")
        if provider is not None:
            provider.refreshAlgorithms()  # every algorithm, without restarting QGIS
        return {self.FOLDER: deps.target_dir()}
