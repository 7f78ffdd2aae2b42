"""Where horizontal lines cut a polygon: its rings' edges and an even-odd scanline, vectorised."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry


def ring_edges(g: BaseGeometry) -> np.ndarray:
    """Every edge of every ring (exteriors and holes) as an (E, 4) array x0, y0, x1, y1."""
    rings = shapely.get_rings(shapely.get_parts(g))
    coords, idx = shapely.get_coordinates(rings, return_index=True)
    same = idx[1:] == idx[:-1]
    return np.column_stack([coords[:-1][same], coords[1:][same]])


def scanline(
    edges: np.ndarray, vs: np.ndarray, shift: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where horizontal lines v = vs cut a polygon, by the even-odd rule, vectorised.

    ``edges`` from :func:`ring_edges` (in the same frame); ``vs`` sorted ascending. Returns
    (line index, u start, u end) of every inside piece. An edge counts for the lines in
    [min(y0, y1), max(y0, y1)), so a line through a vertex is not cut twice. ``shift``, a
    pair (per edge, per line), cuts several frames at once: the lines of a frame meet only
    the edges moved as far as they are (the lines sorted with their shifts), and the cuts
    are computed in each frame's own coordinates.
    """
    x0, y0, x1, y1 = edges.T
    lo_y, hi_y = np.minimum(y0, y1), np.maximum(y0, y1)
    if shift is not None:  # several frames at once: each frame's edges and lines moved apart
        edge_shift, line_shift = shift
        keys = vs + line_shift
        lo = np.searchsorted(keys, lo_y + edge_shift, side="left")
        hi = np.searchsorted(keys, hi_y + edge_shift, side="left")
    else:
        lo = np.searchsorted(vs, lo_y, side="left")
        hi = np.searchsorted(vs, hi_y, side="left")
    counts = np.maximum(hi - lo, 0)
    e = np.repeat(np.arange(len(edges)), counts)
    starts = np.repeat(lo, counts)
    line = starts + (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts))
    v = vs[line]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = x0[e] + (v - y0[e]) * (x1[e] - x0[e]) / (y1[e] - y0[e])
    order = np.lexsort((u, line))
    line, u = line[order], u[order]
    # crossings alternate in/out along each line: pair them up
    first = np.concatenate([[True], line[1:] != line[:-1]])
    rank = np.arange(len(line)) - np.maximum.accumulate(np.where(first, np.arange(len(line)), 0))
    start = rank % 2 == 0
    ok = start & (np.concatenate([line[1:], [-1]]) == line)
    i = np.flatnonzero(ok)
    return line[i], u[i], u[i + 1]
