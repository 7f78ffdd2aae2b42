"""The promise on the real ground: over a DEM, the promise is counted on the ground each
photo sees, not on the rectangles a level ground at each station's height would give. Where
the ground at the area's edge rises above the ground under the last stations, the real
footprints reach less far than the rectangles, and only this count sees it.

The count is a raster of the area (UTM, cell centres inside the area, holes excluded, each at
the DEM's height): a cell is in an image when the ray from the camera to it lies within the
image's half-angles, tested for every cell of the box about each photo's outline on the
ground (:func:`.terrain.ray_footprints`: rays through its border marched to the first ground
they meet), vectorised over all pairs at once; per pass each cell's images of its best strip
and its distinct strips are counted from the (strip, cell) pairs. An outline of border rays
would misplace the ground between two rays where a crest or a valley lies there; the cells
are tested as they are. A plan is said to keep the promise on a finer count (:data:`FINE`),
of cells that no whole number of makes a base.

With ``sight``, a cell in an image's frame counts only where the camera sees it
(:func:`in_sight_of`): the ground between them never rises above the ray, so the roofs, walls,
trees and crests of a DSM hide the ground behind them; the share they hide is counted too.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from .. import hooks
from .. import photogrammetry as pg
from .. import terrain as terrain_mod
from ..aim import Aim
from ..arrays import unique_sorted
from ..promise import Measured, PromiseCount

if TYPE_CHECKING:
    from ..model import FlightPlan, Stations

#: the raster's cell: this share of the shorter of the base and the strip spacing, made coarser
#: when the footprints' cells would make more (footprint, cell) pairs than MAX_PAIRS
CELL_SHARE = 1.0 / 6.0
#: the fine count's cells, as a share of the coarse count's: the golden ratio's inverse, so
#: that no whole number of cells makes a base (a cell a twelfth of a base would sample every
#: base at the same twelve places, and miss a sliver between two photos at every one)
FINE = 2.0 / (1.0 + math.sqrt(5.0))
MAX_PAIRS = 20_000_000
#: the (footprint, cell) pairs tested between two polls for a cancel
PAIRS_A_POLL = 2_000_000
#: the line of sight is marched on this many pairs at a time (its arrays stay in the caches)
SIGHT_PAIRS = 1 << 17
#: the line of sight is marched from the ground towards the camera in steps of this share of
#: a DEM cell (a wall or a mast one cell wide is met)
SIGHT_STEP = 0.25
#: the ground hides a cell from a camera where it rises this far above the ray between them
#: (m): the bilinear surface's own bend on ground the ray grazes is not a wall
SIGHT_TOLERANCE_M = 0.05


def half_angles(plan: FlightPlan) -> tuple[float, float]:
    """The image's half-extent over the focal length, along the strip and across it."""
    cam, s = plan.setup.camera, plan.setup
    return pg.half_angles(cam.sensor_width_mm, cam.sensor_height_mm, s.focal_mm, s.long_side)


def ground_footprints(plan: FlightPlan, edge: int = 9) -> np.ndarray:
    """Each station's footprint cast onto the DEM (shapely polygons, UTM): the outline its
    image border's rays draw on the ground (``edge`` rays a side)."""
    st = plan.stations
    assert plan.settings.dem is not None  # the ground is a DEM's
    assert st.alt_amsl_m is not None  # and the stations' altitudes are on it
    aim = Aim.nadir(st.grid_heading_deg, *half_angles(plan))
    # the footprint's ground metres are the scale factor longer on the UTM grid the stations are in
    k = plan.area.scale_factor
    return terrain_mod.ray_footprints(plan.settings.dem, plan.area.utm_epsg, st.x, st.y, st.alt_amsl_m, aim, k, edge)


def _cell(plan: FlightPlan, boxes: np.ndarray, share: float = CELL_SHARE) -> float:
    k = plan.area.scale_factor
    cell = share * min(float(plan.figures.base_m), float(plan.figures.line_spacing_m)) * k
    pairs = float(np.sum((boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]))) / (cell * cell)
    if pairs > MAX_PAIRS:
        cell *= math.sqrt(pairs / MAX_PAIRS)
    minx, miny = float(boxes[:, 0].min()), float(boxes[:, 1].min())
    maxx, maxy = float(boxes[:, 2].max()), float(boxes[:, 3].max())
    return max(cell, math.sqrt((maxx - minx) * (maxy - miny) / 4_000_000))


#: the cells short of images along a strip (centres, UTM, shape (m, 2), and each one's strip)
#: and short of strips (centres, and each one's pass)
_Shorts = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class GroundCount:
    """The promise counted on the ground cells each image sees: the :class:`.Coverage` fields
    it measures (promised, images_min, strips_min, seen_1, seen_2, cell_m, cells, gap_m2),
    the gaps (UTM; None where there is none), the greatest height any camera is above the
    lowest ground its real footprint sees (m), the cells short of images along a strip (their
    centres, UTM, shape (m, 2), and for each the strip that sees it most) and the cells short
    of strips (their centres, and each one's pass)."""

    measured: Measured
    gaps: BaseGeometry | None
    highest_above_m: float
    short_along_xy: np.ndarray
    short_along_strip: np.ndarray
    short_across_xy: np.ndarray
    short_across_pass: np.ndarray
    #: with ``sight``: the promise counted on what the cameras see (the measured fields and
    #: the gaps, as above) and the share of the area that keeps the promise in the images'
    #: frames but not in sight (the DEM's relief hides it); None when not counted
    in_sight: tuple[Measured, BaseGeometry | None, float | None] | None = None
    #: without ``sight`` and with ``keep``: the pairs found in the images' frames, for
    #: :func:`in_sight_of` to march only them
    framed: Framed | None = None


def promise_on_the_ground(
    plan: FlightPlan, fps: np.ndarray | None = None, fine: bool = False, sight: bool = False, keep: bool = False
) -> GroundCount:
    """The promise counted on the ground cells each image sees (:class:`GroundCount`);
    ``fine``: on cells half as large (:data:`FINE`), the count a plan is said to keep the
    promise by: the slivers between photos' edges on rough ground can be narrower than a
    cell; ``sight``: a cell in an image's frame counts only where its camera sees it, and the
    share hidden is counted; ``keep`` (without ``sight``): the pairs found in the frames are
    kept (:attr:`GroundCount.framed`), for :func:`in_sight_of` to count the sight on later."""
    st = plan.stations
    fps = ground_footprints(plan) if fps is None else fps
    # every ground point an image may see lies within its outline's box, widened by a fifth
    # of it each way: between two border rays the outline bulges out over lower ground
    boxes = shapely.bounds(fps)
    grow = 0.2 * np.maximum(boxes[:, 2:] - boxes[:, :2], 0.0)
    boxes = np.concatenate([boxes[:, :2] - grow, boxes[:, 2:] + grow], axis=1)
    cell = _cell(plan, boxes, CELL_SHARE * (FINE if fine else 1.0))
    # the raster spans the area and every footprint: the count is the area's cells', the
    # lowest ground under a footprint its own cells' wherever they lie
    ax0, ay0, ax1, ay1 = plan.area.utm.bounds
    minx, miny = min(ax0, float(boxes[:, 0].min())), min(ay0, float(boxes[:, 1].min()))
    maxx, maxy = max(ax1, float(boxes[:, 2].max())), max(ay1, float(boxes[:, 3].max()))
    nu, nv = max(1, math.ceil((maxx - minx) / cell)), max(1, math.ceil((maxy - miny) / cell))
    cx = minx + (np.arange(nu) + 0.5) * cell
    cy = miny + (np.arange(nv) + 0.5) * cell
    gx, gy = np.meshgrid(cx, cy)
    inside = shapely.contains_xy(plan.area.utm, gx, gy).ravel()
    assert plan.settings.dem is not None  # the ground is a DEM's
    # the cells on the DEM's own grid once: their ground, and the line of sight's march
    pixels = plan.settings.dem.pixels(gx.ravel(), gy.ravel(), plan.area.utm_epsg)
    ground = plan.settings.dem.sample_pixels(*pixels)
    # every footprint's candidate cells: those of its bounding box
    c0 = np.clip(np.ceil((boxes[:, 0] - minx) / cell - 0.5), 0, nu).astype(np.int64)
    c1 = np.clip(np.floor((boxes[:, 2] - minx) / cell - 0.5), -1, nu - 1).astype(np.int64)
    r0 = np.clip(np.ceil((boxes[:, 1] - miny) / cell - 0.5), 0, nv).astype(np.int64)
    r1 = np.clip(np.floor((boxes[:, 3] - miny) / cell - 0.5), -1, nv - 1).astype(np.int64)
    c0, r0, c1, r1 = _framed_at_most(plan, (c0, r0, c1, r1), ground.reshape(nv, nu), (minx, miny, cell))
    w, h = np.maximum(c1 - c0 + 1, 0), np.maximum(r1 - r0 + 1, 0)
    station, flat = _seen_pairs(plan, (c0, r0, w, h), (cx, cy, nu), ground)
    lowest = np.full(len(fps), np.inf)
    np.minimum.at(lowest, station, np.where(np.isnan(ground[flat]), np.inf, ground[flat]))
    hit = inside[flat]  # the cells off the area count no image: only their ground is kept
    station, flat = station[hit], flat[hit]
    grid = _Raster(minx, miny, cell, nu, nv, cx, cy, inside)
    measured, gaps, keeps, shorts = _tally(plan, station, flat, grid)
    framed = Framed(grid, ground, pixels, boxes, station, flat, keeps)
    # the count on what the cameras see, and what keeps the promise only in the frames
    seen = in_sight_of(plan, framed) if sight else None
    along_xy, along_strip, across_xy, across_pass = shorts
    highest = _highest_above(st, lowest)
    kept = framed if keep and not sight else None
    return GroundCount(measured, gaps, highest, along_xy, along_strip, across_xy, across_pass, seen, kept)


#: the raster's cells a side of the blocks whose lowest ground bounds a frame's reach
FLOOR_BLOCK = 8


def _framed_at_most(
    plan: FlightPlan,
    box: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    ground: np.ndarray,
    grid: tuple[float, float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each station's candidate cells (``box``: first and last column and row of the raster,
    whose ``ground`` is (rows, columns) and whose first cell's corner and size are ``grid``)
    cut to those its image can frame: a cell is in the image only where its offsets from the
    camera are within the half-angles times its depth (:func:`_in_image`), and no depth is
    more than the camera's height above the lowest ground of the blocks of
    :data:`FLOOR_BLOCK` cells the box meets; the frame on that ground, turned to the
    station's heading, bounds every cell the image holds (a cell's margin to spare). The same
    cells are found in the frames, fewer tested."""
    c0, r0, c1, r1 = box
    minx, miny, cell = grid
    nv, nu = ground.shape
    b = FLOOR_BLOCK
    nbr, nbc = -(-nv // b), -(-nu // b)
    padded = np.full((nbr * b, nbc * b), np.inf)
    padded[:nv, :nu] = np.where(np.isnan(ground), np.inf, ground)  # nodata is in no image
    floors = padded.reshape(nbr, b, nbc, b).min(axis=(1, 3))
    br0, br1 = np.clip(r0 // b, 0, nbr - 1), np.clip(r1 // b, 0, nbr - 1)
    bc0, bc1 = np.clip(c0 // b, 0, nbc - 1), np.clip(c1 // b, 0, nbc - 1)
    low = np.full(len(c0), np.inf)
    for dr in range(int(np.max(br1 - br0, initial=0)) + 1):
        for dc in range(int(np.max(bc1 - bc0, initial=0)) + 1):
            rr, cc = np.minimum(br0 + dr, br1), np.minimum(bc0 + dc, bc1)
            np.minimum(low, floors[rr, cc], out=low)
    st = plan.stations
    depth = np.asarray(st.alt_amsl_m, dtype=float) - low  # the deepest any framed cell can be
    tan_along, tan_across = half_angles(plan)
    k = plan.area.scale_factor
    a, c = np.maximum(depth, 0.0) * tan_along * k, np.maximum(depth, 0.0) * tan_across * k  # grid metres
    h = np.radians(np.asarray(st.grid_heading_deg, dtype=float))
    sx, sy = a * np.abs(np.sin(h)) + c * np.abs(np.cos(h)), a * np.abs(np.cos(h)) + c * np.abs(np.sin(h))
    with np.errstate(invalid="ignore"):
        fc0 = np.floor((st.x - sx - minx) / cell - 0.5) - 1
        fc1 = np.ceil((st.x + sx - minx) / cell - 0.5) + 1
        fr0 = np.floor((st.y - sy - miny) / cell - 0.5) - 1
        fr1 = np.ceil((st.y + sy - miny) / cell - 0.5) + 1
    ok = np.isfinite(depth)  # a box over nodata only frames nothing: left as it is (none found)
    c0 = np.where(ok, np.maximum(c0, np.nan_to_num(fc0, nan=0.0).astype(np.int64)), c0)
    c1 = np.where(ok, np.minimum(c1, np.nan_to_num(fc1, nan=0.0).astype(np.int64)), c1)
    r0 = np.where(ok, np.maximum(r0, np.nan_to_num(fr0, nan=0.0).astype(np.int64)), r0)
    r1 = np.where(ok, np.minimum(r1, np.nan_to_num(fr1, nan=0.0).astype(np.int64)), r1)
    return c0, r0, c1, r1


@dataclass(frozen=True)
class Framed:
    """A count's (station, cell) pairs in the images' frames on the area's cells, and what
    the count in sight needs beside them: the raster, its cells' ground and their DEM
    columns and rows, the footprints' boxes (UTM), and which cells kept the promise."""

    grid: _Raster
    ground: np.ndarray
    pixels: tuple[np.ndarray, np.ndarray]
    boxes: np.ndarray
    station: np.ndarray
    flat: np.ndarray
    keeps: npt.NDArray[np.bool_]


def in_sight_of(plan: FlightPlan, framed: Framed) -> tuple[Measured, BaseGeometry | None, float | None]:
    """The promise counted on what the cameras see (:attr:`GroundCount.in_sight`: the
    measured fields, the gaps, the share hidden), from the pairs a count found in the frames
    (:class:`Framed`): a pair counts only where its camera sees its cell (:func:`_rays`). The
    rays are fed to one march :data:`SIGHT_PAIRS` pairs at a time (:func:`_march_fed`)."""
    grid, station, flat = framed.grid, framed.station, framed.flat
    gx, gy = np.meshgrid(grid.cx, grid.cy)
    seeing = _Sight.of(plan, framed.boxes, (gx.ravel(), gy.ravel()), framed.pixels)
    dem = plan.settings.dem
    assert dem is not None  # the ground is a DEM's

    def feed() -> Iterator[_Rays]:
        for lo in range(0, len(station), SIGHT_PAIRS):
            hooks.checkpoint("the promise on the ground", counts=False)
            part = slice(lo, lo + SIGHT_PAIRS)
            yield _rays(plan, station[part], flat[part], framed.ground[flat[part]], seeing, lo)

    visible = ~_march_fed(dem, feed(), len(station))
    seen_measured, seen_gaps, seen_keeps, _ = _tally(plan, station[visible], flat[visible], grid)
    lost = int((framed.keeps & ~seen_keeps).sum())
    hidden = max(round(lost / max(int(grid.inside.sum()), 1), 6), 1e-6) if lost else None
    return seen_measured, seen_gaps, hidden


@dataclass(frozen=True)
class _Raster:
    """The count's raster: its origin, cell and size (UTM), its cells' centres and which lie
    inside the area."""

    minx: float
    miny: float
    cell: float
    nu: int
    nv: int
    cx: np.ndarray
    cy: np.ndarray
    inside: np.ndarray


def counted_passes(plan: FlightPlan) -> np.ndarray:
    """Each station's pass as the promise counts it: each pass of a crosshatch keeps the
    promise on its own, while a corridor's legs are one pass, a strip being its offset line
    on every leg (a cell at a bend seen by both legs' photos)."""
    st = plan.stations
    if st.pass_no is None or plan.settings.corridor is not None:
        return np.ones(len(st), dtype=int)
    return st.pass_no


def _tally(
    plan: FlightPlan, station: np.ndarray, flat: np.ndarray, grid: _Raster
) -> tuple[Measured, BaseGeometry | None, npt.NDArray[np.bool_], _Shorts]:
    """The promise on the (station, cell) pairs given (:class:`~flightplan_gis.promise.PromiseCount`,
    a pass at a time): the :class:`.Coverage` fields it measures, the gaps (UTM; None where
    there is none), which cells keep it, and the cells short of images along a strip and
    short of strips (:class:`GroundCount`'s four)."""
    st = plan.stations
    inside = grid.inside
    passes = counted_passes(plan)
    count = PromiseCount(inside, (plan.coverage.forward_images, plan.coverage.side_strips))
    shorts: list[_Shorts] = []  # per pass: the cells short along the strips, their strips, short across, pass
    for p in unique_sorted(passes):
        hooks.checkpoint("the promise on the ground", counts=False)
        sel = passes[station] == p
        keyed = count.pairs(st.strip[station[sel]], flat[sel])
        shorts.append(_short_cells(plan, keyed, (count.best, count.distinct), inside, (grid.cx, grid.cy, grid.nu), p))
        count.end_pass()
    gaps = count.gaps(grid.minx, grid.miny, grid.cell, plan.area.utm, (grid.nv, grid.nu))
    along_xy, along_strip, across_xy, across_pass = (np.concatenate([s[i] for s in shorts]) for i in range(4))
    return count.measured(grid.cell, gaps), gaps, inside & count.holds, (along_xy, along_strip, across_xy, across_pass)


@dataclass(frozen=True)
class _Sight:
    """What the line of sight is marched on, placed once: each station's ceiling (the
    highest ground within its footprint's box: no ray from its camera can be hidden above
    it) and steepest slope there (a ray that climbs faster from its cell than the ground can
    is never hidden), the raster's cells (UTM, and as the DEM's column and row) and the
    stations as the DEM's (column, row)."""

    ceiling: np.ndarray
    steepest: np.ndarray
    cell_x: np.ndarray
    cell_y: np.ndarray
    cell_col: np.ndarray
    cell_row: np.ndarray
    station_col: np.ndarray
    station_row: np.ndarray

    @classmethod
    def of(
        cls,
        plan: FlightPlan,
        boxes: np.ndarray,
        cells_xy: tuple[np.ndarray, np.ndarray],
        cells_px: tuple[np.ndarray, np.ndarray],
    ) -> _Sight:
        """The sight of the raster's cells (``cells_xy`` on the UTM grid, ``cells_px`` the same
        as the DEM's column and row) from the plan's stations."""
        dem, epsg, st = plan.settings.dem, plan.area.utm_epsg, plan.stations
        assert dem is not None  # the ground is a DEM's
        sc, sr = dem.pixels(st.x, st.y, epsg)
        # the reach in the DEM's own columns and rows: from each station to the farthest
        # corner of its own box (a footprint over a slope is not centred on its station)
        corners = [dem.pixels(boxes[:, i], boxes[:, j], epsg) for i in (0, 2) for j in (1, 3)]
        reach_c = max(float(np.max(np.abs(c - sc))) for c, _ in corners) if len(sc) else 0.0
        reach_r = max(float(np.max(np.abs(r - sr))) for _, r in corners) if len(sr) else 0.0
        mid = len(st.x) // 2
        cell_m = dem.pixel_metres(float(st.x[mid]), float(st.y[mid]), epsg) if len(st.x) else (1.0, 1.0)
        ceiling = dem.ceiling(sc, sr, reach_c, reach_r)
        steepest = dem.steepest(sc, sr, reach_c, reach_r, cell_m)
        (cx, cy), (ccol, crow) = cells_xy, cells_px
        return cls(ceiling, steepest, cx, cy, ccol, crow, sc, sr)


def _seen_pairs(
    plan: FlightPlan,
    boxes: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    grid: tuple[np.ndarray, np.ndarray, int],
    ground: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The (station, cell) pairs where the station's image sees the cell: every cell of each
    footprint's box (``boxes``: its first column and row, width and height in cells) tested
    by :func:`_in_image`, :data:`PAIRS_A_POLL` pairs at a time."""
    c0, r0, w, h = boxes
    cx, cy, nu = grid
    n = w * h
    wide = np.maximum(w, 1)
    # the stations' pairs in runs of whole stations, about PAIRS_A_POLL pairs a run: the
    # pairs of every box are never held at once
    before = np.concatenate([[0], np.cumsum(n)])
    out_station, out_flat = [np.zeros(0, np.int32)], [np.zeros(0, np.int32)]
    first = 0
    while first < len(n):
        hooks.checkpoint("the promise on the ground", counts=False)
        last = max(first + 1, int(np.searchsorted(before, before[first] + PAIRS_A_POLL, side="right")) - 1)
        last = min(last, len(n))
        count = n[first:last]
        s = np.repeat(np.arange(first, last), count)
        kk = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)  # the pair's rank in its box
        first = last
        row, col = np.divmod(kk, wide[s])  # the pair's row and column in its box
        flat = (r0[s] + row) * nu + (c0[s] + col)
        seen = _in_image(plan, s, cx[flat % nu], cy[flat // nu], ground[flat])
        out_station.append(s[seen].astype(np.int32))
        out_flat.append(flat[seen].astype(np.int32))
    return np.concatenate(out_station), np.concatenate(out_flat)


#: a ray to march: the pairs' indices (into all the pairs marched), the cells' fractional DEM
#: column and row and the columns and rows to below the camera, the DEM cells to it, the share
#: of the way marched, the steps, and the ray's ground and rise (:func:`_march`'s arguments)
_Rays = tuple[
    np.ndarray,
    tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    np.ndarray,
    np.ndarray,
    np.ndarray,
    tuple[np.ndarray, np.ndarray],
]


def _rays(
    plan: FlightPlan, station: np.ndarray, flat: np.ndarray, z: np.ndarray, seeing: _Sight, first: int = 0
) -> _Rays:
    """The rays marched for these pairs (numbered from ``first``) to tell whether each raster
    cell (``flat``, its ground at ``z`` in the DEM's datum) is in sight of its station's
    camera: the ground between them, followed from the cell towards the camera in steps of
    :data:`SIGHT_STEP` of a DEM cell (on the DEM's own cells, to the ground below the camera as
    the DEM's grid places it), never rises :data:`SIGHT_TOLERANCE_M` above the ray; followed
    no farther than where the ray climbs above the station's ceiling. Only the rays with a
    step to judge: one that climbs faster than the ground near its station can, or whose cell
    is below the camera, has none."""
    rise = np.asarray(plan.stations.alt_amsl_m, dtype=float)[station] - z
    c0, r0 = seeing.cell_col[flat], seeing.cell_row[flat]
    dc, dr = seeing.station_col[station] - c0, seeing.station_row[station] - r0
    cells = np.hypot(dc, dr)  # DEM cells from the cell to below the camera
    # a ray that climbs from its cell faster than the ground near the station can rise
    # (a hundredth more, for the grid's scale) is never under it
    st = plan.stations
    run = np.hypot(st.x[station] - seeing.cell_x[flat], st.y[station] - seeing.cell_y[flat]) / plan.area.scale_factor
    free = rise / np.maximum(run, 1e-9) > 1.01 * seeing.steepest[station]
    with np.errstate(invalid="ignore", divide="ignore"):
        reach = np.where(
            (rise > 0) & (cells > 0) & ~free,
            np.clip((seeing.ceiling[station] - z) / np.maximum(rise, 1e-9), 0.0, 1.0),
            0.0,
        )
    steps = np.ceil(reach * cells / SIGHT_STEP).astype(np.int64)  # the march's steps, the last at ``reach``
    a = np.flatnonzero(steps > 0)
    return a + first, (c0[a], r0[a], dc[a], dr[a]), cells[a], reach[a], steps[a], (z[a], rise[a])


#: the march's spans: at level 0 one step, sampled; at level l a run of steps bounded by one
#: look-up in :class:`.terrain.BlockTops`'s level l - 1 (its samples' cells span less than
#: its block side)
_SPANS = np.array([1] + [int((b - 1) / SIGHT_STEP) for b in terrain_mod.BLOCK_SIDES], dtype=np.int64)


def _march(
    dem: terrain_mod.Dem,
    start: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    cells: np.ndarray,
    reach: np.ndarray,
    steps: np.ndarray,
    ray: tuple[np.ndarray, np.ndarray],
) -> npt.NDArray[np.bool_]:
    """Whether the ground hides each ray: the march of :func:`in_sight_of` from each cell
    (``start``: its fractional column and row and the columns and rows to below the camera)
    in ``steps`` steps of :data:`SIGHT_STEP` DEM cells (``cells`` to the camera, the last at
    the share ``reach`` of the way), hidden where a step's ground rises above the ray (``ray``:
    its ground and its rise to the camera) by more than :data:`SIGHT_TOLERANCE_M`. The same
    steps are judged as one at a time, but a run of them is passed over at once where the
    highest cell centre about it (:attr:`.terrain.Dem.block_tops`) stays below the ray at
    the run's first step: a run that passes, the next is longer; one that fails, shorter,
    down to a single step sampled (:func:`_march_fed`, every ray fed at once)."""
    n = len(steps)
    return _march_fed(dem, iter([(np.arange(n), start, cells, reach, steps, ray)]), n)


def _march_fed(dem: terrain_mod.Dem, feed: Iterator[_Rays], n: int) -> npt.NDArray[np.bool_]:
    """Whether the ground hides each of ``n`` rays, marched as :func:`_march` marches them,
    the rays taken from ``feed`` a block at a time (:func:`_rays`: their numbers among the
    ``n``) and the next block added whenever fewer than half :data:`SIGHT_PAIRS` rays are
    still marching: each ray's steps are its own, so the march judges the same steps; its
    arrays stay about a block long, and the last rays of a block march with the next's
    instead of on their own. A ray never fed is not hidden."""
    tops = dem.block_tops
    shape = dem.data.shape
    hidden = np.zeros(n, dtype=bool)
    empty_f: np.ndarray = np.zeros(0)
    empty_i: np.ndarray = np.zeros(0, dtype=np.int64)
    idx, k, level, hold = empty_i, empty_i, empty_i, empty_i
    c0 = r0 = dc = dr = cells = reach = z = rise = empty_f
    steps = empty_i
    top = len(_SPANS) - 1
    more = True
    while True:
        while more and len(idx) < SIGHT_PAIRS // 2:
            block = next(feed, None)
            if block is None:
                more = False
                break
            i, (bc, br, bdc, bdr), bcells, breach, bsteps, (bz, brise) = block
            m = len(i)
            idx = np.concatenate([idx, i])
            k = np.concatenate([k, np.ones(m, dtype=np.int64)])  # the next step to judge
            level = np.concatenate([level, np.ones(m, dtype=np.int64)])
            # no longer runs before this step: a run failed there
            hold = np.concatenate([hold, np.zeros(m, dtype=np.int64)])
            c0, r0, dc, dr = (np.concatenate([a, b]) for a, b in ((c0, bc), (r0, br), (dc, bdc), (dr, bdr)))
            cells, reach, steps = (
                np.concatenate([cells, bcells]),
                np.concatenate([reach, breach]),
                np.concatenate([steps, bsteps]),
            )
            z, rise = np.concatenate([z, bz]), np.concatenate([rise, brise])
        if not idx.size:
            break
        hooks.poll()
        frac = np.minimum(k * SIGHT_STEP / cells, reach)
        line = z + rise * frac + SIGHT_TOLERANCE_M  # the ray at step k, and below it after
        ca, ra = c0 + dc * frac, r0 + dr * frac
        # every pair's run (a single step at level 0): its last step, and the square about it
        last = np.minimum(k + _SPANS[level] - 1, steps)
        f1 = np.minimum(last * SIGHT_STEP / cells, reach)
        cb, rb = c0 + dc * f1, r0 + dr * f1
        cmin, cmax = np.floor(np.minimum(ca, cb)).astype(np.int64), np.floor(np.maximum(ca, cb)).astype(np.int64)
        rmin, rmax = np.floor(np.minimum(ra, rb)).astype(np.int64), np.floor(np.maximum(ra, rb)).astype(np.int64)
        one, runs = np.flatnonzero(level == 0), np.flatnonzero(level > 0)
        passed = np.zeros(len(idx), dtype=bool)
        if runs.size:  # the four centres about every sample lie in the square's columns and rows
            at, lo_c, lo_r = level[runs] - 1, cmin[runs], rmin[runs]
            side = tops.side[at]
            fits = (cmax[runs] - lo_c < side) & (rmax[runs] - lo_r < side)
            passed[runs] = fits & (tops.bound(at, lo_c, lo_r, shape) + 1e-6 <= line[runs])
        hid = np.zeros(len(idx), dtype=bool)
        if one.size:  # single steps, sampled
            gz = dem.sample_pixels(ca[one], ra[one])
            hid[one] = np.nan_to_num(gz, nan=-np.inf) > line[one]
            passed[one] = ~hid[one]
        # a failed run: no longer runs until past its last step
        hold = np.where(passed | (level == 0), hold, np.maximum(hold, last))
        k = np.where(passed, last + 1, k)
        up = passed & (k > hold)
        level = np.where(up, np.minimum(level + 1, top), np.where(passed, level, np.maximum(level - 1, 0)))
        hidden[idx[hid]] = True
        keep = np.flatnonzero(~hid & (k <= steps))
        if keep.size < len(idx):
            idx, k, level, hold = idx[keep], k[keep], level[keep], hold[keep]
            c0, r0, dc, dr, cells, reach, steps = (v[keep] for v in (c0, r0, dc, dr, cells, reach, steps))
            z, rise = z[keep], rise[keep]
    return hidden


def _in_image(plan: FlightPlan, station: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Whether each ground point (x, y on the UTM grid, z in the DEM's datum) lies inside the
    image of its station (nadir, turned to its grid heading): the ray from the camera to the
    point within the image's half-angles, the grid's distances made ground metres. Points
    an outline of border rays would misplace on rough ground (a crest between two rays) are
    tested as they are; what a ridge hides inside the image is not (no occlusion test)."""
    st = plan.stations
    tan_along, tan_across = half_angles(plan)
    k = plan.area.scale_factor
    h = np.radians(np.asarray(st.grid_heading_deg, dtype=float))
    dx, dy = (x - st.x[station]) / k, (y - st.y[station]) / k
    depth = np.asarray(st.alt_amsl_m, dtype=float)[station] - z
    # the heading's sine and cosine a station, not a pair: the same values, a fraction of the work
    turn = (np.sin(h)[station], np.cos(h)[station])
    return pg.in_image(dx, dy, depth, None, tan_along, tan_across, sin_cos=turn)


def _short_cells(
    plan: FlightPlan,
    keyed: tuple[np.ndarray, np.ndarray, np.ndarray],
    counts: tuple[np.ndarray, np.ndarray],
    inside: np.ndarray,
    grid: tuple[np.ndarray, np.ndarray, int],
    pass_no: int,
) -> _Shorts:
    """One pass's cells short of images along a strip (centres, and each one's best strip, the
    last of any tie) and short of strips (centres, and the pass): ``keyed`` the (strip, cell)
    keys with their images and cells, ``counts`` each cell's best strip's images and strips."""
    uniq, count, where = keyed
    best, distinct = counts
    cx, cy, nu = grid
    ncell = len(best)
    top = count == best[where]
    short = top & inside[where] & (best[where] < plan.coverage.forward_images)
    cells, strips = where[short], uniq[short] // ncell
    few = np.flatnonzero(inside & (distinct < plan.coverage.side_strips))
    return (
        np.column_stack([cx[cells % nu], cy[cells // nu]]),
        strips,
        np.column_stack([cx[few % nu], cy[few // nu]]),
        np.full(len(few), pass_no, dtype=np.int64),
    )


def _highest_above(st: Stations, lowest: np.ndarray) -> float:
    """The greatest height a camera is above the lowest ground its footprint sees (the
    ground under the camera where the footprint's cells have no data)."""
    under = np.asarray(st.ground_m, dtype=float)
    low = np.where(np.isfinite(lowest), np.minimum(lowest, under), under)
    return float(np.max(np.asarray(st.alt_amsl_m, dtype=float) - low)) if len(low) else 0.0


def reach_shares(plan: FlightPlan, fps: np.ndarray) -> tuple[float, float]:
    """How far the footprints at the plan's edges reach on the ground, as shares of the
    layout's footprint: along the strip, the least of the runs' first and last stations'
    reaches past their ends; across, the least of the outermost strips' reaches outward.
    A reach is the nearest of a side's border points, measured from the station along the
    strip's axes."""
    st = plan.stations
    k = plan.area.scale_factor
    # the layout's footprint, the one its runs' ends and outer strips were drawn with
    half_along = 0.5 * float(plan.figures.footprint_along_m) * k
    half_across = 0.5 * float(plan.figures.footprint_across_m) * k
    h = np.radians(np.asarray(st.grid_heading_deg, dtype=float))[:, None]
    coords = shapely.get_coordinates(fps).reshape(len(fps), -1, 2)[:, :-1]  # the ring, closed once
    dx, dy = coords[..., 0] - st.x[:, None], coords[..., 1] - st.y[:, None]
    u = dx * np.sin(h) + dy * np.cos(h)  # along the heading
    v = dx * np.cos(h) - dy * np.sin(h)  # to its right
    on_end = np.abs(u) / half_along >= np.abs(v) / half_across  # on the nominal rectangle's ends
    # a run's first station reaches back (u < 0), its last forward; runs are the segments
    n = len(st.x)
    seg = np.asarray(st.segment)
    first = np.r_[True, seg[1:] != seg[:-1]]
    last = np.r_[seg[1:] != seg[:-1], True]
    back = np.where(on_end & (u < 0), -u, np.inf).min(axis=1) / half_along
    ahead = np.where(on_end & (u > 0), u, np.inf).min(axis=1) / half_along
    ends = np.concatenate([back[first], ahead[last]])
    # the outermost strips of each pass reach outward: left of the first, right of the last
    passes = st.pass_no if st.pass_no is not None else np.ones(n, dtype=int)
    left = np.where(~on_end & (v < 0), -v, np.inf).min(axis=1) / half_across
    right = np.where(~on_end & (v > 0), v, np.inf).min(axis=1) / half_across
    sides = []
    for p in unique_sorted(passes):
        inp = passes == p
        lo, hi = st.strip[inp].min(), st.strip[inp].max()
        # which way is "out" depends on the strips' order across: the outer strip's side that
        # faces away from its neighbour
        for outer, inner in ((lo, lo + 1), (hi, hi - 1)):
            sel = inp & (st.strip == outer)
            nb = inp & (st.strip == inner)
            if not nb.any():
                sides.append(np.minimum(left[sel], right[sel]))
                continue
            hh = float(h[np.flatnonzero(sel)[0], 0])
            off = (st.x[nb].mean() - st.x[sel].mean()) * math.cos(hh) - (st.y[nb].mean() - st.y[sel].mean()) * math.sin(
                hh
            )
            sides.append(left[sel] if off > 0 else right[sel])
    across = np.concatenate(sides) if sides else np.array([1.0])
    fa = float(np.min(ends[np.isfinite(ends)], initial=1.0))
    fc = float(np.min(across[np.isfinite(across)], initial=1.0))
    return fa, fc
