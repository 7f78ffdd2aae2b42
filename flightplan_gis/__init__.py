"""flightplan_gis: photogrammetric flight planning for UAV surveys.

The method follows Wade (2014), *WADE_flight2014*: footprint, ground pixel size, base,
line spacing, accuracies, speed and shutter time from the camera, lens and height; this
package adds real survey areas (GIS polygons with holes), strips at the best azimuth,
camera stations and the exports that flight software loads.
"""

from .errors import FlightPlanError

__version__ = "0.2.0"

__all__ = ["FlightPlanError", "__version__"]
