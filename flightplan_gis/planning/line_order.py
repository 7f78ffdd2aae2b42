"""The photo lines in flight order: cells of adjacent strips joined one to one, flown
boustrophedon, the nearest cell's entry next (a grid of buckets keeps it near linear); then
the hops between the lines shortened by a local search over the order (:func:`shorter`).
The same again from the cells woven (every other line out, the others back:
:func:`woven`), and the cheaper of the two orders kept.

Woven, a cell's lines are flown every other one, the hops two spacings across: where the
lines' ends are staggered (every other line reaching farther, to give the edge its forward
images), the hops of a boustrophedon each fly the stagger along, and the woven ones join
lines whose ends are level. Its last line is beside its first, so a cell of an even number
of lines ends where it began: no leg the cell's width back.

The nearest entry next leaves long hops where the shape makes it walk into a corner: a
comb's teeth, a field whose strips cross an inlet, lines left behind and flown last. The
search moves a line, or two or three in a row, to another place in the order, either way
round, and flies a stretch of the order backwards (2-opt), one move at a time, the one that
shortens the closed path the most, until none does. The hops it counts are straight lines
between the lines' ends, from home and back where there is one (a closed tour otherwise: the
plan then starts and ends at its first station); the lines' own lengths are the same in every
order, as is the number of turns."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from shapely.geometry.base import BaseGeometry

from .layout import Segment
from .scanlines import ring_edges


def woven(cell: list[int]) -> list[int]:
    """A cell's lines (in their order across) woven: the first, third, fifth, .. out, and
    the others back, the last first. A cell of fewer than four lines as it is."""
    return cell if len(cell) < 4 else cell[0::2] + cell[1::2][::-1]


def _cells(segments: list[Segment]) -> list[list[int]]:
    """Group segments into cells: runs of adjacent strips joined one-to-one."""
    by_strip: dict[int, list[int]] = {}
    for i, s in enumerate(segments):
        by_strip.setdefault(s.strip, []).append(i)

    def overlaps(i: int, j: int) -> bool:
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


#: A line order: (segment index, flown reversed), in flight order.
Order = list[tuple[int, bool]]

#: A pass of more lines than this keeps the nearest-entry order: each move of the search
#: compares every pair of places in the order.
SEARCH_LINES = 300
#: The search stops after this many moves a line (each shortens the path; it stops sooner
#: where no move does).
MOVES_A_LINE = 8
#: A move is taken only where it shortens the path by more than this (grid metres).
SHORTER_BY = 1e-6


@dataclass(frozen=True)
class Outside:
    """What a hop outside the area costs the search: the area's outline (its holes filled) in
    the pass's strip frame, and each metre outside counted ``1 + weight`` times (the plan's
    outside weight)."""

    outline: BaseGeometry
    weight: float


def next_on_strip(segments: Iterable[Segment]) -> dict[int, int]:
    """Each line's next along its strip (segment indices), where the way from the one to the
    other is straight along the strip and clear of the no-fly zones
    (:attr:`.layout.Segment.flies_on`)."""
    segs = list(segments)
    by_strip: dict[int, list[int]] = {}
    for i, sg in enumerate(segs):
        by_strip.setdefault(sg.strip, []).append(i)
    out: dict[int, int] = {}
    for mine in by_strip.values():
        mine.sort(key=lambda i: segs[i].u0)
        for i, k in zip(mine[:-1], mine[1:]):
            if segs[i].flies_on and segs[k].flies_on and segs[k].u0 > segs[i].u1:
                out[i] = k
    return out


def flown_on(nxt: dict[int, int], before: tuple[int, bool], after: tuple[int, bool]) -> bool:
    """Whether the line ``after`` (segment index, flown reversed), flown next after ``before``,
    is flown on into along one flight line: the next of the same strip the same way
    (``nxt``: :func:`next_on_strip`). The aircraft then turns at neither end between them."""
    (i, back), (k, back_k) = before, after
    if back != back_k:
        return False
    return nxt.get(k) == i if back else nxt.get(i) == k


def order_segments(
    segments: list[Segment],
    start_uv: ArrayLike | None = None,
    outside: Outside | None = None,
    end: End = None,
    weave: bool | None = False,
    flown: Flown | None = None,
    join_m: float = 0.0,
) -> Order:
    """Flight order: (segment index, reversed?), the nearest entry first
    (:func:`nearest_first`) and then shortened (:func:`shorter`, ``end`` where the path goes
    after the last line); with ``outside``, the shortest order made cheaper again with the
    path outside weighed, so it never costs more, weighed, than the order with no weight.
    ``weave``: the cells woven first (:func:`woven`), or not; None: both, and the order whose
    hops cost less (:func:`order_cost`) kept (ties: the one not woven). ``flown``: the hops'
    lengths as flown, which the search counts once its order holds them (:func:`shorter`).
    ``join_m``: what each hop that flies a line on into the next of its strip saves (a turn:
    :func:`flown_on`), in grid metres."""
    weighed = outside is not None and outside.weight > 0.0
    best: tuple[float, Order] | None = None
    tried: list[Order] = []
    for weave_it in (False, True) if weave is None else (weave,):
        first = nearest_first(segments, start_uv, weave_it)
        if first in tried:  # no cell of four lines: the same order
            continue
        tried.append(first)
        order = shorter(segments, first, start_uv, None, end, None if weighed else flown, join_m)
        if weighed:
            order = shorter(segments, order, start_uv, outside, end, flown, join_m)
        cost = order_cost(segments, order, start_uv, outside if weighed else None, end, flown, join_m)
        if best is None or cost < best[0] - SHORTER_BY:
            best = (cost, order)
    return [] if best is None else best[1]


#: How many times :func:`kicked` perturbs a pass's order and searches again: on a pass of
#: ``n`` lines, at most ``KICK_WORK // n**2`` times (each search compares pairs of places).
KICKS = 60
KICK_WORK = 30_000


def kicked(
    segments: list[Segment],
    order: Order,
    start_uv: ArrayLike | None = None,
    outside: Outside | None = None,
    end: End = None,
    flown: Flown | None = None,
    join_m: float = 0.0,
) -> Order:
    """``order`` searched again from perturbations (an iterated local search): each time its
    order cut in four stretches, the middle two swapped (a double bridge, which the search's
    moves of one to three lines do not undo), then shortened by the search's moves (on the
    straight hops, the path outside weighed); the cheaper order as flown (:func:`order_cost`)
    kept each time. :data:`KICKS` times at most, fewer on a pass
    of many lines (:data:`KICK_WORK`); the same perturbations for the same pass, so the same
    plan. Never costlier than ``order``."""
    n = len(order)
    kicks = min(KICKS, KICK_WORK // max(1, n * n))
    if n < 8 or kicks < 1 or n > SEARCH_LINES:
        return order
    weigh = outside if outside is not None and outside.weight > 0.0 else None
    _, hops, near, home = _problem(segments, start_uv, weigh, end, join_m)  # made once, every kick searched on it
    best, cost = order, order_cost(segments, order, start_uv, weigh, end, flown, join_m)
    rng = np.random.default_rng(n)
    for _ in range(kicks):
        a, b, c = sorted(rng.choice(np.arange(1, n), 3, replace=False).tolist())
        node, back = _nodes(best[:a] + best[b:c] + best[a:b] + best[c:], len(segments), home)
        node, back = _searched(hops, near, node, back, home, MOVES_A_LINE * n)
        if home:
            node, back = node[1:], back[1:]
        cand = list(zip(node, back))
        got = order_cost(segments, cand, start_uv, weigh, end, flown, join_m)
        if got < cost - SHORTER_BY:
            best, cost = cand, got
    return best


def order_cost(
    segments: list[Segment],
    order: Order,
    start_uv: ArrayLike | None = None,
    outside: Outside | None = None,
    end: End = None,
    flown: Flown | None = None,
    join_m: float = 0.0,
) -> float:
    """What the hops of ``order`` cost, as :func:`shorter` counts them: from ``start_uv``
    through the lines' ends to ``end`` (back to ``start_uv``, a point, or ``"free"``: the last
    hop costs nothing; with no start, a closed tour, or with a free end a path from the first
    line), each hop its length, and with ``outside`` its length outside the outline
    ``outside.weight`` times more; with ``flown``, each hop what it is flown longer too; each
    hop that flies a line on into the next of its strip ``join_m`` less."""
    if not order:
        return 0.0
    joined = 0
    if join_m:
        nxt = next_on_strip(segments)
        joined = sum(flown_on(nxt, a, b) for a, b in zip(order[:-1], order[1:]))
    ends = [
        ((s.u1, s.v), (s.u0, s.v)) if rev else ((s.u0, s.v), (s.u1, s.v))
        for s, rev in ((segments[i], r) for i, r in order)
    ]
    pts = np.array(ends, dtype=float).reshape(-1, 2)  # entry, exit of each line in turn
    frm, to = list(range(1, len(pts) - 1, 2)), list(range(2, len(pts), 2))
    if start_uv is not None:
        start = np.asarray(start_uv, dtype=float).reshape(1, 2)
        back = start if end is None or isinstance(end, str) else np.asarray(end, dtype=float).reshape(1, 2)
        pts = np.concatenate([pts, start, back])
        frm, to = frm + [len(pts) - 2], to + [0]
        if end != "free":
            frm, to = frm + [len(pts) - 3], to + [len(pts) - 1]
    elif end != "free":  # a closed tour
        frm, to = frm + [len(pts) - 1], to + [0]
    if not frm:
        return 0.0
    i, j = np.asarray(frm, dtype=np.int64), np.asarray(to, dtype=np.int64)
    d = np.hypot(pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1])
    longer = 0.0 if flown is None else float(np.maximum(0.0, flown(pts[i], pts[j]) - d).sum())
    return longer + _weighed(segments, pts, i, j, d, start_uv, outside, end) - joined * join_m


def _weighed(
    segments: list[Segment],
    pts: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    d: np.ndarray,
    start_uv: ArrayLike | None,
    outside: Outside | None,
    end: End,
) -> float:
    """The straight hops ``pts[i] -> pts[j]`` (lengths ``d``) as :func:`shorter` costs them."""
    if outside is None or outside.weight <= 0.0:
        return float(d.sum())
    edges = ring_edges(outside.outline).reshape(-1, 2, 2)
    # the points :func:`shorter` weighs: the lines' ends, and the path's two ends where it has them
    k = 2 * len(segments) + (2 if start_uv is not None or end == "free" else 0)
    if not len(edges) or k * (k - 1) // 2 * len(edges) > OUTSIDE_WORK:  # as :func:`hop_costs` counts
        return float(d.sum())
    return float((d * (1.0 + outside.weight * _shares(pts, i, j, edges))).sum())


def nearest_first(segments: list[Segment], start_uv: ArrayLike | None = None, weave: bool = False) -> Order:
    """Flight order: (segment index, reversed?) cell by cell, nearest cell next.

    Each cell can be entered at either end of its first or its last line; the next cell is
    the one with the nearest entry (ties: the lowest cell, then from its first line, then
    forward), found in a grid of buckets (:class:`_NearestEntry`). ``weave``: each cell's
    lines woven (:func:`woven`), its first and last lines those the weave starts and ends on.
    """
    if not segments:
        return []
    cells = _cells(list(segments))
    if weave:
        cells = [woven(c) for c in cells]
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
    order: Order = []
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


#: Where the path goes after a pass's last line: back to its start (None), to a point, or
#: on anywhere (``"free"``: the next pass starts where this one ends).
End = tuple[float, float] | str | None


def shorter(
    segments: list[Segment],
    order: Order,
    start_uv: ArrayLike | None = None,
    outside: Outside | None = None,
    end: End = None,
    flown: Flown | None = None,
    join_m: float = 0.0,
) -> Order:
    """``order`` with its hops shortened: the path through the lines' ends from ``start_uv``
    to ``end`` (back to ``start_uv``, a point, or ``"free"``: anywhere; with no start, a
    closed tour, or with a free end a path from anywhere) made cheaper one move at a time,
    the move that saves most first, until no move does or :data:`MOVES_A_LINE` a line are
    made. A move takes a line, or two or three that follow each other, out of the order and
    puts them in another place, either way round (or-opt), or flies a stretch of the order
    backwards, each of its lines the other way (2-opt). A hop costs its length, and with
    ``outside`` its length outside the outline ``outside.weight`` times more
    (:func:`hop_costs`), and ``join_m`` less where it flies a line on into the next of its
    strip (:func:`flown_on`: a turn saved). Never costlier than ``order``; ``order`` itself on
    a pass of more than :data:`SEARCH_LINES` lines.

    ``flown``: how long the hops are as flown (routed round the ground the transits keep out
    of). The search counts a hop straight until its order holds it; then, where it is flown
    longer, it counts it so and searches again, up to :data:`FLOWN_ROUNDS` times, and keeps
    the order of those whose hops were all counted as flown that costs least so (never more,
    as flown, than the first)."""
    n = len(order)
    if n < 2 or n > SEARCH_LINES:
        return order
    pts, cost, near, home = _problem(segments, start_uv, outside, end, join_m)
    node, back = _nodes(order, len(segments), home)
    node, back = _searched(cost, near, node, back, home, MOVES_A_LINE * n)
    if flown is not None:
        free = np.zeros_like(cost, dtype=bool)  # the hops that cost nothing: never flown as such
        if home and end == "free":
            free[:, 2 * len(segments)] = True
        if start_uv is None and end == "free":
            free[2 * len(segments) + 1, :] = True
        checked = np.zeros_like(free)
        best: tuple[float, list[int], list[bool]] | None = None  # the cheapest order as flown
        for _ in range(FLOWN_ROUNDS):
            frm, to = _hops(node, back)
            new = ~free[frm, to] & ~checked[frm, to]
            a, b = frm[new], to[new]
            extra = np.maximum(0.0, flown(pts[a], pts[b]) - np.hypot(*(pts[b] - pts[a]).T))
            checked[a, b] = checked[b, a] = True
            cost[a, b] += extra
            cost[b, a] += extra
            # every hop of this order now costs what it flies
            total = float(np.where(free[frm, to], 0.0, cost[frm, to]).sum())
            if best is None or total < best[0] - SHORTER_BY:
                best = (total, node, back)
            if not (extra > FLOWN_BY).any():
                break
            node, back = _searched(cost, near, node, back, home, MOVES_A_LINE * n)
        assert best is not None
        node, back = best[1], best[2]
    if home:  # the ends' node stays first
        node, back = node[1:], back[1:]
    return list(zip(node, back))


def _problem(
    segments: list[Segment], start_uv: ArrayLike | None, outside: Outside | None, end: End, join_m: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """What :func:`shorter` searches on: the lines' ends (and, where the path has ends, a
    node of no length for them: entered at the end, left from the start), what each hop
    between them costs (``join_m`` less from a line's end to the next line of its strip, either
    way: :func:`flown_on`), each point's nearest points by it, and whether that node is there."""
    pts = np.array([[(s.u0, s.v), (s.u1, s.v)] for s in segments], dtype=float).reshape(-1, 2)
    home = start_uv is not None or end == "free"
    if home:
        start = np.asarray(start_uv if start_uv is not None else pts[0], dtype=float).reshape(2)
        to = start if end is None or isinstance(end, str) else np.asarray(end, dtype=float).reshape(2)
        pts = np.concatenate([pts, to.reshape(1, 2), start.reshape(1, 2)])
    cost = hop_costs(pts, outside)
    if join_m:
        for i, k in next_on_strip(segments).items():
            cost[2 * i + 1, 2 * k] -= join_m
            cost[2 * k, 2 * i + 1] -= join_m
    if home and end == "free":
        cost[:, 2 * len(segments)] = 0.0  # the last line's end goes on, at no cost here
    if start_uv is None and end == "free":
        cost[2 * len(segments) + 1, :] = 0.0  # and the first line starts anywhere
    return pts, cost, _nearest(cost), home


def _nodes(order: Order, n_segments: int, home: bool) -> tuple[list[int], list[bool]]:
    """The order as the search's places (the ends' node first where there is one)."""
    node = [i for i, _ in order]
    back = [bool(r) for _, r in order]
    return ([n_segments] + node, [False] + back) if home else (node, back)


#: How many times the search counts the hops of its order as flown and searches again.
FLOWN_ROUNDS = 6
#: A hop flown longer than straight by more than this (grid metres) is counted as flown.
FLOWN_BY = 0.01

#: How long hops are as flown: from each of the points ``(k, 2)`` to the one beside it in the
#: other array (the pass's strip frame), at least their straight length.
Flown = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _hops(node: list[int], back: list[bool]) -> tuple[np.ndarray, np.ndarray]:
    """The closed order's hops: from each place's exit point to the next place's entry."""
    idx, flip = np.asarray(node), np.asarray(back, dtype=np.int64)
    entry, exit_ = 2 * idx + flip, 2 * idx + 1 - flip
    return exit_, np.roll(entry, -1)


def _searched(
    cost: np.ndarray, near: np.ndarray, node: list[int], back: list[bool], home: bool, moves: int
) -> tuple[list[int], list[bool]]:
    """The order shortened by the search's moves on ``cost``, the best move first, until none
    saves or ``moves`` are made."""
    for _ in range(moves):
        found = _best(cost, near, node, back, fixed_first=home)
        if found is None:
            break
        gain, move = found
        if gain >= -SHORTER_BY:
            break
        node, back = move(node, back)
    return node, back


_Move = tuple[float, Callable[[list[int], list[bool]], tuple[list[int], list[bool]]]]


#: The outside part of the hops' cost is counted only where hops times the outline's edges
#: are at most this many (else the hops cost their length alone), this many at a time.
OUTSIDE_WORK = 8_000_000
CHUNK = 1_000_000
#: A stretch of a hop whose midpoint is this close to the outline (m) is on it, not outside,
#: as the plan's outside length counts it (:data:`flightplan_gis.model.ON_EDGE_M`).
ON_EDGE_M = 0.01
#: A crossing this share of an edge's length beyond its end is a crossing through its vertex.
ON_VERTEX = 1e-9


def hop_costs(pts: np.ndarray, outside: Outside | None = None) -> np.ndarray:
    """What the straight hop between every two of ``pts`` ((k, 2), strip frame) costs: its
    length, and with ``outside`` its length outside the outline ``outside.weight`` times
    more: where it crosses the outline's edges it goes in or out, and the stretches between
    are outside where their midpoints are (:func:`_outside_share`). The hops are counted in
    chunks of :data:`CHUNK` hops times edges; past :data:`OUTSIDE_WORK` of them in all (a pass
    of some 140 lines over a 200-edge outline) the hops cost their length alone."""
    d: np.ndarray = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    if outside is None or outside.weight <= 0.0 or len(pts) < 2:
        return d
    edges = ring_edges(outside.outline).reshape(-1, 2, 2)
    i, j = np.triu_indices(len(pts), 1)
    if not len(edges) or len(i) * len(edges) > OUTSIDE_WORK:
        return d
    key = (pts.tobytes(), edges.tobytes(), float(outside.weight))
    kept = _COSTS.get(key)
    if kept is not None:
        return kept.copy()
    extra = np.zeros_like(d)
    extra[i, j] = outside.weight * _shares(pts, i, j, edges) * d[i, j]
    cost: np.ndarray = d + extra + extra.T
    if len(pts) <= COSTS_POINTS:
        with _COSTS_LOCK:  # plans may run in threads at once (the QGIS plugin's algorithms)
            _COSTS[key] = cost.copy()
            while len(_COSTS) > COSTS_KEPT:
                del _COSTS[next(iter(_COSTS))]
    return cost


#: The hops' costs of the last few problems, outside weighed (:func:`hop_costs`): a layout's
#: orders (woven or not, searched again from perturbations, by time alone) ask the same ones.
COSTS_KEPT = 16
#: Only the costs of problems of at most this many points are kept (a megabyte or so each).
COSTS_POINTS = 400
_COSTS: dict[tuple[bytes, bytes, float], np.ndarray] = {}
_COSTS_LOCK = threading.Lock()


def legs_outside(origin: tuple[float, float], x: np.ndarray, y: np.ndarray, outline: BaseGeometry) -> np.ndarray:
    """The length of the straight leg from ``origin`` to each point (``x``, ``y``) outside
    ``outline``, counted on the outline's edges as :func:`hop_costs` counts the hops (in
    chunks of :data:`CHUNK` legs times edges)."""
    pts = np.concatenate([np.asarray([origin], dtype=float), np.column_stack([x, y])])
    edges = ring_edges(outline).reshape(-1, 2, 2)
    if not len(edges) or not len(x):
        return np.zeros(len(x))
    j = np.arange(1, len(pts))
    share = _shares(pts, np.zeros(len(j), dtype=np.int64), j, edges)
    out: np.ndarray = share * np.hypot(pts[1:, 0] - pts[0, 0], pts[1:, 1] - pts[0, 1])
    return out


def _shares(pts: np.ndarray, i: np.ndarray, j: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """The share of each straight line ``pts[i] -> pts[j]`` outside the rings of ``edges``
    (:func:`_outside_share`), :data:`CHUNK` lines times edges at a time. A line that crosses no
    edge lies all inside or all outside: as its ends do that lie off the edges (a point on an
    edge, a rounding off it, may be either)."""
    inside, on = _where(pts, edges)
    side = np.where(on, 0, np.where(inside, 1, -1))
    share = np.empty(len(i))
    step = max(1, CHUNK // len(edges))
    for k in range(0, len(i), step):
        share[k : k + step] = _outside_share(pts, i[k : k + step], j[k : k + step], side, edges)
    return share


def _outside_share(pts: np.ndarray, i: np.ndarray, j: np.ndarray, side: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """The share of each hop ``pts[i] -> pts[j]`` outside the rings of ``edges`` (``side``:
    each point inside 1, outside -1, on an edge 0)."""
    p, r = pts[i], pts[j] - pts[i]  # each hop p + t r, 0 <= t <= 1
    a, s = edges[:, 0], edges[:, 1] - edges[:, 0]
    den = r[:, None, 0] * s[None, :, 1] - r[:, None, 1] * s[None, :, 0]
    qp = a[None, :, :] - p[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[..., 0] * s[None, :, 1] - qp[..., 1] * s[None, :, 0]) / den
        w = (qp[..., 0] * r[:, None, 1] - qp[..., 1] * r[:, None, 0]) / den
    # through a vertex a rounding may put the crossing a hair off both its edges: kept on each
    hit = (np.abs(den) > 1e-12) & (t > 0.0) & (t < 1.0) & (w >= -ON_VERTEX) & (w <= 1.0 + ON_VERTEX)
    which = np.where(side[i] != 0, side[i], side[j])
    share: np.ndarray = (which < 0).astype(float)
    cut = np.flatnonzero(hit.any(axis=1) | (which == 0) | (side[i] * side[j] < 0))
    if len(cut):  # the stretches between the crossings: outside where their midpoints are
        cuts = np.sort(np.where(hit[cut], t[cut], np.inf), axis=1)
        cuts = np.concatenate([np.zeros((len(cut), 1)), np.minimum(cuts, 1.0), np.ones((len(cut), 1))], axis=1)
        lo, hi = cuts[:, :-1], cuts[:, 1:]
        rows, cols = np.nonzero(hi > lo + 1e-12)
        mid = p[cut[rows]] + (0.5 * (lo + hi))[rows, cols, None] * r[cut[rows]]
        # a stretch along an edge is inside, as the plan's outside length counts it
        inside, on = _where(mid, edges)
        out = ~(inside | on)
        part = np.zeros(len(cut))
        np.add.at(part, rows[out], (hi - lo)[rows[out], cols[out]])
        share[cut] = part
    return share


def _where(xy: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whether each point ``xy`` ((m, 2)) lies inside the rings of ``edges`` ((e, 2, 2)), by the
    even-odd rule, and whether it lies within :data:`ON_EDGE_M` of an edge (a chunk of
    :data:`CHUNK` points times edges at a time)."""
    inside, near = np.zeros(len(xy), dtype=bool), np.zeros(len(xy), dtype=bool)
    (x0, y0), (x1, y1) = edges[:, 0].T, edges[:, 1].T
    dx, dy = x1 - x0, y1 - y0
    length2 = dx * dx + dy * dy
    step = max(1, CHUNK // len(edges))
    for k in range(0, len(xy), step):
        px, py = xy[k : k + step, 0, None], xy[k : k + step, 1, None]
        straddle = (y0 > py) != (y1 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross = x0 + (py - y0) * dx / dy
            f = np.clip(np.where(length2 > 0, ((px - x0) * dx + (py - y0) * dy) / length2, 0.0), 0.0, 1.0)
        inside[k : k + step] = (straddle & (px < cross)).sum(axis=1) % 2 == 1
        near[k : k + step] = np.hypot(px - (x0 + f * dx), py - (y0 + f * dy)).min(axis=1) <= ON_EDGE_M
    return inside, near


#: The search's moves make only hops to each point's this many nearest points (by cost).
NEAREST = 10


def _nearest(cost: np.ndarray) -> np.ndarray:
    """Each point's :data:`NEAREST` nearest other points by ``cost`` (all of them where
    there are fewer)."""
    k = min(NEAREST, len(cost) - 1)
    c = cost + np.diag(np.full(len(cost), np.inf))
    near: np.ndarray = np.argpartition(c, k - 1, axis=1)[:, :k] if k < len(cost) - 1 else np.argsort(c, axis=1)[:, :k]
    return near


def _best(
    cost: np.ndarray, near: np.ndarray, node: list[int], back: list[bool], fixed_first: bool = False
) -> _Move | None:
    """The move that shortens the closed path most, of those whose new hops go to a point's
    nearest points (``near``): a 2-opt, the stretch ``a..b`` of the order flown backwards
    (the place before ``a`` then hops to ``b``'s exit, ``a``'s entry to the place after
    ``b``; a stretch and the rest of the cycle flown backwards are one move, so the whole
    cycle is left out), or an or-opt, one to three places ``a..`` taken out (the place before
    them hops to the place after) and put between the places ``c`` and ``c + 1``, in their
    order or backwards. ``fixed_first``: no move takes the first place (the path's ends)."""
    n = len(node)
    idx, flip = np.asarray(node), np.asarray(back, dtype=np.int64)
    entry, exit_ = 2 * idx + flip, 2 * idx + 1 - flip  # each place's points, as it is flown
    place = np.zeros(len(near), dtype=np.int64)
    leaves = np.zeros(len(near), dtype=bool)
    place[entry], place[exit_] = np.arange(n), np.arange(n)
    leaves[exit_] = True

    def hops(frm: np.ndarray, exits: bool) -> tuple[np.ndarray, np.ndarray]:
        """(place p, place q) where ``frm[p]``'s nearest points hold q's exit (or entry)."""
        q = near[frm]
        rows, cols = np.nonzero(leaves[q] == exits)
        return rows, place[q[rows, cols]]

    ex, ee, xx, xe = hops(entry, True), hops(entry, False), hops(exit_, True), hops(exit_, False)
    moves: list[tuple[float, str, int, int, int, bool]] = []
    # 2-opt: the place before a hops to b's exit, or a's entry to the place after b
    a = np.concatenate([(xx[0] + 1) % n, ee[0]])
    b = np.concatenate([xx[1], (ee[1] - 1) % n])
    keep = (b >= a) & ~((a == 0) & (b == n - 1)) & (a >= int(fixed_first))
    a, b = a[keep], b[keep]
    if len(a):
        p, q = exit_[(a - 1) % n], entry[(b + 1) % n]
        gain = cost[p, exit_[b]] + cost[entry[a], q] - cost[p, entry[a]] - cost[exit_[b], q]
        k = int(np.argmin(gain))
        moves.append((float(gain[k]), "reverse", int(a[k]), int(b[k]), 0, False))
    for length in (1, 2, 3):
        if n < length + 2:
            break
        # the hop into the block from c (to its entry, or backwards to its last exit), or out
        # of it to c + 1 (from its last exit, or backwards from its entry)
        a = np.concatenate([ex[0], xx[0] - length + 1, xe[0] - length + 1, ee[0]])
        c = np.concatenate([ex[1], xx[1], (xe[1] - 1) % n, (ee[1] - 1) % n])
        # not beside the block, nor in it
        keep = (a >= int(fixed_first)) & (a <= n - length) & ((c - (a - 1)) % n > length)
        a, c = a[keep], c[keep]
        if not len(a):
            continue
        last = a + length - 1
        before, after = exit_[(a - 1) % n], entry[(last + 1) % n]
        out = cost[before, entry[a]] + cost[exit_[last], after] - cost[before, after]
        at, nxt = exit_[c], entry[(c + 1) % n]
        stay = cost[at, nxt]
        ahead = cost[at, entry[a]] + cost[exit_[last], nxt] - stay
        backwards = cost[at, exit_[last]] + cost[entry[a], nxt] - stay
        gain = np.minimum(ahead, backwards) - out
        k = int(np.argmin(gain))
        moves.append((float(gain[k]), "move", int(a[k]), int(c[k]), length, bool(backwards[k] < ahead[k])))
    if not moves:
        return None
    gain_m, kind, lo, hi, length, rev = min(moves, key=lambda m: m[0])

    def apply(node: list[int], back: list[bool]) -> tuple[list[int], list[bool]]:
        if kind == "reverse":
            return (
                node[:lo] + node[lo : hi + 1][::-1] + node[hi + 1 :],
                back[:lo] + [not r for r in back[lo : hi + 1][::-1]] + back[hi + 1 :],
            )
        block, flips = node[lo : lo + length], back[lo : lo + length]
        if rev:
            block, flips = block[::-1], [not r for r in flips[::-1]]
        rest, rest_back = node[:lo] + node[lo + length :], back[:lo] + back[lo + length :]
        pos = (hi if hi < lo else hi - length) + 1  # after place ``hi`` in what is left
        return rest[:pos] + block + rest[pos:], rest_back[:pos] + flips + rest_back[pos:]

    return gain_m, apply


#: A position more buckets than this beyond the points' buckets is searched point by point.
FAR_BUCKETS = 64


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
        self.top = keys.max(axis=0)  # the last bucket on each axis

    def lowest(self) -> int:
        return int(np.flatnonzero(self.alive)[0])

    def remove(self, idx: Iterable[int]) -> None:
        for i in idx:
            if self.alive[i]:
                self.alive[i] = False
                self.buckets[tuple(self.keys[i].tolist())].remove(i)

    def pop_nearest(self, pos: np.ndarray) -> int:
        px, py = float(pos[0]), float(pos[1])
        ca, cb = (int(math.floor((px - self.lo[0]) / self.size)), int(math.floor((py - self.lo[1]) / self.size)))
        best = (math.inf, -1)
        if max(-ca, ca - int(self.top[0]), -cb, cb - int(self.top[1])) > FAR_BUCKETS:
            # far beyond the buckets (a home away from lines that all end at one place, whose
            # buckets are a hair wide): every point left compared, as the rings would
            for i in np.flatnonzero(self.alive).tolist():
                x, y = self.pts[i]
                d = math.hypot(x - px, y - py)
                if (d, i) < best:
                    best = (d, i)
            return best[1]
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
