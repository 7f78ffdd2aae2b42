"""Survey areas: read them from GIS files or corners, validate, pick the UTM zone, reproject.

Geometry is kept twice: in WGS84 lon/lat as read, and in the area's UTM zone (metres),
where all planning happens. Holes are kept: they are not mapped.
"""

from __future__ import annotations

import functools
import math
import os
import re
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from pyproj import CRS, Transformer
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from .coords import parse_corners
from .errors import AreaError

#: Default upper bound of a survey area (km²); ``max_area_km2`` overrides it.
MAX_AREA_KM2 = 1000.0
#: Smallest area worth planning (m²): below it the input is almost surely in wrong units.
MIN_AREA_M2 = 10.0
#: UTM's latitude range (beyond it a polar stereographic projection is needed).
UTM_LAT_MIN, UTM_LAT_MAX = -80.0, 84.0
#: Safety limits on KMZ archives: uncompressed size, and size over compressed size.
KMZ_MAX_BYTES = 256 * 1024 * 1024
KMZ_MAX_RATIO = 200

READABLE = (".kml", ".kmz", ".geojson", ".json", ".gpkg", ".shp", ".zip")

_WGS84 = CRS.from_epsg(4326)


@functools.lru_cache(maxsize=64)
def transformer(src, dst) -> Transformer:
    """A lon/lat-ordered pyproj Transformer, built once a pair (building one takes ms)."""
    return Transformer.from_crs(src, dst, always_xy=True)


@functools.lru_cache(maxsize=16)
def proj_of(epsg: int):
    from pyproj import Proj

    return Proj(f"EPSG:{epsg}")


def utm_epsg_for(lon: float, lat: float) -> int:
    """EPSG code of the UTM zone (WGS84) holding a point, north or south, with the zone
    exceptions of the standard grid: 32V over south-western Norway (56-64 N, 3-12 E) and the
    Svalbard zones 31X, 33X, 35X, 37X (72-84 N)."""
    return (32600 if lat >= 0 else 32700) + utm_zone_for(lon, lat)


def utm_zone_for(lon: float, lat: float) -> int:
    lon = (lon + 180.0) % 360.0 - 180.0
    zone = int(math.floor((lon + 180.0) / 6.0)) % 60 + 1
    if 56.0 <= lat < 64.0 and 3.0 <= lon < 12.0:
        return 32
    if 72.0 <= lat <= 84.0 and 0.0 <= lon < 42.0:
        for west, z in ((0.0, 31), (9.0, 33), (21.0, 35), (33.0, 37)):
            if lon >= west:
                zone = z
    return zone


def _is_exception(lon: float, lat: float) -> bool:
    lon = (lon + 180.0) % 360.0 - 180.0
    return utm_zone_for(lon, lat) != int(math.floor((lon + 180.0) / 6.0)) % 60 + 1


def check_utm_epsg(epsg: int) -> int:
    if not (32601 <= epsg <= 32660 or 32701 <= epsg <= 32760):
        raise AreaError(f"⟦utm_epsg⟧ {epsg} is not a WGS84 UTM zone: use 32601..32660 (north) or 32701..32760 (south)")
    return epsg


#: Largest share by which the area in the chosen UTM zone may differ from the area on the
#: ellipsoid before the area is refused as too wide for one zone (0.5 %: about 480 km from
#: the central meridian; a zone's own edge is 0.19 %).
MAX_ZONE_AREA_ERROR = 0.005
#: Edges are densified to this spacing in degrees before projecting: an edge is straight in
#: lon/lat (RFC 7946), not in UTM.
DENSIFY_DEG = 0.001
#: Up to this many points the convergence is PROJ's at each; beyond, interpolated on a grid
#: of this many points a side.
CONVERGENCE_EXACT_UP_TO = 5000
CONVERGENCE_GRID = 65


def _repair(g, where: str):
    """--repair: each polygon becomes its outer ring made valid, less its holes made valid.

    A repair never adds area and never drops a hole: a hole that reaches outside its outer
    ring (a hole larger than the ring, or beside it) is refused, since no repair can tell
    what was meant.
    """
    with np.errstate(invalid="ignore"):
        return _repair_parts(g, where)


def _repair_parts(g, where: str):
    parts = []
    for poly in _polygons_only(g):
        shell = shapely.union_all(_polygons_only(shapely.make_valid(Polygon(poly.exterior))))
        holes = [shapely.union_all(_polygons_only(shapely.make_valid(Polygon(r)))) for r in poly.interiors]
        for h in holes:
            if h.is_empty or h.area == 0:
                continue
            outside = h.difference(shell).area
            if outside > 1e-6 * h.area:
                c = h.representative_point()
                lon = (c.x + 180) % 360 - 180
                raise AreaError(
                    f"{where}: a hole near lat {c.y:.6f}, lon {lon:.6f} reaches outside its polygon's outer ring "
                    f"({outside / h.area * 100:.0f} % of it); ⟦repair⟧ will not guess what was meant: fix the hole"
                )
        parts.append(shell.difference(shapely.union_all(holes)) if holes else shell)
    out = _polygons_only(shapely.union_all(parts))
    if not out:
        raise AreaError(f"{where}: nothing left after ⟦repair⟧")
    return _as_multi(out)


def _geodesic_area(g) -> float:
    """Area on the WGS84 ellipsoid (m²), holes subtracted (rings oriented first)."""
    from pyproj import Geod
    from shapely.geometry.polygon import orient

    geod = Geod(ellps="WGS84")
    return sum(float(geod.geometry_area_perimeter(orient(p, 1.0))[0]) for p in _polygons_only(g))


def _checked_lonlat(g, label: str):
    """Latitudes and longitudes in range, and the area shifted east by 360 degrees when it
    crosses the antimeridian: (the geometry, the shift)."""
    minx, miny, maxx, maxy = g.bounds
    if miny < -90 or maxy > 90:
        hint = " (are longitude and latitude swapped?)" if minx >= -90 and maxx <= 90 else ""
        raise AreaError(f"{label}: latitude {maxy if maxy > 90 else miny:g} is outside -90..90{hint}")
    if minx < -180 or maxx > 360:
        raise AreaError(f"{label}: longitude outside -180..180 ({minx:g}..{maxx:g})")
    shift = 0.0
    if maxx - minx > 180:
        # across the antimeridian: shift the western longitudes by 360 and see if it closes up
        shifted = shapely.transform(
            g, lambda c: np.column_stack([np.where(c[:, 0] < 0, c[:, 0] + 360, c[:, 0]), c[:, 1]])
        )
        sx0, _, sx1, _ = shifted.bounds
        if sx1 - sx0 >= 180:
            raise AreaError(f"{label}: spans {maxx - minx:.0f} degrees of longitude; not a survey area")
        g, shift = shifted, 360.0
    if maxy > UTM_LAT_MAX or miny < UTM_LAT_MIN:
        raise AreaError(
            f"{label}: reaches latitude {maxy if maxy > UTM_LAT_MAX else miny:.2f}, beyond UTM's "
            f"{UTM_LAT_MIN:g}..{UTM_LAT_MAX:g}; polar areas are not supported"
        )
    return g, shift


def _valid_or_repaired(g, label: str, repair: bool):
    """An invalid polygon repaired when asked, else refused with the reason and the place."""
    if repair:
        return _repair(g, label)
    reason = shapely.is_valid_reason(g)
    where = ""
    if "[" in reason:
        try:
            xs, ys = reason[reason.index("[") + 1 : reason.index("]")].split()[:2]
            lon = (float(xs) + 180) % 360 - 180
            where = f" near lat {float(ys):.6f}, lon {lon:.6f}"
        except ValueError:
            where = ""
    what = reason.split("[")[0].strip().lower() or "invalid geometry"
    raise AreaError(f"{label}: the polygon is not valid: {what}{where}; fix it or pass ⟦repair⟧")


def _projected_checked(g, epsg: int, label: str, max_area_km2: float, chosen: bool = False):
    """The area densified and projected into ``epsg``, refused when larger than the limit,
    distorted by the zone beyond MAX_ZONE_AREA_ERROR, or too small to survey; ``chosen``:
    the zone is the user's (--utm-epsg), so a distortion is said to be the zone's fault."""
    t = transformer(4326, epsg)
    dense = shapely.segmentize(g, DENSIFY_DEG)
    utm = shapely.transform(dense, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
    if not utm.is_valid:
        with np.errstate(invalid="ignore"):  # coordinates far outside the zone are not finite
            utm = _as_multi(_polygons_only(shapely.make_valid(utm)) or [Polygon()])
    area = utm.area
    if area > max_area_km2 * 1e6:
        raise AreaError(
            f"{label}: the area is {area / 1e6:,.0f} km², larger than the {max_area_km2:g} km² limit; "
            "split it, or raise the limit with ⟦max_area_km2⟧"
        )
    geodesic = _geodesic_area(dense)
    error = abs(area / geodesic - 1.0) if geodesic > 0 and math.isfinite(area) else math.inf
    if not error <= MAX_ZONE_AREA_ERROR and chosen:
        c = g.centroid
        own = utm_epsg_for((c.x + 180) % 360 - 180, c.y)
        raise AreaError(
            f"{label}: EPSG:{epsg} (⟦utm_epsg⟧) is not this area's zone: it would distort the area by "
            f"{min(error, 1.0) * 100:.1f} %; the area lies in EPSG:{own}: give ⟦utm_epsg⟧ {own} or leave it out"
        )
    if not error <= MAX_ZONE_AREA_ERROR:
        span = g.bounds[2] - g.bounds[0]
        raise AreaError(
            f"{label}: the area spans {span:.2f} degrees of longitude, too wide for one UTM zone "
            f"(EPSG:{epsg} would distort its area by {min(error, 1.0) * 100:.1f} %, more than "
            f"{MAX_ZONE_AREA_ERROR * 100:g} %); plan parts that far apart one at a time (⟦feature⟧), "
            "or choose the zone with ⟦utm_epsg⟧"
        )
    if area < MIN_AREA_M2:
        raise AreaError(
            f"{label}: the area is {area:.2f} m², too small to survey (minimum {MIN_AREA_M2:g} m²); "
            "check the coordinates' units"
        )
    return utm


def _polygons_only(geom: BaseGeometry | None) -> list[Polygon]:
    """The polygons inside any geometry (GeometryCollection, MultiPolygon...), 2D."""
    if geom is None or geom.is_empty:
        return []
    geom = shapely.force_2d(geom)
    out = []
    for part in shapely.get_parts(geom):
        if isinstance(part, Polygon):
            out.append(part)
        elif part.geom_type in ("MultiPolygon", "GeometryCollection"):
            out.extend(_polygons_only(part))
    return [p for p in out if not p.is_empty]


def _as_multi(polys) -> MultiPolygon | Polygon:
    if len(polys) == 1:
        return polys[0]
    return MultiPolygon(polys)


# --- safety checks before GDAL sees a file --------------------------------------------------


def _check_xml_text(head: bytes, where: str) -> None:
    """Reject document type declarations: real KML has none, and entities are an attack."""
    probe = head[:65536].lower()
    if b"<!doctype" in probe or b"<!entity" in probe:
        raise AreaError(
            f"{where} declares a DOCTYPE or entities, which KML never needs; they are not expanded "
            "for safety: remove the declaration"
        )


_KML_POLYGON = re.compile(rb"<(?:[\w-]+:)?Polygon\b.*?</(?:[\w-]+:)?Polygon\s*>", re.S)
_KML_OUTER = re.compile(rb"<(?:[\w-]+:)?outerBoundaryIs\b")


def _check_kml_rings(data: bytes, where: str) -> None:
    """A KML Polygon has one outer boundary. GDAL keeps the first of several and drops the
    rest without a word (a field lost from the plan): refuse such a polygon instead."""
    for k, m in enumerate(_KML_POLYGON.finditer(data), start=1):
        n = len(_KML_OUTER.findall(m.group(0)))
        if n > 1:
            raise AreaError(
                f"{where}: polygon {k} has {n} outer boundaries, and KML allows one; write each as its own "
                "Polygon (inside a MultiGeometry to keep them one feature)"
            )


def _check_kmz(path: Path) -> None:
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError):
        raise AreaError(f"{path} is not a KMZ (zip) archive; re-save it from Google Earth") from None
    with zf:
        infos = zf.infolist()
        kmls = [i for i in infos if i.filename.lower().endswith(".kml")]
        if not kmls:
            raise AreaError(f"{path} holds no .kml document; a KMZ needs a doc.kml inside")
        total = sum(i.file_size for i in infos)
        packed = max(1, sum(i.compress_size for i in infos))
        if total > KMZ_MAX_BYTES or total / packed > KMZ_MAX_RATIO:
            raise AreaError(
                f"{path} would expand to {total / 1e6:.0f} MB ({total / packed:.0f}x its size); "
                "refusing to unpack it (not a survey area?)"
            )
        for info in kmls:
            with zf.open(info) as fh:
                data = fh.read()
            _check_xml_text(data[:65536], f"{path}:{info.filename}")
            _check_kml_rings(data, f"{path}:{info.filename}")


def read_frame(path: Path, layer: str | None):
    """Read every layer (or one) with geopandas' pyogrio engine into one GeoDataFrame (EPSG:4326)."""
    import geopandas as gpd
    import pandas as pd
    import pyogrio

    try:
        layers = [layer] if layer else [str(row[0]) for row in pyogrio.list_layers(path)]
    except Exception as exc:  # pyogrio raises DataSourceError and friends
        raise AreaError(f"cannot read {path}: {_gdal_message(exc)}") from None
    if not layers:
        raise AreaError(f"{path} has no layers")
    if layer is None and {"survey_area", "footprints", "plan_summary"} <= set(layers):
        # this planner's own output: its area is the survey_area layer, not that layer united
        # with every footprint, flight line and gap beside it
        layers = ["survey_area"]
    frames = []
    for name in layers:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                df = gpd.read_file(path, layer=name, engine="pyogrio")
        except UnicodeDecodeError:
            try:
                df = gpd.read_file(path, layer=name, engine="pyogrio", encoding="latin-1")
            except Exception as exc:
                raise AreaError(f"cannot read {path}: text is not UTF-8 ({_gdal_message(exc)})") from None
        except Exception as exc:
            msg = _gdal_message(exc)
            if layer and "not found" in msg.lower():
                raise AreaError(f"{path} has no layer {layer!r}; layers: {', '.join(_layers(path))}") from None
            df = _read_layer_leniently(path, name)
            if df is None:
                raise AreaError(f"cannot read {path}: {msg}") from None
        if not isinstance(df, gpd.GeoDataFrame) or "geometry" not in df:
            continue  # a table without geometry (the planner's own plan_summary, say)
        if df.crs is None and len(df):
            minx, miny, maxx, maxy = df.total_bounds
            if not (-180 <= minx <= 360 and -180 <= maxx <= 360 and miny >= -90.5 and maxy <= 90.5):
                raise AreaError(
                    f"{path} has no CRS and its coordinates ({minx:.0f}, {miny:.0f}) are not degrees: "
                    "add its .prj (or save it with a CRS)"
                )
            df = df.set_crs(4326)
        elif df.crs is not None and not df.crs.equals(_WGS84):
            df = df.to_crs(4326)
        df["__layer"] = name
        frames.append(df)
    if not frames:
        raise AreaError(f"{path} has no layer with geometry; give a file with the area's polygon")
    return pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]


def _wkb_type(w: bytes) -> int:
    """The 2D geometry type of a WKB blob (3 polygon, 6 multipolygon...), ISO or EWKB."""
    if len(w) < 5:
        return 0
    t = int.from_bytes(w[1:5], "little" if w[0] == 1 else "big")
    return (t & 0x0FFFFFFF) % 1000


def _read_layer_leniently(path: Path, name: str):
    """A layer whose features shapely cannot all build (a one-point gx:Track beside the area's
    polygon): read as WKB and keep the features that are geometries; None if none is."""
    import geopandas as gpd
    import pyogrio.raw

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            meta, _, wkb, _ = pyogrio.raw.read(path, layer=name)
    except Exception:
        return None
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        geoms = shapely.from_wkb(wkb, on_invalid="ignore")
    bad = [w for w, g in zip(wkb, geoms) if g is None and w is not None]
    if any(_wkb_type(w) in (3, 6) for w in bad):
        return None  # a broken polygon is the area's: its own error says what is wrong
    geoms = geoms[[g is not None for g in geoms]]
    if not len(geoms):
        return gpd.GeoDataFrame({"Name": []}, geometry=[], crs=meta.get("crs"))
    return gpd.GeoDataFrame({"Name": [""] * len(geoms)}, geometry=list(geoms), crs=meta.get("crs"))


def _layers(path) -> list[str]:
    import pyogrio

    try:
        return [str(r[0]) for r in pyogrio.list_layers(path)]
    except Exception:
        return []


def _gdal_message(exc: Exception) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return text[:300]


# --- the survey area --------------------------------------------------------------------------


@dataclass(frozen=True)
class SurveyArea:
    """A survey polygon (holes kept) in WGS84 and in its UTM zone."""

    name: str
    wgs84: Polygon | MultiPolygon
    utm_epsg: int
    utm: Polygon | MultiPolygon
    lon_shift: float = 0.0  # 360 when the area crosses the antimeridian and was shifted east
    source: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_utm(self):
        return transformer(4326, self.utm_epsg)

    def to_wgs84(self):
        return transformer(self.utm_epsg, 4326)

    def lonlat(self, x, y):
        """UTM metres -> lon, lat degrees (arrays); lon normalised to -180..180."""
        lon, lat = self.to_wgs84().transform(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        lon = (np.asarray(lon) + 180.0) % 360.0 - 180.0
        return lon, np.asarray(lat)

    def xy(self, lon, lat):
        lon = np.asarray(lon, dtype=float)
        if self.lon_shift:
            lon = np.where(lon < 0, lon + self.lon_shift, lon)
        return self.to_utm().transform(lon, np.asarray(lat, dtype=float))

    @property
    def convergence_deg(self) -> float:
        """Meridian convergence at the centroid: true azimuth = grid azimuth + this."""
        c = self.wgs84.centroid
        return float(proj_of(self.utm_epsg).get_factors(c.x, c.y).meridian_convergence)

    def convergence_at(self, lon, lat) -> np.ndarray:
        """Meridian convergence (deg) at each point: true azimuth = grid azimuth + this.

        PROJ's own at every point of a few thousand; for more, PROJ's on a grid of
        ``CONVERGENCE_GRID`` x ``CONVERGENCE_GRID`` points over their extent, interpolated
        bilinearly (the convergence is smooth: within 1e-6 degrees of PROJ's over a zone's
        width, tested)."""
        lon = np.asarray(lon, dtype=float)
        lat = np.asarray(lat, dtype=float)
        proj = proj_of(self.utm_epsg)
        if lon.size <= CONVERGENCE_EXACT_UP_TO:
            return np.asarray(proj.get_factors(lon, lat).meridian_convergence, dtype=float)
        n = CONVERGENCE_GRID
        gx = np.linspace(lon.min(), lon.max(), n)
        gy = np.linspace(lat.min(), lat.max(), n)
        mx, my = np.meshgrid(gx, gy)
        g = np.asarray(proj.get_factors(mx.ravel(), my.ravel()).meridian_convergence, dtype=float).reshape(n, n)
        fx = np.clip((lon - gx[0]) / max(gx[-1] - gx[0], 1e-300) * (n - 1), 0, n - 1)
        fy = np.clip((lat - gy[0]) / max(gy[-1] - gy[0], 1e-300) * (n - 1), 0, n - 1)
        i = np.minimum(fx.astype(int), n - 2)
        j = np.minimum(fy.astype(int), n - 2)
        tx, ty = fx - i, fy - j
        return (
            g[j, i] * (1 - tx) * (1 - ty)
            + g[j, i + 1] * tx * (1 - ty)
            + g[j + 1, i] * (1 - tx) * ty
            + g[j + 1, i + 1] * tx * ty
        )

    @functools.cached_property
    def area_m2(self) -> float:
        """The area on the WGS84 ellipsoid (m²), not on the UTM grid."""
        return _geodesic_area(self.wgs84)

    @functools.cached_property
    def scale_factor(self) -> float:
        """UTM's point scale factor k at the centroid: a ground metre is k grid metres there
        (0.9996 on the central meridian, about 1.001 at a zone's edge)."""
        c = self.wgs84.centroid
        return float(proj_of(self.utm_epsg).get_factors(c.x, c.y).meridional_scale)

    def project(self, geom_wgs84: BaseGeometry) -> BaseGeometry:
        """A lon/lat geometry into this area's UTM zone (antimeridian shift applied)."""
        t = self.to_utm()
        shift = self.lon_shift
        if shift:
            # shifted before it is densified: an edge written from 179.9 to -179.9 spans 0.2
            # degrees, not 359.8 (densified first, a zone became 720,000 vertices)
            geom_wgs84 = shapely.transform(
                geom_wgs84, lambda c: np.column_stack([np.where(c[:, 0] < 0, c[:, 0] + shift, c[:, 0]), c[:, 1]])
            )

        def fn(coords):
            x, y = t.transform(coords[:, 0], coords[:, 1])
            return np.column_stack([x, y])

        return shapely.transform(shapely.segmentize(geom_wgs84, DENSIFY_DEG), fn)

    # --- constructors ---------------------------------------------------------------------

    @classmethod
    def from_geometry(
        cls,
        geom: BaseGeometry,
        name: str = "area",
        repair: bool = False,
        max_area_km2: float = MAX_AREA_KM2,
        source: str = "",
        utm_epsg: int | None = None,
    ) -> SurveyArea:
        """Validate a lon/lat geometry and build the area in its UTM zone."""
        label = source or name
        polys = _polygons_only(geom)
        if not polys:
            kind = geom.geom_type if geom is not None and not geom.is_empty else "nothing"
            raise AreaError(f"{label}: no polygon to survey (found {kind}); draw the area as a polygon")
        g, shift = _checked_lonlat(_as_multi(polys), label)
        if shift and len(polys) > 1:
            # parts split at the antimeridian (RFC 7946 asks GeoJSON writers to cut there) meet
            # again along lon 180 once shifted: one polygon, not two touching ones
            g = _as_multi(_polygons_only(shapely.union_all(shapely.get_parts(g))))
        if not g.is_valid:
            g = _valid_or_repaired(g, label, repair)
        c = g.centroid
        lon_c = (c.x + 180) % 360 - 180
        notes = []
        if utm_epsg is not None:
            epsg = check_utm_epsg(int(utm_epsg))
        else:
            epsg = utm_epsg_for(lon_c, c.y)
            if _is_exception(lon_c, c.y):
                notes.append(f"planned in EPSG:{epsg}, the UTM zone exception that holds the area (32V or Svalbard)")
        utm = _projected_checked(g, epsg, label, max_area_km2, chosen=utm_epsg is not None)
        if shift:
            notes.append("the area crosses the antimeridian; planned in one UTM zone")
        zones = {utm_epsg_for(x, c.y) for x in (g.bounds[0], g.bounds[2])} | {epsg}
        if len(zones) > 1:
            notes.append(
                f"the area spans {len(zones)} UTM zones; planned in EPSG:{epsg}"
                + (" (its centroid's)" if utm_epsg is None else " (⟦utm_epsg⟧)")
            )
        return cls(name=name, wgs84=g, utm_epsg=epsg, utm=utm, lon_shift=shift, source=source, notes=tuple(notes))

    @classmethod
    def from_corners(cls, text: str, name: str = "corners", **kw) -> SurveyArea:
        """The NW;NE;SE;SW corners (Wade 2014, Appendix A) as a polygon."""
        pts = parse_corners(text)
        return cls.from_geometry(Polygon(pts), name=name, source="corners", **kw)

    @classmethod
    def read(
        cls,
        path: str | os.PathLike,
        layer: str | None = None,
        feature: str | None = None,
        repair: bool = False,
        max_area_km2: float = MAX_AREA_KM2,
        utm_epsg: int | None = None,
    ) -> SurveyArea:
        """Read a survey area file; several polygons make their union unless ``feature`` picks one."""
        path = Path(path)
        geom, name = read_polygons(path, layer=layer, feature=feature)
        return cls.from_geometry(
            geom, name=name, repair=repair, max_area_km2=max_area_km2, source=str(path), utm_epsg=utm_epsg
        )


def read_polygons(path, layer: str | None = None, feature: str | None = None):
    """All polygons of a file (lon/lat) as one geometry, and a name for the outputs."""
    path = Path(path)
    if not path.exists():
        raise AreaError(f"{path} does not exist")
    if path.is_dir():
        raise AreaError(f"{path} is a folder; give the area file")
    suffix = path.suffix.lower()
    if suffix not in READABLE:
        raise AreaError(f"{path}: unknown format {suffix or '(none)'}; use KML, KMZ, GeoJSON, GeoPackage or Shapefile")
    if path.stat().st_size == 0:
        raise AreaError(f"{path} is empty")
    data: bytes | None = None  # a KML's bytes, read once for the checks and the plain reader
    if suffix == ".kml":
        data = path.read_bytes()
        _check_xml_text(data[:65536], str(path))
        _check_kml_rings(data, str(path))
    elif suffix == ".kmz":
        _check_kmz(path)
    fast = _read_plain(path, suffix, data) if layer is None else None
    if fast is not None:
        return _pick_feature(path, fast, feature)
    df = read_frame(path, layer)
    name_col = next((c for c in ("name", "Name", "NAME") if c in df.columns), None)
    if feature is not None:
        if name_col is None:
            raise AreaError(f"{path}: features have no names, so ⟦feature⟧ cannot pick one")
        names = df[name_col].astype(str)
        pick = df[names == feature]
        if pick.empty:
            known = sorted({n for n, g in zip(names, df.geometry) if _polygons_only(g)})
            raise AreaError(f"{path}: no feature named {feature!r}; polygons: {', '.join(known[:10]) or 'none'}")
        df = pick
    polys = [p for g in df.geometry for p in _polygons_only(g)]
    if not polys:
        kinds = sorted({g.geom_type for g in df.geometry if g is not None})
        found = ", ".join(kinds) if kinds else "no features"
        hint = " (a line: give ⟦corridor_width_m⟧ to map a corridor along it)" if "LineString" in found else ""
        raise AreaError(f"{path}: no polygon to survey (found {found}); the area must be a polygon{hint}")
    geom = shapely.union_all(polys) if len(polys) > 1 else polys[0]
    if feature is not None:
        name = feature
    else:
        name = path.stem
    return geom, safe_name(name)


def _pick_feature(path: Path, features: list[tuple[str, list[Polygon]]], feature: str | None):
    """(name, polygons) features -> the area (all, or the one named) and its output name."""
    if feature is not None:
        # every feature of that name, as the GeoPackage path takes them: two parcels both
        # called "Field" are one field to survey, never only the first of them
        picked = [p for name, polys in features if name == feature for p in polys]
        if not picked:
            known = sorted({name for name, polys in features if polys and name})
            raise AreaError(f"{path}: no feature named {feature!r}; polygons: {', '.join(known[:10]) or 'none'}")
        features = [(feature, picked)]
    polys = [p for _, ps in features for p in ps]
    geom = shapely.union_all(polys) if len(polys) > 1 else polys[0]
    return geom, safe_name(feature if feature is not None else path.stem)


def _read_plain(path: Path, suffix: str, data: bytes | None = None):
    """Plain KML and GeoJSON polygons read without GDAL (a small plan starts in a third of
    the time): a list of (name, polygons), or None to let GDAL read the file (and word any
    error) whenever it holds anything this reader does not fully understand."""
    try:
        if suffix == ".kml":
            return _plain_kml(data if data is not None else path.read_bytes())
        if suffix in (".geojson", ".json"):
            return _plain_geojson(path.read_bytes())
    except Exception:  # malformed, unusual or not ours to judge: GDAL reads it and words the error
        return None
    return None


def _ring(coords) -> np.ndarray | None:
    a = np.asarray(coords, dtype=float)
    if a.ndim != 2 or a.shape[0] < 4 or a.shape[1] < 2 or not np.isfinite(a).all() or not (a[0] == a[-1]).all():
        return None
    return a[:, :2]


def _plain_geojson(data: bytes):
    import json

    doc = json.loads(data.decode("utf-8"))
    if not isinstance(doc, dict) or "crs" in doc:
        return None  # a pre-RFC 7946 CRS member: GDAL knows them
    items = doc["features"] if doc.get("type") == "FeatureCollection" else [doc]
    out = []
    for f in items:
        g = f.get("geometry") if f.get("type") == "Feature" else f
        props = (f.get("properties") or {}) if f.get("type") == "Feature" else {}
        if g is None or g.get("type") not in ("Polygon", "MultiPolygon"):
            return None
        parts = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
        polys = []
        for rings in parts:
            rr = [_ring(r) for r in rings]
            if not rr or any(r is None for r in rr):
                return None
            polys.append(Polygon(rr[0], rr[1:]))
        name = next((str(props[k]) for k in ("name", "Name", "NAME") if props.get(k) is not None), "")
        out.append((name, polys))
    return out or None


def _plain_kml(data: bytes):
    import xml.etree.ElementTree as ET

    low = data.lower()
    if b"<!doctype" in low or b"<!entity" in low:
        return None  # GDAL's path refuses it with the reason
    root = ET.fromstring(data)
    kml = "{http://www.opengis.net/kml/2.2}"
    if not root.tag.startswith(kml):
        return None
    out = []
    for pm in root.iter(f"{kml}Placemark"):
        name = (pm.findtext(f"{kml}name") or "").strip()
        polys = []
        for poly in pm.iter(f"{kml}Polygon"):
            outer = poly.findall(f"{kml}outerBoundaryIs/{kml}LinearRing/{kml}coordinates")
            inner = poly.findall(f"{kml}innerBoundaryIs/{kml}LinearRing/{kml}coordinates")
            rings = [_ring([c.split(",") for c in (e.text or "").split()]) for e in outer + inner]
            if len(outer) != 1 or any(r is None for r in rings):
                return None
            polys.append(Polygon(rings[0], rings[1:]))
        kinds = {el.tag for el in pm.iter()} - {
            f"{kml}{t}"
            for t in (
                "Placemark",
                "name",
                "description",
                "styleUrl",
                "Polygon",
                "outerBoundaryIs",
                "innerBoundaryIs",
                "LinearRing",
                "coordinates",
                "tessellate",
                "altitudeMode",
                "extrude",
                "MultiGeometry",
                "visibility",
            )
        }
        if kinds or not polys:
            return None  # other geometries or extensions: GDAL reads them
        out.append((name, polys))
    return out or None


def safe_name(name: str) -> str:
    """A file-name stem from a feature's name: letters, digits, - and _, at most 100 bytes
    (outputs add their suffixes; a file name is at most 255 bytes)."""
    keep = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name.strip())
    keep = keep.encode("utf-8")[:100].decode("utf-8", "ignore")
    return keep.strip("_") or "area"


def read_no_fly(path, area: SurveyArea) -> Polygon | MultiPolygon:
    """No-fly zones from a file, in the area's UTM zone."""
    geom, _ = read_polygons(path)
    if not geom.is_valid:
        geom = shapely.make_valid(geom)
    return area.project(_as_multi(_polygons_only(geom)))
