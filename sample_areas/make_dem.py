"""Build the sample DEM (a hill) and the survey area over it.

hill_dem.tif: 3 km x 3 km at 10 m in GDA94 / MGA zone 56 (EPSG:28356), Float32 metres: a
plain at 120 m rising gently to the east, with a rounded hill 110 m high whose top lies
north-east of the area's centre, near Mount Sugarloaf, NSW. hill_site.geojson/.kml: an
800 m x 600 m block over its western slope. Run from the project folder:
python sample_areas/make_dem.py (the outputs are committed).
"""

import json
from pathlib import Path

import numpy as np
import rasterio
from pyproj import Transformer
from rasterio.transform import from_origin

HERE = Path(__file__).parent
EPSG = 28356
CENTRE_LONLAT = (151.5440, -32.8920)


def main():
    fwd = Transformer.from_crs(4326, EPSG, always_xy=True)
    inv = Transformer.from_crs(EPSG, 4326, always_xy=True)
    cx, cy = fwd.transform(*CENTRE_LONLAT)
    res, size = 10.0, 300
    x0, y0 = cx - size * res / 2, cy + size * res / 2
    cols = x0 + (np.arange(size) + 0.5) * res
    rows = y0 - (np.arange(size) + 0.5) * res
    gx, gy = np.meshgrid(cols, rows)
    hx, hy = cx + 250.0, cy + 150.0  # the hill's top
    z = 120.0 + 0.01 * (gx - cx) + 110.0 * np.exp(-(((gx - hx) / 380.0) ** 2 + ((gy - hy) / 300.0) ** 2))
    with rasterio.open(
        HERE / "hill_dem.tif",
        "w",
        driver="GTiff",
        width=size,
        height=size,
        count=1,
        dtype="float32",
        crs=f"EPSG:{EPSG}",
        transform=from_origin(x0, y0, res, res),
        nodata=-9999.0,
        compress="deflate",
        predictor=3,
    ) as dst:
        dst.write(z.astype("float32"), 1)
    ring = [
        (cx - 400, cy - 300),
        (cx + 400, cy - 300),
        (cx + 400, cy + 300),
        (cx - 400, cy + 300),
        (cx - 400, cy - 300),
    ]
    lonlat = [tuple(round(v, 8) for v in inv.transform(x, y)) for x, y in ring]
    gj = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"name": "hill_site", "title": "Block over a hill (with hill_dem.tif)"},
                "geometry": {"type": "Polygon", "coordinates": [[list(p) for p in lonlat]]},
            }
        ],
    }
    (HERE / "hill_site.geojson").write_text(json.dumps(gj, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
