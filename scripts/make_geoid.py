"""Build ``flightplan_gis/data/egm96_15.npy.xz``, the EGM96 geoid the photo check converts
ellipsoidal heights with, from the NGA's 15-minute grid as PROJ distributes it
(``egm96_15.gtx``: Debian's proj-data package, or https://download.osgeo.org/proj/vdatum/).

The grid is stored as the undulation N in whole centimetres (int16, rounding error at most
5 mm), 721 rows from 90 S to 90 N by 1440 columns from 180 W eastwards, 0.25 degrees apart,
as second differences (along each row, then down the columns) compressed with LZMA: 0.55 MB
where the floats take 4.2 MB. :mod:`flightplan_gis.geoid` undoes it.

    python scripts/make_geoid.py [/usr/share/proj/egm96_15.gtx]
"""

from __future__ import annotations

import io
import lzma
import struct
import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent.parent / "flightplan_gis" / "data" / "egm96_15.npy.xz"


def read_gtx(path: str) -> np.ndarray:
    """A GTX grid (NOAA's format: a big-endian header of lat0, lon0, dlat, dlon as doubles and
    rows, cols as int32, then the rows south to north as float32)."""
    raw = Path(path).read_bytes()
    lat0, lon0, dlat, dlon, rows, cols = struct.unpack(">4d2i", raw[:40])
    if (lat0, lon0, dlat, dlon, rows, cols) != (-90.0, -180.0, 0.25, 0.25, 721, 1440):
        raise SystemExit(f"{path}: not the 15-minute EGM96 grid ({lat0}, {lon0}, {dlat}, {dlon}, {rows}, {cols})")
    return np.frombuffer(raw[40:], dtype=">f4").reshape(rows, cols).astype(float)


def main(argv: list[str]) -> int:
    grid = read_gtx(argv[0] if argv else "/usr/share/proj/egm96_15.gtx")
    cm = np.round(grid * 100.0).astype(np.int32)
    d2 = np.diff(np.diff(cm, axis=1, prepend=0), axis=0, prepend=0).astype(np.int16)
    buf = io.BytesIO()
    np.save(buf, d2, allow_pickle=False)
    OUT.write_bytes(lzma.compress(buf.getvalue(), preset=9))
    print(f"wrote {OUT} ({OUT.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
