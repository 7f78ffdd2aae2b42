"""GIS review: the plan's layers (:mod:`.layers`) as a GeoPackage, through pyogrio.

The GDAL stack's adapter: geopandas frames of the core's layers, written with the layer
descriptions in ``gpkg_contents`` and a fixed change date, so the file is byte-identical
for the same plan.
"""

from __future__ import annotations

import geopandas as gpd
import pandas as pd
import pyogrio

from ..errors import ExportError
from .layers import layers


def frame_of(layer):
    """A layer as a GeoDataFrame (a DataFrame for a table)."""
    if layer.geometry is None:
        return pd.DataFrame(layer.columns)
    return gpd.GeoDataFrame(
        layer.columns, geometry=list(layer.geometry) if not len(layer.geometry) else layer.geometry, crs=layer.crs
    )


def frames(plan, crs: str = "utm", alt_frame: str | None = None) -> dict:
    """Every spatial layer as a GeoDataFrame, by name."""
    return {name: frame_of(layer) for name, layer in layers(plan, crs, alt_frame).items() if layer.geometry is not None}


#: GeoPackages record a last-change time; a fixed one keeps the file byte-identical.
FIXED_DATE = "2000-01-01T00:00:00.000Z"


def write(plan, path, crs: str = "utm", alt_frame: str | None = None) -> None:
    write_layers(layers(plan, crs, alt_frame), path)


#: SQLite's sync at every commit is left out: the file is written whole into a staging
#: folder and moved into place when complete (:mod:`..atomic`), so a crash leaves the old
#: outputs, never a half-written one, and the writer does not wait for the disk at each commit.
WRITE_OPTIONS = {"OGR_CURRENT_DATE": FIXED_DATE, "OGR_SQLITE_SYNCHRONOUS": "OFF"}


def write_layers(named_layers: dict, path) -> None:
    """Core layers (:class:`.layers.Layer`) into one GeoPackage, each with its description."""
    old = {k: pyogrio.get_gdal_config_option(k) for k in WRITE_OPTIONS}
    pyogrio.set_gdal_config_options(WRITE_OPTIONS)
    try:
        _write_layers(named_layers, path)
    finally:
        pyogrio.set_gdal_config_options(old)


def _write_layers(named_layers: dict, path) -> None:
    try:
        for name, layer in named_layers.items():
            df = frame_of(layer)
            kw = {"geometry_type": layer.geometry_type} if layer.geometry is not None and not len(layer) else {}
            pyogrio.write_dataframe(
                df,
                path,
                layer=name,
                driver="GPKG",
                append=False,
                layer_options={"DESCRIPTION": layer.description},
                **kw,
            )
    except ExportError:
        raise
    except Exception as exc:
        raise ExportError(f"cannot write the GeoPackage {path}: {str(exc).splitlines()[0]}") from None
