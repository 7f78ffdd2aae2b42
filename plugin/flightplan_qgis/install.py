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
            "Installs the Python packages Flight Plan GIS needs and QGIS lacks (shapely 2, simplekml for KML "
            "mission files, defusedxml and Pillow for the photo check) into a folder of your QGIS profile, with QGIS's own Python and pip's --target: "
            "nothing of QGIS's is replaced, numpy is never installed. Offline, give a folder of wheels "
            "downloaded elsewhere; the log prints the command for that."
        )

    def createInstance(self):  # noqa: N802
        return type(self)()

    def helpUrl(self):  # noqa: N802
        import os

        from qgis.PyQt.QtCore import QUrl

        return QUrl.fromLocalFile(os.path.join(os.path.dirname(__file__), "README.md")).toString() + "#the-qgis-plugin"

    def initAlgorithm(self, config=None):  # noqa: N802
        wheels = QgsProcessingParameterFile(
            "WHEELS", "Folder of downloaded wheels (offline; leave empty to use PyPI)",
            behavior=QgsProcessingParameterFile.Folder, optional=True)
        wheels.setHelp("A folder of wheel files (.whl) downloaded on a machine with internet, for an offline "
                       "install; the log of a failed online run prints the download command.")
        kml = QgsProcessingParameterBoolean("KML", "Also simplekml (KML and KMZ mission files)", True)
        kml.setHelp("simplekml is needed only to write KML and KMZ files from the plugin's mission folder.")
        photo = QgsProcessingParameterBoolean("PHOTO_CHECK", "Also defusedxml and Pillow (the photo check)", True)
        photo.setHelp("defusedxml reads DJI's XMP safely and Pillow the EXIF, for 'Check flight photos'; QGIS "
                      "usually has Pillow already.")
        self.addParameter(wheels)
        self.addParameter(kml)
        self.addParameter(photo)
        self.addOutput(QgsProcessingOutputString("FOLDER", "Package folder"))

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        wheels = self.parameterAsFile(parameters, "WHEELS", context) or None
        names = list(deps.REQUIRED) + (["simplekml"] if self.parameterAsBool(parameters, "KML", context) else [])
        if self.parameterAsBool(parameters, "PHOTO_CHECK", context):
            names += list(deps.PHOTO_CHECK)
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
