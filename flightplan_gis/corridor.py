"""Corridor mapping from a centreline: a road, river, pipeline or power line and a width.

The survey area is the centreline buffered by half the width (flat ends, round bends). The
centreline is simplified to straight *legs* (by a tenth of the width), and the corridor is
shared between them: each point belongs to the leg nearest it (a Voronoi partition of points
along the legs), so the shares meet on the bisectors of the bends, and where a curve comes back
near itself each arm keeps its own side. Each leg's share is laid out as one pass at the leg's
own azimuth, its strips parallel to the leg and centred on it, so strip *i* of every leg lies
at the same offset from the centreline: the offset lines, flown in order (the first along the
centreline, the next back, and so on), each leg's piece joined to the next at the bend. The
promise is laid out on each leg's share with that leg's strips alone, so it holds at every
bend, inside and outside; about each bend the stations both legs need no longer, counted with
both legs' photos, are then dropped (:mod:`.joints`), and the promise is counted with every
photo, a strip being its offset line on any leg.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString
from shapely.geometry.base import BaseGeometry

from .area import MAX_AREA_KM2, SurveyArea, proj_of, transformer, utm_epsg_for
from .coords import parse_point
from .errors import AreaError, InputError

#: The legs follow the centreline within this share of the corridor's width.
SIMPLIFY_SHARE = 0.1
#: Points along each leg a share of the width apart make the partition.
PARTITION_SHARE = 0.1
#: The widest corridor (m) and the narrowest.
WIDTH_RANGE_M = (1.0, 5000.0)


@dataclass(frozen=True)
class Leg:
    """A straight piece of the centreline (UTM grid) and the share of the corridor it flies."""

    start: tuple[float, float]
    end: tuple[float, float]
    part: BaseGeometry  # the corridor's points nearest this leg (UTM)

    @property
    def azimuth_deg(self) -> float:
        """Grid azimuth from start to end, 0..360."""
        return math.degrees(math.atan2(self.end[0] - self.start[0], self.end[1] - self.start[1])) % 360.0

    @property
    def centre(self) -> tuple[float, float]:
        return (0.5 * (self.start[0] + self.end[0]), 0.5 * (self.start[1] + self.end[1]))

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class Corridor:
    """A corridor: its legs in order along the centreline, and its width (ground metres)."""

    legs: tuple[Leg, ...]
    width_m: float

    def bends_deg(self) -> list[float]:
        """The turn at each joint between legs (degrees, 0 straight on, 180 back)."""
        out = []
        for a, b in zip(self.legs[:-1], self.legs[1:]):
            out.append(abs((b.azimuth_deg - a.azimuth_deg + 180.0) % 360.0 - 180.0))
        return out


def check_width(width_m: object) -> float:
    lo, hi = WIDTH_RANGE_M
    if isinstance(width_m, bool) or not isinstance(width_m, (int, float)) or not math.isfinite(width_m):
        raise InputError(f"corridor width must be a number of metres, got {width_m!r}")
    if not lo <= width_m <= hi:
        raise InputError(f"corridor width must be {lo:g} to {hi:g} m, got {width_m:g}")
    return float(width_m)


def parse_points(text: str) -> LineString:
    """``LAT,LON;LAT,LON;...`` (decimal degrees or DMS) -> a lon/lat centreline."""
    parts = [p for p in text.split(";") if p.strip()]
    if len(parts) < 2:
        raise InputError(f"a centreline takes two or more points LAT,LON separated by ';', got {len(parts)}")
    return LineString([parse_point(p) for p in parts])


class Centreline(NamedTuple):
    """A corridor's centreline (lon/lat), a name for the outputs, and what was said reading
    it (the datum shift from the file's CRS)."""

    line: LineString
    name: str
    notes: tuple[str, ...] = ()


def read_centreline(path: str | os.PathLike[str], layer: str | None = None, feature: str | None = None) -> Centreline:
    """The one line of a file (KML path, GeoJSON, GeoPackage or Shapefile line layer), lon/lat,
    and a name for the outputs; pieces that meet end to end are merged into one line."""
    from .area_files import one_layer_of, read_frame, safe_name

    path = Path(path)
    if not path.exists():
        raise AreaError(f"{path} does not exist")
    df = read_frame(path, layer)
    if layer is None:
        df = one_layer_of(path, df, "line", lambda g: g is not None and "LineString" in g.geom_type)
    if feature is not None:
        col = next((c for c in ("name", "Name", "NAME") if c in df.columns), None)
        if col is None:
            raise AreaError(f"{path}: features have no names, so ⟦feature⟧ cannot pick one")
        df = df[df[col].astype(str) == feature]
    lines = [
        part for g in df.geometry if g is not None for part in shapely.get_parts(g) if part.geom_type == "LineString"
    ]
    if not lines:
        kinds = sorted({g.geom_type for g in df.geometry if g is not None}) or ["no features"]
        raise AreaError(
            f"{path}: no line to follow (found {', '.join(kinds)}); a corridor needs its centreline as a line"
        )
    merged = shapely.line_merge(MultiLineString(lines)) if len(lines) > 1 else lines[0]
    if merged.geom_type != "LineString":
        raise AreaError(
            f"{path}: {len(shapely.get_parts(merged))} separate lines; a corridor follows one centreline: "
            "join them, or pick one with ⟦feature⟧"
        )
    line = LineString(np.asarray(merged.coords)[:, :2])
    return Centreline(line, safe_name(feature if feature is not None else path.stem), tuple(df.attrs.get("notes", ())))


def corridor_area(
    line_lonlat: LineString,
    width_m: float,
    name: str = "corridor",
    source: str = "",
    utm_epsg: int | None = None,
    max_area_km2: float = MAX_AREA_KM2,
    notes: tuple[str, ...] = (),
) -> tuple[SurveyArea, Corridor]:
    """The survey area of a corridor ``width_m`` wide about a lon/lat centreline, and its legs."""
    width_m = check_width(width_m)
    label = source or name
    xy = np.asarray(line_lonlat.coords, dtype=float)[:, :2]
    if len(xy) < 2 or not np.isfinite(xy).all():
        raise AreaError(f"{label}: the centreline needs two or more points")
    if not np.ptp(xy, axis=0).any():
        raise AreaError(
            f"{label}: the centreline has no length (all its points are the same); give two or more distinct points"
        )
    if np.abs(xy[:, 1]).max() > 84.0 or np.abs(xy[:, 0]).max() > 360.0:
        raise AreaError(f"{label}: the centreline's coordinates are not lon/lat degrees within UTM's 84° N to 80° S")
    c = line_lonlat.centroid
    epsg = utm_epsg if utm_epsg is not None else utm_epsg_for(c.x, c.y)
    fwd = transformer(4326, epsg)
    dense = np.asarray(shapely.segmentize(line_lonlat, 0.001).coords)[:, :2]
    ux, uy = fwd.transform(dense[:, 0], dense[:, 1])
    line = LineString(np.column_stack([ux, uy]))
    if line.length < 1e-6:
        raise AreaError(f"{label}: the centreline has no length")
    k = float(proj_of(epsg).get_factors(c.x, c.y).meridional_scale)  # ground metres to grid
    half = 0.5 * width_m * k
    poly_utm = line.buffer(half, cap_style="flat", join_style="round", quad_segs=16)
    back = transformer(epsg, 4326)
    coords = shapely.get_coordinates(poly_utm)
    lon, lat = back.transform(coords[:, 0], coords[:, 1])
    poly_ll = shapely.set_coordinates(poly_utm, np.column_stack([lon, lat]))
    area = SurveyArea.from_geometry(
        poly_ll, name=name, source=source or name, utm_epsg=epsg, max_area_km2=max_area_km2, repair=True
    )
    if notes:
        area = replace(area, notes=tuple(notes) + area.notes)
    legs = _legs(line, area.utm, width_m * k)
    return area, Corridor(legs=legs, width_m=width_m)


def _legs(line: LineString, corridor_utm: BaseGeometry, width: float) -> tuple[Leg, ...]:
    """The simplified centreline's legs, each with the share of the corridor nearest it."""
    simple = line.simplify(SIMPLIFY_SHARE * width, preserve_topology=False)
    pts = np.asarray(simple.coords)
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-6])
    pts = pts[keep]
    ends = list(zip(map(tuple, pts[:-1]), map(tuple, pts[1:])))
    if len(ends) == 1:
        return (Leg(ends[0][0], ends[0][1], corridor_utm),)
    step = PARTITION_SHARE * width
    seeds, owner = [], []
    for i, (a, b) in enumerate(ends):
        n = max(2, int(math.ceil(math.dist(a, b) / step)))
        t = (np.arange(n) + 0.5) / n  # inside the leg: a bend's vertex belongs to neither
        seeds.append(np.column_stack([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]))
        owner.append(np.full(n, i))
    sx = np.concatenate(seeds)
    own = np.concatenate(owner)
    frame = shapely.box(*corridor_utm.bounds).buffer(2 * width)
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(sx), extend_to=frame))
    # each cell holds exactly one seed: match them
    tree = shapely.STRtree(cells)
    pi, ci = tree.query(shapely.points(sx), predicate="within")
    cell_owner = np.full(len(cells), -1)
    cell_owner[ci] = own[pi]
    legs = []
    for i, (a, b) in enumerate(ends):
        mine = cells[cell_owner == i]
        part = shapely.intersection(shapely.union_all(mine), corridor_utm) if len(mine) else shapely.Polygon()
        legs.append(Leg(a, b, part))
    return tuple(legs)
