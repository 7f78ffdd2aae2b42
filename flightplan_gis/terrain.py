"""Terrain: sample a DEM (GeoTIFF, any CRS) under the plan, and fit altitudes to it.

- :class:`Dem` reads the part of a GeoTIFF under the area (rasterio) and samples it with
  bilinear interpolation at UTM points, vectorised (pyproj to the DEM's CRS, the inverse
  affine transform to fractional pixels).
- ``strip`` mode flies each strip at one altitude: the highest ground under it plus the
  height, so the height above ground is never below the target.
- ``follow`` mode inserts waypoints along each strip (a Douglas-Peucker fit of the
  ground-plus-height profile) so the height above ground stays within the tolerance.

Base and strip spacing are computed for the smallest footprint: at the height in ``strip``
mode, at height - tolerance in ``follow`` mode, so the overlap never drops below the target.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from pyproj import CRS, Transformer

from . import hooks
from .choices import TerrainMode
from .errors import TerrainError

if TYPE_CHECKING:
    import os

    from shapely.geometry.base import BaseGeometry

    from .aim import Aim
    from .imaging import ImagingSetup

MODES = TerrainMode.words()

#: band unit names GDAL writers use, in metres per unit ("" and None: not declared)
_UNITS = {
    "m": 1.0,
    "metre": 1.0,
    "metres": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "ft": 0.3048,
    "foot": 0.3048,
    "feet": 0.3048,
    "international foot": 0.3048,
    "us-ft": 1200 / 3937,
    "ftus": 1200 / 3937,
    "us survey foot": 1200 / 3937,
    "foot_us": 1200 / 3937,
}


def vertical_scale(unit: str | None, crs: CRS, path: str) -> float:
    """Metres per elevation unit of a DEM, from the unit its band declares and the vertical
    axis of its CRS (a compound CRS such as EPSG:32756+8228, NAVD88 height in feet). Every
    unit declared is honoured; one that is unknown, or two that disagree, are refused, and so
    is a DEM laid out in feet that declares none: a DEM in feet read as metres puts the
    aircraft hundreds of metres off its height."""
    scales = []
    name = (unit or "").strip().lower()
    if name:
        if name not in _UNITS:
            raise TerrainError(
                f"the DEM {path} declares its elevations in {unit!r}, a unit this planner does not know: "
                "convert it to metres (gdal_calc.py), or set its band unit to m or ft"
            )
        scales.append((f"its band unit {unit!r}", _UNITS[name]))
    vertical = [s for s in (crs.sub_crs_list if crs.is_compound else []) if s.is_vertical]
    if vertical and vertical[0].axis_info:
        axis = vertical[0].axis_info[0]
        scales.append((f"its vertical CRS {vertical[0].name!r} ({axis.unit_name})", float(axis.unit_conversion_factor)))
    if len(scales) == 2 and not math.isclose(scales[0][1], scales[1][1], rel_tol=1e-6):
        raise TerrainError(
            f"the DEM {path} declares two vertical units, {scales[0][0]} and {scales[1][0]}: "
            "correct the one that is wrong (gdal_edit.py)"
        )
    feet = _horizontal_feet(crs)
    if not scales and feet:
        # a DEM laid out in feet (a US state plane) almost always holds feet, and feet read as
        # metres look like any other terrain: the plan flies 3.3 times its height off the ground
        raise TerrainError(
            f"the DEM {path} is laid out in {feet} and declares no unit for its elevations: say which they are "
            "(gdal_edit.py -units ft, or -units m)"
        )
    return scales[0][1] if scales else 1.0


def _horizontal_feet(crs: CRS) -> str | None:
    """The name of the foot a DEM's horizontal CRS measures in (None: not feet)."""
    horizontal = next((s for s in crs.sub_crs_list if not s.is_vertical), crs) if crs.is_compound else crs
    for axis in horizontal.axis_info[:2]:
        name = (axis.unit_name or "").lower()
        if "foot" in name or "feet" in name:
            return axis.unit_name
    return None


#: Elevations a DEM of the earth's land can hold (m): the Dead Sea shore is at -430 m,
#: Everest at 8,849 m; a margin either side.
ELEVATION_RANGE_M = (-500.0, 9000.0)


def _check_elevations(z: np.ndarray, path: str) -> None:
    """Refuse elevations no terrain has: a DEM in centimetres, or in feet or decimetres that
    does not say so, an image read as a DEM."""
    finite = np.isfinite(z)  # a mask, not a copy of the elevations
    if not finite.any():
        return
    lo = float(np.min(z, where=finite, initial=np.inf))
    hi = float(np.max(z, where=finite, initial=-np.inf))
    low, high = ELEVATION_RANGE_M
    if lo < low or hi > high:
        raise TerrainError(
            f"the DEM {path} gives ground from {lo:,.0f} to {hi:,.0f} m, which no terrain has "
            f"({low:g} to {high:g} m): are its heights in centimetres, or in feet without a declared unit? "
            "Set its band unit (gdal_edit.py -units ft) or convert it to metres"
        )


@dataclass(frozen=True)
class Dem:
    """A DEM window in memory: elevations (m), its affine transform, CRS and nodata mask."""

    path: str
    data: np.ndarray  # float64, NaN where nodata
    transform: tuple[float, ...]  # affine a, b, c, d, e, f
    crs_wkt: str
    resolution_m: float

    @classmethod
    def from_array(
        cls,
        data: npt.ArrayLike,
        transform: Sequence[float],
        crs_wkt: str,
        path: str = "array",
        nodata: float | None = None,
        unit: str | None = None,
    ) -> Dem:
        """A DEM from an elevation array and its affine transform (a, b, c, d, e, f: x = a col
        + b row + c, y = d col + e row + f, at cell corners) in the CRS ``crs_wkt``; ``nodata``
        cells (and infinite ones) become NaN; ``unit``: the band's declared unit (with the CRS's vertical axis, see
        :func:`vertical_scale`), the elevations converted to metres. No raster library needed:
        any shell can read the raster its way."""
        z = np.asarray(data, dtype="float64")
        if nodata is not None and np.isfinite(nodata):
            z = np.where(z == nodata, np.nan, z)
        if np.isinf(z).any():  # an infinite elevation (a nodata of -inf, say) is no ground either
            z = np.where(np.isinf(z), np.nan, z)
        crs = CRS.from_wkt(crs_wkt)
        horizontal = crs.sub_crs_list[0] if crs.is_compound and crs.sub_crs_list else crs
        if not (horizontal.is_geographic or horizontal.is_projected):
            raise TerrainError(
                f"the DEM {path} is in a local (engineering) CRS, {crs.name!r}, not tied to the earth: "
                "give it a geographic or projected CRS (gdal_edit.py -a_srs EPSG:...) or use another DEM"
            )
        scale = vertical_scale(unit, crs, str(path))
        if scale != 1.0:
            z = z * scale
        _check_elevations(z, str(path))
        a = float(transform[0])
        res = abs(a) if crs.is_projected else abs(a) * 111_320.0
        return cls(str(path), z, tuple(float(v) for v in transform), crs.to_wkt(), float(res))

    @staticmethod
    def window(
        area_utm: BaseGeometry,
        utm_epsg: int,
        crs_wkt: str,
        transform: Sequence[float],
        width: int,
        height: int,
        path: str,
        margin_m: float = 200.0,
    ) -> tuple[int, int, int, int]:
        """The pixel window (col, row, width, height) of a raster that covers ``area_utm``
        grown by ``margin_m``, one pixel more on every side; refused when the raster misses
        part of the area."""
        import shapely

        a, b, c, d, e, f = transform
        t = Transformer.from_crs(utm_epsg, CRS.from_wkt(crs_wkt), always_xy=True)
        xs = [c, c + a * width, c + b * height, c + a * width + b * height]
        ys = [f, f + d * width, f + e * height, f + d * width + e * height]
        dense = shapely.segmentize(area_utm, max(1.0, math.sqrt(area_utm.area) / 64))
        with np.errstate(invalid="ignore"):
            in_dem = shapely.transform(dense, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
        covered = shapely.box(min(xs), min(ys), max(xs), max(ys))
        share = 1.0 - in_dem.intersection(covered).area / in_dem.area if in_dem.area > 0 else 1.0
        if not share <= 1e-6:
            raise TerrainError(
                f"the DEM {path} does not cover the area: {share * area_utm.area:,.0f} m² "
                f"({share * 100:.1f} %) lie outside it; use a DEM that covers the whole area"
            )
        gx, gy = shapely.get_coordinates(area_utm.buffer(margin_m)).T
        dx, dy = t.transform(gx, gy)
        det = a * e - b * d
        cols = ((dx - c) * e - (dy - f) * b) / det
        rows = ((dy - f) * a - (dx - c) * d) / det
        c0 = max(0, int(math.floor(np.min(cols))) - 1)
        r0 = max(0, int(math.floor(np.min(rows))) - 1)
        c1 = min(width, int(math.ceil(np.max(cols))) + 1)
        r1 = min(height, int(math.ceil(np.max(rows))) + 1)
        return c0, r0, max(1, c1 - c0), max(1, r1 - r0)

    @staticmethod
    def shifted(transform: Sequence[float], col: int, row: int) -> tuple[float, float, float, float, float, float]:
        """The affine transform of a window starting at (col, row)."""
        a, b, c, d, e, f = transform
        return (a, b, c + a * col + b * row, d, e, f + d * col + e * row)

    @classmethod
    def open(cls, path: str | os.PathLike[str], area_utm: BaseGeometry, utm_epsg: int, margin_m: float = 200.0) -> Dem:
        """Read the window of the GeoTIFF ``path`` that covers ``area_utm`` (grown by
        ``margin_m``) with rasterio: the command line's raster adapter."""
        from .errors import require

        require("rasterio", "terrain", "reading a DEM")
        import rasterio
        import rasterio.windows

        try:
            src = rasterio.open(path)
        except Exception as exc:  # rasterio raises RasterioIOError and friends
            raise TerrainError(f"cannot read the DEM {path}: {str(exc).splitlines()[0]}") from None
        with src:
            if src.count >= 3 and all(d == "uint8" for d in src.dtypes[:3]):
                raise TerrainError(
                    f"the DEM {path} has {src.count} bands of 8-bit values: that is an image (an orthophoto?), "
                    "not a DEM; give a one-band elevation GeoTIFF"
                )
            if src.crs is None:
                raise TerrainError(f"the DEM {path} has no CRS: assign one (e.g. gdal_edit.py -a_srs EPSG:...)")
            tr = src.transform
            full = (tr.a, tr.b, tr.c, tr.d, tr.e, tr.f)
            c0, r0, w, h = cls.window(
                area_utm, utm_epsg, src.crs.to_wkt(), full, src.width, src.height, str(path), margin_m
            )
            try:
                band = src.read(1, window=rasterio.windows.Window(c0, r0, w, h), masked=True)
            except Exception as exc:  # a damaged or truncated file
                del exc
                raise TerrainError(
                    f"the DEM {path} cannot be read: the file is damaged or truncated; export it again"
                ) from None
            data = np.ma.getdata(band).astype("float64")  # one copy of the window, NaN where masked
            data[np.ma.getmaskarray(band)] = np.nan
            del band
            unit = src.units[0] if src.units else None
            return cls.from_array(data, cls.shifted(full, c0, r0), src.crs.to_wkt(), str(path), unit=unit)

    def with_holes_filled(self) -> tuple[Dem, float]:
        """This DEM with its holes filled, and the area filled (m²): a hole is nodata enclosed
        by data (a lake a lidar DSM does not see, a gap between tiles), filled from its rim
        inwards with the highest of each cell's neighbours, so that no strip flies lower over
        it than over its shore. Nodata that reaches the window's edge (the DEM's own border)
        is left: it is no hole, and what lies there is not known."""
        z = self.data
        missing = ~np.isfinite(z)
        if not missing.any() or missing.all():
            return self, 0.0
        outside = np.zeros_like(missing)
        outside[0, :], outside[-1, :], outside[:, 0], outside[:, -1] = (
            missing[0, :],
            missing[-1, :],
            missing[:, 0],
            missing[:, -1],
        )
        while True:  # the nodata connected to the window's edge
            hooks.checkpoint("filling the DEM's holes", counts=False)
            grown = outside.copy()
            grown[1:, :] |= outside[:-1, :]
            grown[:-1, :] |= outside[1:, :]
            grown[:, 1:] |= outside[:, :-1]
            grown[:, :-1] |= outside[:, 1:]
            grown &= missing
            if (grown == outside).all():
                break
            outside = grown
        hole = missing & ~outside
        if not hole.any():
            return self, 0.0
        filled = z.copy()
        todo = hole.copy()
        while todo.any():
            hooks.checkpoint("filling the DEM's holes", counts=False)
            pad = np.pad(np.where(todo | ~np.isfinite(filled), -np.inf, filled), 1, constant_values=-np.inf)
            near = np.max(
                [
                    pad[1 + di : pad.shape[0] - 1 + di, 1 + dj : pad.shape[1] - 1 + dj]
                    for di in (-1, 0, 1)
                    for dj in (-1, 0, 1)
                ],
                axis=0,
            )
            ready = todo & np.isfinite(near)
            filled[ready] = near[ready]
            todo &= ~ready
        cell_m2 = self.resolution_m**2
        return Dem(self.path, filled, self.transform, self.crs_wkt, self.resolution_m), float(hole.sum() * cell_m2)

    @property
    def datum(self) -> tuple[str, str]:
        """What the elevations are above: ("ellipsoid", name) where the CRS has an ellipsoidal
        height axis (a 3D CRS such as EPSG:4979), else ("geoid", name): the vertical CRS the
        DEM declares (``EGM2008 height``), or, declaring none, mean sea level as DEMs give it."""
        crs = CRS.from_wkt(self.crs_wkt)
        axes = crs.axis_info if not crs.is_compound else []
        if any("ellipsoidal height" in a.name.lower() for a in axes):
            return "ellipsoid", f"the WGS84 ellipsoid ({crs.name})"
        vertical = [s for s in (crs.sub_crs_list if crs.is_compound else []) if s.is_vertical]
        if vertical:
            return "geoid", vertical[0].name
        return "geoid", "sea level (the DEM declares no vertical datum)"

    def sample(self, x_utm: npt.ArrayLike, y_utm: npt.ArrayLike, utm_epsg: int) -> np.ndarray:
        """Bilinear elevations at UTM points; NaN outside the window or over nodata."""
        return self.sample_pixels(*self.pixels(x_utm, y_utm, utm_epsg))

    def pixels(self, x_utm: npt.ArrayLike, y_utm: npt.ArrayLike, utm_epsg: int) -> tuple[np.ndarray, np.ndarray]:
        """UTM points as the DEM's fractional (column, row), cell centres at whole numbers."""
        t = _to_dem(utm_epsg, self.crs_wkt)
        x, y = t.transform(np.asarray(x_utm, dtype=float), np.asarray(y_utm, dtype=float))
        a, b, c, d, e, f = self.transform
        det = a * e - b * d
        return ((x - c) * e - (y - f) * b) / det - 0.5, ((y - f) * a - (x - c) * d) / det - 0.5

    def sample_pixels(self, col: npt.ArrayLike, row: npt.ArrayLike) -> np.ndarray:
        """Bilinear elevations at fractional (column, row) of :meth:`pixels`; NaN outside the
        window or over nodata."""
        col, row = np.asarray(col, dtype=float), np.asarray(row, dtype=float)
        h, w = self.data.shape
        below_c, below_r = np.floor(col), np.floor(row)
        fc, fr = col - below_c, row - below_r
        c0, r0 = below_c.astype(np.intp), below_r.astype(np.intp)
        c0c, c1c = np.clip(c0, 0, w - 1), np.clip(c0 + 1, 0, w - 1)
        r0c, r1c = np.clip(r0, 0, h - 1) * w, np.clip(r0 + 1, 0, h - 1) * w  # first cells of their rows
        flat, gc, gr = self._flat, 1 - fc, 1 - fr  # the four centres taken from the flat cells
        z = (
            flat.take(r0c + c0c) * gc * gr
            + flat.take(r0c + c1c) * fc * gr
            + flat.take(r1c + c0c) * gc * fr
            + flat.take(r1c + c1c) * fc * fr
        )
        outside = (col < -0.5) | (row < -0.5) | (col > w - 0.5) | (row > h - 0.5)
        return np.where(outside, np.nan, z)

    def pixel_metres(self, x_utm: float, y_utm: float, utm_epsg: int) -> tuple[float, float]:
        """A cell's width and height on the ground (m) at a UTM point: a geographic DEM's
        columns narrow with the latitude, a DEM in feet has cells of feet."""
        col, row = self.pixels(np.array([x_utm]), np.array([y_utm]), utm_epsg)
        a, b, c, d, e, f = self.transform
        cc = float(col[0]) + 0.5 + np.array([0.0, 1.0, 0.0])
        rr = float(row[0]) + 0.5 + np.array([0.0, 0.0, 1.0])
        x, y = _to_dem(utm_epsg, self.crs_wkt).transform(a * cc + b * rr + c, d * cc + e * rr + f, direction="INVERSE")
        return float(math.hypot(x[1] - x[0], y[1] - y[0])), float(math.hypot(x[2] - x[0], y[2] - y[0]))

    def ceiling(self, col: np.ndarray, row: np.ndarray, reach_cols: float, reach_rows: float) -> np.ndarray:
        """An upper bound of the ground within ``reach_cols`` columns and ``reach_rows`` rows
        of each fractional (column, row) of :meth:`pixels`, as :meth:`sample_pixels`
        interpolates it: the highest cell centre of the blocks of cells around the point's
        (blocks at least the reach and a cell's diagonal wide, so every centre that shapes
        the surface that near lies in one of the nine); the DEM's highest off it."""
        sc, sr = _block_sides(reach_cols, reach_rows)
        blocks = self._blocks(("ceiling", sc, sr), sc, sr, self._heights_band)
        return _near_most(blocks, sc, sr, col, row, float(np.nanmax(self.data)))

    def steepest(
        self, col: np.ndarray, row: np.ndarray, reach_cols: float, reach_rows: float, cell_m: tuple[float, float]
    ) -> np.ndarray:
        """An upper bound of the ground's slope (rise over run on the ground, in any
        direction) within the reach of each fractional (column, row), as
        :meth:`sample_pixels` interpolates it: between four cell centres the bilinear
        surface is never steeper than the hypotenuse of its steepest differences along the
        rows and the columns, each over its cell's side on the ground (``cell_m``: width,
        height); infinite where nodata or the DEM's edge is near."""
        sc, sr = _block_sides(reach_cols + 1.0, reach_rows + 1.0)
        cw, ch = (float(v) for v in cell_m)

        def band(r0: int, r1: int) -> np.ndarray:
            return self._slopes_band(r0, r1, cw, ch)

        blocks = self._blocks(("steepest", sc, sr, cw, ch), sc, sr, band)
        return _near_most(blocks, sc, sr, col, row, np.inf)

    def _heights_band(self, r0: int, r1: int) -> np.ndarray:
        """Rows ``r0`` to ``r1`` of the elevations, nodata lowest."""
        z = self.data[r0:r1]
        return np.where(np.isnan(z), -np.inf, z)

    def _slopes_band(self, r0: int, r1: int, cw: float, ch: float) -> np.ndarray:
        """Rows ``r0`` to ``r1`` of the squares' slopes (:meth:`steepest`): the square whose
        top-left centre is (r, c), infinite where nodata or the DEM's edge is near."""
        h = self.data.shape[0]
        z = self.data[r0 : min(r1 + 1, h)]
        along = np.abs(np.diff(z, axis=1))  # between the columns
        down = np.abs(np.diff(z, axis=0))  # between the rows
        # a square of four centres: its two differences each way (NaN where either is nodata)
        gx = np.maximum(along[:-1, :], along[1:, :]) / max(cw, 1e-9)
        gy = np.maximum(down[:, :-1], down[:, 1:]) / max(ch, 1e-9)
        slope = np.hypot(gx, gy)
        square = np.full((r1 - r0, z.shape[1]), np.inf)
        square[: slope.shape[0], :-1] = np.where(np.isnan(slope), np.inf, slope)
        return square

    def _blocks(self, key: tuple[object, ...], sc: int, sr: int, band: Callable[[int, int], np.ndarray]) -> np.ndarray:
        """The greatest of a grid of the DEM's shape over every block of ``sc`` columns and
        ``sr`` rows, the grid made ``band`` by band of rows (``band(r0, r1)``: rows r0 to r1)
        so no copy of the whole DEM is made; kept for the next count (``key``)."""
        cache = self._block_cache
        if key in cache:
            return cache[key]
        h, w = self.data.shape
        nbr, nbc = -(-h // sr), -(-w // sc)
        out = np.empty((nbr, nbc))
        rows = sr * max(1, BAND_CELLS // max(w * sr, 1))  # rows a band, whole blocks
        for r0 in range(0, h, rows):
            hooks.poll()
            r1 = min(h, r0 + rows)
            values = band(r0, r1)
            n = -(-(r1 - r0) // sr)
            padded = np.full((n * sr, nbc * sc), -np.inf)
            padded[: r1 - r0, :w] = values
            out[r0 // sr : r0 // sr + n] = padded.reshape(n, sr, nbc, sc).max(axis=(1, 3))
        if len(cache) >= 8:
            cache.pop(next(iter(cache)))
        cache[key] = out
        return out

    @cached_property
    def _flat(self) -> np.ndarray:
        """The cells as one flat array, row after row (a view where the window is contiguous)."""
        return np.ascontiguousarray(self.data).reshape(-1)

    @cached_property
    def _block_cache(self) -> dict[tuple[object, ...], np.ndarray]:
        return {}

    @cached_property
    def block_tops(self) -> BlockTops:
        """The highest cell centre of every square of 2 x 2 blocks of cells, for each block
        side of :data:`BLOCK_SIDES` (:class:`BlockTops`), nodata lowest: the line of sight's
        bounds, built once a DEM."""
        return BlockTops.of(self.data)

    @cached_property
    def block_tops_nodata_high(self) -> BlockTops:
        """:attr:`block_tops` with nodata highest: the ray cast's bounds (a ray over nodata
        meets the ground below its camera), built once a DEM; the same as :attr:`block_tops`
        over a DEM with no nodata."""
        if not np.isnan(self.data).any():
            return self.block_tops
        return BlockTops.of(self.data, nodata=np.inf)

    def highest_under(self, polygon_utm: BaseGeometry, utm_epsg: int, what: str = "the footprints") -> float:
        """The highest ground under a UTM polygon as :meth:`sample` interpolates it: the
        highest of every cell centre that shapes the bilinear surface anywhere on the polygon
        (the four centres around each of its points: within a cell's diagonal of it), not
        samples along a few lines (a mast one cell wide lies between them). A TerrainError
        when part of the polygon has no data under it (off the DEM, or nodata)."""
        import shapely

        t = _to_dem(utm_epsg, self.crs_wkt)
        dense = shapely.segmentize(polygon_utm, max(1.0, self.resolution_m))
        poly = shapely.transform(dense, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
        a, b, c, d, e, f = self.transform
        det = a * e - b * d
        bx0, by0, bx1, by1 = poly.bounds
        xs, ys = np.array([bx0, bx1, bx0, bx1]), np.array([by0, by0, by1, by1])
        cols = ((xs - c) * e - (ys - f) * b) / det
        rows = ((ys - f) * a - (xs - c) * d) / det
        h, w = self.data.shape
        if cols.min() < 0 or rows.min() < 0 or cols.max() > w or rows.max() > h:
            raise TerrainError(
                f"the DEM {self.path} has no data under part of {what}: use a DEM that covers the area and "
                "a footprint around it"
            )
        c0, c1 = max(0, int(np.floor(cols.min())) - 1), min(w, int(np.ceil(cols.max())) + 1)
        r0, r1 = max(0, int(np.floor(rows.min())) - 1), min(h, int(np.ceil(rows.max())) + 1)
        # a point's bilinear elevation is drawn from the four cell centres around it, each up to
        # a cell's diagonal away: every centre that near the polygon shapes the ground on it (half
        # the diagonal, the cells whose area meets it, let the surface at a footprint's edge rise
        # above the highest found: 45 photos of 1,568 flew 2 m low on a real mountain)
        reach = math.hypot(abs(a) + abs(b), abs(d) + abs(e))
        grown = poly.buffer(reach, quad_segs=2)
        top = self._highest_centre_in(grown, (c0, r0, c1, r1))
        if not np.isfinite(top):
            raise TerrainError(
                f"the DEM {self.path} has no data under part of {what} (nodata cells): fill its holes "
                "(gdal_fillnodata.py) or use a DEM without them there"
            )
        return top

    def _highest_centre_in(self, polygon: BaseGeometry, window: tuple[int, int, int, int]) -> float:
        """The highest of the cells of the window (c0, r0, c1, r1) whose centres lie in
        ``polygon`` (the DEM's CRS; ``shapely.contains_xy``): NaN where one of them is nodata,
        -inf where none is. The DEM's tiles of :data:`TILE_SIDES` cells a side (aligned on its
        grid) wholly inside the polygon and the window give their highest cell at once
        (:meth:`_blocks`), those off either are passed over, those the polygon's boundary or
        the window's edge crosses are split into smaller tiles, and only the centres of the
        smallest such tiles are tested one by one."""
        import shapely

        a, b, c, d, e, f = self.transform
        c0, r0, c1, r1 = window
        h, w = self.data.shape
        shapely.prepare(polygon)

        def states(side: int, tr: np.ndarray, tc: np.ndarray) -> np.ndarray:
            """2 for tiles wholly inside the polygon and the window, 1 for those a boundary
            crosses, 0 for those off either; each tile as its cells' own extent."""
            lo_c, lo_r = tc * side, tr * side
            hi_c, hi_r = np.minimum(lo_c + side, w), np.minimum(lo_r + side, h)
            cols = np.stack([lo_c, hi_c, hi_c, lo_c], axis=1).astype(float)
            rows = np.stack([lo_r, lo_r, hi_r, hi_r], axis=1).astype(float)
            tiles = shapely.polygons(np.stack([c + a * cols + b * rows, f + d * cols + e * rows], axis=-1))
            state = np.where(
                shapely.contains_properly(polygon, tiles), 2, np.where(shapely.intersects(polygon, tiles), 1, 0)
            )
            whole = (lo_c >= c0) & (hi_c <= c1) & (lo_r >= r0) & (hi_r <= r1)
            meets = (hi_c > c0) & (lo_c < c1) & (hi_r > r0) & (lo_r < r1)
            return np.where(meets, np.where((state == 2) & ~whole, 1, state), 0)

        side = TILE_SIDES[0]
        tr, tc = (
            v.ravel()
            for v in np.meshgrid(
                np.arange(r0 // side, -(-r1 // side)), np.arange(c0 // side, -(-c1 // side)), indexing="ij"
            )
        )
        top = -np.inf
        for n, side in enumerate(TILE_SIDES):
            state = states(side, tr, tc)
            whole = state == 2
            if whole.any():  # nodata highest: a tile holding any is no ground to plan over
                most = float(np.max(self.block_tops_nodata_high.blocks[side][tr[whole], tc[whole]]))
                if not math.isfinite(most):
                    return math.nan
                top = max(top, most)
            tr, tc = tr[state == 1], tc[state == 1]
            if n + 1 < len(TILE_SIDES):  # each tile a boundary crosses, split into the smaller ones
                k = side // TILE_SIDES[n + 1]
                sub = np.arange(k)
                tr = (tr[:, None, None] * k + sub[None, :, None] + 0 * sub[None, None, :]).ravel()
                tc = (tc[:, None, None] * k + 0 * sub[None, :, None] + sub[None, None, :]).ravel()
        # the cells of the smallest tiles a boundary crosses, in the window, tested one by one
        off = np.arange(side)
        rr = (tr[:, None, None] * side + off[None, :, None] + 0 * off[None, None, :]).ravel()
        cc = (tc[:, None, None] * side + 0 * off[None, :, None] + off[None, None, :]).ravel()
        mine = (cc >= c0) & (cc < c1) & (rr >= r0) & (rr < r1)
        rr, cc = rr[mine], cc[mine]
        if rr.size:
            x, y = cc + 0.5, rr + 0.5
            hit = shapely.contains_xy(polygon, c + a * x + b * y, f + d * x + e * y)
            if hit.any():
                z = self.data[rr[hit], cc[hit]]
                if np.isnan(z).any():
                    return math.nan
                top = max(top, float(z.max()))
        return top

    def sample_checked(self, x_utm: npt.ArrayLike, y_utm: npt.ArrayLike, utm_epsg: int, what: str) -> np.ndarray:
        z = self.sample(x_utm, y_utm, utm_epsg)
        bad = ~np.isfinite(z)
        if bad.any():
            raise TerrainError(
                f"the DEM {self.path} has no data under {int(bad.sum())} of {bad.size} {what}; "
                "fill its gaps or use another DEM"
            )
        return z


#: the sides (cells) of the tiles :meth:`Dem._highest_centre_in` settles whole, coarsest first (each a
#: multiple of the next): the tiles its boundary crosses are split into the next ones
TILE_SIDES = (32, 8)


#: the cells of a band of rows :meth:`Dem.ceiling` and :meth:`Dem.steepest` read at once
BAND_CELLS = 4_000_000


def _block_sides(reach_cols: float, reach_rows: float) -> tuple[int, int]:
    """The columns and rows of the blocks about a point that hold every cell centre within
    the reach of it (:func:`_near_most`)."""
    return max(1, math.ceil(reach_cols + 1.5)), max(1, math.ceil(reach_rows + 1.5))


def _near_most(blocks: np.ndarray, sc: int, sr: int, col: np.ndarray, row: np.ndarray, off: float) -> np.ndarray:
    """The greatest of a grid's blocks of ``sc`` columns and ``sr`` rows (``blocks``, from
    :meth:`Dem._blocks`) in the block of each fractional (column, row) and the eight about
    it: every value within ``sc - 1.5`` columns and ``sr - 1.5`` rows of the point, from
    above; ``off`` off the DEM."""
    nbr, nbc = blocks.shape
    grown = np.pad(blocks, 1, constant_values=-np.inf)
    top = blocks.copy()
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            np.maximum(top, grown[dr : dr + nbr, dc : dc + nbc], out=top)
    col, row = np.asarray(col, dtype=float), np.asarray(row, dtype=float)
    bc, br = np.floor((col + 0.5) / sc).astype(np.int64), np.floor((row + 0.5) / sr).astype(np.int64)
    on = (bc >= 0) & (bc < nbc) & (br >= 0) & (br < nbr)
    out = np.full(np.shape(col), off)
    out[on] = top[br[on], bc[on]]
    return np.where(np.isneginf(out), off, out)


#: the block sides (DEM cells) of :class:`BlockTops`, finest first
BLOCK_SIDES = (2, 4, 8, 16, 32, 64)


@dataclass(frozen=True)
class BlockTops:
    """Upper bounds of a DEM's bilinear surface over any square of cells: for each block side
    B of :data:`BLOCK_SIDES`, the highest cell centre of the 2 x 2 blocks of B x B cells whose
    first is block (i, j), flattened into ``tops`` (level l's grid starts at ``offset[l]``,
    ``width[l]`` blocks a row; nodata lowest). Every centre of columns c .. c + B and rows
    r .. r + B lies in level l's square at (r // B, c // B), so a run of samples whose four
    centres span no more than B + 1 columns and rows is bounded by one look-up."""

    tops: np.ndarray
    offset: np.ndarray
    width: np.ndarray
    side: np.ndarray
    #: the highest cell of every block of B x B cells (nodata as ``nodata``; past the DEM's
    #: edge lowest), for each block side B of :data:`TILE_SIDES`: the tiles the highest ground
    #: under a strip settles whole (:meth:`Dem._highest_centre_in`)
    blocks: dict[int, np.ndarray] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(cls, data: np.ndarray, nodata: float = -np.inf) -> BlockTops:
        nan = np.isnan(data)
        z = np.where(nan, nodata, data) if nan.any() else data
        tops, offset, width = [], [], []
        blocks: dict[int, np.ndarray] = {}
        done = 0
        level, side = z, 1
        for b in BLOCK_SIDES:
            k = b // side  # the previous level's blocks a side of this one's
            h, w = level.shape
            nbr, nbc = -(-h // k), -(-w // k)
            padded = level
            if (nbr * k, nbc * k) != (h, w):
                padded = np.full((nbr * k, nbc * k), -np.inf, dtype=level.dtype)
                padded[:h, :w] = level
            # the greatest of each k x k block: of its k * k strided views (a max is exact)
            views = [padded[i::k, j::k] for i in range(k) for j in range(k)]
            level, side = functools.reduce(np.maximum, views[1:], views[0].copy()), b
            if b in TILE_SIDES:
                blocks[b] = level
            grown = np.pad(level, ((0, 1), (0, 1)), constant_values=-np.inf)
            square = np.maximum(np.maximum(grown[:-1, :-1], grown[1:, :-1]), np.maximum(grown[:-1, 1:], grown[1:, 1:]))
            tops.append(square.ravel())
            offset.append(done)
            width.append(nbc)
            done += square.size
        return cls(
            np.asarray(np.concatenate(tops), dtype=np.float64),
            np.array(offset, dtype=np.int64),
            np.array(width, dtype=np.int64),
            np.array(BLOCK_SIDES, dtype=np.int64),
            blocks,
        )

    def bound(self, level: np.ndarray, col: np.ndarray, row: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """The highest centre of the square at level ``level`` (index into
        :data:`BLOCK_SIDES`) whose first cell holds the whole-numbered (col, row), clipped to
        a DEM of ``shape`` (rows, columns)."""
        h, w = shape
        side = self.side[level]
        c = np.clip(col, 0, w - 1) // side
        r = np.clip(row, 0, h - 1) // side
        top: np.ndarray = self.tops[self.offset[level] + r * self.width[level] + c]
        return top


#: the least DEM margin read around an area (m)
MIN_MARGIN_M = 200.0


def margin_for(
    setup: ImagingSetup, height_m: float | None, gsd_m: float | None = None, turnaround_m: float = 0.0
) -> float:
    """How far past the area a plan's DEM must be read: the stations lie up to a footprint
    past its edges (the strips' end stations, the outer strips), and each footprint reaches
    half its diagonal further; the turnaround runs out past them. At least 200 m. A fixed
    200 m refused plans flown high over a DEM that covers them ("no data under 3 of 30 camera
    stations" at 400 m)."""
    if height_m is None:
        if gsd_m is None:
            return MIN_MARGIN_M
        height_m = setup.height_for_gsd(gsd_m)
    diag = float(setup.at(float(height_m)).footprint_diagonal_half_m)
    return max(MIN_MARGIN_M, 3.0 * diag + float(turnaround_m) + 50.0)


@lru_cache(maxsize=16)
def _to_dem(utm_epsg: int, crs_wkt: str) -> Transformer:
    return Transformer.from_crs(utm_epsg, CRS.from_wkt(crs_wkt), always_xy=True)


#: the march of :func:`ray_depths` takes at most this many steps a ray
MAX_MARCH_STEPS = 1024
#: the march's step along the ground, as a share of a DEM cell
MARCH_CELL = 0.25


def ray_depths(
    dem: Dem,
    utm_epsg: int,
    xc: npt.ArrayLike,
    yc: npt.ArrayLike,
    ac: npt.ArrayLike,
    dx: npt.ArrayLike,
    dy: npt.ArrayLike,
    iterations: int = 22,
) -> np.ndarray:
    """How far below cameras at (xc, yc, ac) (UTM east, north, AMSL altitude; shape (n, 1)) rays that move (dx, dy)
    per metre of descent (shape (n, m)) first meet the DEM's ground: the least depth t where
    the altitude less t reaches the ground at (xc + dx t, yc + dy t). Each ray is marched
    from the depth of the highest ground to that of the lowest in steps of at most one DEM
    cell along the ground (at most :data:`MAX_MARCH_STEPS`), and the step where it first
    goes under is bisected: bisection alone between the two depths finds some crossing, and
    past a cliff's edge a later one. Off the DEM the ground is taken as the one below the
    camera."""
    xc, yc, ac = (np.asarray(v, dtype=float) for v in (xc, yc, ac))
    dx, dy = np.asarray(dx, dtype=float), np.asarray(dy, dtype=float)
    shape = np.broadcast_shapes(dx.shape, dy.shape, xc.shape, ac.shape)
    zmin, zmax = float(np.nanmin(dem.data)), float(np.nanmax(dem.data))
    nadir = np.nan_to_num(dem.sample(xc.ravel(), yc.ravel(), utm_epsg), nan=zmin).reshape(xc.shape)

    # every ray's camera, nadir ground and direction, flattened
    rx, ry, ra, rn, rdx, rdy = (np.broadcast_to(v, shape).reshape(-1) for v in (xc, yc, ac, nadir, dx, dy))

    def under(t: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        """Whether each ray (or the rays ``idx``, flattened) is at or under the ground at depth t."""
        sel = slice(None) if idx is None else idx
        gz = dem.sample(rx[sel] + rdx[sel] * t, ry[sel] + rdy[sel] * t, utm_epsg)
        below: np.ndarray = ra[sel] - t <= np.where(np.isnan(gz), rn[sel], gz)
        return below

    a = np.broadcast_to(ac, shape)
    t0 = np.maximum(a - zmax, 0.0)  # above the highest ground the ray meets nothing
    t1 = np.maximum(a - zmin + 1.0, t0)
    slope = np.broadcast_to(np.hypot(dx, dy), shape)
    step = np.maximum(MARCH_CELL * dem.resolution_m / np.maximum(slope, 1e-9), (t1 - t0) / MAX_MARCH_STEPS)
    step = np.minimum(np.maximum(step, 1e-6), np.maximum(t1 - t0, 1e-6))
    lo, hi = t0.reshape(-1).copy(), t1.reshape(-1).copy()
    stp = step.reshape(-1)
    start = under(t0.reshape(-1))
    hi[start] = lo[start]  # at or under the ground already where the march begins
    _march_down(dem, utm_epsg, (rx, ry, ra, rdx, rdy), t0.reshape(-1), t1.reshape(-1), stp, under, (lo, hi), ~start)
    todo = np.flatnonzero(hi > lo)
    for _ in range(iterations):
        if not todo.size:
            break
        hooks.checkpoint("the ray cast onto the DEM", counts=False)
        mid = 0.5 * (lo[todo] + hi[todo])
        down = under(mid, todo)
        hi[todo[down]] = mid[down]
        lo[todo[~down]] = mid[~down]
    return (0.5 * (lo + hi)).reshape(shape)


def _march_down(
    dem: Dem,
    utm_epsg: int,
    rays: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    t0: np.ndarray,
    t1: np.ndarray,
    stp: np.ndarray,
    under: Callable[[np.ndarray, np.ndarray], np.ndarray],
    bracket: tuple[np.ndarray, np.ndarray],
    todo: np.ndarray,
) -> None:
    """The march of :func:`ray_depths` for the rays ``todo``: from depth ``t0`` in steps of
    ``stp`` (capped at ``t1``), the first step at or under the ground found, its depth and
    the step's before written into ``bracket`` (lo, hi); a ray that reaches ``t1`` above it
    has lo = t1. The same steps are judged as one at a time, but a run of them is passed
    over at once where the highest cell centre about its track
    (:attr:`Dem.block_tops_nodata_high`, a cell's diagonal to spare) lies below the ray at
    the run's last step: a run that passes, the next is longer; one that fails, shorter, down
    to a single step sampled (``under``)."""
    rx, ry, ra, rdx, rdy = rays
    lo, hi = bracket
    tops = dem.block_tops_nodata_high
    h, w = dem.data.shape
    idx = np.flatnonzero(todo)
    if not idx.size:
        return
    # the cells a step moves, on the DEM's grid
    c_a, r_a = dem.pixels(rx[idx] + rdx[idx] * t0[idx], ry[idx] + rdy[idx] * t0[idx], utm_epsg)
    c_b, r_b = dem.pixels(
        rx[idx] + rdx[idx] * (t0[idx] + stp[idx]), ry[idx] + rdy[idx] * (t0[idx] + stp[idx]), utm_epsg
    )
    move = np.maximum(np.maximum(np.abs(c_b - c_a), np.abs(r_b - r_a)), 1e-9)
    # each level's run: its track spans at most its block side less three cells
    sides = np.asarray(BLOCK_SIDES, dtype=float)
    spans = np.maximum(1, np.floor((sides[None, :] - 3.0) / move[:, None])).astype(np.int64)
    spans[:, sides < 4] = 0  # too small a block to hold a track with a cell to spare
    # the first level whose run is more than one step (nl + 1: none), a ray's
    first = np.where((spans > 1).any(axis=1), np.argmax(spans > 1, axis=1) + 1, len(BLOCK_SIDES) + 1)
    k = np.ones(len(idx), dtype=np.int64)
    level = np.zeros(len(idx), dtype=np.int64)  # 0: one step sampled; l: BLOCK_SIDES[l - 1]
    hold = np.zeros(len(idx), dtype=np.int64)
    nl = len(BLOCK_SIDES)
    rows = np.arange(len(idx))
    while idx.size:
        hooks.checkpoint("the ray cast onto the DEM", counts=False)  # a cancel stops it within a step
        t = np.minimum(t0[idx] + k * stp[idx], t1[idx])
        passed = np.zeros(len(idx), dtype=bool)
        hit = np.zeros(len(idx), dtype=bool)
        last = k.copy()
        one = np.flatnonzero(level == 0)
        if one.size:
            hit[one] = under(t[one], idx[one])
            passed[one] = ~hit[one]
        run = np.flatnonzero(level > 0)
        if run.size:
            i = idx[run]
            span = spans[rows[run], level[run] - 1]
            last[run] = k[run] + span - 1
            tl = np.minimum(t0[i] + last[run] * stp[i], t1[i])
            ca, ra_ = dem.pixels(rx[i] + rdx[i] * t[run], ry[i] + rdy[i] * t[run], utm_epsg)
            cb, rb = dem.pixels(rx[i] + rdx[i] * tl, ry[i] + rdy[i] * tl, utm_epsg)
            cmin, cmax = np.floor(np.minimum(ca, cb)), np.floor(np.maximum(ca, cb))
            rmin, rmax = np.floor(np.minimum(ra_, rb)), np.floor(np.maximum(ra_, rb))
            side = tops.side[level[run] - 1]
            # a cell to spare each side (the track need not be straight on the DEM's grid),
            # and wholly on the DEM (off it the ground is the nadir's)
            fits = (cmax - cmin <= side - 3) & (rmax - rmin <= side - 3)
            fits &= (cmin >= 1) & (rmin >= 1) & (cmax <= w - 3) & (rmax <= h - 3)
            bound = tops.bound(level[run] - 1, cmin.astype(np.int64) - 1, rmin.astype(np.int64) - 1, (h, w))
            passed[run] = fits & (bound + 1e-6 < ra[i] - tl)
            t[run] = np.where(passed[run], tl, t[run])
            hold[run] = np.where(passed[run], hold[run], np.maximum(hold[run], last[run]))
        done = idx[hit]
        hi[done], lo[done] = t[hit], np.maximum(t[hit] - stp[done], t0[done])
        lo[idx[passed]] = t[passed]
        k = np.where(passed, last + 1, k)
        up = passed & (k > hold)
        # up a level (from single steps to the first whose run is more than one), or down
        f = first[rows]
        rise = np.where(level == 0, f, np.minimum(level + 1, nl))
        fall = np.where(level - 1 < f, 0, level - 1)
        level = np.where(up, np.where(rise > nl, 0, rise), np.where(passed, level, fall))
        keep = np.flatnonzero(~hit & (t < t1[idx]))
        idx, k, level, hold, rows = idx[keep], k[keep], level[keep], hold[keep], rows[keep]


#: the bisection steps of a footprint's rays (after the march): 2^-26 of the depth range
RAY_ITERATIONS = 26


def ray_footprints(
    dem: Dem,
    utm_epsg: int,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    alt_amsl: npt.ArrayLike,
    aim: Aim,
    scale: float = 1.0,
    edge: int = 4,
) -> np.ndarray:
    """Each camera's footprint on the DEM's ground: the rays of ``aim`` through ``edge`` points
    a side of the image border (:meth:`.aim.Aim.rays`), from the cameras at (x, y) (UTM) and
    ``alt_amsl``, marched to the first ground they meet (:func:`ray_depths`); ``scale`` is the
    grid's scale factor. Shapely polygons in the UTM frame; off the DEM the ground is taken as
    the station's. The plan's ground count, its ground fit and the photo check cast with it."""
    import shapely

    dx, dy = aim.descent(scale, edge)
    xc, yc = np.asarray(x, dtype=float)[:, None], np.asarray(y, dtype=float)[:, None]
    depth = ray_depths(dem, utm_epsg, xc, yc, np.asarray(alt_amsl, dtype=float)[:, None], dx, dy, RAY_ITERATIONS)
    polygons: np.ndarray = shapely.polygons(np.stack([xc + dx * depth, yc + dy * depth], axis=-1))
    return polygons


def douglas_peucker(s: np.ndarray, z: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the profile points (s, z) kept so no point lies more than ``tol`` off
    the straight lines between kept ones (vertical distance)."""
    keep = np.zeros(len(s), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(s) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        ss, zz = s[i + 1 : j], z[i + 1 : j]
        line = z[i] + (z[j] - z[i]) * (ss - s[i]) / (s[j] - s[i]) if s[j] > s[i] else np.full_like(zz, z[i])
        dev = np.abs(zz - line)
        k = int(np.argmax(dev))
        if dev[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return np.flatnonzero(keep)


def profile_step(dem: Dem) -> float:
    """Sampling step along a strip: half the DEM's resolution, at least 1 m."""
    return max(1.0, 0.5 * dem.resolution_m)


def strip_profile(
    dem: Dem, start: Sequence[float], end: Sequence[float], utm_epsg: int, step: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ground along a segment: distances from the start, points and elevations."""
    length = math.dist(start, end)
    n = max(2, int(math.ceil(length / step)) + 1)
    t = np.linspace(0.0, 1.0, n)
    x = start[0] + (end[0] - start[0]) * t
    y = start[1] + (end[1] - start[1]) * t
    return t * length, x, y, dem.sample_checked(x, y, utm_epsg, "points along the strips")
