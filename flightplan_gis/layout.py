"""Strips and camera stations: best azimuth, strips centred on the area, stations on one phase.

All geometry here is in the area's UTM zone (metres). A layout works in a frame turned so
that the strips run along +x: for an azimuth a (clockwise from north) the along-strip unit
vector is (sin a, cos a) and the across-strip one (-cos a, sin a).

- Strips: n = ceil(H / spacing) + 1 lines centred on the area's across-strip extent H, so
  the outermost lines lie on or just beyond the edges and the edge gets the side overlap of
  the interior (for a 1000 m x 100 m rectangle at 10 m spacing: 11 strips).
- Each strip is responsible for the band of the area within half a spacing of its line;
  the band's pieces give the strip's photo segments. Stations run past each end by half a
  footprint, so every point of the area, edges included, is seen by all the images the
  forward overlap promises; segments closer than that merge. Stations of every strip sit
  on one lattice x = x0 + j * base (one phase).
- No-fly zones cut the flight lines; transits between segments go around them.
- Segments are flown cell by cell (boustrophedon inside a cell, nearest cell next).

Per-station work is numpy; Python loops run over strips, segments and cells only.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

_EPS = 1e-9


def turn(x, y, az_deg: float, cx: float, cy: float):
    """UTM -> strip frame (along, across) about the centre (cx, cy)."""
    a = math.radians(az_deg)
    s, c = math.sin(a), math.cos(a)
    dx, dy = np.asarray(x) - cx, np.asarray(y) - cy
    return dx * s + dy * c, -dx * c + dy * s


def unturn(u, v, az_deg: float, cx: float, cy: float):
    """Strip frame -> UTM."""
    a = math.radians(az_deg)
    s, c = math.sin(a), math.cos(a)
    u, v = np.asarray(u), np.asarray(v)
    return cx + u * s - v * c, cy + u * c + v * s


def turn_geom(g: BaseGeometry, az_deg: float, cx: float, cy: float) -> BaseGeometry:
    return shapely.transform(g, lambda xy: np.column_stack(turn(xy[:, 0], xy[:, 1], az_deg, cx, cy)))


def extent(g: BaseGeometry, az_deg: float, centre=None) -> tuple[float, float]:
    """The geometry's extent along and across strips at ``az_deg``: the thesis's Dx, Dy."""
    cx, cy = centre if centre is not None else (g.centroid.x, g.centroid.y)
    minu, minv, maxu, maxv = turn_geom(g, az_deg, cx, cy).bounds
    return maxu - minu, maxv - minv


def strip_count(extent: float, spacing: float) -> int:
    return int(math.ceil(extent / spacing - _EPS)) + 1 if extent > _EPS else 1


def _merge(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + _EPS:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def _subtract(intervals, blocked):
    """Intervals minus blocked intervals (both sorted lists)."""
    out = []
    for a, b in intervals:
        pieces = [(a, b)]
        for c, d in blocked:
            nxt = []
            for p, q in pieces:
                if d <= p or c >= q:
                    nxt.append((p, q))
                    continue
                if c > p:
                    nxt.append((p, c))
                if d < q:
                    nxt.append((d, q))
            pieces = nxt
        out.extend(pieces)
    return out


@dataclass(frozen=True)
class Segment:
    """A photo segment of one strip in the strip frame: stations from u0 to u1 at v."""

    strip: int  # 1-based, counted across the area
    v: float
    u0: float
    u1: float
    j0: int  # lattice index of the first station
    j1: int  # lattice index of the last station (inclusive)

    @property
    def stations(self) -> int:
        return self.j1 - self.j0 + 1


@dataclass(frozen=True)
class Pass:
    """One pass over the area at one azimuth: its segments in the strip frame."""

    azimuth_deg: float
    centre: tuple[float, float]
    x0: float  # lattice phase
    base: float
    spacing: float
    strips: int
    segments: tuple[Segment, ...]


def layout_pass(
    area: BaseGeometry, az_deg: float, base: float, spacing: float, footprint_along: float,
    no_fly: BaseGeometry | None = None, centre=None,
) -> Pass:
    """Strips and photo segments of one pass at ``az_deg``."""
    cx, cy = centre if centre is not None else (area.centroid.x, area.centroid.y)
    a = turn_geom(area, az_deg, cx, cy)
    minu, minv, maxu, maxv = a.bounds
    n = strip_count(maxv - minv, spacing)
    vc = 0.5 * (minv + maxv)
    vs = vc + (np.arange(n) - (n - 1) / 2.0) * spacing
    half = 0.5 * spacing
    bands = shapely.box(minu - 1.0, vs - half, maxu + 1.0, vs + half)
    shapely.prepare(a)
    pieces = shapely.intersection(bands, a)
    margin = 0.5 * footprint_along
    x0 = 0.0  # stations on the lattice through the centre
    nf = turn_geom(no_fly, az_deg, cx, cy) if no_fly is not None and not no_fly.is_empty else None
    # every band's pieces at once: their along-strip extents, grouped by strip
    parts, owner = shapely.get_parts(pieces, return_index=True)
    if len(parts):
        keep = shapely.area(parts) > 0
        parts, owner = parts[keep], owner[keep]
    pb = shapely.bounds(parts) if len(parts) else np.zeros((0, 4))
    blocked: dict[int, list] = {}
    if nf is not None:
        lines = shapely.linestrings(
            np.stack([np.column_stack([np.full(n, minu - margin - 1.0), vs]),
                      np.column_stack([np.full(n, maxu + margin + 1.0), vs])], axis=1))
        hits = shapely.intersection(lines, nf)
        hparts, hown = shapely.get_parts(hits, return_index=True)
        if len(hparts):
            hb = shapely.bounds(hparts)
            for k, a0, a1 in zip(hown, hb[:, 0], hb[:, 2]):
                blocked.setdefault(int(k), []).append((a0, a1))
    order = np.argsort(owner, kind="stable")
    owner, pb = owner[order], pb[order]
    splits = np.flatnonzero(np.diff(owner)) + 1
    segments: list[Segment] = []
    for idx in np.split(np.arange(len(owner)), splits) if len(owner) else []:
        k = int(owner[idx[0]])
        ivs = _merge([(u0 - margin, u1 + margin) for u0, u1 in zip(pb[idx, 0], pb[idx, 2])])
        if k in blocked:
            ivs = _subtract(ivs, _merge(blocked[k]))
        for u0, u1 in ivs:
            j0 = int(math.ceil((u0 - x0) / base - _EPS))
            j1 = int(math.floor((u1 - x0) / base + _EPS))
            if k in blocked:
                # stations exactly on a no-fly boundary are inside: keep strictly clear of it
                while j0 <= j1 and nf.intersects(Point(x0 + j0 * base, vs[k])):
                    j0 += 1
                while j1 >= j0 and nf.intersects(Point(x0 + j1 * base, vs[k])):
                    j1 -= 1
            if j1 < j0:
                if k in blocked:
                    continue
                j0 = j1 = int(round(((u0 + u1) / 2 - x0) / base))
            segments.append(Segment(k + 1, float(vs[k]), x0 + j0 * base, x0 + j1 * base, j0, j1))
    return Pass(float(az_deg), (float(cx), float(cy)), x0, base, spacing, n, tuple(segments))


# --- ordering: cells, boustrophedon ---------------------------------------------------------


def _cells(segments: list[Segment]) -> list[list[int]]:
    """Group segments into cells: runs of adjacent strips joined one-to-one."""
    by_strip: dict[int, list[int]] = {}
    for i, s in enumerate(segments):
        by_strip.setdefault(s.strip, []).append(i)

    def overlaps(i, j):
        a, b = segments[i], segments[j]
        return a.u0 <= b.u1 and b.u0 <= a.u1

    nxt: dict[int, list[int]] = {}
    prv: dict[int, list[int]] = {}
    for k, idx in by_strip.items():
        for i in idx:
            nxt[i] = [j for j in by_strip.get(k + 1, []) if overlaps(i, j)]
            prv[i] = [j for j in by_strip.get(k - 1, []) if overlaps(i, j)]
    seen: set[int] = set()
    cells = []
    for i in sorted(range(len(segments)), key=lambda i: (segments[i].strip, segments[i].u0)):
        if i in seen:
            continue
        cell = [i]
        seen.add(i)
        cur = i
        while len(nxt[cur]) == 1 and len(prv[nxt[cur][0]]) == 1 and nxt[cur][0] not in seen:
            cur = nxt[cur][0]
            cell.append(cur)
            seen.add(cur)
        cells.append(cell)
    return cells


def order_segments(segments: list[Segment], start_uv=None) -> list[tuple[int, bool]]:
    """Flight order: (segment index, reversed?) cell by cell, nearest cell next."""
    if not segments:
        return []
    cells = _cells(list(segments))
    left = set(range(len(cells)))
    pos = np.asarray(start_uv, dtype=float) if start_uv is not None else None
    order: list[tuple[int, bool]] = []
    while left:
        best = None
        for c in left:
            cell = cells[c]
            for from_end in (False, True):
                seq = cell[::-1] if from_end else cell
                first = segments[seq[0]]
                for rev in (False, True):
                    entry = (first.u1 if rev else first.u0, first.v)
                    d = 0.0 if pos is None else math.hypot(entry[0] - pos[0], entry[1] - pos[1])
                    key = (d, c, from_end, rev)
                    if best is None or key < best:
                        best = key
        _, c, from_end, rev = best
        seq = cells[c][::-1] if from_end else cells[c]
        for i in seq:
            order.append((i, rev))
            s = segments[i]
            pos = np.array([s.u0 if rev else s.u1, s.v])
            rev = not rev
        left.remove(c)
    return order


# --- transits that keep out of no-fly zones ------------------------------------------------


class Router:
    """Shortest paths around no-fly polygons (a visibility graph on their buffered corners)."""

    def __init__(self, no_fly: BaseGeometry | None, clearance: float = 5.0):
        self.zone = None
        if no_fly is not None and not no_fly.is_empty:
            self.zone = shapely.make_valid(no_fly)
            grown = self.zone.buffer(clearance * 1.5, quad_segs=2, join_style="mitre")
            nodes = []
            for poly in shapely.get_parts(grown):
                nodes.extend(list(poly.exterior.coords)[:-1])
            self.nodes = np.asarray(nodes, dtype=float)
            shapely.prepare(self.zone)

    def _clear(self, p, q) -> bool:
        if self.zone is None:
            return True
        line = LineString([p, q])
        return not self.zone.intersects(line) or self.zone.intersection(line).length < 1e-6

    def path(self, p, q) -> list[tuple[float, float]]:
        """Vertices from p to q (both included) avoiding the zones."""
        p, q = (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
        if self._clear(p, q):
            return [p, q]
        pts = [p, q] + [tuple(n) for n in self.nodes]
        dist = {0: 0.0}
        prev: dict[int, int] = {}
        heap = [(0.0, 0)]
        done: set[int] = set()
        while heap:
            d, i = heapq.heappop(heap)
            if i in done:
                continue
            done.add(i)
            if i == 1:
                break
            for j in range(1, len(pts)):
                if j in done or not self._clear(pts[i], pts[j]):
                    continue
                nd = d + math.dist(pts[i], pts[j])
                if nd < dist.get(j, math.inf):
                    dist[j] = nd
                    prev[j] = i
                    heapq.heappush(heap, (nd, j))
        if 1 not in prev:
            return [p, q]  # no way around: the caller reports it
        out = [1]
        while out[-1] != 0:
            out.append(prev[out[-1]])
        return [pts[i] for i in reversed(out)]


def polyline_length(pts) -> float:
    a = np.asarray(pts, dtype=float)
    return float(np.hypot(*np.diff(a, axis=0).T).sum()) if len(a) > 1 else 0.0


# --- best azimuth -----------------------------------------------------------------------------


def candidate_azimuths(area: BaseGeometry, sweep_deg: float | None = 1.0, max_edges: int = 64) -> np.ndarray:
    """Every edge direction of the area (the longest ``max_edges``) and a sweep over 0..180."""
    ring_pts = []
    for poly in shapely.get_parts(area):
        ring_pts.append(np.asarray(poly.exterior.coords))
    dirs = []
    lens = []
    for c in ring_pts:
        d = np.diff(c, axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        az = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0
        dirs.append(az)
        lens.append(ln)
    dirs = np.concatenate(dirs)
    lens = np.concatenate(lens)
    edge_az = dirs[np.argsort(-lens)][:max_edges]
    sweep = np.arange(0.0, 180.0, sweep_deg) if sweep_deg else np.zeros(0)
    return np.unique(np.round(np.concatenate([edge_az, sweep]), 6))


def longest_edge_azimuth(area: BaseGeometry) -> float:
    best, az = -1.0, 0.0
    for poly in shapely.get_parts(area):
        c = np.asarray(poly.exterior.coords)
        d = np.diff(c, axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        i = int(np.argmax(ln))
        if ln[i] > best:
            best, az = float(ln[i]), float(np.degrees(np.arctan2(d[i, 0], d[i, 1])) % 180.0)
    return az


def ring_edges(g: BaseGeometry) -> np.ndarray:
    """Every edge of every ring (exteriors and holes) as an (E, 4) array x0, y0, x1, y1."""
    rings = shapely.get_rings(shapely.get_parts(g))
    coords, idx = shapely.get_coordinates(rings, return_index=True)
    same = idx[1:] == idx[:-1]
    return np.column_stack([coords[:-1][same], coords[1:][same]])


def scanline(edges: np.ndarray, vs: np.ndarray):
    """Where horizontal lines v = vs cut a polygon, by the even-odd rule, vectorised.

    ``edges`` from :func:`ring_edges` (in the same frame); ``vs`` sorted ascending. Returns
    (line index, u start, u end) of every inside piece. An edge counts for the lines in
    [min(y0, y1), max(y0, y1)), so a line through a vertex is not cut twice.
    """
    x0, y0, x1, y1 = edges.T
    lo_y, hi_y = np.minimum(y0, y1), np.maximum(y0, y1)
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
    first = np.r_[True, line[1:] != line[:-1]]
    rank = np.arange(len(line)) - np.maximum.accumulate(np.where(first, np.arange(len(line)), 0))
    start = rank % 2 == 0
    ok = start & (np.r_[line[1:], -1] == line)
    i = np.flatnonzero(ok)
    return line[i], u[i], u[i + 1]


def quick_estimate(edges_uv: np.ndarray, bounds, spacing: float, footprint_along: float, speed: float,
                   turn_s: float) -> float:
    """A coarse flight-time estimate from the strips' centre lines (a numpy scanline).

    Each piece of a line inside the area is a photo segment flown half a footprint past
    both ends, with a turn and a hop of one spacing between segments. It screens the
    azimuth candidates; the best few are then compared with exact layouts.
    """
    minu, minv, maxu, maxv = bounds
    n = strip_count(maxv - minv, spacing)
    vs = 0.5 * (minv + maxv) + (np.arange(n) - (n - 1) / 2.0) * spacing
    vs = np.clip(vs, minv + 1e-6 * spacing, maxv - 1e-6 * spacing)
    _, ua, ub = scanline(edges_uv, vs)
    k = max(len(ua), 1)
    dist = float((ub - ua).sum()) + k * footprint_along + (n - 1) * spacing
    return dist / speed + turn_s * (k - 1)


def estimate_time(p: Pass, speed: float, turn_s: float) -> float:
    """Quick flight-time estimate of a pass: photo lines, turns and the hops between strips."""
    if not p.segments:
        return math.inf
    segs = list(p.segments)
    order = order_segments(segs)
    dist = 0.0
    pos = None
    for i, rev in order:
        s = segs[i]
        a, b = (s.u1, s.u0) if rev else (s.u0, s.u1)
        if pos is not None:
            dist += math.hypot(a - pos[0], s.v - pos[1])
        dist += abs(b - a)
        pos = (b, s.v)
    return dist / speed + turn_s * (len(order) - 1)
