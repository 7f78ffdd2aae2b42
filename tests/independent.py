"""Independent checks of a plan, written without the planner's code.

The promise (shared/DESIGN.md): every point of the area, holes excluded, is seen by at least
floor(1 / (1 - forward)) images of one strip and from at least floor(1 / (1 - side))
different strips. Here it is counted from footprint polygons as they were written (read
back from the GeoPackage, or any polygons with a strip number), at points on a regular grid
inside the area, with shapely's STRtree (:func:`promise_share`), or exactly, face by face of
the arrangement the footprints' edges cut the area into (:func:`shortfall`): nothing of
``flightplan_gis.planning.layout`` or ``flightplan_gis.plan`` is used.
"""

from __future__ import annotations

import math

import numpy as np
import shapely


def needed(overlap: float) -> int:
    """floor(1 / (1 - overlap)), robust to 1 / (1 - 0.8) = 4.999..."""
    return int(math.floor(1.0 / (1.0 - overlap) + 1e-9))


def grid_points(area, points: int = 40_000):
    """Cell centres of a square grid of about ``points`` cells over the area's bounds, kept
    where they lie inside the area (holes excluded)."""
    x0, y0, x1, y1 = area.bounds
    cell = math.sqrt((x1 - x0) * (y1 - y0) / points)
    xs = np.arange(x0 + cell / 2, x1, cell)
    ys = np.arange(y0 + cell / 2, y1, cell)
    gx, gy = np.meshgrid(xs, ys)
    gx, gy = gx.ravel(), gy.ravel()
    inside = shapely.contains_xy(area, gx, gy)
    return gx[inside], gy[inside], cell


def promise_share(
    area, footprints, strips, passes, forward: float, side: float, points: int = 40_000, shrink: float = 0.0
):
    """Share of grid points of ``area`` that keep the promise in every pass.

    ``footprints``: shapely polygons; ``strips``: each footprint's strip number;
    ``passes``: each footprint's pass (any labels). ``shrink`` moves every point that far
    inside the footprints it is tested against (a tolerance for points exactly on an
    edge). Returns (share, failing point coordinates as an (n, 2) array).
    """
    fp = np.asarray(footprints, dtype=object)
    strips = np.asarray(strips)
    passes = np.asarray(passes)
    if shrink:
        fp = shapely.buffer(fp, -shrink, join_style="mitre")
    gx, gy, _ = grid_points(area, points)
    pts = shapely.points(gx, gy)
    tree = shapely.STRtree(fp)
    pi, fi = tree.query(pts, predicate="intersects")
    nf, ns = needed(forward), needed(side)
    ok = np.ones(len(pts), dtype=bool)
    for label in np.unique(passes):
        sel = passes[fi] == label
        p, s = pi[sel], strips[fi[sel]]
        # images of each strip at each point
        key = np.unique(np.column_stack([p, s]), axis=0, return_counts=True)
        (pk, _), counts = key[0].T, key[1]
        best = np.zeros(len(pts), dtype=int)
        np.maximum.at(best, pk, counts)
        distinct = np.bincount(pk, minlength=len(pts))
        ok &= (best >= nf) & (distinct >= ns)
    share = float(ok.mean()) if len(ok) else 0.0
    return share, np.column_stack([gx[~ok], gy[~ok]])


def shortfall(area, footprints, strips, passes, forward: float, side: float, thinnest_m: float = 0.001):
    """The ground of ``area`` that does not keep the promise in every pass, exactly: every
    footprint's edges and the area's, noded together (shapely's union), cut the area into
    faces (``polygonize``) each seen by the same footprints throughout, and each face is
    counted at a point inside it. A face no disc ``thinnest_m`` across fits in (two edges a
    rounding apart) is left out. Returns (its area in m², the failing faces as one geometry)."""
    fp = np.asarray(footprints, dtype=object)
    strips = np.asarray(strips)
    passes = np.asarray(passes)
    noded = shapely.union_all(np.concatenate([shapely.boundary(fp), [shapely.boundary(area)]]))
    faces = np.asarray(shapely.get_parts(shapely.polygonize(shapely.get_parts(noded))), dtype=object)
    faces = faces[shapely.area(faces) > 0.0]
    pts = shapely.point_on_surface(faces)
    keep = shapely.contains(area, pts)
    faces, pts = faces[keep], pts[keep]
    pi, fi = shapely.STRtree(fp).query(pts, predicate="within")  # the face's point inside the footprint
    nf, ns = needed(forward), needed(side)
    ok = np.ones(len(pts), dtype=bool)
    for label in np.unique(passes):
        sel = passes[fi] == label
        p, s = pi[sel], strips[fi[sel]]
        key, counts = np.unique(np.column_stack([p, s]), axis=0, return_counts=True)
        at = key[:, 0].astype(np.int64)
        best = np.zeros(len(pts), dtype=int)
        np.maximum.at(best, at, counts)
        distinct = np.bincount(at, minlength=len(pts))
        ok &= (best >= nf) & (distinct >= ns)
    short = faces[~ok]
    short = short[~shapely.is_empty(shapely.buffer(short, -0.5 * thinnest_m))]
    gaps = shapely.union_all(short) if len(short) else shapely.Polygon()
    return float(shapely.area(short).sum()), gaps


def length_outside(lines, area, on_edge_m: float = 0.0) -> float:
    """Metres of the flight lines that lie outside the area (holes count as outside); with
    ``on_edge_m``, those farther than that from it (a line along the edge within it is on the
    edge)."""
    shape = area.buffer(on_edge_m) if on_edge_m > 0 else area
    total = 0.0
    for line in lines:
        total += float(shapely.length(shapely.difference(line, shape)))
    return total
