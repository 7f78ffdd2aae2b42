"""The plan's GIS layers as plain columns and shapely geometries: what every GIS output
writes (the GeoPackage through pyogrio, the QGIS plugin through QGIS's own sinks), built by
the core with numpy and shapely alone.

Layers ``survey_area``, ``flight_lines`` (LineStringZ, a vertex at every waypoint, home to
home on the ground), ``camera_stations`` (PointZ), ``footprints`` (with their strip and pass),
``no_fly`` (always; empty without zones), ``promise_gaps`` (where the overlap promise is not
kept, when anywhere) and the non-spatial ``plan_summary`` (key, value). CRS: the plan's UTM
zone or EPSG:4326. The Z of the lines and stations is in the altitude frame asked for (above
home, AMSL or above the terrain; by default AMSL over a DEM, else above home), said by each
layer's description and by the lines' ``z_reference``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import shapely

from .common import flight_line_xyz

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from ..model import Flight, FlightPlan, FlightSegment


@dataclass(frozen=True)
class Layer:
    """One layer: its columns in order, its geometries (None for a table), CRS and
    geometry type, and a description of what it holds."""

    name: str
    columns: dict[str, np.ndarray]
    geometry: np.ndarray | None
    crs: str | None
    geometry_type: str | None
    description: str

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0


def station_yaw(plan: FlightPlan) -> np.ndarray:
    """Each station's aircraft heading (deg from true north) as the mission files command it
    (``common.camera_yaw``): the track, or a quarter turn off it for a long-side-along plan."""
    from .common import camera_yaw

    return np.asarray(camera_yaw(plan, np.asarray(plan.stations.heading_deg, dtype=float)), dtype=float)


def station_table(plan: FlightPlan) -> dict[str, np.ndarray]:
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
        assert st.alt_amsl_m is not None  # over a DEM, as the ground
        out["alt_amsl_m"] = st.alt_amsl_m
        out["ground_m"] = st.ground_m
    out["heading_deg"] = np.round(st.heading_deg, 3)  # the track: the direction flown
    out["yaw_deg"] = np.round(station_yaw(plan), 3)  # the aircraft's heading, as every mission commands it
    out["gsd_cm"] = plan.station_gsd_m() * 100
    return out


def _reproject(plan: FlightPlan, geoms: np.ndarray, crs: str) -> tuple[np.ndarray, str]:
    if crs == "utm":
        return geoms, f"EPSG:{plan.area.utm_epsg}"
    t = plan.area.to_wgs84()
    shifted = bool(plan.area.lon_shift)

    def fn(xy: np.ndarray) -> np.ndarray:
        lon, lat = t.transform(xy[:, 0], xy[:, 1])
        lon = np.asarray(lon)
        # across the antimeridian: continuous longitudes 0..360 first, split below
        lon = np.where(lon < 0, lon + 360.0, lon) if shifted else (lon + 180) % 360 - 180
        return np.column_stack([lon, lat])

    out = shapely.transform(geoms, fn)
    if shifted:
        west = shapely.intersection(out, shapely.box(-180.0, -90.0, 180.0, 90.0))
        east = shapely.transform(
            shapely.intersection(out, shapely.box(180.0, -90.0, 540.0, 90.0)),
            lambda c: np.column_stack([c[:, 0] - 360.0, c[:, 1]]),
        )
        out = np.where(shapely.is_empty(east), west, np.where(shapely.is_empty(west), east, shapely.union(west, east)))
    return out, "EPSG:4326"


#: The words each layer's metadata uses for its Z.
Z_REFERENCE = {
    "home": "Z: metres above the take-off point",
    "amsl": "Z: metres above mean sea level (the DEM's vertical datum)",
    "terrain": (
        "Z: metres above the ground under each vertex (the DEM's, else flat ground at the take-off point's level)"
    ),
}


def z_frame(plan: FlightPlan, alt_frame: str | None) -> str:
    """The GeoPackage's altitude frame: the one asked for, else AMSL over a DEM, else above home."""
    if alt_frame is not None:
        from .common import check_frame

        check_frame(plan, alt_frame)
        return alt_frame
    return "amsl" if plan.stations.alt_amsl_m is not None else "home"


def station_z(plan: FlightPlan, frame: str) -> np.ndarray:
    st = plan.stations
    z = {"home": st.alt_rel_home_m, "amsl": st.alt_amsl_m, "terrain": st.height_agl_m}[frame]
    assert z is not None  # amsl over a DEM only (z_frame)
    return z


def layers(plan: FlightPlan, crs: str = "utm", alt_frame: str | None = None) -> dict[str, Layer]:
    """Every layer of the plan, by name, in the order they are written."""
    st = plan.stations
    frame = z_frame(plan, alt_frame)
    z = station_z(plan, frame)
    if crs == "utm":
        pts, crs_name = shapely.points(st.x, st.y, z), f"EPSG:{plan.area.utm_epsg}"
    else:
        pts, crs_name = shapely.points(st.lon, st.lat, z), "EPSG:4326"
    zref = Z_REFERENCE[frame]

    def layer(
        name: str, columns: Mapping[str, npt.ArrayLike], geometry: np.ndarray | None, kind: str, z_said: bool = False
    ) -> Layer:
        text = DESCRIPTION[name] + (f". {zref}" if z_said else "")
        return Layer(name, {k: np.asarray(v) for k, v in columns.items()}, geometry, crs_name, kind, text)

    out: dict[str, Layer] = {}
    out["survey_area"] = layer(
        "survey_area",
        {"name": [plan.area.name], "area_m2": [plan.area.area_m2]},
        _reproject(plan, np.array([plan.area.utm]), crs)[0],
        "MultiPolygon",
    )
    by_flight: dict[int, list[FlightSegment]] = {}
    for seg in plan.segments:
        by_flight.setdefault(seg.flight, []).append(seg)
    lines = np.array([_line_3d(plan, fl, by_flight[fl.number], crs, frame) for fl in plan.flights], dtype=object)
    fl = plan.flights
    out["flight_lines"] = layer(
        "flight_lines",
        {
            "flight": [f.number for f in fl],
            "length_m": [f.length_m for f in fl],
            "time_min": [f.time_s / 60 for f in fl],
            "first_seq": [f.first + 1 for f in fl],
            "last_seq": [f.last + 1 for f in fl],
            "z_reference": np.array([zref] * len(fl), dtype=object),
        },
        lines,
        "LineStringZ",
        z_said=True,
    )
    out["camera_stations"] = layer("camera_stations", station_table(plan), pts, "PointZ", z_said=True)
    fps, _ = _reproject(plan, plan.footprints(), crs)
    pass_no = st.pass_no if st.pass_no is not None else np.ones(len(st), dtype=int)
    out["footprints"] = layer(
        "footprints",
        {"seq": st.seq.astype("int32"), "strip": st.strip.astype("int32"), "pass": pass_no.astype("int32")},
        fps,
        "Polygon",
    )
    if plan.promise_gaps is not None and not plan.promise_gaps.is_empty:
        gaps, _ = _reproject(plan, np.array([plan.promise_gaps]), crs)
        cov = plan.coverage
        out["promise_gaps"] = layer(
            "promise_gaps",
            {
                "area_m2": [float(plan.promise_gaps.area)],
                "promise": np.array(
                    [f"{cov.forward_images} images of one strip, {cov.side_strips} strips"], dtype=object
                ),
            },
            gaps,
            "MultiPolygon",
        )
    nf = plan.settings.no_fly
    if nf is not None and not nf.is_empty:
        out["no_fly"] = layer(
            "no_fly",
            {"name": np.array(["no-fly"], dtype=object)},
            _reproject(plan, np.array([nf]), crs)[0],
            "MultiPolygon",
        )
    else:  # always there, empty without zones, so a project's styles and joins find it
        out["no_fly"] = layer(
            "no_fly", {"name": np.array([], dtype=object)}, np.array([], dtype=object), "MultiPolygon"
        )
    gc = plan.ground_control
    if gc is not None:
        pts_gc = gc.points
        if crs == "utm":
            geom = shapely.points([p.x for p in pts_gc], [p.y for p in pts_gc])
        else:
            geom = shapely.points([p.lon for p in pts_gc], [p.lat for p in pts_gc])
        out["gcps"] = layer(
            "gcps",
            {
                "id": np.array([p.id for p in pts_gc], dtype=object),
                "role": np.array([p.role for p in pts_gc], dtype=object),
                "images": np.array([p.images_one_flight for p in pts_gc], dtype="int32"),
                "strips": np.array([p.strips for p in pts_gc], dtype="int32"),
                "flights": np.array([",".join(map(str, p.flights)) for p in pts_gc], dtype=object),
                "photos": np.array([" ".join(map(str, p.images)) for p in pts_gc], dtype=object),
                "easting_m": np.array([p.x for p in pts_gc]),
                "northing_m": np.array([p.y for p in pts_gc]),
                "lon": np.array([p.lon for p in pts_gc]),
                "lat": np.array([p.lat for p in pts_gc]),
                "ground_m": np.array([np.nan if p.ground_m is None else p.ground_m for p in pts_gc]),
            },
            geom,
            "Point",
        )
    summary = plan.summary().to_rows()
    out["plan_summary"] = Layer(
        "plan_summary",
        {
            "key": np.array([k for k, _ in summary], dtype=object),
            "value": np.array([v for _, v in summary], dtype=object),
        },
        None,
        None,
        None,
        DESCRIPTION["plan_summary"],
    )
    return out


def _line_3d(plan: FlightPlan, fl: Flight, segs: list[FlightSegment], crs: str, frame: str) -> BaseGeometry:
    """A flight's line through every waypoint, Z in the layer's altitude frame."""
    xyz = flight_line_xyz(plan, fl, segs, frame)
    line2d, _ = _reproject(plan, np.array([shapely.linestrings(xyz[:, :2])], dtype=object), crs)
    if shapely.get_num_geometries(line2d[0]) == 1 and shapely.get_num_coordinates(line2d[0]) == len(xyz):
        return shapely.linestrings(np.column_stack([shapely.get_coordinates(line2d[0]), xyz[:, 2]]))
    return shapely.force_3d(line2d[0], float(np.median(xyz[:, 2])))  # split at the antimeridian


#: Each layer's description (the GeoPackage's gpkg_contents.description).
DESCRIPTION = {
    "survey_area": "The survey area",
    "flight_lines": "One line a flight, home to home, a vertex at every waypoint",
    "camera_stations": "One point a photo, in flight order",
    "footprints": "Each photo's ground footprint on the ground under its station",
    "promise_gaps": "Where the area is not seen by the promised images and strips",
    "no_fly": "Zones the flight path never enters",
    "plan_summary": "The plan's printed numbers, key and value",
    "gcps": "Ground control points and checkpoints: the photos of one flight and the strips that see each",
}
