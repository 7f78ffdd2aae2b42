"""Raster helpers the promise counts share: a mask of cells back to polygons."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry


def cells_to_polygons(mask: np.ndarray, minu: float, minv: float, cell: float) -> BaseGeometry:
    """A raster mask's cells (row r, column c at minu + c·cell, minv + r·cell) as polygons:
    one box per run of cells in a row, merged."""
    pad = np.pad(mask, ((0, 0), (1, 1))).astype(np.int8)
    d = np.diff(pad, axis=1)
    rs, cs = np.nonzero(d == 1)
    re, ce = np.nonzero(d == -1)
    boxes = shapely.box(minu + cs * cell, minv + rs * cell, minu + ce * cell, minv + (rs + 1) * cell)
    return shapely.union_all(boxes)
