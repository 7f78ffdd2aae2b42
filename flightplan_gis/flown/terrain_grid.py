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
from numpy.typing import ArrayLike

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
        return float(self.many([lon], [lat])[0])

    def many(self, lon: ArrayLike, lat: ArrayLike) -> np.ndarray:
        """The terrain height at many points: each grid point sampled once (``ground`` is
        asked per point of the grid, a few hundred a km², not per query), bilinear
        between them, vectorised."""
        lon, lat = np.ravel(np.asarray(lon, dtype=float)), np.ravel(np.asarray(lat, dtype=float))
        lat0, lon0 = np.floor(lat).astype(int), np.floor(lon).astype(int)
        fx = (lat - lat0) * LATLON_TO_M / self.spacing  # north
        fy = (lon - lon0) * LATLON_TO_M * np.cos(np.radians(lat)) / self.spacing  # east
        ix, iy = np.floor(fx).astype(int), np.floor(fy).astype(int)
        fx, fy = fx - ix, fy - iy
        h: dict[tuple[int, int], np.ndarray] = {}
        for dx in (0, 1):
            for dy in (0, 1):
                keys = np.column_stack([lat0, lon0, ix + dx, iy + dy])
                nodes, back = np.unique(keys, axis=0, return_inverse=True)
                heights = np.array([self._node(*map(int, k)) for k in nodes], dtype=float)
                h[dx, dy] = heights[np.ravel(back)]
        z: np.ndarray = (1 - fy) * ((1 - fx) * h[0, 0] + fx * h[1, 0]) + fy * ((1 - fx) * h[0, 1] + fx * h[1, 1])
        off = ~np.isfinite(z)  # a grid point off the DEM's window: the ground itself there
        for k in np.flatnonzero(off):
            z[k] = float(self.ground(float(lon[k]), float(lat[k])))
        return z
