"""The stations in flight order: each pass's lines, boustrophedon or woven (the cheaper:
:mod:`.line_order`), nearest the home point first; a corridor's offset lines leg by leg
(:class:`Sequence`, :class:`Run`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike
from shapely.geometry.base import BaseGeometry

from .. import hooks
from ..errors import InputError
from . import layout as lay
from .bends import flies_on
from .line_order import End, Flown, Outside, flown_on, kicked, next_on_strip, order_segments


@dataclass(frozen=True)
class Run:
    """A photo run as flown: consecutive stations of one flight line (trigger on to off)."""

    line: int  # flight line, counted in flight order over the plan
    strip: int
    first: int  # index of its first station
    last: int  # index of its last station (inclusive)
    heading_deg: float  # grid heading
    start: tuple[float, float]
    end: tuple[float, float]
    continues: bool  # the previous run is on the same line: flown on straight, no turn
    spacing_m: float = 0.0  # between its stations (grid m); 0: the pass's base
    #: the layout's line it lies on: (pass from 1, the line's index among the pass's)
    key: tuple[int, int] = (0, 0)

    @property
    def length_m(self) -> float:
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class Sequence:
    """Every station of every pass in flight order, and the photo runs that hold them."""

    x: np.ndarray
    y: np.ndarray
    strip: np.ndarray
    heading: np.ndarray  # grid heading
    run: np.ndarray  # index into runs
    pass_no: np.ndarray
    runs: tuple[Run, ...]
    offset: np.ndarray  # distance of each station from its run's first station (m)
    #: each station's place on its pass's lattice, in bases from the lattice's origin (a whole
    #: number on the lattice; between two where a run is narrowed or slid in off it)
    lattice: np.ndarray | None = None


#: lines in flight order: (segment index, flown reversed)
_Order = list[tuple[int, bool]]


@dataclass(frozen=True)
class _Laid:
    """One pass's stations in flight order (strip frame) and its photo runs' figures."""

    u: np.ndarray
    v: np.ndarray
    strip: np.ndarray
    heading: np.ndarray
    run_of: np.ndarray  # each station's run
    counts: np.ndarray  # per run: its stations
    lines: np.ndarray  # per run: its flight line over the plan
    spacing: np.ndarray  # per run: between its stations (grid m); 0: the pass's base
    keys: list[int]  # per run: its line's index among the pass's
    lattice: np.ndarray  # each station's place on the pass's lattice, in bases


def _stations_of_pass(p: lay.Pass, order: _Order, strip_offset: int, line_offset: int) -> _Laid:
    """One pass's stations in flight order (strip frame), vectorised per photo run: on the
    lattice, or evenly between the run's ends where its base is narrowed (the ground fit, a
    dense end), each run moved as far off the lattice as its segment's shift says."""
    runs: list[tuple[int, int, int, bool, int, int]] = []  # (line, start, end, reversed, segment, run)
    li = -1
    nxt = next_on_strip(p.segments)
    for n, (i, back) in enumerate(order):
        if not (n and flown_on(nxt, order[n - 1], (i, back))):
            li += 1
        idx = list(range(len(p.segments[i].runs)))
        for r in idx[::-1] if back else idx:
            a, b = p.segments[i].runs[r]
            runs.append((li + line_offset, a, b, back, i, r))
    ja = np.array([r[1] for r in runs], dtype=np.int64)
    jb = np.array([r[2] for r in runs], dtype=np.int64)
    rev = np.array([r[3] for r in runs], dtype=bool)
    seg = np.array([r[4] for r in runs], dtype=np.int_)
    share = np.array([_share(p.segments[r[4]], r[5]) for r in runs], dtype=float)
    # a segment's first run moved in by its shift's first share of the base, its last back
    moved = np.array([_moved(p.segments[r[4]], r[5]) for r in runs], dtype=float)
    span = jb - ja
    narrow = share < 1.0
    counts = np.where(narrow & (span > 0), np.ceil(span / np.where(narrow, share, 1.0) - 1e-9) + 1, span + 1)
    counts = counts.astype(np.int64)
    run_of = np.repeat(np.arange(len(runs)), counts)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    k = np.arange(counts.sum()) - np.repeat(starts, counts)  # index within the run
    j = np.where(rev[run_of], jb[run_of] - k, ja[run_of] + k)
    u = p.x0 + (j + moved[run_of]) * p.base
    spacing = np.where(narrow & (counts > 1), span * p.base / np.maximum(counts - 1, 1), 0.0)
    if narrow.any():
        ua, ub = p.x0 + (ja + moved) * p.base, p.x0 + (jb + moved) * p.base
        t = k * spacing[run_of]
        evenly = np.where(rev[run_of], ub[run_of] - t, ua[run_of] + t)
        u = np.where(narrow[run_of], evenly, u)
    v = np.array([s.v for s in p.segments])[seg][run_of]
    strip = np.array([s.strip for s in p.segments])[seg][run_of] + strip_offset
    heading = np.where(rev[run_of], (p.azimuth_deg + 180.0) % 360.0, p.azimuth_deg % 360.0)
    lines = np.array([r[0] for r in runs], dtype=np.int_)
    keys = [r[4] for r in runs]
    return _Laid(u, v, strip, heading, run_of, counts, lines, spacing, keys, (u - p.x0) / p.base)


def station_places(p: lay.Pass) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every station of pass ``p`` in its strip frame: (u, v, strip), as the sequence lays
    them out (the runs narrowed and moved as their segments say)."""
    laid = _stations_of_pass(p, [(i, False) for i in range(len(p.segments))], 0, 0)
    return laid.u, laid.v, laid.strip


def _share(segment: lay.Segment, run: int) -> float:
    return segment.narrowed[run] if segment.narrowed else 1.0


def _moved(segment: lay.Segment, run: int) -> float:
    """How far run ``run`` of ``segment`` lies off the lattice, in bases along the line."""
    first, last = segment.shift
    return (first if run == 0 else 0.0) - (last if run == len(segment.runs) - 1 else 0.0)


def _nearer_home(p: lay.Pass, order: _Order, home_uv: tuple[float, float]) -> _Order:
    """The order or its reverse, whichever starts and ends nearer home (the lines between are
    the same length both ways)."""

    def ends(o: _Order) -> float:
        (i, r), (k, q) = o[0], o[-1]
        a, b = p.segments[i], p.segments[k]
        entry = (a.u1 if r else a.u0, a.v)
        exit_ = (b.u0 if q else b.u1, b.v)
        return math.dist(home_uv, entry) + math.dist(exit_, home_uv)

    back = [(i, not r) for i, r in reversed(order)]
    return back if ends(back) < ends(order) - 1e-6 else order


def sequence_stations(
    passes: list[lay.Pass],
    home_xy: tuple[float, float] | None,
    outline: BaseGeometry | None = None,
    outside_weight: float = 0.0,
    weave: bool | None = None,
    router: Routes | None = None,
    kick: bool = False,
    join_m: float = 0.0,
) -> Sequence:
    """Order every pass's lines (nearest to home first, the hops then shortened, each metre
    outside ``outline`` (UTM; the area's, its holes filled) counted ``1 + outside_weight``
    times: :func:`.line_order.order_segments`; ``weave``: its cells woven first, or not, or
    (None) the cheaper of the two; ``router``: how the transits are flown, the hops counted
    so once the order holds them; ``kick``: the order searched again from perturbations,
    :func:`.line_order.kicked`; ``join_m``: what a turn saved is worth, in grid metres of
    hop, where two lines of a strip are flown one into the other) and lay out their stations."""
    blocks: list[_Block] = []
    strip_offset = line_offset = n_done = 0
    pos_xy = home_xy
    flown = [k for k, p in enumerate(passes) if p.segments]
    for pass_no, p in enumerate(passes, start=1):
        hooks.poll()  # a pass at a time
        if not p.segments:
            continue
        start_uv = lay.turn(pos_xy[0], pos_xy[1], p.azimuth_deg, *p.centre) if pos_xy is not None else None
        outside = None
        if outline is not None and outside_weight > 0.0:
            outside = Outside(lay.turn_geom(outline, p.azimuth_deg, *p.centre), outside_weight)
        # a pass before the last goes on to the next from where it ends; the last back home
        # (with no home, to the first pass's first station)
        end: End = "free" if pass_no - 1 != flown[-1] else None
        if end is None and len(flown) > 1:
            back_home = home_xy if home_xy is not None else (float(blocks[0][0][0]), float(blocks[0][1][0]))
            hu, hv = lay.turn(back_home[0], back_home[1], p.azimuth_deg, *p.centre)
            end = (float(hu), float(hv))
        as_flown = None if router is None else _flown_in(p, router)
        order = order_segments(list(p.segments), start_uv, outside, end, weave, as_flown, join_m)
        if kick:
            order = kicked(list(p.segments), order, start_uv, outside, end, as_flown, join_m)
        if start_uv is not None and len(passes) == 1:
            order = _nearer_home(p, order, start_uv)
        block = _block(p, order, strip_offset, line_offset, n_done, pass_no, sum(len(b[5]) for b in blocks))
        blocks.append(block)
        n_done += len(block[0])
        strip_offset += p.strips
        line_offset = block[5][-1].line + 1
        pos_xy = (float(block[0][-1]), float(block[1][-1]))
    hooks.poll()
    return _sequence_of(blocks)


def in_order(passes: list[lay.Pass]) -> Sequence:
    """Every pass's stations with its lines in the order they are laid out, each flown the one
    way, its order not searched: the stations to count the promise on (which no order changes)."""
    blocks: list[_Block] = []
    strip_offset = line_offset = n_done = 0
    for pass_no, p in enumerate(passes, start=1):
        if not p.segments:
            continue
        order: _Order = [(i, False) for i in range(len(p.segments))]
        block = _block(p, order, strip_offset, line_offset, n_done, pass_no, sum(len(b[5]) for b in blocks))
        blocks.append(block)
        n_done += len(block[0])
        strip_offset += p.strips
        line_offset = block[5][-1].line + 1
    return _sequence_of(blocks)


class Routes(Protocol):
    """What routes the transits (:func:`.route.transit_router`, UTM): whether straight lines
    meet the zones they keep out of, and the lengths of the ways round from a point."""

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray: ...

    def lengths_from(self, p: tuple[float, float], xs: ArrayLike, ys: ArrayLike) -> np.ndarray: ...


def _flown_in(p: lay.Pass, router: Routes) -> Flown:
    """The lengths of hops in pass ``p``'s strip frame as ``router`` flies them: straight,
    or routed where the straight line meets a zone (those one at a time)."""

    def flown(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        ax, ay = lay.unturn(a[:, 0], a[:, 1], p.azimuth_deg, *p.centre)
        bx, by = lay.unturn(b[:, 0], b[:, 1], p.azimuth_deg, *p.centre)
        out: np.ndarray = np.hypot(bx - ax, by - ay)
        for k in np.flatnonzero(router.blocked(np.column_stack([ax, ay]), np.column_stack([bx, by]))).tolist():
            way = router.lengths_from((float(ax[k]), float(ay[k])), bx[k : k + 1], by[k : k + 1])
            out[k] = max(out[k], float(way[0]))
        return out

    return flown


def sequence_corridor(passes: list[lay.Pass], home_xy: tuple[float, float] | None) -> Sequence:
    """A corridor's offset lines in order: strip 0 of every leg from the first leg to the
    last, strip 1 back from the last to the first, and so on; strip ``i`` of each leg keeps
    the number ``i`` (the same offset from the centreline), each leg is a pass. Each offset
    line is one flight line, its legs' runs flown on one into the next (:attr:`Run.continues`:
    no turnaround between them) across each bend it flies on through; the aircraft turns
    around at the corridor's ends, and at a bend only where its pieces overlap."""
    blocks: list[_Block] = []
    n_done = line = 0
    numbers = sorted({sg.strip for p in passes for sg in p.segments})
    for n, i in enumerate(numbers):
        back = n % 2 == 1
        legs = list(enumerate(passes, start=1))
        before: Run | None = None  # the offset line's last run so far
        for pass_no, p in reversed(legs) if back else legs:
            hooks.poll()  # a leg's line at a time
            mine = sorted((k for k, sg in enumerate(p.segments) if sg.strip == i), key=lambda k: p.segments[k].u0)
            if not mine:
                continue
            order = [(k, back) for k in (reversed(mine) if back else mine)]
            block = _block(p, order, 0, 0, n_done, pass_no, sum(len(b[5]) for b in blocks))
            runs = block[5]
            for r, run in enumerate(runs):
                # the runs of a segment, and the next piece of the offset line where the
                # way to it flies on (over a gap, across a bend: :func:`.bends.flies_on`),
                # are one flight line; a piece the line turns back to starts the next
                on = before is not None and (
                    (r > 0 and run.key == runs[r - 1].key)
                    or flies_on(before.end, run.start, before.heading_deg, run.heading_deg)
                )
                if before is not None and not on:
                    line += 1
                runs[r] = replace(run, line=line, continues=on)
                before = runs[r]
            blocks.append(block)
            n_done += len(block[0])
        line += 1
    if not blocks:
        raise InputError("no photo segment could be laid out along the corridor")
    return _sequence_of(blocks)


#: one pass's lines: (x, y, strip, heading, run index, runs, pass numbers, lattice places)
_Block = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[Run], np.ndarray, np.ndarray]


def _block(
    p: lay.Pass, order: _Order, strip_offset: int, line_offset: int, n_done: int, pass_no: int, runs_before: int
) -> _Block:
    """One pass's lines in ``order``: (x, y, strip, heading, run index, runs, pass numbers)."""
    laid = _stations_of_pass(p, order, strip_offset, line_offset)
    strip, heading, counts, lines = laid.strip, laid.heading, laid.counts, laid.lines
    x, y = lay.unturn(laid.u, laid.v, p.azimuth_deg, *p.centre)
    ends = np.cumsum(counts) - 1
    firsts = ends - counts + 1
    runs = []
    for r in range(len(counts)):
        f, l_ = int(firsts[r]), int(ends[r])
        runs.append(
            Run(
                int(lines[r]),
                int(strip[f]),
                n_done + f,
                n_done + l_,
                float(heading[f]),
                (float(x[f]), float(y[f])),
                (float(x[l_]), float(y[l_])),
                bool(r > 0 and lines[r] == lines[r - 1]),
                float(laid.spacing[r]),
                (pass_no, laid.keys[r]),
            )
        )
    return x, y, strip, heading, laid.run_of + runs_before, runs, np.full(len(x), pass_no), laid.lattice


def _sequence_of(blocks: list[_Block]) -> Sequence:
    runs: list[Run] = [r for b in blocks for r in b[5]]
    x, y = np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks])
    run = np.concatenate([b[4] for b in blocks]).astype(int)
    first = np.array([r.first for r in runs])[run]
    return Sequence(
        x,
        y,
        np.concatenate([b[2] for b in blocks]).astype(int),
        np.concatenate([b[3] for b in blocks]),
        run,
        np.concatenate([b[6] for b in blocks]),
        tuple(runs),
        np.hypot(x - x[first], y - y[first]),
        np.concatenate([b[7] for b in blocks]),
    )
