"""The ``flightplan:install_dependencies`` algorithm: the packages QGIS lacks, into the
profile's private folder, and every other algorithm registered at once."""

from qgis.core import (
    QgsApplication,
    QgsProcessingAlgorithm,
    QgsProcessingException,
    QgsProcessingOutputString,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterFile,
)

from . import deps


class InstallDependenciesAlgorithm(QgsProcessingAlgorithm):
    def name(self):
        return "install_dependencies"

    def displayName(self):  # noqa: N802
        return "Install dependencies"

    def group(self):
        return "Set-up"

    def groupId(self):  # noqa: N802
        return "setup"

    def shortHelpString(self):  # noqa: N802
        return (
            "Installs the Python packages Flight Plan GIS needs and QGIS lacks (shapely 2, and simplekml for KML "
            "mission files) into a folder of your QGIS profile, with QGIS's own Python and pip's --target: "
            "nothing of QGIS's is replaced, numpy is never installed. Offline, give a folder of wheels "
            "downloaded elsewhere; the log prints the command for that."
        )

    def createInstance(self):  # noqa: N802
        return type(self)()

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            "WHEELS", "Folder of downloaded wheels (offline; leave empty to use PyPI)",
            behavior=QgsProcessingParameterFile.Folder, optional=True))
        self.addParameter(QgsProcessingParameterBoolean("KML", "Also simplekml (KML and KMZ mission files)", True))
        self.addOutput(QgsProcessingOutputString("FOLDER", "Package folder"))

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        wheels = self.parameterAsFile(parameters, "WHEELS", context) or None
        names = list(deps.REQUIRED) + (["simplekml"] if self.parameterAsBool(parameters, "KML", context) else [])
        wanted = [deps.PACKAGES[n][0] for n in names if not deps._usable(n)]
        if not wanted:
            feedback.pushInfo("Every package is there already.")
        else:
            try:
                deps.install(wanted, wheels, log=feedback.pushInfo)
            except RuntimeError as exc:
                raise QgsProcessingException(str(exc)) from None
        still = deps.missing()
        if still:
            raise QgsProcessingException("still missing after the install: " + ", ".join(still) + "; "
                                         + deps.offline_commands(still))
        provider = QgsApplication.processingRegistry().providerById("flightplan")
        if provider is not None:
            provider.refreshAlgorithms()  # every algorithm, without restarting QGIS
        return {"FOLDER": deps.target_dir()}
