"""The plugin's icons and help pages, from its own folder (the ZIP's)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from qgis.PyQt.QtGui import QIcon

HERE = os.path.dirname(__file__)
ICONS = os.path.join(HERE, "icons")
#: the plugin's own icon (metadata.txt's, the toolbar button's)
PLUGIN_ICON = os.path.join(HERE, "icon.svg")
#: the built help pages the ZIP carries, one anchor an algorithm
HELP_PAGE = os.path.join(HERE, "help", "plugin.html")
#: the plugin's README, shipped in the ZIP: the help where the built pages are missing
README = os.path.join(HERE, "README.md")

#: each algorithm's anchor in the help page
ANCHORS = {
    "plan_survey": "plan-survey",
    "plan_corridor": "plan-corridor",
    "flight_options": "survey-options-table",
    "georef_budget": "direct-georeferencing-budget",
    "check_photos": "check-flight-photos",
    "survey_report": "survey-report",
    "install_dependencies": "install-dependencies",
}


def icon_path(name: str) -> str:
    """The SVG of ``name`` (an algorithm's name, or "provider"), else the plugin's own icon."""
    path = os.path.join(ICONS, f"{name}.svg")
    return path if os.path.isfile(path) else PLUGIN_ICON


def icon(name: str | None = None) -> QIcon:
    """The QIcon of ``name`` (see icon_path); without one, the plugin's own."""
    from qgis.PyQt.QtGui import QIcon

    return QIcon(PLUGIN_ICON if name is None else icon_path(name))


def help_url(name: str) -> str:
    """The help of algorithm ``name``: its section of the built help page when the ZIP has
    it, else the README's plugin section."""
    from qgis.PyQt.QtCore import QUrl

    if os.path.isfile(HELP_PAGE) and name in ANCHORS:
        return QUrl.fromLocalFile(HELP_PAGE).toString() + "#" + ANCHORS[name]
    return QUrl.fromLocalFile(README).toString() + "#the-qgis-plugin"
