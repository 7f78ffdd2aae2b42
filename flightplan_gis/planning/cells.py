"""The raster of cells the promise is counted on (:mod:`.coverage`) and the path bound asks
it on (:mod:`.path_bound`): one definition for both."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from shapely.geometry.base import BaseGeometry

from . import layout as lay
from .scanlines import ring_edges, scanline


@dataclass(frozen=True)
class Raster:
    """The cells the promise is counted on: ``nv`` rows of ``nu`` cells ``cell`` metres wide
    (grid metres) from ``(minu, minv)`` in the strip frame at grid azimuth ``az_deg`` about
    ``centre`` (:func:`~flightplan_gis.planning.layout.turn`), and which of them the area
    holds (their centres in it, holes excluded: ``inside[row, column]``)."""

    az_deg: float
    centre: tuple[float, float]
    minu: float
    minv: float
    cell: float
    nu: int
    nv: int
    inside: npt.NDArray[np.bool_]


def raster(area_utm: BaseGeometry, az: float, base_m: float, spacing_m: float, max_cells: int = 4_000_000) -> Raster:
    """The cells :func:`.coverage.coverage` counts the promise on for ``area_utm`` at grid azimuth
    ``az``: an eighth of the smaller of the base and the strips' spacing wide, or wider so
    that about ``max_cells`` of them cover the area's bounds in the strip frame."""
    c = area_utm.centroid
    a = lay.turn_geom(area_utm, az, c.x, c.y)
    minu, minv, maxu, maxv = a.bounds
    cell = max(min(base_m, spacing_m) / 8.0, math.sqrt((maxu - minu) * (maxv - minv) / max_cells))
    nu = max(1, int(math.ceil((maxu - minu) / cell)))
    nv = max(1, int(math.ceil((maxv - minv) / cell)))
    return Raster(az, (c.x, c.y), minu, minv, cell, nu, nv, _inside_cells(a, minu, minv, cell, nu, nv))


def _inside_cells(a: BaseGeometry, minu: float, minv: float, cell: float, nu: int, nv: int) -> npt.NDArray[np.bool_]:
    """Cells whose centre lies in the (turned) area, by a scanline (even-odd rule)."""
    cv = minv + (np.arange(nv) + 0.5) * cell
    row, ua, ub = scanline(ring_edges(a), cv)
    ia = np.clip(np.ceil((ua - minu) / cell - 0.5), 0, nu).astype(int)
    ib = np.clip(np.ceil((ub - minu) / cell - 0.5), 0, nu).astype(int)
    mark = np.zeros((nv, nu + 1), dtype=np.int32)
    np.add.at(mark, (row, ia), 1)
    np.add.at(mark, (row, ib), -1)
    return mark.cumsum(axis=1)[:, :nu] > 0
