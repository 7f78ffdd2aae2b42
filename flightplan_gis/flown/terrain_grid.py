"""ArduPilot's terrain, as its terrain frame follows it.

A mission item in MAV_FRAME_GLOBAL_TERRAIN_ALT (10) holds a height above *ArduPilot's own*
terrain data, not above the DEM the plan was made on. ArduPilot (``AP_Terrain``) keeps the
ground's height at the points of a grid ``TERRAIN_SPACING`` metres apart (100 m by default,
``AP_Terrain.cpp``: "If your GCS is using the worldwide SRTM database then a resolution of
100 meters is appropriate"), counted north and east from the whole degree south-west of the
vehicle, each point's height served by the ground station, and interpolates bilinearly
between the four points around the vehicle (``AP_Terrain::height_amsl``). The vehicle's
altitude relative to home is the height above terrain plus the terrain's rise from home
(``height_relative_home_equivalent``).

Modelled here on the plan's own DEM: the grid's points are sampled on it, so what is left
is the grid's smoothing of the ground between its points (a ridge between two points is
cut), not the differences between SRTM and the DEM, which can only add to it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: ArduPilot's default TERRAIN_SPACING (m), AP_Terrain.cpp
TERRAIN_SPACING_M = 100.0
#: metres a degree of latitude, as ArduPilot's Location scales them (LATLON_TO_M)
LATLON_TO_M = 0.011131884502145034 * 1e7


class AutopilotTerrain:
    """ArduPilot's terrain height (AMSL) at a point: the grid's points sampled on
    ``ground`` (a function of lon, lat), bilinear between them."""

    def __init__(self, ground: Callable[[float, float], float], spacing_m: float = TERRAIN_SPACING_M):
        self.ground, self.spacing = ground, float(spacing_m)
        self._cache: dict[tuple[int, int, int, int], float] = {}

    def _node(self, lat0: int, lon0: int, ix: int, iy: int) -> float:
        key = (lat0, lon0, ix, iy)
        z = self._cache.get(key)
        if z is None:
            lat = lat0 + ix * self.spacing / LATLON_TO_M
            lon = lon0 + iy * self.spacing / (LATLON_TO_M * math.cos(math.radians(lat)))
            try:
                z = float(self.ground(lon, lat))
            except Exception:  # a grid point off the DEM's window: no model there
                z = math.nan
            self._cache[key] = z
        return z

    def __call__(self, lon: float, lat: float) -> float:
        lat0, lon0 = math.floor(lat), math.floor(lon)
        north = (lat - lat0) * LATLON_TO_M
        east = (lon - lon0) * LATLON_TO_M * math.cos(math.radians(lat))
        fx, fy = north / self.spacing, east / self.spacing
        ix, iy = math.floor(fx), math.floor(fy)
        fx, fy = fx - ix, fy - iy
        h00, h01 = self._node(lat0, lon0, ix, iy), self._node(lat0, lon0, ix, iy + 1)
        h10, h11 = self._node(lat0, lon0, ix + 1, iy), self._node(lat0, lon0, ix + 1, iy + 1)
        if not all(map(math.isfinite, (h00, h01, h10, h11))):
            return float(self.ground(lon, lat))
        avg1 = (1 - fx) * h00 + fx * h10
        avg2 = (1 - fx) * h01 + fx * h11
        return (1 - fy) * avg1 + fy * avg2

    def many(self, lon, lat) -> np.ndarray:
        return np.array([self(float(a), float(b)) for a, b in zip(np.ravel(lon), np.ravel(lat))], dtype=float)
