"""A flight kept inside the area's outline (``PlanSettings.stay_inside``): what it stays in
(``PlanSettings.inside_of``), and the ground around that kept out of as a no-fly zone is
(``PlanSettings.avoid``, ``avoid_photos``), so the layout drops the stations outside, the
transits go round inside and the run-ins stop at the outline. A take-off point outside the
outline keeps a straight way in (``PlanSettings.way_in``): a lane from it to the nearest
ground well inside, wide enough for the transits' clearance, flown but never photographed.
The missions' fence holds both as an inclusion polygon (:mod:`flightplan_gis.export.fence`).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPoint, Point
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from ..area import outline_of

#: The half-width of the lane from a take-off point outside the outline (m): three times the
#: transits' clearance (flightplan_gis.planning.transits), so a path fits down it.
LANE_HALF_M = 15.0


def way_in(area_utm: BaseGeometry, home_xy: tuple[float, float]) -> BaseGeometry | None:
    """The lane from a take-off point outside the outline into it; None for one inside."""
    shape = outline_of(area_utm)
    home = Point(home_xy)
    if shape.covers(home):
        return None
    deep = shape.buffer(-2.0 * LANE_HALF_M)
    target = deep if not deep.is_empty else shape
    _, entry = nearest_points(home, target)
    return MultiPoint([home, entry]).buffer(LANE_HALF_M).convex_hull


def long_sides(area_utm: BaseGeometry, n: int) -> list[float]:
    """The grid azimuths (0..180) of the outline's ``n`` longest sides, a side being the
    edges of one direction (to 0.5°) added up, so a densified edge counts whole."""
    lengths: dict[float, float] = {}
    for ring in shapely.get_exterior_ring(shapely.get_parts(outline_of(area_utm))):
        xy = shapely.get_coordinates(ring)
        d = np.diff(xy, axis=0)
        az = np.round(np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0 * 2.0) / 2.0 % 180.0
        for a, ln in zip(az.tolist(), np.hypot(d[:, 0], d[:, 1]).tolist()):
            lengths[a] = lengths.get(a, 0.0) + ln
    return [a for a, _ in sorted(lengths.items(), key=lambda kv: -kv[1])[:n]]
