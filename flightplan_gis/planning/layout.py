"""Strips and camera stations: best azimuth, strips centred (or moved within their room), stations on one phase.

All geometry here is in the area's UTM zone (metres). A layout works in a frame turned so
that the strips run along +x: for an azimuth a (clockwise from north) the along-strip unit
vector is (sin a, cos a) and the across-strip one (-cos a, sin a).

The layout keeps the overlap promise (:class:`Promise`): every point of the area is seen by
``forward`` = floor(1 / (1 - p)) images of one strip and from ``side`` = floor(1 / (1 - q))
strips, at the least cost.

- Strips: centred on the area's across-strip extent H, the outer ones inset by the
  side-overlap slack W/2 - (side - 1) * spacing, so an edge point still has ``side`` strips
  within half a footprint: max(side, ceil((H - 2 * inset) / spacing) + 1) lines (a
  1000 m x 100 m rectangle at 10 m spacing and a 25 m footprint: 11 strips). Those lines
  span more than H - 2 * inset: the pipeline may move them across by up to half the excess
  either way (:func:`strip_room`), and keeps the placement cheapest as flown.
- Each strip answers for the band of area of which it is one of the ``side`` nearest strips
  (the outer ``side`` strips for everything beyond them). Each piece of a band needs the
  stations that give its two ends ``forward`` images; all stations sit on one lattice
  u = x0 + j * base, at the phase that needs the fewest.
- A strip's needed stations make photo runs; runs close together share a flight line, flown
  straight with the camera off between them, but where a hole or a bay across the band leaves
  no ground of it between two pieces, each is a line of its own (:data:`LINES_APART`): the
  line order flies the one into the other where that is cheaper, and routes them apart where
  that is. No-fly zones end a line, and transits between lines go around them.
- Lines are flown cell by cell (boustrophedon or woven inside a cell, nearest cell next: :mod:`.line_order`).

Per-station work is numpy; Python loops run over strips, segments and cells only.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import overload

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from .. import hooks

_EPS = 1e-9
#: A strip's pieces of band with no ground of the band between them along the strip (a hole
#: or a bay across the band), their stations apart, flight lines of their own, where no
#: no-fly zone crosses the strip: the line order flies the one into the other where that is
#: cheaper (:func:`.line_order.flown_on`: one flight line), and routes them apart where
#: that is. Otherwise, and off, a strip's runs closer than twice the footprint's length share
#: a line, flown straight with the camera off between them.
LINES_APART = True

#: coordinates, or places along and across the strips (m), one a point
_Xy = npt.NDArray[np.float64]
#: lattice indices of stations, one a piece
_Js = npt.NDArray[np.int64]


@overload
def turn(x: float, y: float, az_deg: float, cx: float, cy: float) -> tuple[float, float]: ...
@overload
def turn(x: npt.ArrayLike, y: npt.ArrayLike, az_deg: float, cx: float, cy: float) -> tuple[_Xy, _Xy]: ...
def turn(
    x: npt.ArrayLike, y: npt.ArrayLike, az_deg: float, cx: float, cy: float
) -> tuple[float, float] | tuple[_Xy, _Xy]:
    """UTM -> strip frame (along, across) about the centre (cx, cy)."""
    a = math.radians(az_deg)
    s, c = math.sin(a), math.cos(a)
    dx, dy = np.asarray(x) - cx, np.asarray(y) - cy
    return dx * s + dy * c, -dx * c + dy * s


def unturn(u: npt.ArrayLike, v: npt.ArrayLike, az_deg: float, cx: float, cy: float) -> tuple[_Xy, _Xy]:
    """Strip frame -> UTM."""
    a = math.radians(az_deg)
    s, c = math.sin(a), math.cos(a)
    ua, va = np.asarray(u), np.asarray(v)
    return cx + ua * s - va * c, cy + ua * c + va * s


def turn_geom(g: BaseGeometry, az_deg: float, cx: float, cy: float) -> BaseGeometry:
    return shapely.transform(g, lambda xy: np.column_stack(turn(xy[:, 0], xy[:, 1], az_deg, cx, cy)))


def extent(g: BaseGeometry, az_deg: float, centre: tuple[float, float] | None = None) -> tuple[float, float]:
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
    #: per run, its base as a share of the pass's (the ground fit's, where the real ground
    #: needs more images along it); empty: every run on the lattice. A narrowed run keeps its
    #: ends and spaces its stations evenly between them, at most that share of the base apart.
    narrowed: tuple[float, ...] = ()
    #: how far its first and its last run are moved in along the line, off the lattice (in
    #: bases): an end stretch of its own slid in (:func:`.dense_ends.slid_in`); ``u0`` and
    #: ``u1`` moved with them
    shift: tuple[float, float] = (0.0, 0.0)
    #: the way to it from the line before it on its strip is straight along the strip, clear
    #: of the no-fly zones: the two flown one after the other, the one way, are one flight line
    #: (:func:`.line_order.flown_on`)
    flies_on: bool = True

    def __post_init__(self) -> None:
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


def strip_lines(
    width_v: tuple[float, float], pr: Promise, gaps: dict[int, float] | None = None, shift: float = 0.0
) -> np.ndarray:
    """Strip positions across (v), centred on the extent [minv, maxv], or moved across by
    ``shift`` (-1 to 1) of the room the strips' count leaves: the outer strips may lie up to
    the inset from the edges, and as many strips span more than that (:func:`strip_room`).
    ``gaps``: the ground fit's narrower pairs (strip k, from 1, and k + 1 -> their spacing as
    a share of the layout's): the first strip stays, the others close up, and strips are
    added beyond the last until one lies where the layout's last did (not moved)."""
    minv, maxv = width_v
    n = pr.strips_for(maxv - minv)
    spacing = pr.spacing_for(maxv - minv)
    vs = 0.5 * (minv + maxv) + (np.arange(n) - (n - 1) / 2.0) * spacing
    if not gaps:
        return vs + shift * strip_room(width_v, pr) if shift else vs
    steps = [spacing * gaps.get(k, 1.0) for k in range(1, n)]
    out = [float(vs[0])]
    for step in steps:
        out.append(out[-1] + step)
    while out[-1] < vs[-1] - 1e-9:  # the last where the layout's last was, never beyond it
        out.append(min(out[-1] + spacing * gaps.get(len(out), 1.0), float(vs[-1])))
    return np.array(out)


def strip_room(width_v: tuple[float, float], pr: Promise) -> float:
    """How far across (m) the strips centred on the extent may move either way and still
    have the outer ones within the inset of its edges: half of what their span exceeds the
    extent less twice the inset by. 0 across an extent narrower than a footprint."""
    minv, maxv = width_v
    width = maxv - minv
    n = pr.strips_for(width)
    if n < 2 or pr.narrow(width):
        return 0.0
    return max(0.0, 0.5 * ((n - 1) * pr.spacing_for(width) - (width - 2.0 * pr.inset)) - pr.tol)


def _bands(vs: np.ndarray, pr: Promise, minv: float, maxv: float) -> tuple[_Xy, _Xy]:
    """Each strip's band of responsibility: the points for which it is one of the ``side``
    nearest strips. The outer ``side`` strips answer for everything beyond them."""
    n = len(vs)
    k = np.arange(n)
    lo = np.where(k < pr.side, minv - 1.0, vs - pr.band)
    hi = np.where(k >= n - pr.side, maxv + 1.0, vs + pr.band)
    return lo, hi


def _needed_ranges(u0: np.ndarray, u1: np.ndarray, x0: float | np.ndarray, pr: Promise) -> tuple[_Js, _Js]:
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


def phase_and_bound(
    strip_of: npt.ArrayLike, u0: np.ndarray, u1: np.ndarray, pr: Promise, candidates: int = 32
) -> tuple[float, int]:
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


def _strip_lines_of(
    ranges: list[tuple[int, int]], blocked: list[tuple[int, int]], max_gap: int
) -> list[list[tuple[int, int]]]:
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


def _segment(
    k: int, runs: list[tuple[int, int]], vs: np.ndarray, x0: float, base: float, flies_on: bool = True
) -> Segment:
    ja, jb = runs[0][0], runs[-1][1]
    return Segment(k + 1, float(vs[k]), x0 + ja * base, x0 + jb * base, ja, jb, tuple(runs), flies_on=flies_on)


def _lines_of_strips(
    owner: np.ndarray,
    j0: np.ndarray,
    j1: np.ndarray,
    max_gap: int,
    along: tuple[np.ndarray, np.ndarray] | None = None,
) -> Iterator[tuple[int, list[tuple[int, int]]]]:
    """:func:`_strip_lines_of` for many strips without no-fly ranges, vectorised: each
    strip's station ranges (``owner`` sorted) merged into runs where they overlap or abut,
    and runs closer than ``max_gap`` stations joined into one line. ``along``: each range's
    piece of band, its first and last place along the strip; where given, a range whose
    piece begins beyond every piece before it on its strip (no ground of the band between
    them) and whose stations do not overlap theirs begins a line of its own
    (:data:`LINES_APART`). Yields (strip index, runs) in strip order."""
    if not len(owner):
        return
    order = np.lexsort((j0, owner))
    k, a, b = owner[order], j0[order].astype(np.int64), j1[order].astype(np.int64)
    first = np.concatenate([[True], k[1:] != k[:-1]])
    strip_no = np.cumsum(first) - 1
    # the running end of the ranges within each strip: offset each strip far above the last
    span = int(b.max() - a.min()) + 2 * max(max_gap, 0) + 10
    reach = np.maximum.accumulate(b + strip_no * span) - strip_no * span
    before = np.concatenate([[0], reach[:-1]])
    parted = np.zeros(len(a), dtype=bool)
    if along is not None:
        u0, u1 = along[0][order], along[1][order]
        uspan = float(u1.max() - u0.min()) + 10.0
        ureach = np.maximum.accumulate(u1 + strip_no * uspan) - strip_no * uspan
        parted = ~first & (u0 > np.concatenate([[-np.inf], ureach[:-1]]) + _EPS) & (a > before)
    new_run = first | (a > before + 1) | parted
    rs = np.flatnonzero(new_run)
    run_k, run_a = k[rs], a[rs]
    run_b = reach[np.concatenate([rs[1:] - 1, [len(a) - 1]])]
    new_line = np.concatenate(
        [[True], (run_k[1:] != run_k[:-1]) | (run_a[1:] - run_b[:-1] - 1 > max_gap) | parted[rs[1:]]]
    )
    ls = np.flatnonzero(new_line).tolist() + [len(rs)]
    ra, rb, rk = run_a.tolist(), run_b.tolist(), run_k.tolist()
    for i, j in zip(ls[:-1], ls[1:]):
        yield int(rk[i]), list(zip(ra[i:j], rb[i:j]))


def _blocked_stations(
    lines_geom: np.ndarray, nf: BaseGeometry, x0: float, base: float
) -> dict[int, list[tuple[int, int]]]:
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


def _clip_bands(a: BaseGeometry, u0: float, u1: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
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

    def rec(g: BaseGeometry, idx: npt.NDArray[np.intp]) -> None:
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
    centre: tuple[float, float] | None = None,
    gaps: dict[int, float] | None = None,
    shift: float = 0.0,
    apart: bool | None = None,
) -> Pass:
    """Strips, flight lines and photo runs of one pass at ``az_deg`` that keep the promise;
    ``gaps``: the strip pairs the ground fit closed up, ``shift``: the strips moved across by
    that share of their room (:func:`strip_lines`), ``apart``: a strip's pieces of band with
    no ground of it between them lines of their own, or not (None: :data:`LINES_APART`). It
    polls for a cancel in the stage that runs it (the azimuth search, the strips)."""
    hooks.poll()
    cx, cy = centre if centre is not None else (area.centroid.x, area.centroid.y)
    a = turn_geom(area, az_deg, cx, cy)
    minu, minv, maxu, maxv = a.bounds
    vs = strip_lines((minv, maxv), pr, gaps, shift)
    n = len(vs)
    lo, hi = _bands(vs, pr, minv, maxv)
    pieces = _clip_bands(a, minu - 1.0, maxu + 1.0, lo, hi)
    hooks.poll()
    parts, owner = shapely.get_parts(pieces, return_index=True)
    if len(parts):
        keep = shapely.area(parts) > 0
        parts, owner = parts[keep], owner[keep]
    pb = shapely.bounds(parts) if len(parts) else np.zeros((0, 4))
    order = np.lexsort((pb[:, 0], owner))
    owner, pb = owner[order], pb[order]
    x0, bound = phase_and_bound(owner, pb[:, 0], pb[:, 2], pr)
    j0, j1 = _needed_ranges(pb[:, 0], pb[:, 2], x0, pr)
    hooks.poll()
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
    # the strips that cross no zone, all at once (apart: a line of its own where no ground of
    # the band lies between two pieces); those that do, one by one around their zones
    apart = LINES_APART if apart is None else apart
    along = (pb[free, 0], pb[free, 2]) if apart else None
    for k, runs in _lines_of_strips(owner[free], j0[free], j1[free], max_gap, along):
        segments.append(_segment(k, runs, vs, x0, pr.base))
    splits = np.flatnonzero(np.diff(owner[~free])) + 1
    for idx in np.split(np.flatnonzero(~free), splits) if (~free).any() else []:
        k = int(owner[idx[0]])
        for runs in _strip_lines_of(list(zip(j0[idx].tolist(), j1[idx].tolist())), blocked.get(k, []), max_gap):
            segments.append(_segment(k, runs, vs, x0, pr.base, flies_on=False))
    hooks.poll()
    segments.sort(key=lambda sg: (sg.strip, sg.j0))
    spacing = pr.spacing_for(maxv - minv)
    return Pass(float(az_deg), (float(cx), float(cy)), x0, pr.base, spacing, n, tuple(segments), bound)
