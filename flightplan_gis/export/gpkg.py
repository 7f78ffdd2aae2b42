"""GIS review: the plan's layers (:mod:`.layers`) as a GeoPackage, through pyogrio.

The GDAL stack's adapter: geopandas frames of the core's layers, written with the layer
descriptions in ``gpkg_contents`` and a fixed change date, so the file is byte-identical
for the same plan.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING

import geopandas as gpd
import pandas as pd
import pyogrio

from ..errors import ExportError
from .layers import Layer, layers

if TYPE_CHECKING:
    from ..model import FlightPlan


def frame_of(layer: Layer) -> pd.DataFrame:
    """A layer as a GeoDataFrame (a DataFrame for a table)."""
    if layer.geometry is None:
        return pd.DataFrame(layer.columns)
    return gpd.GeoDataFrame(
        layer.columns, geometry=list(layer.geometry) if not len(layer.geometry) else layer.geometry, crs=layer.crs
    )


def frames(plan: FlightPlan, crs: str = "utm", alt_frame: str | None = None) -> dict[str, gpd.GeoDataFrame]:
    """Every spatial layer as a GeoDataFrame, by name."""
    return {name: frame_of(layer) for name, layer in layers(plan, crs, alt_frame).items() if layer.geometry is not None}


#: GeoPackages record a last-change time; a fixed one keeps the file byte-identical.
FIXED_DATE = "2000-01-01T00:00:00.000Z"


def write(plan: FlightPlan, path: str | os.PathLike[str], crs: str = "utm", alt_frame: str | None = None) -> None:
    write_layers(layers(plan, crs, alt_frame), path)


#: SQLite's sync at every commit is left out: the file is written whole into a staging
#: folder and moved into place when complete (:mod:`..atomic`), so a crash leaves the old
#: outputs, never a half-written one, and the writer does not wait for the disk at each commit.
WRITE_OPTIONS = {"OGR_CURRENT_DATE": FIXED_DATE, "OGR_SQLITE_SYNCHRONOUS": "OFF"}


def write_layers(named_layers: Mapping[str, Layer], path: str | os.PathLike[str]) -> None:
    """Core layers (:class:`.layers.Layer`) into one GeoPackage, each with its description."""
    old = {k: pyogrio.get_gdal_config_option(k) for k in WRITE_OPTIONS}
    pyogrio.set_gdal_config_options(WRITE_OPTIONS)
    try:
        _write_layers(named_layers, path)
    finally:
        pyogrio.set_gdal_config_options(old)


#: The GeoPackage version written: 1.2, which every GDAL and QGIS 3 reads without a warning
#: (GDAL 3.7 and later write 1.4 by default, which QGIS 3.22 says "may only be partially supported").
GPKG_VERSION = "1.2"


def _write_layers(named_layers: Mapping[str, Layer], path: str | os.PathLike[str]) -> None:
    from .styles import style_rows

    try:
        for k, (name, layer) in enumerate(named_layers.items()):
            df = frame_of(layer)
            kw = {"geometry_type": layer.geometry_type} if layer.geometry is not None and not len(layer) else {}
            pyogrio.write_dataframe(
                df,
                path,
                layer=name,
                driver="GPKG",
                append=False,
                layer_options={"DESCRIPTION": layer.description},
                dataset_options={"VERSION": GPKG_VERSION} if k == 0 else None,
                **kw,
            )
        rows = style_rows([n for n, lay in named_layers.items() if lay.geometry is not None], FIXED_DATE)
        if rows is not None:  # the layers' default styles, which QGIS loads with them
            pyogrio.write_dataframe(pd.DataFrame(rows), path, layer="layer_styles", driver="GPKG", append=False)
    except ExportError:
        raise
    except Exception as exc:
        raise ExportError(f"cannot write the GeoPackage {path}: {str(exc).splitlines()[0]}") from None
