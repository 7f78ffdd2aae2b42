"""The plugin object QGIS loads: it registers the Processing provider."""

from qgis.core import Qgis, QgsApplication, QgsMessageLog

from . import deps


class FlightplanPlugin:
    def __init__(self, iface):
        self.iface = iface
        self.provider = None

    def initProcessing(self):  # noqa: N802 - QGIS's name
        lacking = deps.missing()
        if lacking:
            msg = deps.install_hint(lacking)
            QgsMessageLog.logMessage(msg, "Flight Plan GIS", Qgis.Warning)
            if self.iface is not None:
                self.iface.messageBar().pushWarning("Flight Plan GIS", msg)
            return
        from .provider import FlightplanProvider

        self.provider = FlightplanProvider()
        QgsApplication.processingRegistry().addProvider(self.provider)

    def initGui(self):  # noqa: N802
        self.initProcessing()

    def unload(self):
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
