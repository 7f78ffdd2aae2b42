"""QGIS plugin: Processing algorithms over the flightplan_gis library.

The library is carried inside the plugin (``lib/``) when installed from the ZIP; an
installed copy of flightplan_gis is used otherwise.
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from qgis.gui import QgisInterface

    from .plugin import FlightplanPlugin

_LIB = os.path.join(os.path.dirname(__file__), "lib")
if os.path.isdir(_LIB) and _LIB not in sys.path:
    sys.path.insert(0, _LIB)


#: The library needs Python 3.11 (tomllib, enum.StrEnum); QGIS builds with an older Python
#: (QGIS 3.22 on Debian 11 has 3.9) get a plugin that says so, not an ImportError.
MIN_PYTHON = (3, 11)


def _tr(text: str) -> str:
    """The plugin's translation (its i18n module is plain Python, for any QGIS's Python)."""
    try:
        from .i18n import tr
    except ImportError:  # this file loaded on its own, outside its package
        return text
    return tr(text)


class PythonTooOld:
    """The plugin on a QGIS whose Python is older than ``MIN_PYTHON``: it loads, says why it
    cannot run in QGIS's message bar and log, and adds nothing."""

    def __init__(self, iface: QgisInterface | None) -> None:
        self.iface = iface

    @property
    def message(self) -> str:
        have = ".".join(map(str, sys.version_info[:3]))
        need = ".".join(map(str, MIN_PYTHON))
        return _tr(
            "Flight planner needs Python {need} or newer; this QGIS runs Python {have}. "
            "Install a QGIS built with a newer Python (QGIS 3.28 or later on most systems)."
        ).format(need=need, have=have)

    def initGui(self) -> None:
        try:
            from qgis.core import Qgis, QgsMessageLog

            QgsMessageLog.logMessage(self.message, "Flight planner", Qgis.MessageLevel.Critical)
            if self.iface is not None:  # qgis_process has no desktop
                self.iface.messageBar().pushMessage(
                    _tr("Flight planner"), self.message, level=Qgis.MessageLevel.Critical
                )
        except Exception:  # a message only: never break QGIS's start-up
            pass

    def unload(self) -> None:
        pass


def classFactory(iface: QgisInterface | None) -> PythonTooOld | FlightplanPlugin:
    if sys.version_info < MIN_PYTHON:
        return PythonTooOld(iface)
    from .plugin import FlightplanPlugin

    return FlightplanPlugin(iface)
