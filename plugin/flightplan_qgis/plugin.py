"""The plugin object QGIS loads: it registers the Processing provider, and says (with a
button) when the packages must be installed first."""

from qgis.core import Qgis, QgsApplication, QgsMessageLog

from . import deps


class FlightplanPlugin:
    def __init__(self, iface):
        self.iface = iface
        self.provider = None

    def initProcessing(self):  # noqa: N802 - QGIS's name
        from .provider import FlightplanProvider

        deps.add_to_path()
        self.provider = FlightplanProvider()
        QgsApplication.processingRegistry().addProvider(self.provider)
        lacking = deps.missing()
        if lacking:
            msg = deps.install_hint(lacking)
            QgsMessageLog.logMessage(msg, "Flight Plan GIS", Qgis.Warning)
            if self.iface is not None:
                self._offer_install(msg)

    def _offer_install(self, msg):
        from qgis.PyQt.QtWidgets import QPushButton

        bar = self.iface.messageBar()
        item = bar.createMessage("Flight Plan GIS", msg)
        button = QPushButton("Install dependencies")

        def run():
            import processing

            processing.execAlgorithmDialog("flightplan:install_dependencies")

        button.clicked.connect(run)
        item.layout().addWidget(button)
        bar.pushWidget(item, Qgis.Warning)

    def initGui(self):  # noqa: N802
        self.initProcessing()

    def unload(self):
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
