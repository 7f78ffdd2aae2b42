"""Run ends the promise does not need: dropped where the neighbouring strips see to it.

The layout gives every strip the stations that keep the forward promise on the band of area
it answers for, on its own. At a run's end that is more than the promise needs wherever a
neighbouring strip already gives those points their forward images of one strip and their
strips: its own run goes on further there. This stage counts the promise exactly and drops
run ends, the first and last stations of each run one at a time, while every point of the area
that kept the promise keeps it. Neighbouring strips' ends come out staggered.

Exact, because in one pass every footprint is a rectangle along the strip frame's axes: the
lines of all footprints' edges cut the frame into cells in each of which every strip's count
is one number. The promise is counted on the cells that meet the area (holes excluded), with
each footprint a tolerance smaller than it is, and again with each footprint smaller by a
margin against the camera positions' errors: a station goes only if every cell keeps what it
kept in both counts, so the plan keeps the promise wherever it did, and its room to spare
wherever it had some.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..arrays import unique_sorted
from . import layout as lay

#: Passes with more stations, or more cells times strips, are not pruned (the saving is a
#: strip's ends, a small share of a large plan, and the count grows with the area).
MAX_STATIONS = 20_000
MAX_CELLS = 8_000_000
#: Stations dropped at most from each end of a run: as many as the promise lets go (a
#: line across a comb's gap, or along an edge its neighbour covers, may need none of a
#: stretch longer than a few bases).
MAX_DROP = 10_000
#: A cell that keeps the promise with every footprint this much smaller (m, or this share of
#: the footprint's smaller side) keeps it so after the ends are dropped: room for the camera
#: positions' errors where the layout had it.
MARGIN_M = 0.5
MARGIN_SHARE = 0.01
#: Whether a stretch inside a run that the promise does not need (its neighbours see to it:
#: a line across a dam whose band the strips each side cover), at least a footprint's length
#: of stations, is dropped too where asked, and the run parted into two lines there
#: (:func:`pruned_both`, :func:`_drop_inner`).
INNER_STRETCHES = True
#: How many windows of an inner stretch :meth:`_Count.stretches` counts at once: each lot on
#: the columns of its own stations, so a long run's count stays the size of a lot's.
WINDOWS_AT_ONCE = 64
#: Edges of footprints closer than this (m) are one cell edge.
EDGE_TOL = 1e-6

#: A run: (strip, its v, first and last lattice index, its segment's index in the pass).
_Run = tuple[int, float, int, int, int]
#: Each station's cell index ranges for one size of footprint: (u from, u to, v from, v to),
#: each "to" exclusive.
_Ranges = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
#: Which cells meet the area, each footprint size's ranges, and the cells' edges (along, across).
_Cells = tuple[np.ndarray, list[_Ranges], tuple[np.ndarray, np.ndarray]]
#: A station's cells (rows, columns) and their counts without it.
_Change = tuple[slice, slice, np.ndarray, np.ndarray]


def prune_run_ends(p: lay.Pass, pr: lay.Promise, area: BaseGeometry) -> lay.Pass:
    """The pass with the run-end stations the promise does not need dropped (``area``: the
    UTM polygon; ``pr``: the promise in grid metres). Unchanged when it is too large."""
    return _pruned(p, pr, area, False)[0]


def pruned_both(p: lay.Pass, pr: lay.Promise, area: BaseGeometry) -> tuple[lay.Pass, lay.Pass]:
    """The pass pruned two ways, from one count: the run ends and the inner stretches of at
    least a footprint's length that the promise does not need dropped, each run parted into
    lines of their own where one went (:func:`_drop_inner`), and the run ends alone. The two
    are the same object where no inner stretch went."""
    return _pruned(p, pr, area, True)


def _pruned(p: lay.Pass, pr: lay.Promise, area: BaseGeometry, inner: bool) -> tuple[lay.Pass, lay.Pass]:
    runs: list[_Run] = [(sg.strip, sg.v, a, b, si) for si, sg in enumerate(p.segments) for a, b in sg.runs]
    counts_of = np.array([b - a + 1 for _, _, a, b, _ in runs], dtype=np.int64)
    if not runs or int(counts_of.sum()) > MAX_STATIONS:
        return p, p
    run_of = np.repeat(np.arange(len(runs)), counts_of)
    j = np.concatenate([np.arange(a, b + 1) for _, _, a, b, _ in runs])
    u = p.x0 + j * p.base
    v = np.array([r[1] for r in runs])[run_of]
    strip = np.array([r[0] for r in runs])[run_of]
    half = (0.5 * pr.along - pr.tol, 0.5 * pr.across - pr.tol)
    m = max(MARGIN_M, MARGIN_SHARE * min(pr.along, pr.across))
    inner_half = (half[0] - m, half[1] - m)
    cells = _cells(p, area, u, v, (half, inner_half), len(unique_sorted(strip)))
    if cells is None:
        return p, p
    firsts = np.concatenate([[0], np.cumsum(counts_of)[:-1]])
    # an inner stretch goes only if it spans a footprint: its two sides may then fly apart;
    # not on a pass of runs with bases of their own (each run's base is its own)
    least = math.ceil(pr.along / p.base - 1e-9) if inner and not any(sg.narrowed for sg in p.segments) else 0
    ends, drop = _dropped(cells, strip, firsts, counts_of, pr, least)
    by_ends = _rebuilt(p, runs, firsts, counts_of, ends) if ends.any() else p
    if not (drop & ~ends).any():
        return by_ends, by_ends
    return _rebuilt(p, runs, firsts, counts_of, drop), by_ends


def lost_cells(
    p: lay.Pass,
    before: tuple[np.ndarray, np.ndarray, np.ndarray],
    after: tuple[np.ndarray, np.ndarray, np.ndarray],
    pr: lay.Promise,
    area: BaseGeometry,
    margin: bool = True,
    band: tuple[float, float] | None = None,
) -> np.ndarray | None:
    """The cells of ``area`` (UTM) that keep the promise with the stations ``before`` and not
    with the stations ``after`` (each (u, v, strip) in the frame of pass ``p``, every strip in
    both), counted exactly as the run ends are (cells of both sets' footprint edges, each
    footprint a tolerance smaller, and with ``margin`` again with each a margin smaller, as
    :func:`_dropped` keeps the room to spare where there was some): their centres (n, 2) in
    the frame. Where the cells of the whole pass are too many, they are counted in bands of
    :data:`BAND_STRIPS` strips across (:func:`_lost_in_bands`); None where a band's are too.
    ``band``: only the area between these offsets across (in the frame)."""
    (ub, vb, sb), (ua, va, sa) = before, after
    half = (0.5 * pr.along - pr.tol, 0.5 * pr.across - pr.tol)
    m = max(MARGIN_M, MARGIN_SHARE * min(pr.along, pr.across))
    halves = (half, (half[0] - m, half[1] - m)) if margin else (half,)
    strips, strip_of = np.unique(np.concatenate([sb, sa]), return_inverse=True)
    u, v = np.concatenate([ub, ua]), np.concatenate([vb, va])
    cells = _cells(p, area, u, v, halves, len(strips), band)
    if cells is None:
        return _lost_in_bands(p, before, after, pr, area, margin) if band is None else None
    inside, ranges_of, (ue, ve) = cells
    n = len(ub)
    lost = np.zeros(inside.shape, dtype=bool)
    for ranges in ranges_of:
        kept = [
            _Count(
                inside,
                (ranges[0][part], ranges[1][part], ranges[2][part], ranges[3][part]),
                strip_of[part],
                len(strips),
                pr,
            ).kept
            for part in (slice(0, n), slice(n, None))
        ]
        lost |= kept[0] & ~kept[1]
    rows, cols = np.nonzero(lost)
    return np.column_stack([0.5 * (ue[cols] + ue[cols + 1]), 0.5 * (ve[rows] + ve[rows + 1])])


#: The strips a band holds where a pass's cells are too many to count at once (:func:`lost_cells`).
BAND_STRIPS = 8


def _lost_in_bands(
    p: lay.Pass,
    before: tuple[np.ndarray, np.ndarray, np.ndarray],
    after: tuple[np.ndarray, np.ndarray, np.ndarray],
    pr: lay.Promise,
    area: BaseGeometry,
    margin: bool,
) -> np.ndarray | None:
    """:func:`lost_cells` in bands across the strips: each :data:`BAND_STRIPS` strips' share
    of the area (to halfway to the next strip each side), counted with the stations of every
    strip whose footprints reach into it (no other sees a point of it), the bands' lost cells
    together; None where a band's cells are too many, or there is one strip."""
    vs = np.unique(np.concatenate([before[1], after[1]]))
    if len(vs) < 2:
        return None
    reach = 0.5 * pr.across
    out: list[np.ndarray] = []
    for i0 in range(0, len(vs), BAND_STRIPS):
        i1 = min(i0 + BAND_STRIPS, len(vs)) - 1
        lo = -math.inf if i0 == 0 else 0.5 * float(vs[i0 - 1] + vs[i0])
        hi = math.inf if i1 == len(vs) - 1 else 0.5 * float(vs[i1] + vs[i1 + 1])
        near = [(st[1] >= lo - reach) & (st[1] <= hi + reach) for st in (before, after)]
        b, a = ((st[0][k], st[1][k], st[2][k]) for st, k in zip((before, after), near))
        lost = lost_cells(p, b, a, pr, area, margin, (lo, hi))
        if lost is None:
            return None
        out.append(lost)
    return np.concatenate(out) if out else np.zeros((0, 2))


def _cells(
    p: lay.Pass,
    area: BaseGeometry,
    u: np.ndarray,
    v: np.ndarray,
    halves: Sequence[tuple[float, float]],
    strips: int,
    band: tuple[float, float] | None = None,
) -> _Cells | None:
    """The cells of the footprints' edges, whole and shrunk (``halves``), in the strip frame:
    (which cells meet the area, each station's cell index ranges for each footprint), or None
    when too many. ``band``: the area only between these offsets across."""
    ue = _edges(np.concatenate([u - h[0] for h in halves] + [u + h[0] for h in halves]))
    ve = _edges(np.concatenate([v - h[1] for h in halves] + [v + h[1] for h in halves]))
    if len(ue) < 2 or len(ve) < 2 or (len(ue) - 1) * (len(ve) - 1) * strips > MAX_CELLS:
        return None
    a = lay.turn_geom(area, p.azimuth_deg, *p.centre)
    if band is not None:
        x0, _, x1, _ = a.bounds
        lo, hi = max(band[0], float(ve[0]) - 1.0), min(band[1], float(ve[-1]) + 1.0)
        a = shapely.intersection(a, shapely.box(x0 - 1.0, lo, x1 + 1.0, hi)) if hi > lo else shapely.Polygon()
    cu0, cv0 = np.meshgrid(ue[:-1], ve[:-1])
    cu1, cv1 = np.meshgrid(ue[1:], ve[1:])
    # a cell whose centre is in the area meets it; of the others only those near its outline
    # can, and those are tested as boxes
    shapely.prepare(a)
    inside: np.ndarray = shapely.contains_xy(a, 0.5 * (cu0 + cu1), 0.5 * (cv0 + cv1))
    reach = 0.5 * float(max(np.diff(ue).max(), np.diff(ve).max())) * 1.5
    near = ~inside & shapely.intersects_xy(a.buffer(reach, join_style="mitre"), 0.5 * (cu0 + cu1), 0.5 * (cv0 + cv1))
    if near.any():
        boxes = shapely.box(cu0[near], cv0[near], cu1[near], cv1[near])
        meets = shapely.intersects(a, boxes)
        meets[meets] = ~shapely.touches(a, boxes[meets])  # a box that only touches it does not meet it
        inside[near] = meets
    # each station's cells: index ranges on both axes (its edges are cell edges)
    ranges = [
        (
            np.searchsorted(ue, u - h[0] - EDGE_TOL),
            np.searchsorted(ue, u + h[0] - EDGE_TOL),  # exclusive
            np.searchsorted(ve, v - h[1] - EDGE_TOL),
            np.searchsorted(ve, v + h[1] - EDGE_TOL),
        )
        for h in halves
    ]
    return inside, ranges, (ue, ve)


class _Count:
    """The promise counted on the cells with one size of footprint: per strip, the images of
    each cell, the strips with the forward images and the strips that see it, and the cells
    that keep it.

    Each strip's images are kept only on its own rows of cells (those its footprints reach),
    a few strips' width, not the whole frame's."""

    def __init__(self, inside: np.ndarray, ranges: _Ranges, strip_of: np.ndarray, strips: int, pr: lay.Promise):
        self.i0, self.i1, self.k0, self.k1 = ranges
        self.pr = pr
        rows, cols = inside.shape
        self.nkf = np.zeros((rows, cols), dtype=np.int32)
        self.nd = np.zeros((rows, cols), dtype=np.int32)
        self.row0 = np.zeros(strips, dtype=np.int64)
        self.grid: list[np.ndarray] = []
        for k in range(strips):
            mine = strip_of == k
            r0, r1 = int(self.k0[mine].min()), int(self.k1[mine].max())
            # the strip's rectangles of cells at once: a difference array on its own rows
            diff = np.zeros((r1 - r0 + 1, cols + 1), dtype=np.int32)
            k0, k1 = self.k0[mine] - r0, self.k1[mine] - r0
            i0, i1 = self.i0[mine], self.i1[mine]
            for r, c, sign in ((k0, i0, 1), (k0, i1, -1), (k1, i0, -1), (k1, i1, 1)):
                np.add.at(diff, (r, c), sign)
            g = diff.cumsum(axis=0).cumsum(axis=1)[: r1 - r0, :cols]
            self.row0[k] = r0
            self.grid.append(g)
            self.nkf[r0:r1] += g >= pr.forward
            self.nd[r0:r1] += g >= 1
        self.kept = inside & (self.nkf >= 1) & (self.nd >= pr.side)

    def without(self, s: int, strip: int) -> _Change | None:
        """The counts of station ``s``'s cells without it, or None where a cell that kept the
        promise would lose it."""
        rows, cols = slice(self.k0[s], self.k1[s]), slice(self.i0[s], self.i1[s])
        r0 = self.row0[strip]
        c = self.grid[strip][self.k0[s] - r0 : self.k1[s] - r0, cols]
        nkf = self.nkf[rows, cols] - (c == self.pr.forward)
        nd = self.nd[rows, cols] - (c == 1)
        if not ((~self.kept[rows, cols]) | ((nkf >= 1) & (nd >= self.pr.side))).all():
            return None
        return rows, cols, nkf, nd

    def drop(self, s: int, strip: int, change: _Change) -> None:
        rows, cols, nkf, nd = change
        r0 = self.row0[strip]
        self.grid[strip][self.k0[s] - r0 : self.k1[s] - r0, cols] -= 1
        self.nkf[rows, cols], self.nd[rows, cols] = nkf, nd

    def alone(self, ss: np.ndarray, strip: int) -> np.ndarray:
        """For each of the stations ``ss`` of one run on ``strip``, whether every cell that kept
        the promise keeps it without that station alone (:meth:`without` is not None): their
        windows of one (:meth:`stretches`), or one at a time where their rows differ."""
        if not self._one_band(ss):
            return np.array([self.without(int(s), strip) is not None for s in ss.tolist()], dtype=bool)
        return self.stretches(ss, strip, 1)

    def _one_band(self, ss: np.ndarray) -> bool:
        """Whether the stations ``ss`` have their footprints on the same rows of cells."""
        return bool(len(ss)) and bool((self.k0[ss] == self.k0[ss[0]]).all() and (self.k1[ss] == self.k1[ss[0]]).all())

    def stretches(self, ss: np.ndarray, strip: int, least: int) -> np.ndarray:
        """For each ``least`` consecutive stations of ``ss`` (one run's on ``strip``, their
        footprints on the same rows of cells), whether every cell that kept the promise keeps
        it without all of them at once; where their rows differ, True (not known here). The
        windows are counted :data:`WINDOWS_AT_ONCE` at a time, each lot on its own columns: a
        cell fails a window if it fails with that strip's images less by as many of the
        window's stations as see it."""
        n = len(ss) - least + 1
        if n < 1 or not self._one_band(ss):
            return np.ones(max(n, 0), dtype=bool)
        k0, k1 = int(self.k0[ss[0]]), int(self.k1[ss[0]])
        rows = slice(k0, k1)
        grid = self.grid[strip][k0 - self.row0[strip] : k1 - self.row0[strip]]
        f, ok = self.pr.forward, np.ones(n, dtype=bool)
        for w0 in range(0, n, WINDOWS_AT_ONCE):
            w1 = min(n, w0 + WINDOWS_AT_ONCE)
            mine = ss[w0 : w1 + least - 1]  # the lot's stations
            c0, c1 = int(self.i0[mine].min()), int(self.i1[mine].max())
            cols = slice(c0, c1)
            c = grid[:, cols]
            # each window's images less on each column: the stations' columns summed a window at a time
            col = np.arange(c0, c1)
            sees = (self.i0[mine][:, None] <= col[None, :]) & (col[None, :] < self.i1[mine][:, None])
            upto = np.vstack([np.zeros((1, c1 - c0), dtype=np.int64), np.cumsum(sees, axis=0)])
            less = (upto[least : least + w1 - w0] - upto[: w1 - w0])[:, None, :]  # (window, 1, column)
            left = c[None, :, :] - less
            nkf = self.nkf[rows, cols][None] - ((c[None] >= f) & (left < f))
            nd = self.nd[rows, cols][None] - ((c[None] >= 1) & (left < 1))
            fails = self.kept[rows, cols][None] & ~((nkf >= 1) & (nd >= self.pr.side))
            ok[w0:w1] = ~fails.any(axis=(1, 2))
        return ok

    def add(self, s: int, strip: int) -> None:
        """Station ``s`` back, after :meth:`drop`: its cells' counts as they were."""
        rows, cols = slice(self.k0[s], self.k1[s]), slice(self.i0[s], self.i1[s])
        r0 = self.row0[strip]
        c = self.grid[strip][self.k0[s] - r0 : self.k1[s] - r0, cols]
        self.nkf[rows, cols] += c + 1 == self.pr.forward
        self.nd[rows, cols] += c == 0
        c += 1


def _dropped(
    cells: _Cells,
    strip: np.ndarray,
    firsts: np.ndarray,
    counts_of: np.ndarray,
    pr: lay.Promise,
    inner_least: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Greedily, from each run's two ends inwards: the stations without which every cell
    keeps the promise it kept, counted with the whole footprints and with footprints shrunk by
    the margin (so that what had room to spare keeps it); and then, with ``inner_least``, the
    inner stretches of at least that many stations (:func:`_drop_inner`). The ends' drops, and
    all."""
    inside, ranges, _ = cells
    strips, strip_of = np.unique(strip, return_inverse=True)
    counts = [_Count(inside, r, strip_of, len(strips), pr) for r in ranges]
    drop = np.zeros(len(strip), dtype=bool)
    for first, count in zip(firsts, counts_of):
        last = first + count - 1
        for s, step in ((first, 1), (last, -1)):
            for _ in range(MAX_DROP):
                if s < first or s > last or drop[s] or (~drop[first : last + 1]).sum() <= 1:
                    break
                changes = [c.without(s, strip_of[s]) for c in counts]
                if any(ch is None for ch in changes):
                    break
                for c, ch in zip(counts, changes):
                    assert ch is not None  # none is, as tested above
                    c.drop(s, strip_of[s], ch)
                drop[s] = True
                s += step
    ends = drop.copy()
    for first, count in zip(firsts, counts_of):
        _drop_inner(counts, strip_of, drop, first, first + count - 1, inner_least)
    return ends, drop


def _drop_inner(
    counts: list[_Count], strip_of: np.ndarray, drop: np.ndarray, first: int, last: int, least: int
) -> None:
    """The stretches of at least ``least`` stations inside the run ``first..last`` (its
    ends kept) that the promise does not need, dropped. Of the stations the promise lets go
    one at a time, each stretch is dropped from its first on while every cell keeps what it
    kept; where a station cannot go, the stations dropped before it stay dropped if they are
    at least ``least``, and are put back if they are fewer, and the next stretch begins after
    it."""
    kept = first + np.flatnonzero(~drop[first : last + 1])
    inner = kept[1:-1]
    if least < 1 or len(inner) < least:
        return
    strip = int(strip_of[first])
    alone = np.logical_and.reduce([c.alone(inner, strip) for c in counts])
    edges = np.diff(np.concatenate([[0], alone.astype(np.int8), [0]]))

    def settled(done: list[int]) -> None:  # a stretch kept if long enough, else put back
        if len(done) >= least:
            drop[done] = True
            return
        for d in reversed(done):
            for c in counts:
                c.add(d, strip)

    for a, b in zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()):
        # until a stretch goes the counts are as they were (each short one is put back): where
        # no ``least`` stations of the block can go at once, none goes
        if b - a < least or not np.logical_and.reduce([c.stretches(inner[a:b], strip, least) for c in counts]).any():
            continue
        done: list[int] = []
        for s in inner[a:b].tolist():
            changes = [c.without(s, strip) for c in counts]
            if any(ch is None for ch in changes):
                settled(done)
                done = []
                continue
            for c, ch in zip(counts, changes):
                assert ch is not None
                c.drop(s, strip, ch)
            done.append(s)
        settled(done)


def _rebuilt(p: lay.Pass, runs: list[_Run], firsts: np.ndarray, counts_of: np.ndarray, drop: np.ndarray) -> lay.Pass:
    """The pass with the dropped stations taken off its runs: off their ends, and where an
    inner stretch went, the run in two and its line parted there (:func:`_parted`)."""
    new_runs: dict[int, list[tuple[int, int]]] = {si: [] for si in range(len(p.segments))}
    parted: dict[int, list[int]] = {}  # each segment's runs after which an inner stretch went
    for r, (_, _, a0, _, si) in enumerate(runs):
        keep = np.flatnonzero(~drop[firsts[r] : firsts[r] + counts_of[r]])
        if not len(keep):
            continue
        cut = np.flatnonzero(np.diff(keep) > 1)
        starts, ends = np.r_[keep[0], keep[cut + 1]], np.r_[keep[cut], keep[-1]]
        for i, (ja, jb) in enumerate(zip(starts.tolist(), ends.tolist())):
            if i:
                parted.setdefault(si, []).append(len(new_runs[si]))
            new_runs[si].append((a0 + ja, a0 + jb))
    return _parted(with_runs(p, new_runs), new_runs, parted)


def _parted(p: lay.Pass, runs: dict[int, list[tuple[int, int]]], parted: dict[int, list[int]]) -> lay.Pass:
    """The pass with each segment parted into lines of their own where an inner stretch of
    a run went (``parted``: the segment's runs that begin one): the line order flies the one
    on into the other where that is cheaper (:func:`.line_order.flown_on`), and routes them
    apart where that is."""
    if not parted:
        return p
    segs: list[lay.Segment] = []
    kept = [si for si in sorted(runs) if runs[si]]  # the segments with_runs kept, in order
    for si, sg in zip(kept, p.segments, strict=True):
        cuts = parted.get(si, [])
        if not cuts:
            segs.append(sg)
            continue
        rs = runs[si]
        for i0, i1 in zip([0, *cuts], [*cuts, len(rs)]):
            piece = tuple(rs[i0:i1])
            ja, jb = piece[0][0], piece[-1][1]
            segs.append(
                replace(
                    sg,
                    u0=p.x0 + ja * p.base,
                    u1=p.x0 + jb * p.base,
                    j0=ja,
                    j1=jb,
                    runs=piece,
                    flies_on=sg.flies_on if i0 == 0 else True,
                )
            )
    return replace(p, segments=tuple(segs))


def with_runs(p: lay.Pass, runs: dict[int, list[tuple[int, int]]]) -> lay.Pass:
    """The pass with each segment's runs (lattice index ranges) replaced, its line and first
    and last stations moved with them; a segment left with no run is dropped."""
    segs = []
    for si, sg in enumerate(p.segments):
        kept = runs.get(si, list(sg.runs))
        if not kept:
            continue
        ja, jb = kept[0][0], kept[-1][1]
        segs.append(replace(sg, u0=p.x0 + ja * p.base, u1=p.x0 + jb * p.base, j0=ja, j1=jb, runs=tuple(kept)))
    return replace(p, segments=tuple(segs))


def _edges(x: np.ndarray) -> np.ndarray:
    """Sorted cell edges, those closer than EDGE_TOL merged."""
    x = np.sort(x)
    keep = np.concatenate([[True], np.diff(x) > EDGE_TOL])
    edges: np.ndarray = x[keep]
    return edges
