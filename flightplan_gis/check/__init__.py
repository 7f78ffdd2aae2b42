"""After the flight: the photos as flown against the overlap promise.

Each photo's footprint is its image border projected through the camera's attitude (see
:mod:`flightplan_gis.aim` for the rotation order) onto the ground: the DEM where one is given, else a
level ground at the take-off point's height. The photo's height above the take-off point is
DJI's ``RelativeAltitude``, else its EXIF GPS altitude less the take-off point's ground
(``home_ground_m``). Photos that cannot serve the plan are flagged (a :class:`~.faults.Fault`
set) and left out of the count:

- ``too_high``: more than 10 % above the planned height over the ground (the GSD is that
  much coarser);
- ``tilted``: the optical axis more than 10 degrees off nadir;
- ``blurred``: the motion blur (speed from the neighbouring photos' positions and times,
  times the exposure, over the GSD) above 1.2 times the plan's 0.5 px.

The usable photos are grouped into strips (a new strip where the track turns by more than 30
degrees; the aircraft's yaw is not the track's when it flies crabbed to turn the camera) and the
promise is counted on a raster of the area: every
cell seen by floor(1/(1-forward)) photos of one strip and from floor(1/(1-side)) strips. The
cells that fail form the gaps; each gap is put down to the flagged photos that were to
cover at least half of it (their footprints at the planned height, looking down), else to
missing photos (a :class:`~.faults.Gap`, its causes a Fault set).
"""

from .photos import as_taken, camera_of, focal_of
from .verdict import CheckResult, check_photos, planned_vs_taken, reflight_area

__all__ = ["CheckResult", "as_taken", "camera_of", "check_photos", "focal_of", "planned_vs_taken", "reflight_area"]
