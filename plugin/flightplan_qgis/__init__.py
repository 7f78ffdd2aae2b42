"""QGIS plugin: Processing algorithms over the flightplan_gis library.

The library is carried inside the plugin (``lib/``) when installed from the ZIP; an
installed copy of flightplan_gis is used otherwise.
"""

import os
import sys

_LIB = os.path.join(os.path.dirname(__file__), "lib")
if os.path.isdir(_LIB) and _LIB not in sys.path:
    sys.path.insert(0, _LIB)


def classFactory(iface):
    from .plugin import FlightplanPlugin

    return FlightplanPlugin(iface)
