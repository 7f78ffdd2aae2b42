"""A test harness plugin: ``flightplan_tests:pytest`` runs pytest inside the QGIS executable
that loaded it (``qgis_process.bin``), so the plugin's tests run in QGIS's own process, with
its GEOS, PROJ and GDAL loaded the way QGIS loads them. Installed into a fresh test profile
by scripts/qgis-tests.sh; never part of the plugin ZIP."""


class _Plugin:
    def __init__(self, iface):
        self.provider = None

    def initProcessing(self):
        from qgis.core import QgsApplication

        from .provider import Provider

        self.provider = Provider()
        QgsApplication.processingRegistry().addProvider(self.provider)

    def initGui(self):
        self.initProcessing()

    def unload(self):
        from qgis.core import QgsApplication

        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)


def classFactory(iface):
    return _Plugin(iface)
