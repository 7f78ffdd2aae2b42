"""GIS review: a GeoPackage (pyogrio) with the plan's layers.

Layers ``survey_area``, ``flight_lines`` (LineStringZ, a vertex at every waypoint, home to
home on the ground), ``camera_stations`` (PointZ), ``footprints`` (with
their strip and pass), ``no_fly`` (always; empty without zones), ``promise_gaps`` (where
the overlap promise is not kept, when anywhere) and a non-spatial ``plan_summary`` (key, value).
CRS: the plan's UTM zone (lengths and areas measure right in QGIS) or EPSG:4326.
Heights name their reference: ``height_agl_m`` above ground, ``alt_rel_home_m`` above the
take-off point. The Z of the lines and stations is in the altitude frame asked for (above home,
AMSL or above the terrain; by default AMSL over a DEM, else above home), said by each layer's
description in ``gpkg_contents`` and by the lines' ``z_reference``.
"""

from __future__ import annotations

import json

import geopandas as gpd
import numpy as np
import pandas as pd
import pyogrio
import shapely

from ..errors import ExportError
from .common import flight_line_xyz


def station_table(plan) -> dict:
    """The station attributes every GIS output shares (the plugin's sinks too)."""
    st = plan.stations
    out = {
        "seq": st.seq.astype("int32"),
        "strip": st.strip.astype("int32"),
        "flight": st.flight.astype("int32"),
        "lon": st.lon,
        "lat": st.lat,
        "height_agl_m": st.height_agl_m,
        "alt_rel_home_m": st.alt_rel_home_m,
    }
    if st.ground_m is not None:
        out["alt_amsl_m"] = st.alt_amsl_m
        out["ground_m"] = st.ground_m
    out["heading_deg"] = np.round(st.heading_deg, 3)
    out["gsd_cm"] = plan.station_gsd_m() * 100
    return out


def _reproject(plan, geoms, crs: str):
    if crs == "utm":
        return geoms, f"EPSG:{plan.area.utm_epsg}"
    t = plan.area.to_wgs84()
    shifted = bool(plan.area.lon_shift)

    def fn(xy):
        lon, lat = t.transform(xy[:, 0], xy[:, 1])
        lon = np.asarray(lon)
        # across the antimeridian: continuous longitudes 0..360 first, split below
        lon = np.where(lon < 0, lon + 360.0, lon) if shifted else (lon + 180) % 360 - 180
        return np.column_stack([lon, lat])

    out = shapely.transform(geoms, fn)
    if shifted:
        west = shapely.intersection(out, shapely.box(-180.0, -90.0, 180.0, 90.0))
        east = shapely.transform(shapely.intersection(out, shapely.box(180.0, -90.0, 540.0, 90.0)),
                                 lambda c: np.column_stack([c[:, 0] - 360.0, c[:, 1]]))
        out = np.where(shapely.is_empty(east), west, np.where(shapely.is_empty(west), east,
                                                              shapely.union(west, east)))
    return out, "EPSG:4326"


#: The words each layer's metadata uses for its Z.
Z_REFERENCE = {
    "home": "Z: metres above the take-off point",
    "amsl": "Z: metres above mean sea level (the DEM's vertical datum)",
    "terrain": "Z: metres above the ground under each vertex (the DEM's, else flat ground at the take-off point's level)",
}


def z_frame(plan, alt_frame: str | None) -> str:
    """The GeoPackage's altitude frame: the one asked for, else AMSL over a DEM, else above home."""
    if alt_frame is not None:
        from .common import check_frame

        check_frame(plan, alt_frame)
        return alt_frame
    return "amsl" if plan.stations.alt_amsl_m is not None else "home"


def station_z(plan, frame: str) -> np.ndarray:
    st = plan.stations
    return {"home": st.alt_rel_home_m, "amsl": st.alt_amsl_m, "terrain": st.height_agl_m}[frame]


def frames(plan, crs: str = "utm", alt_frame: str | None = None) -> dict[str, gpd.GeoDataFrame]:
    st = plan.stations
    frame = z_frame(plan, alt_frame)
    z = station_z(plan, frame)
    if crs == "utm":
        pts, crs_name = shapely.points(st.x, st.y, z), f"EPSG:{plan.area.utm_epsg}"
    else:
        pts, crs_name = shapely.points(st.lon, st.lat, z), "EPSG:4326"
    out = {}
    out["survey_area"] = gpd.GeoDataFrame(
        {"name": [plan.area.name], "area_m2": [plan.area.area_m2]},
        geometry=_reproject(plan, np.array([plan.area.utm]), crs)[0], crs=crs_name)
    by_flight: dict[int, list] = {}
    for seg in plan.segments:
        by_flight.setdefault(seg.flight, []).append(seg)
    lines = np.array([_line_3d(plan, fl, by_flight[fl.number], crs, frame) for fl in plan.flights], dtype=object)
    out["flight_lines"] = gpd.GeoDataFrame(
        {"flight": [f.number for f in plan.flights], "length_m": [f.length_m for f in plan.flights],
         "time_min": [f.time_s / 60 for f in plan.flights],
         "first_seq": [f.first + 1 for f in plan.flights], "last_seq": [f.last + 1 for f in plan.flights],
         "z_reference": [Z_REFERENCE[frame]] * len(plan.flights)},
        geometry=lines, crs=crs_name)
    out["camera_stations"] = gpd.GeoDataFrame(station_table(plan), geometry=pts, crs=crs_name)
    fps, _ = _reproject(plan, plan.footprints(), crs)
    pass_no = st.pass_no if st.pass_no is not None else np.ones(len(st), dtype=int)
    out["footprints"] = gpd.GeoDataFrame(
        {"seq": st.seq.astype("int32"), "strip": st.strip.astype("int32"), "pass": pass_no.astype("int32")},
        geometry=fps, crs=crs_name)
    if plan.promise_gaps is not None and not plan.promise_gaps.is_empty:
        gaps, _ = _reproject(plan, np.array([plan.promise_gaps]), crs)
        cov = plan.coverage
        out["promise_gaps"] = gpd.GeoDataFrame(
            {"area_m2": [float(plan.promise_gaps.area)],
             "promise": [f"{cov.forward_images} images of one strip, {cov.side_strips} strips"]},
            geometry=gaps, crs=crs_name)
    if plan.settings.no_fly is not None and not plan.settings.no_fly.is_empty:
        nf, _ = _reproject(plan, np.array([plan.settings.no_fly]), crs)
        out["no_fly"] = gpd.GeoDataFrame({"name": ["no-fly"]}, geometry=nf, crs=crs_name)
    else:  # always there, empty without zones, so a project's styles and joins find it
        out["no_fly"] = gpd.GeoDataFrame({"name": np.array([], dtype=object)}, geometry=[], crs=crs_name)
    return out


def _line_3d(plan, fl, segs, crs: str, frame: str):
    """A flight's line through every waypoint, Z in the layer's altitude frame."""
    xyz = flight_line_xyz(plan, fl, segs, frame)
    line2d, _ = _reproject(plan, np.array([shapely.linestrings(xyz[:, :2])], dtype=object), crs)
    if shapely.get_num_geometries(line2d[0]) == 1 and shapely.get_num_coordinates(line2d[0]) == len(xyz):
        return shapely.linestrings(np.column_stack([shapely.get_coordinates(line2d[0]), xyz[:, 2]]))
    return shapely.force_3d(line2d[0], float(np.median(xyz[:, 2])))  # split at the antimeridian


def summary_table(plan) -> pd.DataFrame:
    rows = []
    for k, v in plan.summary().to_dict().items():
        rows.append({"key": k, "value": v if isinstance(v, str) else json.dumps(v)})
    return pd.DataFrame(rows)


#: GeoPackages record a last-change time; a fixed one keeps the file byte-identical.
FIXED_DATE = "2000-01-01T00:00:00.000Z"


#: Each layer's description (the GeoPackage's gpkg_contents.description).
DESCRIPTION = {
    "survey_area": "The survey area",
    "flight_lines": "One line a flight, home to home, a vertex at every waypoint",
    "camera_stations": "One point a photo, in flight order",
    "footprints": "Each photo's ground footprint on the ground under its station",
    "promise_gaps": "Where the area is not seen by the promised images and strips",
    "no_fly": "Zones the flight path never enters",
    "plan_summary": "The plan's printed numbers, key and value",
}


def write(plan, path, crs: str = "utm", alt_frame: str | None = None) -> None:
    old = pyogrio.get_gdal_config_option("OGR_CURRENT_DATE")
    pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": FIXED_DATE})
    try:
        _write(plan, path, crs, alt_frame)
    finally:
        pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": old})


def _write(plan, path, crs: str, alt_frame: str | None) -> None:
    zref = Z_REFERENCE[z_frame(plan, alt_frame)]
    try:
        for name, df in frames(plan, crs, alt_frame).items():
            kw = {"geometry_type": "MultiPolygon"} if df.empty else {}
            text = DESCRIPTION[name] + (f". {zref}" if name in ("flight_lines", "camera_stations") else "")
            pyogrio.write_dataframe(df, path, layer=name, driver="GPKG", append=False,
                                    layer_options={"DESCRIPTION": text}, **kw)
        pyogrio.write_dataframe(summary_table(plan), path, layer="plan_summary", driver="GPKG",
                                layer_options={"DESCRIPTION": DESCRIPTION["plan_summary"]})
    except ExportError:
        raise
    except Exception as exc:
        raise ExportError(f"cannot write the GeoPackage {path}: {str(exc).splitlines()[0]}") from None
