"""Heights above the WGS84 ellipsoid and above the geoid (mean sea level), one to the other.

A GNSS receiver measures heights above the WGS84 ellipsoid; maps, DEMs and altimeters give
them above the geoid. The difference is the geoid undulation N (h = H + N), from -107 m south
of India to +85 m over New Guinea: taking one for the other puts a camera tens of metres
off its real height. DJI writes its ``AbsoluteAltitude`` (and the same number as the EXIF GPS
altitude) above the ellipsoid; other makers write the EXIF GPS altitude above sea level, as
the EXIF standard (before 3.0) defines it.

N is EGM96's, interpolated bilinearly in its 15-minute grid (NGA; public domain), shipped with
the package (``data/egm96_15.npy.xz``, built by ``scripts/make_geoid.py``; stored to the
centimetre). Against the NGA's published test values it is within 0.06 m; between nodes the
grid's own interpolation error is a few decimetres in the mountains. EGM2008 and national
geoids differ from EGM96 by up to a metre or two; that difference is not modelled.
"""

from __future__ import annotations

import io
import lzma
from functools import lru_cache
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

MODEL = "EGM96"
STEP_DEG = 0.25


@lru_cache(maxsize=1)
def _grid() -> np.ndarray:
    """N in metres, shape (721, 1440): rows 90 S to 90 N, columns 180 W eastwards."""
    packed = resources.files("flightplan_gis").joinpath("data", "egm96_15.npy.xz").read_bytes()
    d2 = np.load(io.BytesIO(lzma.decompress(packed)), allow_pickle=False).astype(np.int32)
    return np.cumsum(np.cumsum(d2, axis=0), axis=1) / 100.0


def undulation(lon: ArrayLike, lat: ArrayLike) -> np.ndarray:
    """EGM96's geoid undulation N (m) at each (lon, lat) in degrees: the geoid's height above
    the WGS84 ellipsoid, so that a height above the ellipsoid is the height above the geoid
    plus N."""
    lon, lat = np.broadcast_arrays(np.asarray(lon, dtype=float), np.asarray(lat, dtype=float))
    g = _grid()
    rows, cols = g.shape
    i = np.clip((lat + 90.0) / STEP_DEG, 0.0, rows - 1.0)
    j = ((lon + 180.0) / STEP_DEG) % cols
    i0 = np.minimum(np.floor(i).astype(int), rows - 2)
    j0 = np.floor(j).astype(int) % cols
    j1 = (j0 + 1) % cols  # the grid wraps at 180 degrees
    fi, fj = i - i0, j - np.floor(j)
    n: np.ndarray = (
        g[i0, j0] * (1 - fi) * (1 - fj)
        + g[i0, j1] * (1 - fi) * fj
        + g[i0 + 1, j0] * fi * (1 - fj)
        + g[i0 + 1, j1] * fi * fj
    )
    return n
