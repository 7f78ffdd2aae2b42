"""The promise counted on a raster of the area, each pass on its own: the images of each
strip at every cell, the gaps as polygons."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from .. import hooks
from ..arrays import unique_sorted
from ..model import Shots
from ..promise import PromiseCount
from ..raster import cells_to_polygons
from ..results import Counted, Coverage
from . import layout as lay
from .cells import raster


def coverage(plan: Shots, az: float, pr: lay.Promise, max_cells: int = 4_000_000) -> Counted:
    """The promise, measured: the share of the area (holes excluded) seen by at least
    ``pr.forward`` images of one strip and from at least ``pr.side`` strips, in every pass;
    and the shares seen by one and by two images. Returns (figures, gaps as a UTM geometry
    or None).

    Rasterised in the first pass's strip frame, where every footprint (of either pass) is an
    axis-aligned rectangle: a 2D difference array a strip counts its images exactly at each
    cell centre.
    """
    st = plan.stations
    g = plan.figures
    r = raster(plan.area.utm, az, float(g.base_m), float(g.line_spacing_m), max_cells)
    c, minu, minv, cell, nu, nv, inside = Point(r.centre), r.minu, r.minv, r.cell, r.nu, r.nv, r.inside
    cells = int(inside.sum())
    if cells == 0:
        return Counted(Coverage(promised=0.0, cell_m=cell))
    u, v = lay.turn(st.x, st.y, az, c.x, c.y)
    hu, hv = plan.footprint_half_sizes()
    k = plan.area.scale_factor  # ground metres on the grid
    crossed = np.abs((np.asarray(st.grid_heading_deg) - az) % 180.0 - 90.0) < 45.0  # turned by 90 degrees
    eu, ev = np.where(crossed, hv, hu) * k, np.where(crossed, hu, hv) * k
    i0 = np.clip(np.ceil((u - eu - minu) / cell - 0.5), 0, nu).astype(int)
    i1 = np.clip(np.floor((u + eu - minu) / cell - 0.5), -1, nu - 1).astype(int)
    j0 = np.clip(np.ceil((v - ev - minv) / cell - 0.5), 0, nv).astype(int)
    j1 = np.clip(np.floor((v + ev - minv) / cell - 0.5), -1, nv - 1).astype(int)
    passes = st.pass_no if st.pass_no is not None else np.ones(len(st), dtype=int)
    count = _counted(passes, st.strip, pr, (i0, i1, j0, j1), inside, nu, nv)
    fails = count.fails
    gaps = _gap_geometry(fails, minu, minv, cell, az, c, plan.area.utm) if fails.any() else None
    return Counted(coverage_record(count, pr, cell, gaps), gaps)


def coverage_record(count: PromiseCount, pr: lay.Promise, cell: float, gaps: BaseGeometry | None) -> Coverage:
    """The :class:`~flightplan_gis.results.Coverage` of a count of the promise on cells
    ``cell`` metres wide, its gaps ``gaps``."""
    return Coverage(forward_images=pr.forward, side_strips=pr.side, **count.measured(cell, gaps))


def _counted(
    passes: np.ndarray,
    strips: np.ndarray,
    pr: lay.Promise,
    cells_of: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    inside: npt.NDArray[np.bool_],
    nu: int,
    nv: int,
) -> PromiseCount:
    """The promise counted (:class:`~flightplan_gis.promise.PromiseCount`), a pass at a time
    and in it a strip at a time: each strip's images at every cell of its own block."""
    i0, i1, j0, j1 = cells_of
    count = PromiseCount(inside, (pr.forward, pr.side))
    for pno in unique_sorted(passes):
        sel = np.flatnonzero(passes == pno)
        order = sel[np.argsort(strips[sel], kind="stable")]
        for idx in np.split(order, np.flatnonzero(np.diff(strips[order])) + 1):
            hooks.checkpoint("coverage", counts=False)  # a cancel stops the count within a strip
            idx = idx[(i1[idx] >= i0[idx]) & (j1[idx] >= j0[idx])]
            if not len(idx):
                continue
            # the strip's own block of cells: its rows and its columns
            r0, r1 = int(j0[idx].min()), int(j1[idx].max())
            c0, c1 = int(i0[idx].min()), int(i1[idx].max())
            rects = _rect_counts(i0[idx] - c0, i1[idx] - c0, j0[idx] - r0, j1[idx] - r0, r1 - r0 + 1, c1 - c0 + 1)
            count.strip(rects, (slice(r0, r1 + 1), slice(c0, c1 + 1)))
        count.end_pass()
    return count


def _rect_counts(
    i0: np.ndarray, i1: np.ndarray, j0: np.ndarray, j1: np.ndarray, nrows: int, ncols: int
) -> npt.NDArray[np.int32]:
    """How many of the rectangles [i0..i1] x [j0..j1] (cell indices) cover each cell."""
    diff = np.zeros((nrows + 1, ncols + 1), dtype=np.int32)
    np.add.at(diff, (j0, i0), 1)
    np.add.at(diff, (j0, i1 + 1), -1)
    np.add.at(diff, (j1 + 1, i0), -1)
    np.add.at(diff, (j1 + 1, i1 + 1), 1)
    return diff.cumsum(axis=0).cumsum(axis=1)[:nrows, :ncols]


def _gap_geometry(
    fails: npt.NDArray[np.bool_], minu: float, minv: float, cell: float, az: float, c: Point, area_utm: BaseGeometry
) -> BaseGeometry:
    """The failing cells as polygons (UTM): row runs merged, turned back from the strip
    frame, clipped to the area."""
    merged = cells_to_polygons(fails, minu, minv, cell)
    coords = np.asarray(shapely.get_coordinates(merged))
    x, y = lay.unturn(coords[:, 0], coords[:, 1], az, c.x, c.y)
    back = shapely.set_coordinates(merged, np.column_stack([x, y]))
    return shapely.intersection(back, area_utm)
