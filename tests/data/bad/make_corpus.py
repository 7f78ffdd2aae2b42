"""Write the bad-input corpus (run once; the files are committed).

Each file stands for a mess a surveyor's inputs really arrive in; ``expected.toml`` says
the error each must give.
"""

import json
import zipfile
from pathlib import Path

HERE = Path(__file__).parent
SQUARE = [[151.700, -32.890], [151.702, -32.890], [151.702, -32.892], [151.700, -32.892], [151.700, -32.890]]


def fc(geoms, props=None):
    return json.dumps(
        {
            "type": "FeatureCollection",
            "features": [{"type": "Feature", "properties": props or {}, "geometry": g} for g in geoms],
        }
    )


def kml_doc(body, head=""):
    return f'<?xml version="1.0" encoding="UTF-8"?>\n{head}<kml xmlns="http://www.opengis.net/kml/2.2"><Document>{body}</Document></kml>\n'


POLY_KML = (
    "<Placemark><name>x</name><Polygon><outerBoundaryIs><LinearRing><coordinates>"
    + " ".join(f"{x},{y}" for x, y in SQUARE)
    + "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>"
)


def main():
    w = lambda name, text: (HERE / name).write_text(text, encoding="utf-8")  # noqa: E731
    w("malformed.kml", kml_doc(POLY_KML).replace("</Document>", "<Document>"))
    w(
        "external_entity.kml",
        kml_doc(
            POLY_KML.replace("<name>x</name>", "<name>&xxe;</name>"),
            '<!DOCTYPE kml [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n',
        ),
    )
    lol = "".join(f'<!ENTITY l{i} "' + f"&l{i - 1};" * 10 + '">' for i in range(1, 10))
    w(
        "entity_bomb.kml",
        kml_doc(POLY_KML.replace("<name>x</name>", "<name>&l9;</name>"), f'<!DOCTYPE kml [<!ENTITY l0 "lol">{lol}]>\n'),
    )
    with zipfile.ZipFile(HERE / "no_kml_inside.kmz", "w") as z:
        z.writestr(zipfile.ZipInfo("files/readme.txt", (2020, 1, 1, 0, 0, 0)), "no document here")
    # a KMZ whose doc.kml expands to 2 GiB of spaces (deflate packs it to about 2 MB)
    with zipfile.ZipFile(HERE / "zip_bomb.kmz", "w", compression=zipfile.ZIP_DEFLATED, compresslevel=9) as z:
        info = zipfile.ZipInfo("doc.kml", (2020, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        with z.open(info, "w", force_zip64=True) as fh:
            fh.write(kml_doc(POLY_KML).encode()[:-8])
            block = b" " * (1 << 24)
            for _ in range(128):
                fh.write(block)
    w("points_only.geojson", fc([{"type": "Point", "coordinates": [151.7, -32.89]}]))
    w("lines_only.geojson", fc([{"type": "LineString", "coordinates": SQUARE[:3]}]))
    w("empty.geojson", fc([]))
    w(
        "self_intersecting.geojson",
        fc(
            [
                {
                    "type": "Polygon",
                    "coordinates": [
                        [[151.70, -32.89], [151.71, -32.90], [151.71, -32.89], [151.70, -32.90], [151.70, -32.89]]
                    ],
                }
            ]
        ),
    )
    w("lonlat_swapped.geojson", fc([{"type": "Polygon", "coordinates": [[[y, x] for x, y in SQUARE]]}]))
    w(
        "beyond_84n.geojson",
        fc([{"type": "Polygon", "coordinates": [[[10, 84.1], [10.1, 84.1], [10.1, 84.15], [10, 84.15], [10, 84.1]]]}]),
    )
    w(
        "one_square_metre.geojson",
        fc(
            [
                {
                    "type": "Polygon",
                    "coordinates": [
                        [
                            [151.7, -32.89],
                            [151.70001066, -32.89],
                            [151.70001066, -32.8900090],
                            [151.7, -32.8900090],
                            [151.7, -32.89],
                        ]
                    ],
                }
            ]
        ),
    )
    w(
        "continent.geojson",
        fc([{"type": "Polygon", "coordinates": [[[115, -35], [153, -35], [153, -12], [115, -12], [115, -35]]]}]),
    )
    # a shapefile in metres (UTM) with its .prj lost
    import geopandas as gpd
    from shapely.geometry import Polygon

    gpd.GeoDataFrame(
        {"name": ["utm"]},
        geometry=[Polygon([(380000, 6360000), (380200, 6360000), (380200, 6360200), (380000, 6360200)])],
    ).to_file(HERE / "no_crs_metres.shp", engine="pyogrio")
    (HERE / "no_crs_metres.prj").unlink(missing_ok=True)
    (HERE / "no_crs_metres.cpg").unlink(missing_ok=True)
    w(
        "camera_missing_field.toml",
        '[[camera]]\nname = "Half Cam"\nsensor_width_mm = 23.5\n'
        'image_width_px = 6000\nimage_height_px = 4000\nfocal_mm = [20]\nsource = "x"\n',
    )
    # a DEM whose CRS was lost
    import rasterio
    from rasterio.transform import from_origin

    with rasterio.open(
        HERE / "dem_no_crs.tif",
        "w",
        driver="GTiff",
        width=4,
        height=4,
        count=1,
        dtype="float32",
        transform=from_origin(151.69, -32.88, 0.005, 0.005),
    ) as dst:
        dst.write(__import__("numpy").full((4, 4), 100, dtype="float32"), 1)
    # valid but awkward: Latin-1 names (read, not refused) and an area across the antimeridian
    (HERE.parent / "latin1_names.geojson").write_bytes(
        fc([{"type": "Polygon", "coordinates": [SQUARE]}], {"name": "Caf\u00e9 Ried"}).encode("latin-1")
    )


if __name__ == "__main__":
    main()
