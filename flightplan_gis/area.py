"""Survey areas: read them from GIS files or corners, validate, pick the UTM zone, reproject.

Geometry is kept twice: in WGS84 lon/lat as read, and in the area's UTM zone (metres),
where all planning happens. Holes are kept: they are not mapped.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict, Unpack

import numpy as np
import numpy.typing as npt
import shapely
from pyproj import CRS, Transformer
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from .area_files import DENSIFY_DEG, polygons_only, read_polygons
from .coords import parse_corners
from .errors import AreaError

if TYPE_CHECKING:
    from pyproj import Proj

#: Default upper bound of a survey area (km²); ``max_area_km2`` overrides it.
MAX_AREA_KM2 = 1000.0
#: Smallest area worth planning (m²): below it the input is almost surely in wrong units.
MIN_AREA_M2 = 10.0
#: UTM's latitude range (beyond it a polar stereographic projection is needed).
UTM_LAT_MIN, UTM_LAT_MAX = -80.0, 84.0


_WGS84 = CRS.from_epsg(4326)


@functools.lru_cache(maxsize=64)
def transformer(src: int | str | CRS, dst: int | str | CRS) -> Transformer:
    """A lon/lat-ordered pyproj Transformer, built once a pair (building one takes ms)."""
    return Transformer.from_crs(src, dst, always_xy=True)


@functools.lru_cache(maxsize=16)
def proj_of(epsg: int) -> Proj:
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
#: Up to this many points the convergence is PROJ's at each; beyond, interpolated on a grid
#: of this many points a side.
CONVERGENCE_EXACT_UP_TO = 5000
CONVERGENCE_GRID = 65


def _repair(g: BaseGeometry, where: str) -> MultiPolygon | Polygon:
    """--repair: each polygon becomes its outer ring made valid, less its holes made valid.

    A repair never adds area and never drops a hole: a hole that reaches outside its outer
    ring (a hole larger than the ring, or beside it) is refused, since no repair can tell
    what was meant.
    """
    with np.errstate(invalid="ignore"):
        return _repair_parts(g, where)


def _repair_parts(g: BaseGeometry, where: str) -> MultiPolygon | Polygon:
    parts = []
    for poly in polygons_only(g):
        shell = shapely.union_all(polygons_only(shapely.make_valid(Polygon(poly.exterior))))
        holes = [shapely.union_all(polygons_only(shapely.make_valid(Polygon(r)))) for r in poly.interiors]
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
    out = polygons_only(shapely.union_all(parts))
    if not out:
        raise AreaError(f"{where}: nothing left after ⟦repair⟧")
    return _as_multi(out)


def _geodesic_area(g: BaseGeometry) -> float:
    """Area on the WGS84 ellipsoid (m²), holes subtracted (rings oriented first)."""
    from pyproj import Geod
    from shapely.geometry.polygon import orient

    geod = Geod(ellps="WGS84")
    return sum(float(geod.geometry_area_perimeter(orient(p, 1.0))[0]) for p in polygons_only(g))


def _checked_lonlat(g: BaseGeometry, label: str) -> tuple[BaseGeometry, float]:
    """Latitudes and longitudes in range, and the area shifted east by 360 degrees when it
    crosses the antimeridian: (the geometry, the shift)."""
    minx, miny, maxx, maxy = g.bounds
    if max(abs(minx), abs(maxx), abs(miny), abs(maxy)) > 1000:
        raise AreaError(
            f"{label}: its coordinates ({minx:.0f}, {miny:.0f}) look projected (metres or feet), not "
            "lon/lat degrees: KML and GeoJSON are lon/lat (WGS 84); reproject it to EPSG:4326, or save it "
            "as a GeoPackage with its CRS"
        )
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


def _valid_or_repaired(g: BaseGeometry, label: str, repair: bool) -> MultiPolygon | Polygon:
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


def _projected_checked(
    g: BaseGeometry, epsg: int, label: str, max_area_km2: float, chosen: bool = False
) -> Polygon | MultiPolygon:
    """The area densified and projected into ``epsg``, refused when larger than the limit,
    distorted by the zone beyond MAX_ZONE_AREA_ERROR, or too small to survey; ``chosen``:
    the zone is the user's (--utm-epsg), so a distortion is said to be the zone's fault."""
    t = transformer(4326, epsg)
    dense = shapely.segmentize(g, DENSIFY_DEG)
    utm = shapely.transform(dense, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
    if not utm.is_valid:
        with np.errstate(invalid="ignore"):  # coordinates far outside the zone are not finite
            utm = _as_multi(polygons_only(shapely.make_valid(utm)) or [Polygon()])
    area = utm.area
    if area > max_area_km2 * 1e6:
        raise AreaError(
            f"{label}: the area is {_km2(area)}, larger than the {max_area_km2:g} km² limit; "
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


def _km2(m2: float) -> str:
    """An area in km² with the digits that tell it from a limit (0.006 km², 1,204 km²)."""
    km2 = m2 / 1e6
    return f"{km2:,.0f} km²" if km2 >= 10 else f"{km2:.3g} km²"


def outline_of(geom: BaseGeometry) -> BaseGeometry:
    """A polygon (or several) with its holes filled: the ground a flight that stays inside it
    may fly over."""
    return shapely.union_all([Polygon(p.exterior.coords) for p in shapely.get_parts(geom)])


def _as_multi(polys: Sequence[Polygon]) -> MultiPolygon | Polygon:
    if len(polys) == 1:
        return polys[0]
    return MultiPolygon(polys)


class _Checks(TypedDict, total=False):
    """How :meth:`SurveyArea.from_geometry` checks an area, besides its name and source."""

    repair: bool
    max_area_km2: float
    utm_epsg: int | None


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

    def to_utm(self) -> Transformer:
        return transformer(4326, self.utm_epsg)

    def to_wgs84(self) -> Transformer:
        return transformer(self.utm_epsg, 4326)

    def lonlat(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """UTM metres -> lon, lat degrees (arrays); lon normalised to -180..180."""
        lon, lat = self.to_wgs84().transform(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        lon = (np.asarray(lon) + 180.0) % 360.0 - 180.0
        return lon, np.asarray(lat)

    def xy(self, lon: npt.ArrayLike, lat: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        lon = np.asarray(lon, dtype=float)
        if self.lon_shift:
            lon = np.where(lon < 0, lon + self.lon_shift, lon)
        x, y = self.to_utm().transform(lon, np.asarray(lat, dtype=float))
        return x, y

    @property
    def convergence_deg(self) -> float:
        """Meridian convergence at the centroid: true azimuth = grid azimuth + this."""
        c = self.wgs84.centroid
        return float(proj_of(self.utm_epsg).get_factors(c.x, c.y).meridian_convergence)

    def convergence_at(self, lon: npt.ArrayLike, lat: npt.ArrayLike) -> npt.NDArray[np.float64]:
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
        out: npt.NDArray[np.float64] = (
            g[j, i] * (1 - tx) * (1 - ty)
            + g[j, i + 1] * tx * (1 - ty)
            + g[j + 1, i] * (1 - tx) * ty
            + g[j + 1, i + 1] * tx * ty
        )
        return out

    @functools.cached_property
    def outline(self) -> BaseGeometry:
        """The UTM polygon with its holes filled (:func:`outline_of`), made once."""
        return outline_of(self.utm)

    @functools.cached_property
    def outline_edges(self) -> tuple[np.ndarray, shapely.STRtree]:
        """The outline's ring edges ((n, 2, 2) segments) and a tree of them, made once."""
        from .planning.scanlines import ring_edges

        edges = ring_edges(self.outline).reshape(-1, 2, 2)
        return edges, shapely.STRtree(shapely.linestrings(edges))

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

        def fn(coords: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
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
        polys = polygons_only(geom)
        if not polys:
            kind = geom.geom_type if geom is not None and not geom.is_empty else "nothing"
            raise AreaError(f"{label}: no polygon to survey (found {kind}); draw the area as a polygon")
        g, shift = _checked_lonlat(_as_multi(polys), label)
        if shift and len(polys) > 1:
            # parts split at the antimeridian (RFC 7946 asks GeoJSON writers to cut there) meet
            # again along lon 180 once shifted: one polygon, not two touching ones
            g = _as_multi(polygons_only(shapely.union_all(shapely.get_parts(g))))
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
    def from_corners(cls, text: str, name: str = "corners", **kw: Unpack[_Checks]) -> SurveyArea:
        """The NW;NE;SE;SW corners (Wade 2014, Appendix A) as a polygon."""
        pts = parse_corners(text)
        return cls.from_geometry(Polygon(pts), name=name, source="corners", **kw)

    @classmethod
    def read(
        cls,
        path: str | os.PathLike[str],
        layer: str | None = None,
        feature: str | None = None,
        repair: bool = False,
        max_area_km2: float = MAX_AREA_KM2,
        utm_epsg: int | None = None,
    ) -> SurveyArea:
        """Read a survey area file; several polygons make their union unless ``feature`` picks one."""
        path = Path(path)
        got = read_polygons(path, layer=layer, feature=feature)
        area = cls.from_geometry(
            got.geom, name=got.name, repair=repair, max_area_km2=max_area_km2, source=str(path), utm_epsg=utm_epsg
        )
        return replace(area, notes=got.notes + area.notes) if got.notes else area


def read_no_fly(path: str | os.PathLike[str], area: SurveyArea) -> Polygon | MultiPolygon:
    """No-fly zones from a file, in the area's UTM zone."""
    geom = read_polygons(path, no_fly=True).geom
    if not geom.is_valid:
        geom = shapely.make_valid(geom)
    return area.project(_as_multi(polygons_only(geom)))
