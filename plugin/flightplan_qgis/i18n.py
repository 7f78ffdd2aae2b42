"""The plugin's words in the user's language: ``tr`` for every label and message it writes
(one context, ``FlightPlanGIS``), and the translator loaded from
``i18n/flightplan_qgis_<lang>.qm`` when one is shipped for the user's locale."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterable

    from qgis.PyQt.QtCore import QTranslator

#: the translation context of every string the plugin writes
CONTEXT = "FlightPlanGIS"

I18N = os.path.join(os.path.dirname(__file__), "i18n")


def tr(text: str) -> str:
    """``text`` in the user's language (as it is where no translation is loaded, or outside QGIS)."""
    try:
        from qgis.PyQt.QtCore import QCoreApplication
    except ImportError:  # not inside QGIS (the dependency helpers run in a bare Python too)
        return text
    return QCoreApplication.translate(CONTEXT, text)


def translation_file(locale: object = None) -> str | None:
    """The .qm file for the user's language (QGIS's "locale/userLocale", its first two
    letters), or None when the plugin ships none for it."""
    if locale is None:
        from qgis.core import QgsSettings

        locale = QgsSettings().value("locale/userLocale", "") or ""
    lang = str(locale)[:2].lower()
    path = os.path.join(I18N, f"flightplan_qgis_{lang}.qm")
    return path if lang and os.path.isfile(path) else None


_installed: list[QTranslator] = []  # the translator QGIS holds (it must outlive the call that loaded it)


def install_translator() -> QTranslator | None:
    """Load the user's language once; returns the translator, or None when there is none."""
    if _installed:
        return _installed[0]
    path = translation_file()
    if path is None:
        return None
    from qgis.PyQt.QtCore import QCoreApplication, QTranslator

    translator = QTranslator()
    if not translator.load(path):
        return None
    QCoreApplication.installTranslator(translator)
    _installed.append(translator)
    return translator


def remove_translator() -> None:
    from qgis.PyQt.QtCore import QCoreApplication

    while _installed:
        QCoreApplication.removeTranslator(_installed.pop())


def tr_options(words: Iterable[str]) -> list[str]:
    """A choice list as the dialog shows it (the values stay their places in the list)."""
    return [tr(w) for w in words]
