"""The plugin object QGIS loads: it registers the Processing provider, and says (with a
button) when the packages must be installed first."""

from __future__ import annotations

from typing import TYPE_CHECKING

from qgis.core import Qgis, QgsApplication, QgsMessageLog
from qgis.PyQt.QtCore import QT_TRANSLATE_NOOP

from . import deps, i18n, resources
from .i18n import tr

if TYPE_CHECKING:
    from qgis.gui import QgisInterface, QgsMessageBarItem

    from .compat import QAction
    from .provider import FlightplanProvider

#: the Plugins menu's entry (translated when it is added)
MENU = QT_TRANSLATE_NOOP("FlightPlanGIS", "&Flight Plan GIS")


class FlightplanPlugin:
    def __init__(self, iface: QgisInterface | None) -> None:
        self.iface = iface
        self.provider: FlightplanProvider | None = None
        self.action: QAction | None = None
        #: the message bar's "needs packages" item, while they are missing
        self._message: QgsMessageBarItem | None = None

    def initProcessing(self) -> None:
        from .provider import FlightplanProvider

        i18n.install_translator()  # before the first label is made
        deps.add_to_path()
        self.provider = FlightplanProvider()
        QgsApplication.processingRegistry().addProvider(self.provider)
        # once the packages are installed (the provider reloads its algorithms), the message goes
        self.provider.algorithmsLoaded.connect(self._dependencies_met)
        lacking = deps.missing()
        if lacking:
            msg = deps.install_hint(lacking)
            QgsMessageLog.logMessage(msg, "Flight Plan GIS", Qgis.MessageLevel.Warning)
            if self.iface is not None:
                self._offer_install(self.iface, msg)

    def _offer_install(self, iface: QgisInterface, msg: str) -> None:
        from qgis.PyQt.QtWidgets import QPushButton

        bar = iface.messageBar()
        item = bar.createMessage(tr("Flight Plan GIS"), msg)
        button = QPushButton(tr("Install dependencies"))

        def run() -> None:
            import processing

            processing.execAlgorithmDialog("flightplan:install_dependencies")

        button.clicked.connect(run)
        item.layout().addWidget(button)
        bar.pushWidget(item, Qgis.MessageLevel.Warning)
        self._message = item

    def _dependencies_met(self) -> None:
        """The "needs packages" message taken down once nothing is missing (the install
        algorithm runs on QGIS's main thread, where the message bar lives)."""
        if self._message is None or deps.missing() or self.iface is None:
            return
        import contextlib

        with contextlib.suppress(RuntimeError):  # the user closed it already: its C++ object is gone
            self.iface.messageBar().popWidget(self._message)
        self._message = None

    def initGui(self) -> None:
        """The provider, and a Plugins-menu entry and a toolbar button that open the plan dialog."""
        i18n.install_translator()
        self.initProcessing()
        if self.iface is None:
            return
        from .compat import QAction

        self.action = QAction(resources.icon(), tr("Plan a survey…"), self.iface.mainWindow())
        self.action.triggered.connect(self.open_plan_dialog)
        self.iface.addPluginToMenu(tr(MENU), self.action)
        self.iface.addToolBarIcon(self.action)

    def open_plan_dialog(self) -> None:
        import processing

        name = "flightplan:plan_survey" if not deps.missing() else "flightplan:install_dependencies"
        processing.execAlgorithmDialog(name)

    def unload(self) -> None:
        if self.action is not None and self.iface is not None:
            self.iface.removePluginMenu(tr(MENU), self.action)
            self.iface.removeToolBarIcon(self.action)
            self.action = None
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
        i18n.remove_translator()
