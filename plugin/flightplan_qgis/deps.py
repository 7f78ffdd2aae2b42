"""Which of the library's dependencies QGIS's Python lacks, and how to install them."""

import importlib

REQUIRED = ("numpy", "shapely", "pyproj", "geopandas", "pyogrio", "simplekml")


def missing() -> list[str]:
    out = []
    for name in REQUIRED:
        try:
            importlib.import_module(name)
        except Exception:
            out.append(name)
    try:
        import shapely

        if int(shapely.__version__.split(".")[0]) < 2:
            out.append("shapely>=2")
    except Exception:
        pass
    return out


def install_hint(names) -> str:
    return (
        "Flight Plan GIS needs these Python packages in QGIS's Python: " + ", ".join(names)
        + ". Install them with QGIS's Python, e.g. `python3 -m pip install --user " + " ".join(names)
        + "` (on Windows, from the OSGeo4W shell), then restart QGIS."
    )
