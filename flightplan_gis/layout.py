"""Strips and camera stations: best azimuth, strips centred on the area, stations on one phase.

All geometry here is in the area's UTM zone (metres). A layout works in a frame turned so
that the strips run along +x: for an azimuth a (clockwise from north) the along-strip unit
vector is (sin a, cos a) and the across-strip one (-cos a, sin a).

The layout keeps the overlap promise (:class:`Promise`): every point of the area is seen by
``forward`` = floor(1 / (1 - p)) images of one strip and from ``side`` = floor(1 / (1 - q))
strips, at the least cost.

- Strips: centred on the area's across-strip extent H, the outer ones inset by the
  side-overlap slack W/2 - (side - 1) * spacing, so an edge point still has ``side`` strips
  within half a footprint: max(side, ceil((H - 2 * inset) / spacing) + 1) lines (a
  1000 m x 100 m rectangle at 10 m spacing and a 25 m footprint: 11 strips).
- Each strip answers for the band of area of which it is one of the ``side`` nearest strips
  (the outer ``side`` strips for everything beyond them). Each piece of a band needs the
  stations that give its two ends ``forward`` images; all stations sit on one lattice
  u = x0 + j * base, at the phase that needs the fewest.
- A strip's needed stations make photo runs; runs close together share a flight line, flown
  straight with the camera off between them; no-fly zones end a line, and transits between
  lines go around them.
- Lines are flown cell by cell (boustrophedon inside a cell, nearest cell next).

Per-station work is numpy; Python loops run over strips, segments and cells only.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from .arrays import unique_sorted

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


@dataclass(frozen=True)
class Segment:
    """A flight line of one strip in the strip frame: flown straight from u0 to u1 at v.

    Stations sit on the pass's lattice u = x0 + j * base; ``runs`` are the inclusive index
    ranges (j_start, j_end) where photos are taken, in increasing order. Between two runs the
    aircraft flies on with the camera off (no area point there needs the images).
    """

    strip: int  # 1-based, counted across the area
    v: float
    u0: float
    u1: float
    j0: int  # lattice index of the first station
    j1: int  # lattice index of the last station (inclusive)
    runs: tuple[tuple[int, int], ...] = ()

    def __post_init__(self):
        if not self.runs:
            object.__setattr__(self, "runs", ((self.j0, self.j1),))

    @property
    def stations(self) -> int:
        return sum(b - a + 1 for a, b in self.runs)


@dataclass(frozen=True)
class Pass:
    """One pass over the area at one azimuth: its flight lines in the strip frame."""

    azimuth_deg: float
    centre: tuple[float, float]
    x0: float  # lattice phase
    base: float
    spacing: float
    strips: int
    segments: tuple[Segment, ...]
    lower_bound: int = 0  # the fewest images that keep the promise with these strips

    @property
    def stations(self) -> int:
        return sum(s.stations for s in self.segments)


@dataclass(frozen=True)
class Promise:
    """What the overlaps promise every point (holes excluded), and the figures that keep it.

    ``forward`` images of one strip and ``side`` different strips see each point; a footprint
    ``along`` x ``across`` (m) at stations ``base`` apart on strips ``spacing`` apart.
    """

    forward: int
    side: int
    base: float
    spacing: float
    along: float
    across: float

    @property
    def tol(self) -> float:
        """Safety margin (m) kept at the promise's limits against rounding."""
        return min(0.01, 1e-3 * min(self.base, self.spacing))

    @property
    def reach(self) -> float:
        """How far along the strip a station's footprint reaches, less the margin."""
        return 0.5 * self.along - self.tol

    @property
    def inset(self) -> float:
        """How far inside the area's edge the outermost strip may lie: the side-overlap slack
        (negative: outside). The edge point is then still ``side`` strips from the edge
        within half a footprint: inset + (side - 1) * spacing <= across / 2."""
        return 0.5 * self.across - (self.side - 1) * self.spacing - self.tol

    @property
    def band(self) -> float:
        """Half-width of the band of area a strip answers for: every point has ``side``
        strips within it (side * spacing / 2 <= across / 2)."""
        return 0.5 * self.side * self.spacing + self.tol

    def narrow(self, width: float) -> bool:
        """An extent narrower than a footprint: ``side`` strips see all of it, closer together."""
        return width < self.across - 2.0 * self.tol

    def spacing_for(self, width: float) -> float:
        """The strips' spacing for an across-strip extent ``width``: the nominal one; across an
        extent narrower than a footprint the widest at or below it that gives every point
        ``side`` strips (the edge is then within half a footprint of the farthest of them:
        width / 2 + (side - 1) * spacing / 2 <= across / 2)."""
        if self.side >= 2 and self.narrow(width):
            return min(self.spacing, (0.5 * self.across - self.tol - 0.5 * width) / (0.5 * (self.side - 1)))
        return self.spacing

    def strips_for(self, width: float) -> int:
        """Strips for an across-strip extent ``width``: the outer ones inset by the slack;
        ``side`` of them across an extent narrower than a footprint (:meth:`spacing_for`),
        the fewest that give every point ``side`` strips."""
        if self.narrow(width):
            return self.side
        span = width - 2.0 * self.inset
        n = int(math.ceil(span / self.spacing - _EPS)) + 1 if span > _EPS else 1
        return max(n, self.side)


def strip_lines(width_v: tuple[float, float], pr: Promise) -> np.ndarray:
    """Strip positions across (v), centred on the extent [minv, maxv]."""
    minv, maxv = width_v
    n = pr.strips_for(maxv - minv)
    return 0.5 * (minv + maxv) + (np.arange(n) - (n - 1) / 2.0) * pr.spacing_for(maxv - minv)


def _bands(vs: np.ndarray, pr: Promise, minv: float, maxv: float):
    """Each strip's band of responsibility: the points for which it is one of the ``side``
    nearest strips. The outer ``side`` strips answer for everything beyond them."""
    n = len(vs)
    k = np.arange(n)
    lo = np.where(k < pr.side, minv - 1.0, vs - pr.band)
    hi = np.where(k >= n - pr.side, maxv + 1.0, vs + pr.band)
    return lo, hi


def _needed_ranges(u0, u1, x0, pr: Promise):
    """The fewest consecutive stations that give every point of [u0, u1] ``forward`` images.

    A point u is seen by the stations within ``reach`` of it. The end u1 needs the first
    ``forward`` stations from jf = ceil((u1 - reach) / base), the start u0 the last
    ``forward`` up to jl = floor((u0 + reach) / base). A short piece (jl - jf >= forward - 1)
    is served by one block of ``forward`` stations between them, nearest its middle; a longer
    one by everything from jl - forward + 1 to jf + forward - 1.
    """
    nf = pr.forward
    jf = np.ceil((u1 - pr.reach - x0) / pr.base - _EPS).astype(np.int64)
    jl = np.floor((u0 + pr.reach - x0) / pr.base + _EPS).astype(np.int64)
    short = jl - jf >= nf - 1
    mid = np.round((0.5 * (u0 + u1) - x0) / pr.base - 0.5 * (nf - 1)).astype(np.int64)
    block = np.clip(mid, jf, jl - nf + 1)
    j0 = np.where(short, block, jl - nf + 1)
    j1 = np.where(short, block + nf - 1, jf + nf - 1)
    return j0, j1


def phase_and_bound(strip_of, u0, u1, pr: Promise, candidates: int = 32) -> tuple[float, int]:
    """The lattice phase x0 in [0, base) that needs the fewest stations, and the lower bound.

    Pieces sorted by (strip, u0). For each candidate phase, every strip's stations are the
    union of its pieces' needed ranges; the phase of the least total is the pass's, and the
    sum over strips of each strip's least count (any phase) is a lower bound on the images
    that keep the promise with these strips.
    """
    if len(u0) == 0:
        return 0.0, 0
    phases = np.arange(candidates)[:, None] * (pr.base / candidates)
    j0, j1 = _needed_ranges(np.asarray(u0)[None, :], np.asarray(u1)[None, :], phases, pr)
    big = np.int64(1) << 40
    off = np.asarray(strip_of, dtype=np.int64)[None, :] * big
    k0, k1 = j0 + off, j1 + off
    prev = np.maximum.accumulate(k1, axis=1)
    prev = np.concatenate([np.full((candidates, 1), np.iinfo(np.int64).min // 2), prev[:, :-1]], axis=1)
    new = np.maximum(0, k1 - np.maximum(k0, prev + 1) + 1)
    starts = np.flatnonzero(np.concatenate([[True], np.diff(np.asarray(strip_of)) != 0]))
    per_strip = np.add.reduceat(new, starts, axis=1)  # (phases, strips)
    best = int(np.argmin(per_strip.sum(axis=1)))
    return float(phases[best, 0]), int(per_strip.min(axis=0).sum())


def _strip_lines_of(ranges: list[tuple[int, int]], blocked: list[tuple[int, int]], max_gap: int):
    """Station index ranges of one strip -> flight lines, each a list of photo runs.

    Runs closer than ``max_gap`` stations share a line (flown on with the camera off).
    ``blocked``: (a, c) no-fly ranges, stations a..c inside a zone (c = a - 1: the zone lies
    between stations c and a); a line never spans one.
    """
    lo = min(a for a, _ in ranges) - 1
    hi = max(b for _, b in ranges) + 1
    need = np.zeros(hi - lo + 2, dtype=np.int32)
    for a, b in ranges:
        need[a - lo] += 1
        need[b - lo + 1] -= 1
    mask = np.cumsum(need)[:-1] > 0
    cut = np.zeros(len(mask), dtype=bool)  # cut[i]: no flying from station lo+i to lo+i+1
    for a, c in blocked:
        a0, c0 = max(a, lo), min(c, hi)
        if a0 <= c0:
            mask[a0 - lo : c0 - lo + 1] = False
        ca, cb = max(a - 1, lo), min(c, hi)
        if ca <= cb:
            cut[ca - lo : cb - lo + 1] = True
    idx = np.flatnonzero(mask)
    if not len(idx):
        return []
    breaks = np.flatnonzero((np.diff(idx) > 1) | cut[idx[:-1]])
    starts = (np.concatenate([idx[:1], idx[breaks + 1]]) + lo).tolist()
    ends = (np.concatenate([idx[breaks], idx[-1:]]) + lo).tolist()
    lines: list[list[tuple[int, int]]] = []
    for a, b in zip(starts, ends):
        if lines:
            pa = lines[-1][-1][1]
            if not cut[pa - lo : a - lo].any() and a - pa - 1 <= max_gap:
                lines[-1].append((a, b))
                continue
        lines.append([(a, b)])
    return lines


def _segment(k: int, runs: list[tuple[int, int]], vs: np.ndarray, x0: float, base: float) -> Segment:
    ja, jb = runs[0][0], runs[-1][1]
    return Segment(k + 1, float(vs[k]), x0 + ja * base, x0 + jb * base, ja, jb, tuple(runs))


def _lines_of_strips(owner: np.ndarray, j0: np.ndarray, j1: np.ndarray, max_gap: int):
    """:func:`_strip_lines_of` for many strips without no-fly ranges, vectorised: each
    strip's station ranges (``owner`` sorted) merged into runs, and runs closer than
    ``max_gap`` stations joined into one line. Yields (strip index, runs) in strip order."""
    if not len(owner):
        return
    order = np.lexsort((j0, owner))
    k, a, b = owner[order], j0[order].astype(np.int64), j1[order].astype(np.int64)
    first = np.concatenate([[True], k[1:] != k[:-1]])
    # the running end of the ranges within each strip: offset each strip far above the last
    span = int(b.max() - a.min()) + 2 * max_gap + 10
    shift = (np.cumsum(first) - 1) * span
    reach = np.maximum.accumulate(b + shift) - shift
    new_run = first | (a > np.concatenate([[0], reach[:-1]]) + 1)
    rs = np.flatnonzero(new_run)
    run_k, run_a = k[rs], a[rs]
    run_b = reach[np.concatenate([rs[1:] - 1, [len(a) - 1]])]
    new_line = np.concatenate([[True], (run_k[1:] != run_k[:-1]) | (run_a[1:] - run_b[:-1] - 1 > max_gap)])
    ls = np.flatnonzero(new_line).tolist() + [len(rs)]
    ra, rb, rk = run_a.tolist(), run_b.tolist(), run_k.tolist()
    for i, j in zip(ls[:-1], ls[1:]):
        yield int(rk[i]), list(zip(ra[i:j], rb[i:j]))


def _blocked_stations(lines_geom, nf, x0: float, base: float) -> dict[int, list[tuple[int, int]]]:
    """Each strip's no-fly ranges on the lattice: (a, c) with stations a..c in or on a zone
    (c = a - 1 when the zone lies between two stations). Strips that miss every zone have none."""
    hits = shapely.intersection(lines_geom, nf)
    parts, own = shapely.get_parts(hits, return_index=True)
    out: dict[int, list[tuple[int, int]]] = {}
    if not len(parts):
        return out
    keep = ~shapely.is_empty(parts)  # a strip that misses the zones gives an empty part
    parts, own = parts[keep], own[keep]
    b = shapely.bounds(parts)
    ja = np.ceil((b[:, 0] - x0) / base - 1e-6).astype(np.int64)
    jc = np.floor((b[:, 2] - x0) / base + 1e-6).astype(np.int64)
    for k, a, c in zip(own.tolist(), ja.tolist(), jc.tolist()):
        out.setdefault(int(k), []).append((a, max(c, a - 1)))
    return out


#: Below this many vertices times bands each band is clipped from the whole area at once.
DIRECT_CLIP_WORK = 1_000_000


def _clip_bands(a, u0: float, u1: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The area's pieces in each band [lo, hi] (bands sorted by lo).

    Clipping by a rectangle is much cheaper than an overlay; halving the bands recursively
    and clipping each half from its parent's clip keeps the work near vertices x log(bands),
    not vertices x bands, where that product is large.
    """
    out = np.empty(len(lo), dtype=object)
    if shapely.get_num_coordinates(a) * len(lo) <= DIRECT_CLIP_WORK:
        for i in range(len(lo)):  # few vertices: a clip's fixed cost is most of it
            out[i] = shapely.clip_by_rect(a, u0, lo[i], u1, hi[i])
        return out

    def rec(g, idx):
        if len(idx) <= 4:
            for i in idx:
                out[i] = shapely.clip_by_rect(g, u0, lo[i], u1, hi[i])
            return
        mid = len(idx) // 2
        for part in (idx[:mid], idx[mid:]):
            rec(shapely.clip_by_rect(g, u0, float(lo[part].min()), u1, float(hi[part].max())), part)

    rec(a, np.arange(len(lo)))
    return out


def layout_pass(
    area: BaseGeometry,
    az_deg: float,
    pr: Promise,
    no_fly: BaseGeometry | None = None,
    centre=None,
) -> Pass:
    """Strips, flight lines and photo runs of one pass at ``az_deg`` that keep the promise."""
    cx, cy = centre if centre is not None else (area.centroid.x, area.centroid.y)
    a = turn_geom(area, az_deg, cx, cy)
    minu, minv, maxu, maxv = a.bounds
    vs = strip_lines((minv, maxv), pr)
    n = len(vs)
    lo, hi = _bands(vs, pr, minv, maxv)
    pieces = _clip_bands(a, minu - 1.0, maxu + 1.0, lo, hi)
    parts, owner = shapely.get_parts(pieces, return_index=True)
    if len(parts):
        keep = shapely.area(parts) > 0
        parts, owner = parts[keep], owner[keep]
    pb = shapely.bounds(parts) if len(parts) else np.zeros((0, 4))
    order = np.lexsort((pb[:, 0], owner))
    owner, pb = owner[order], pb[order]
    x0, bound = phase_and_bound(owner, pb[:, 0], pb[:, 2], pr)
    j0, j1 = _needed_ranges(pb[:, 0], pb[:, 2], x0, pr)
    blocked: dict[int, list[tuple[int, int]]] = {}
    if no_fly is not None and not no_fly.is_empty:
        nf = turn_geom(no_fly, az_deg, cx, cy).buffer(1e-3, quad_segs=1)  # a line on a zone's edge is in it
        reach = (pr.forward + 1) * pr.base + pr.along
        lines = shapely.linestrings(
            np.stack(
                [np.column_stack([np.full(n, minu - reach), vs]), np.column_stack([np.full(n, maxu + reach), vs])],
                axis=1,
            )
        )
        blocked = _blocked_stations(lines, nf, x0, pr.base)
    max_gap = int(math.floor(2.0 * pr.along / pr.base))
    segments: list[Segment] = []
    free = ~np.isin(owner, np.fromiter(blocked, dtype=np.int64, count=len(blocked)))
    # the strips that cross no zone, all at once; those that do, one by one around their zones
    for k, runs in _lines_of_strips(owner[free], j0[free], j1[free], max_gap):
        segments.append(_segment(k, runs, vs, x0, pr.base))
    splits = np.flatnonzero(np.diff(owner[~free])) + 1
    for idx in np.split(np.flatnonzero(~free), splits) if (~free).any() else []:
        k = int(owner[idx[0]])
        for runs in _strip_lines_of(list(zip(j0[idx].tolist(), j1[idx].tolist())), blocked.get(k, []), max_gap):
            segments.append(_segment(k, runs, vs, x0, pr.base))
    segments.sort(key=lambda sg: (sg.strip, sg.j0))
    spacing = pr.spacing_for(maxv - minv)
    return Pass(float(az_deg), (float(cx), float(cy)), x0, pr.base, spacing, n, tuple(segments), bound)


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
    """Flight order: (segment index, reversed?) cell by cell, nearest cell next.

    Each cell can be entered at either end of its first or its last line; the next cell is
    the one with the nearest entry (ties: the lowest cell, then from its first line, then
    forward), found in a grid of buckets (:class:`_NearestEntry`).
    """
    if not segments:
        return []
    cells = _cells(list(segments))
    ncell = len(cells)
    entry = np.empty((ncell, 4, 2))  # option k = 2 * from_end + rev
    exit_ = np.empty((ncell, 4, 2))
    for c, cell in enumerate(cells):
        for from_end in (0, 1):
            seq = cell[::-1] if from_end else cell
            first, last = segments[seq[0]], segments[seq[-1]]
            for rev in (0, 1):
                k = 2 * from_end + rev
                entry[c, k] = (first.u1 if rev else first.u0, first.v)
                last_rev = rev ^ ((len(seq) - 1) % 2)
                exit_[c, k] = (last.u0 if last_rev else last.u1, last.v)
    nearest = _NearestEntry(entry.reshape(-1, 2))
    pos = np.asarray(start_uv, dtype=float) if start_uv is not None else None
    order: list[tuple[int, bool]] = []
    for _ in range(ncell):
        flat = nearest.lowest() if pos is None else nearest.pop_nearest(pos)
        c, k = divmod(flat, 4)
        nearest.remove(range(4 * c, 4 * c + 4))
        from_end, rev = bool(k // 2), bool(k % 2)
        for i in cells[c][::-1] if from_end else cells[c]:
            order.append((i, rev))
            rev = not rev
        pos = exit_[c, k]
    return order


class _NearestEntry:
    """Points in a uniform grid of buckets: the nearest one left to a position (ties: the
    lowest index), found by searching rings of buckets outwards. Near-linear over a whole
    ordering, where comparing with every point left is quadratic."""

    def __init__(self, pts: np.ndarray):
        self.pts = pts
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        w, h = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        span = max(w, h, 1e-9)
        # about four points a bucket, whatever the shape of their extent
        self.size = max(2.0 * math.sqrt(max(w, span * 1e-3) * max(h, span * 1e-3) / len(pts)), span * 1e-6)
        self.lo = lo
        keys = np.floor((pts - lo) / self.size).astype(np.int64)
        self.buckets: dict[tuple[int, int], list[int]] = {}
        for i, (a, b) in enumerate(keys.tolist()):
            self.buckets.setdefault((a, b), []).append(i)
        self.keys = keys
        self.alive = np.ones(len(pts), dtype=bool)
        self.reach = int(np.abs(keys).max()) + 2

    def lowest(self) -> int:
        return int(np.flatnonzero(self.alive)[0])

    def remove(self, idx) -> None:
        for i in idx:
            if self.alive[i]:
                self.alive[i] = False
                self.buckets[tuple(self.keys[i].tolist())].remove(i)

    def pop_nearest(self, pos) -> int:
        px, py = float(pos[0]), float(pos[1])
        ca, cb = (int(math.floor((px - self.lo[0]) / self.size)), int(math.floor((py - self.lo[1]) / self.size)))
        best = (math.inf, -1)
        r = 0
        while best[0] >= max(r - 1, 0) * self.size and r <= self.reach + abs(ca) + abs(cb):
            for a in range(ca - r, ca + r + 1):
                for b in range(cb - r, cb + r + 1) if a in (ca - r, ca + r) else (cb - r, cb + r):
                    for i in self.buckets.get((a, b), ()):
                        x, y = self.pts[i]
                        d = math.hypot(x - px, y - py)
                        if (d, i) < best:
                            best = (d, i)
            r += 1
        return best[1]


# --- transits that keep out of no-fly zones ------------------------------------------------


class Router:
    """Shortest paths around no-fly polygons (a visibility graph on their buffered corners)."""

    def __init__(self, no_fly: BaseGeometry | None, clearance: float = 5.0):
        self.zone = None
        if no_fly is not None and not no_fly.is_empty:
            self.zone = shapely.make_valid(no_fly)
            # a path may run along a zone's edge, never into it
            self.core = self.zone.buffer(-1e-3)
            shapely.prepare(self.core)
            # corners to route by: the zone grown by the clearance, thinned (Douglas-Peucker keeps a
            # subset of the grown outline's vertices, so every node stays clear of the zone)
            grown = self.zone.buffer(clearance * 1.5, quad_segs=2, join_style="mitre").simplify(0.5 * clearance)
            nodes = []
            for poly in shapely.get_parts(grown):
                nodes.extend(list(poly.exterior.coords)[:-1])
            self.nodes = np.asarray(nodes, dtype=float)

    def _clear(self, p, q) -> bool:
        if self.zone is None:
            return True
        return not self.core.intersects(LineString([p, q]))

    def lengths_from(self, p, xs, ys) -> np.ndarray:
        """The shortest path lengths from ``p`` to every point (xs, ys) around the zones, as
        :meth:`path` flies them: a straight line where it is clear, else through the zones'
        corners (one shortest-path search from ``p``, then one vectorised visibility test a
        corner for the points whose straight line is blocked)."""
        xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
        d = np.hypot(xs - p[0], ys - p[1])
        if self.zone is None or not len(xs):
            return d
        blocked = shapely.intersects(self.core, _segments((float(p[0]), float(p[1])), xs, ys))
        if not blocked.any():
            return d
        node_d = self._node_distances((float(p[0]), float(p[1])))
        bi = np.flatnonzero(blocked)
        qx, qy = xs[bi], ys[bi]
        best = np.full(len(bi), np.inf)
        for k in np.flatnonzero(np.isfinite(node_d)).tolist():
            nx, ny = self.nodes[k]
            clear = ~shapely.intersects(self.core, _segments((nx, ny), qx, qy))
            cand = node_d[k] + np.hypot(qx - nx, qy - ny)
            best = np.where(clear & (cand < best), cand, best)
        d[bi] = np.where(np.isfinite(best), best, d[bi])  # no way around: the straight line, as path()
        return d

    def _search(self, pts: list, stop: int | None = None) -> tuple[np.ndarray, dict[int, int]]:
        """Dijkstra from ``pts[0]`` over the visibility graph of ``pts`` (the start, maybe a
        goal, the zones' corners): each point's shortest distance (inf: unreachable) and its
        predecessor; stops early once ``stop`` is settled."""
        dist = np.full(len(pts), np.inf)
        dist[0] = 0.0
        prev: dict[int, int] = {}
        heap = [(0.0, 0)]
        done: set[int] = set()
        while heap:
            d, i = heapq.heappop(heap)
            if i in done:
                continue
            done.add(i)
            if i == stop:
                break
            for j in range(1, len(pts)):
                if j in done or not self._clear(pts[i], pts[j]):
                    continue
                nd = d + math.dist(pts[i], pts[j])
                if nd < dist[j]:
                    dist[j] = nd
                    prev[j] = i
                    heapq.heappush(heap, (nd, j))
        return dist, prev

    def _node_distances(self, p) -> np.ndarray:
        """Shortest path lengths from ``p`` to each routing corner (inf where none reaches)."""
        return self._search([p] + [tuple(n) for n in self.nodes])[0][1:]

    def path(self, p, q) -> list[tuple[float, float]]:
        """Vertices from p to q (both included) avoiding the zones."""
        p, q = (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
        if self._clear(p, q):
            return [p, q]
        pts = [p, q] + [tuple(n) for n in self.nodes]
        _, prev = self._search(pts, stop=1)
        if 1 not in prev:
            return [p, q]  # no way around: the caller reports it
        out = [1]
        while out[-1] != 0:
            out.append(prev[out[-1]])
        return [pts[i] for i in reversed(out)]


def _segments(p, xs, ys):
    """Line segments from the point p to each (xs, ys), as one shapely array."""
    n = len(xs)
    starts = np.broadcast_to(np.asarray(p, dtype=float), (n, 2))
    return shapely.linestrings(np.stack([starts, np.column_stack([xs, ys])], axis=1))


def polyline_length(pts) -> float:
    a = np.asarray(pts, dtype=float)
    return float(np.hypot(*np.diff(a, axis=0).T).sum()) if len(a) > 1 else 0.0


# --- best azimuth -----------------------------------------------------------------------------


def candidate_azimuths(area: BaseGeometry, sweep_deg: float | None = 1.0, max_edges: int = 64) -> np.ndarray:
    """Every edge direction of the area (the longest ``max_edges``) and a sweep over 0..180."""
    ring_pts = []
    for poly in shapely.get_parts(area):
        ring_pts.append(np.asarray(poly.exterior.coords))
    dirs: list[np.ndarray] = []
    lens: list[np.ndarray] = []
    for c in ring_pts:
        d = np.diff(c, axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        az = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 180.0
        dirs.append(az)
        lens.append(ln)
    edge_az = _edge_directions(np.concatenate(dirs), np.concatenate(lens))[:max_edges]
    sweep = np.arange(0.0, 180.0, sweep_deg) if sweep_deg else np.zeros(0)
    return unique_sorted(np.round(np.concatenate([edge_az, sweep]), 6))


def _edge_directions(dirs: np.ndarray, lens: np.ndarray, bin_deg: float = 0.5) -> np.ndarray:
    """Edge directions, the longest first, with the pieces of one straight side (a densified
    edge, a side drawn in several segments) counted together: lengths summed within
    ``bin_deg``, the direction of the longest piece of each."""
    if len(dirs) == 0:
        return dirs
    key = np.floor(((dirs + bin_deg / 2) % 180.0) / bin_deg).astype(int)
    total = np.bincount(key, weights=lens)
    order = np.argsort(-lens)
    first: dict[int, float] = {}
    for i in order:  # each bin's longest piece
        first.setdefault(int(key[i]), dirs[i])
    bins = sorted(first, key=lambda b: -total[b])
    return np.array([first[b] for b in bins])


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


def scanline(edges: np.ndarray, vs: np.ndarray, shift=None):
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


#: The quick estimates turn at most this many edges (azimuths times the outline's) at once.
QUICK_BATCH_EDGES = 400_000


def quick_estimates(edges_xy: np.ndarray, azimuths, centre, pr: Promise, speed: float, turn_s: float) -> np.ndarray:
    """A coarse flight-time estimate at each azimuth from the strips' centre lines.

    Each piece of a line inside the area is a photo line flown as far past both ends as
    the forward promise needs, with a turn and a hop of one spacing between lines. It
    screens the azimuth candidates; the best few are then compared with exact layouts. All
    azimuths are cut in one scanline, each frame turned about ``centre`` and, for the search
    only, moved across by its own offset, far enough that no frame's lines meet another's
    edges.
    """
    az = np.asarray(azimuths, dtype=float)
    if len(az) > 1 and len(az) * len(edges_xy) > QUICK_BATCH_EDGES:  # bounded memory: in parts
        half = len(az) // 2
        return np.concatenate(
            [quick_estimates(edges_xy, part, centre, pr, speed, turn_s) for part in (az[:half], az[half:])]
        )
    a = np.radians(az)[:, None]
    sa, ca = np.sin(a), np.cos(a)
    dx0, dy0 = edges_xy[:, 0] - centre[0], edges_xy[:, 1] - centre[1]
    dx1, dy1 = edges_xy[:, 2] - centre[0], edges_xy[:, 3] - centre[1]
    u0, v0 = dx0 * sa + dy0 * ca, -dx0 * ca + dy0 * sa  # (azimuths, edges), as turn() does
    u1, v1 = dx1 * sa + dy1 * ca, -dx1 * ca + dy1 * sa
    minv, maxv = np.minimum(v0, v1).min(axis=1), np.maximum(v0, v1).max(axis=1)
    minu, maxu = np.minimum(u0, u1).min(axis=1), np.maximum(u0, u1).max(axis=1)
    lines = [strip_lines((lo, hi), pr) for lo, hi in zip(minv.tolist(), maxv.tolist())]
    lines = [np.clip(vs, lo + 1e-6 * pr.spacing, hi - 1e-6 * pr.spacing) for vs, lo, hi in zip(lines, minv, maxv)]
    step = 2.0 * float((maxv - minv).max() + (maxu - minu).max()) + 1.0
    edges = np.column_stack([u0.ravel(), v0.ravel(), u1.ravel(), v1.ravel()])
    vs = np.concatenate(lines)
    owner = np.repeat(np.arange(len(az)), [len(v) for v in lines])
    shift = (np.repeat(np.arange(len(az)), u0.shape[1]) * step, owner * step)
    line, ua, ub = scanline(edges, vs, shift)
    pieces = np.bincount(owner[line], minlength=len(az))
    length = np.bincount(owner[line], weights=ub - ua, minlength=len(az))
    k = np.maximum(pieces, 1)
    past = 2.0 * ((pr.forward - 1) * pr.base - pr.reach)
    hops = np.array([(len(vs) - 1) * pr.spacing_for(hi - lo) for vs, lo, hi in zip(lines, minv, maxv)])
    return (length + k * past + hops) / speed + turn_s * (k - 1)


def estimate_time(p: Pass, speed: float, turn_s: float, start_uv=None) -> float:
    """Flight-time estimate of a pass: photo lines, turns and the hops between lines (no
    no-fly detours), from ``start_uv`` when given."""
    if not p.segments:
        return math.inf
    segs = list(p.segments)
    order = order_segments(segs, start_uv)
    dist = 0.0
    pos = start_uv
    for i, rev in order:
        s = segs[i]
        a, b = (s.u1, s.u0) if rev else (s.u0, s.u1)
        if pos is not None:
            dist += math.hypot(a - pos[0], s.v - pos[1])
        dist += abs(b - a)
        pos = (b, s.v)
    if start_uv is not None:
        dist += math.hypot(pos[0] - start_uv[0], pos[1] - start_uv[1])
    return dist / speed + turn_s * (len(order) - 1)
