"""A corridor's bends: each offset line's legs share the stations about the bend.

Each leg's runs keep the promise on the leg's own share, so both reach past the bend's
bisector as far as their own forward images need: an offset line's two pieces then cross,
and the line would loop back through the crossing where one leg hands over to the next.
Counted with every leg's photos (a strip is its offset line on any leg), the loop is taken
out: one leg's stations past the crossing are dropped and the other's run extended until every
piece of the corridor about it keeps what it kept, whichever costs fewer images, so each
offset line is flown without crossing itself. Then the stations at the two ends of each bend
that the promise no longer needs are dropped, the nearest the bend first, alternately from
each leg. Last, the lines' run ends at each bend are moved, a few stations in or out, a
pair of neighbouring lines at a time, where that shortens the path through the bend (an
image weighs a share of the base) and the promise still holds there: which line's runs
overlap past their meeting for a corner's forward images, and so turn back, is chosen then,
the line whose turn costs least. A line flown on across a bend puts its two photos there a
base apart or more: a camera held to its trigger interval may skip the second of two closer
(Litchi restarts its distance interval at each waypoint, a photo at once), so no such way is
taken, one flown so is moved where the promise allows, and the photos it may skip are not
counted. The count is exact: the footprints' outlines cut a window about the bend into faces,
in each of which every strip's images are one number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import shapely

from .. import hooks
from ..arrays import unique_sorted
from ..model import Shots, footprint_corners
from ..promise import keeps
from . import layout as lay
from .run_ends import with_runs

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from ..corridor import Leg
    from ..results import Counted

#: every station as arrays, by column (:data:`COLUMNS`)
_Stations = dict[str, np.ndarray]

#: Stations dropped at most at each end of a bend.
MAX_DROP = 12
#: Stations a run may be extended by past a crossing, so that the other leg's can stop short.
MAX_EXTEND = 12
#: Loops taken out of one offset line at most (a few a bend).
MAX_UNTANGLE = 64
#: A station this far (m) past its line's meeting at a bend still joins it on (rounding).
JOIN_TOL = 1e-3
#: A line flown on through a bend may swing its heading this much (degrees) past the bend
#: either side of the chord between its legs' runs, and never more than MAX_SWING_DEG.
JOIN_SLACK_DEG = 30.0
MAX_SWING_DEG = 140.0
#: A join that swings the heading this much (degrees) or more is a turnaround.
TURNAROUND_DEG = 150.0
#: Faces thinner than this many of the promise's margins are slivers, not ground.
SLIVER_TOLS = 4
#: Stations whose footprints the corridor's coverage rasterises at once.
COVERAGE_CHUNK = 200
#: In the search for the shortest way through a bend, each line's run on either leg ends up
#: to this many stations short of where it ends, or past it.
MAX_MOVE = 12
#: Moves of the search at a bend at most (each of a pair of neighbouring lines' ends).
MAX_MOVES = 8
#: What an image weighs in that search, in path: this share of the base (an image fewer is
#: worth a way a little longer, and a way much shorter an image more).
IMAGE_BASES = 0.25
#: A move shortens the path by more than this (m), or is not made.
SHORTER_M = 0.01
#: Between ways as short, what each metre weighs by which the piece of a line flown second
#: starts past its meeting: a line flown on past its meeting does so on the piece it flies
#: first, cutting back across the bend, so the next piece starts short of the corner (and
#: the approach a mission flies into it, the camera off since, lies on the line's own way,
#: not out in the corner among the other lines' photos).
SECOND_PAST_M = 1e-4
#: What a way a line may not be flown (its photos across the bend closer than a base)
#: weighs where it is flown so now: more than any path.
UNFLOWN_M = 1e6

COLUMNS = ("x", "y", "az", "strip", "pass", "seg", "j")


def prune_joints(passes: list[lay.Pass], legs: Sequence[Leg], pr: lay.Promise, area: BaseGeometry) -> list[lay.Pass]:
    """The passes (one a leg, in order) with each offset line's loops about the bends taken
    out, the stations about each bend that the promise, counted with every leg's photos,
    does not need dropped, and the lines' ends there moved where that shortens the path."""
    half = (0.5 * pr.along - pr.tol, 0.5 * pr.across - pr.tol)
    out = list(passes)
    for strip in sorted({sg.strip for p in out for sg in p.segments}):
        for _ in range(MAX_UNTANGLE):
            hooks.checkpoint("the corridor's bends", counts=False)  # a loop at a time
            loop = _first_loop(out, strip)
            if loop is None:
                break
            untangled = _untangle(out, strip, loop, half, pr, area)
            if untangled is None:
                break  # left as laid out: the promise first
            out = untangled
    for k in range(len(out) - 1):
        hooks.checkpoint("the corridor's bends", counts=False)  # a bend at a time
        out = _join(out, k, legs[k].end, half, pr, area)
    for k in range(len(out) - 1):
        hooks.checkpoint("the corridor's bends", counts=False)  # a bend at a time
        out = _drop_ends(out, k, legs[k].end, half, pr, area)
    for k in range(len(out) - 1):
        hooks.checkpoint("the corridor's bends", counts=False)  # a bend at a time
        out = _shortest(out, k, legs[k].end, half, pr, area)
    return out


def _end_segment(p: lay.Pass, strip: int, last: bool) -> int | None:
    """The index of strip ``strip``'s last segment on pass ``p`` (or its first), None: none."""
    mine = [si for si, sg in enumerate(p.segments) if sg.strip == strip]
    if not mine:
        return None
    return max(mine, key=lambda i: p.segments[i].u0) if last else min(mine, key=lambda i: p.segments[i].u0)


def meeting(p: lay.Pass, v: float, q: lay.Pass, w: float) -> tuple[float, float] | None:
    """Where pass ``p``'s line at ``v`` (across) meets pass ``q``'s at ``w``: its place along
    each (strip frames); None where they are parallel."""
    x0, y0 = lay.unturn(0.0, v, p.azimuth_deg, *p.centre)
    x1, y1 = lay.unturn(0.0, w, q.azimuth_deg, *q.centre)
    a, b = math.radians(p.azimuth_deg), math.radians(q.azimuth_deg)
    m = np.array([[math.sin(a), -math.sin(b)], [math.cos(a), -math.cos(b)]])
    if abs(np.linalg.det(m)) < 1e-9:
        return None
    t = np.linalg.solve(m, np.array([float(x1 - x0), float(y1 - y0)]))
    return float(t[0]), float(t[1])


def _join(
    passes: list[lay.Pass],
    k: int,
    vertex: tuple[float, float],
    half: tuple[float, float],
    pr: lay.Promise,
    area: BaseGeometry,
) -> list[lay.Pass]:
    """The passes with every offset line flown on through bend ``k``: leg ``k``'s run on
    each line stops at the line's meeting with leg ``k + 1``'s (the offset lines'
    intersection: inside the bend where they cross, outside where they would), and leg
    ``k + 1``'s starts there, so the line turns once, the bend's way, on the chord between
    them. The stations past the meeting are dropped; where the faces about the bend then
    lack what they kept, runs are extended up to their meetings (this line's or the others'),
    a station at a time, the one that helps most first. A bend where that cannot keep every
    face what it had is left as it was."""
    p, q = passes[k], passes[k + 1]
    if abs(_signed(p.azimuth_deg, q.azimuth_deg)) > MAX_SWING_DEG:
        return passes  # a hairpin: the lines turn around there whatever the stations
    limits: dict[tuple[int, int], tuple[float, bool]] = {}  # (pass, segment): (u of the meeting, after it)
    for strip in sorted({sg.strip for sg in p.segments} & {sg.strip for sg in q.segments}):
        si, ti = _end_segment(p, strip, True), _end_segment(q, strip, False)
        assert si is not None and ti is not None
        at = meeting(p, p.segments[si].v, q, q.segments[ti].v)
        if at is None:
            continue
        limits[(k, si)] = (at[0], False)
        limits[(k + 1, ti)] = (at[1], True)
    if not limits:
        return passes
    ext = _extensions(passes, [(pi, passes[pi].segments[si].strip, pi == k) for pi, si in limits])

    def beyond(st: _Stations) -> np.ndarray:
        """Which stations lie past their line's meeting (leg k's after it, leg k + 1's before)."""
        out = np.zeros(len(st["x"]), dtype=bool)
        for (pi, si), (u_at, starts) in limits.items():
            here = (st["pass"] == pi) & (st["seg"] == si)
            u = passes[pi].x0 + st["j"] * passes[pi].base
            out |= here & ((u < u_at - JOIN_TOL) if starts else (u > u_at + JOIN_TOL))
        return out

    if len(ext["x"]):
        ext = {key: v[~beyond(ext)] for key, v in ext.items()}
    st = _stations(passes)
    cut = beyond(st)
    if not cut.any():
        return passes
    reach = np.hypot(st["x"][cut] - vertex[0], st["y"][cut] - vertex[1]).max()
    if len(ext["x"]):
        reach = max(reach, np.hypot(ext["x"] - vertex[0], ext["y"] - vertex[1]).max())
    w = _Window.about(passes, ext, vertex, float(reach) + 1.0, half, pr, area)
    if w is None:
        return passes
    gone = np.flatnonzero(beyond(w.st) & w.on)
    if not w.movable[gone].all():
        return passes
    # a segment keeps a station: one wholly past its meeting is left as it was
    for n in gone:
        same = (w.st["pass"] == w.st["pass"][n]) & (w.st["seg"] == w.st["seg"][n]) & w.on
        if not (same & ~np.isin(np.arange(len(same)), gone)).any():
            return passes
    w.on[gone] = False
    w.extra[gone] = True  # to be flown again where the faces need them
    w.recount()
    turn = _signed(passes[k].azimuth_deg, passes[k + 1].azimuth_deg)
    # every line flown on through the bend; where the faces need more, the lines turned back
    if not (_join_on(w, k, turn, ()) or _join_on(w, k, turn, tuple(range(len(w.strips))))):
        return passes
    return w.applied(passes)


def _signed(h0: float, h1: float) -> float:
    """The turn (degrees, left negative) from grid heading ``h0`` to ``h1``."""
    return (h1 - h0 + 180.0) % 360.0 - 180.0


def flies_on(p: npt.ArrayLike, q: npt.ArrayLike, h0: float, h1: float) -> bool:
    """Whether the chord from ``p`` (the last station on heading ``h0``) to ``q`` (the first
    on ``h1``) turns the bend's way, swinging the heading by at most the bend and
    :data:`JOIN_SLACK_DEG` either side of the chord (within a turnaround's 150° less a
    margin): the line is flown on through the bend, no turnaround. A bend sharper than
    :data:`MAX_SWING_DEG` is a turnaround itself: never flown on."""
    return bool(_flown_on(swing(p, q, h0, h1), h0, h1))


def _flown_on(swung: np.ndarray, h0: npt.ArrayLike, h1: npt.ArrayLike) -> np.ndarray:
    """Which chords that swing the heading ``swung`` (degrees) from ``h0`` onto ``h1`` fly on
    (:func:`flies_on`); broadcast."""
    bend = np.abs((np.asarray(h1) - np.asarray(h0) + 180.0) % 360.0 - 180.0)
    slack = np.maximum(bend, np.minimum(bend + 2.0 * JOIN_SLACK_DEG, MAX_SWING_DEG))
    return np.asarray((bend <= MAX_SWING_DEG) & (swung <= slack + 1e-6))


def swing(p: npt.ArrayLike, q: npt.ArrayLike, h0: npt.ArrayLike, h1: npt.ArrayLike) -> np.ndarray:
    """How far (degrees) the heading turns, all told, from ``h0`` at ``p`` onto the chord to
    ``q`` and onto ``h1`` there (a chord under half a metre: the bend alone); ``p`` and
    ``q`` (x, y) on their last axis, broadcast."""
    d = np.asarray(np.subtract(q, p), dtype=float)
    a, b = np.asarray(h0, dtype=float), np.asarray(h1, dtype=float)
    hc = np.degrees(np.arctan2(d[..., 0], d[..., 1]))
    via = np.abs((hc - a + 180.0) % 360.0 - 180.0) + np.abs((b - hc + 180.0) % 360.0 - 180.0)
    bend = np.abs((b - a + 180.0) % 360.0 - 180.0)
    out: np.ndarray = np.where(np.hypot(d[..., 0], d[..., 1]) < 0.5, bend, via)
    return out


def _join_on(w: _Window, k: int, turn: float, free: tuple[int, ...]) -> bool:
    """Stations added about bend ``k``, a station at a time, the one that brings the faces
    nearest what they kept first: the next of a line's run on leg ``k`` or the one before
    its run on leg ``k + 1``, only where its line is still flown on through the bend
    (:func:`flies_on`) but on the lines ``free`` (the window's strip indices), until every
    face keeps what it kept; whether they do."""
    h0 = float(w.st["az"][w.st["pass"] == k][0]) if (w.st["pass"] == k).any() else 0.0
    h1 = (h0 + turn) % 360.0
    xy = np.column_stack([w.st["x"], w.st["y"]])

    def end(s: int, pi: int, last: bool) -> int | None:
        mine = np.flatnonzero((w.st["pass"] == pi) & (w.strip_of == s) & w.on)
        if not len(mine):
            return None
        return int(mine[np.argmax(w.st["j"][mine]) if last else np.argmin(w.st["j"][mine])])

    need = w.deficit(w.counts)
    while need[0] > 0:
        hooks.checkpoint("the corridor's bends", counts=False)  # a station added at a time
        best = None
        for s in range(len(w.strips)):
            for pi, after in ((k, True), (k + 1, False)):
                front = w.candidates(s, pi, after)
                if not len(front):
                    continue
                n = int(front[0])
                if s not in free:
                    p, q = (n, end(s, k + 1, False)) if after else (end(s, k, True), n)
                    if p is not None and q is not None and not flies_on(xy[p], xy[q], h0, h1):
                        continue
                trial = w.counts.copy()
                trial[s] += w.member[n]
                d = w.deficit(trial)
                if d < need and (best is None or d < best[0]):
                    best = (d, n, trial)
        if best is None:
            return False
        need, n, w.counts = best
        w.on[n] = True
    return True


def _stations(passes: Sequence[lay.Pass]) -> _Stations:
    """Every station as arrays: x, y, grid azimuth, strip, pass, segment, lattice index (a
    pass at a time: its runs' stations at once)."""
    cols: dict[str, list[np.ndarray]] = {key: [] for key in COLUMNS}
    for pi, p in enumerate(passes):
        runs = [(si, a, b) for si, sg in enumerate(p.segments) for a, b in sg.runs]
        if not runs:
            continue
        seg, first, last = (np.array(c, dtype=np.int64) for c in zip(*runs))
        size = last - first + 1
        start = np.cumsum(size) - size  # each run's first station among the pass's
        j = np.repeat(first - start, size) + np.arange(int(size.sum()))
        si = np.repeat(seg, size)
        v = np.array([sg.v for sg in p.segments])[si]
        x, y = lay.unturn(p.x0 + j * p.base, v, p.azimuth_deg, *p.centre)
        strip = np.array([sg.strip for sg in p.segments])[si]
        for key, val in zip(COLUMNS, (x, y, np.full(len(j), p.azimuth_deg), strip, np.full(len(j), pi), si, j)):
            cols[key].append(np.asarray(val))
    return _joined(cols)


def _add(cols: dict[str, list[np.ndarray]], p: lay.Pass, pi: int, si: int, sg: lay.Segment, j: np.ndarray) -> None:
    x, y = lay.unturn(p.x0 + j * p.base, np.full(len(j), sg.v), p.azimuth_deg, *p.centre)
    vals: tuple[npt.ArrayLike, ...] = (x, y, p.azimuth_deg, sg.strip, pi, si, j)
    for key, val in zip(COLUMNS, vals):
        cols[key].append(np.broadcast_to(val, j.shape))


def _joined(cols: dict[str, list[np.ndarray]]) -> _Stations:
    return {key: np.concatenate(v) if v else np.zeros(0) for key, v in cols.items()}


def _path(st: _Stations, strip: int) -> np.ndarray:
    """Strip ``strip``'s stations (indices into ``st``) in the order its offset line flies
    them: leg by leg, along each leg."""
    mine = np.flatnonzero(st["strip"] == strip)
    return mine[np.lexsort((st["j"][mine], st["pass"][mine]))]


@dataclass(frozen=True)
class Loop:
    """Where an offset line crosses itself: the crossing, the legs before and after it, and
    the stations flown between the two crossing segments."""

    at: tuple[float, float]
    first: int  # pass index of the leg flown into the loop
    last: int  # pass index of the leg flown out of it
    inside: tuple[tuple[int, int, int], ...]  # (pass, segment, lattice index) of each station


def _first_loop(passes: Sequence[lay.Pass], strip: int) -> Loop | None:
    st = _stations(passes)
    order = _path(st, strip)
    if len(order) < 4:
        return None
    xy = np.column_stack([st["x"][order], st["y"][order]])
    segs = shapely.linestrings(np.stack([xy[:-1], xy[1:]], axis=1))
    a, b = shapely.STRtree(segs).query(segs, predicate="intersects")
    far = b > a + 1
    if not far.any():
        return None
    i = int(a[far].min())
    k = int(b[far][a[far] == i].max())  # the widest loop from the first crossing: all of it goes at once
    at = shapely.intersection(segs[i], segs[k]).centroid
    inside = order[i + 1 : k + 1]
    return Loop(
        at=(float(at.x), float(at.y)),
        first=int(st["pass"][order[i]]),
        last=int(st["pass"][order[k + 1]]),
        inside=tuple((int(st["pass"][n]), int(st["seg"][n]), int(st["j"][n])) for n in inside),
    )


def _untangle(
    passes: list[lay.Pass], strip: int, loop: Loop, half: tuple[float, float], pr: lay.Promise, area: BaseGeometry
) -> list[lay.Pass] | None:
    """The passes with ``loop`` taken out of strip ``strip``'s line, or None where no way
    found keeps every face about it what it kept: the stations in the loop of one leg (the
    one flown into it, or out of it) are kept and the rest dropped, then runs are extended
    (that leg's on this line, any leg's on the other lines) while a face lacks what it had,
    whichever costs fewer images and leaves no other line crossing itself."""
    if loop.first == loop.last:
        return None  # a loop within one leg's piece is not a bend's
    legs = range(min(loop.first, loop.last), max(loop.first, loop.last) + 1)
    strips = sorted({sg.strip for pi in legs for sg in passes[pi].segments})
    ext = _extensions(passes, [(pi, s, after) for pi in legs for s in strips for after in (True, False)])
    inside = np.array(loop.inside)
    st = _stations(passes)
    here = np.isin(_key(st["pass"], st["seg"], st["j"]), _key(*inside.T)) & (st["strip"] == strip)
    radius = 2.0 * math.hypot(*half) + float(np.hypot(st["x"][here] - loop.at[0], st["y"][here] - loop.at[1]).max())
    w = _Window.about(passes, ext, loop.at, radius, half, pr, area)
    if w is None:
        return None
    s = w.strip_index(strip)
    in_loop = np.flatnonzero(
        np.isin(_key(w.st["pass"], w.st["seg"], w.st["j"]), _key(*inside.T)) & (w.strip_of == s) & w.on
    )
    loops_before = {int(t) for t in w.strips if t != strip and _first_loop(passes, int(t)) is not None}
    base_on, base_counts = w.on.copy(), w.counts.copy()
    best: tuple[int, list[lay.Pass]] | None = None
    for owner, after in ((loop.first, True), (loop.last, False)):
        gone = in_loop[w.st["pass"][in_loop] != owner]
        if not w.movable[gone].all():
            continue
        own = w.candidates(s, owner, after)
        others = [w.candidates(t, pi, a) for t in range(len(w.strips)) if t != s for pi in legs for a in (True, False)]
        # the leg's own run on, until the faces keep what they kept; or, a station at a time,
        # the next of whichever run (this line's leg's, or any leg's on the others) helps most
        for greedy in (False, True):
            hooks.checkpoint("the corridor's bends", counts=False)
            w.on, w.counts = base_on.copy(), base_counts.copy()
            w.on[gone] = False
            w.counts = w.trial(s, remove=gone)
            added = w.extend([own, *others]) if greedy else w.extend_run(own)
            if added is None or (best is not None and len(added) - len(gone) >= best[0]):
                continue
            out = w.applied(passes)
            if any(_first_loop(out, int(t)) is not None for t in w.strips if t != strip and int(t) not in loops_before):
                continue
            best = (len(added) - len(gone), out)
    return None if best is None else best[1]


@dataclass(frozen=True)
class _Ends:
    """One line's ways through a bend (each a last station of its run on the leg before and
    a first of its run on the leg after): the stations flown, the line's images in each kept
    face, its path through the bend (m, less a constant, and :data:`IMAGE_BASES` bases an
    image), whether it turns back there, and whether it may be flown so."""

    stations: np.ndarray  # window indices of the stations that move (before's, then after's)
    on: np.ndarray  # ways x stations: which are flown
    counts: np.ndarray  # ways x kept faces
    cost: np.ndarray
    turns: np.ndarray
    ok: np.ndarray
    now: int  # the way the line is flown now


def _shortest(
    passes: list[lay.Pass],
    k: int,
    vertex: tuple[float, float],
    half: tuple[float, float],
    pr: lay.Promise,
    area: BaseGeometry,
) -> list[lay.Pass]:
    """The passes with each offset line's run ends at bend ``k`` moved (up to :data:`MAX_MOVE`
    stations in or out) where that shortens the path through the bend while
    every face about it keeps what it kept, no line crosses itself, and no more lines turn
    back there than did (a line not flown on swinging right round, :data:`TURNAROUND_DEG`);
    an image weighs :data:`IMAGE_BASES` bases of path. A pair of neighbouring lines at a
    time, the pair that shortens it most: where a corner needs one line's runs to overlap
    past their meeting (its forward images), which line turns back there is chosen with the
    others, so that at a right angle it can be the outer line (a short hop back to the next
    leg), and the inner line flies on, rather than the inner line out across the corner and
    back. No line is left flown on with its two photos across the bend closer than a base
    where another way keeps the promise, and the photos a camera may skip (:func:`_skipped`)
    are not counted on."""
    p, q = passes[k], passes[k + 1]
    if abs(_signed(p.azimuth_deg, q.azimuth_deg)) > MAX_SWING_DEG:
        return passes  # a hairpin: the lines turn around there whatever the stations
    common = sorted({sg.strip for sg in p.segments} & {sg.strip for sg in q.segments})
    if not common:
        return passes
    ext = _extensions(passes, [(pi, s, pi == k) for s in common for pi in (k, k + 1)], MAX_MOVE)
    # the faces where the counts may change: those the stations that may move see
    movers = _movers(passes, k, common)
    reach = float(np.hypot(movers["x"] - vertex[0], movers["y"] - vertex[1]).max())
    seen = shapely.union_all(shapely.polygons(footprint_corners(movers["x"], movers["y"], movers["az"], *half)))
    w = _Window.about(passes, ext, vertex, reach + 1.0, half, pr, area, seen)
    if w is None or not w.kept.any():
        return passes
    numbers = sorted({sg.strip for pa in passes for sg in pa.segments})  # every other line flown back
    skipped = np.isin(_key(w.st["pass"], w.st["seg"], w.st["j"]), _skipped(passes, numbers)) & w.on
    ways = [_ways(w, passes, k, s, numbers.index(s) % 2 == 1, skipped) for s in common]
    if any(e is None for e in ways):
        return passes
    lines = [e for e in ways if e is not None]
    pick = [e.now for e in lines]
    budget = int(sum(e.turns[e.now] for e in lines))
    memo: _Memo = {}
    for _ in range(MAX_MOVES):
        hooks.checkpoint("the corridor's bends", counts=False)  # a move at a time
        move = _best_move(lines, pick, budget, pr, memo)
        if move is None:
            break
        for a, i in move:
            pick[a] = i
    if pick == [e.now for e in lines]:
        return passes
    for e, i in zip(lines, pick):
        w.on[e.stations] = e.on[i]
    w.recount()
    if not w.holds(w.counts):
        return passes
    out = w.applied(passes)
    if any(a > b for a, b in zip(_crossings(out, common), _crossings(passes, common))):
        return passes
    return out


def _crossings(passes: Sequence[lay.Pass], strips: Sequence[int]) -> list[int]:
    """How many times each of the offset lines ``strips`` crosses itself."""
    st = _stations(passes)
    out = []
    for strip in strips:
        order = _path(st, strip)
        if len(order) < 4:
            out.append(0)
            continue
        xy = np.column_stack([st["x"][order], st["y"][order]])
        segs = shapely.linestrings(np.stack([xy[:-1], xy[1:]], axis=1))
        a, b = shapely.STRtree(segs).query(segs, predicate="intersects")
        out.append(int((b > a + 1).sum()))
    return out


def _skipped(passes: Sequence[lay.Pass], numbers: Sequence[int]) -> np.ndarray:
    """The stations (:func:`_key`) a camera held to its trigger interval may skip: each
    second, in the order flown (``numbers``: the offset lines, every other one flown back),
    of two consecutive stations of an offset line flown on across a bend closer than a base."""
    st = _stations(passes)
    order = np.lexsort((st["j"], st["pass"], st["strip"]))
    strip, pi = st["strip"][order], st["pass"][order].astype(int)
    bend = np.flatnonzero((strip[1:] == strip[:-1]) & (pi[1:] != pi[:-1]))  # a pair across a bend
    a, b = order[bend], order[bend + 1]
    gap = np.hypot(st["x"][b] - st["x"][a], st["y"][b] - st["y"][a])
    bases = np.array([pa.base for pa in passes])
    close = gap < np.minimum(bases[pi[bend]], bases[pi[bend + 1]]) - JOIN_TOL
    a, b = a[close], b[close]
    xy = np.column_stack([st["x"], st["y"]])
    on = _flown_on(swing(xy[a], xy[b], st["az"][a], st["az"][b]), st["az"][a], st["az"][b])
    later = np.where(np.isin(st["strip"][a], list(numbers[1::2])), a, b)[on]  # every other line flown back
    return _key(st["pass"][later], st["seg"][later], st["j"][later])


def _movers(passes: Sequence[lay.Pass], k: int, strips: Sequence[int]) -> _Stations:
    """The stations that may move at bend ``k`` (flown or not): those within :data:`MAX_MOVE`
    stations of each line's run's end on leg ``k`` and of its start on leg ``k + 1``, either
    way."""
    cols: dict[str, list[np.ndarray]] = {key: [] for key in COLUMNS}
    for s in strips:
        for pi, last in ((k, True), (k + 1, False)):
            p = passes[pi]
            si = _end_segment(p, s, last)
            assert si is not None
            sg = p.segments[si]
            end = sg.runs[-1][1] if last else sg.runs[0][0]
            _add(cols, p, pi, si, sg, end + np.arange(-MAX_MOVE, MAX_MOVE + 1))
    return _joined(cols)


def _ways(w: _Window, passes: Sequence[lay.Pass], k: int, strip: int, back: bool, skipped: np.ndarray) -> _Ends | None:
    """Strip ``strip``'s ways through bend ``k`` in window ``w``, its line flown from leg
    ``k + 1`` to leg ``k`` (``back``, as :func:`.sequence.sequence_corridor` flies every other
    line) or on (None: its stations there do not all lie within the window's reach); its
    images counted without the photos a camera may skip (``skipped``, :func:`_skipped`)."""
    s = w.strip_index(strip)
    p, q = passes[k], passes[k + 1]
    sides = []
    for pi, last in ((k, True), (k + 1, False)):
        pa = passes[pi]
        si = _end_segment(pa, strip, last)
        assert si is not None
        sg = pa.segments[si]
        end = sg.runs[-1][1] if last else sg.runs[0][0]
        j = w.st["j"]
        lo, hi = (
            (max(end - MAX_MOVE, sg.runs[0][0]), end + MAX_MOVE)
            if last
            else (end - MAX_MOVE, min(end + MAX_MOVE, sg.runs[-1][1]))
        )
        mine = np.flatnonzero((w.st["pass"] == pi) & (w.st["seg"] == si) & (w.strip_of == s) & (j >= lo) & (j <= hi))
        mine = mine[np.argsort(j[mine])]
        if not w.movable[mine].all() or not (j[mine] == end).any():
            return None
        ends = mine[w.on[mine] | (j[mine] > end if last else j[mine] < end)]  # a way's end station: flown, or added
        jm, je = j[mine], j[ends]
        # ways x stations: the stations up to (from) the end, those flown now or added past it
        lit = w.on[mine] | ((jm > end) if last else (jm < end))
        on = (jm[None, :] <= je[:, None]) if last else (jm[None, :] >= je[:, None])
        sides.append((mine, ends, on & lit[None, :], int(np.flatnonzero(je == end)[0])))
    (m0, e0, on0, now0), (m1, e1, on1, now1) = sides
    n0, n1 = len(e0), len(e1)
    kept = w.kept
    member = w.member[:, kept].astype(np.int32)
    fixed = w.on & (w.strip_of == s) & ~skipped
    fixed[m0] = fixed[m1] = False
    base = member[fixed].sum(axis=0)
    c0, c1 = on0.astype(np.int32) @ member[m0], on1.astype(np.int32) @ member[m1]
    counts = base + c0[:, None, :] + c1[None, :, :]  # ways of leg k x ways of leg k + 1 x faces
    on = np.concatenate([np.repeat(on0, n1, axis=0), np.tile(on1, (n0, 1))], axis=1)
    # the path through the bend: along leg k to its run's end, the chord, along leg k + 1
    u0, u1 = p.x0 + w.st["j"][e0] * p.base, q.x0 + w.st["j"][e1] * q.base
    x, y = w.st["x"], w.st["y"]
    chord = np.hypot(x[e0][:, None] - x[e1][None, :], y[e0][:, None] - y[e1][None, :])
    images = on0.sum(axis=1)[:, None] + on1.sum(axis=1)[None, :]
    cost = (u0[:, None] - u1[None, :] + chord + IMAGE_BASES * w.pr.base * images).ravel()
    h0, h1 = p.azimuth_deg, q.azimuth_deg
    xy = np.column_stack([x, y])
    swung = swing(xy[e0][:, None, :], xy[e1][None, :, :], h0, h1).ravel()
    turns = ~_flown_on(swung, h0, h1)
    ok = ~turns | (swung >= TURNAROUND_DEG)  # a line not flown on turns right round (a new flight line)
    # a line flown on takes its photos across the bend no closer than along its runs: they are
    # flown at a speed that lets the camera take one a base (its trigger interval) apart, and
    # the camera may skip the second of two closer (Litchi restarts its distance interval at
    # each waypoint, a photo at once): not counted, and no such way taken but the one flown now
    close = ~turns.reshape(n0, n1) & (chord < min(p.base, q.base) - JOIN_TOL)
    later = member[e0][:, None, :] if back else member[e1][None, :, :]
    counts = (counts - np.where(close[:, :, None], later, 0)).reshape(n0 * n1, -1)
    ok &= ~close.ravel()
    si, ti = _end_segment(p, strip, True), _end_segment(q, strip, False)
    assert si is not None and ti is not None
    at = meeting(p, p.segments[si].v, q, q.segments[ti].v)
    if at is not None:  # both runs on past their meeting: the line crosses itself there
        past0, past1 = np.maximum(0.0, u0 - at[0]), np.maximum(0.0, at[1] - u1)
        ok &= ((past0[:, None] <= JOIN_TOL) | (past1[None, :] <= JOIN_TOL)).ravel()
        second = np.broadcast_to(past0[:, None] if back else past1[None, :], (n0, n1)).ravel()
        first = np.broadcast_to(past1[None, :] if back else past0[:, None], (n0, n1)).ravel()
        cost = cost + SECOND_PAST_M * np.where(turns, first, second)
    now = now0 * n1 + now1
    if close.ravel()[now]:  # flown so now: any way it may be flown is shorter
        cost[now] += UNFLOWN_M
    ok[now] = True
    return _Ends(np.concatenate([m0, m1]), on, counts, cost, turns, ok, now)


#: The best ways of a pair of neighbouring lines found with the others' ways, by (the pair's
#: first line, the others' ways): (its way, the next line's, their cost), None: none.
_Memo = dict[tuple[int, tuple[int, ...]], tuple[int, int, float] | None]


def _best_move(
    lines: Sequence[_Ends], pick: list[int], budget: int, pr: lay.Promise, memo: _Memo
) -> list[tuple[int, int]] | None:
    """The new ways of a pair of neighbouring lines (or of the one line) that shorten the path
    through the bend most, the others flown as ``pick`` has them, while every kept face keeps
    the promise and no more than ``budget`` lines turn back; None where none does. A pair's
    best ways depend only on the others' ways: found once for each (``memo``)."""
    best: tuple[float, list[tuple[int, int]]] | None = None
    for a in range(max(1, len(lines) - 1)):
        b = a + 1
        others = tuple(t for t in range(len(lines)) if t not in (a, b))
        key = (a, tuple(pick[t] for t in others))
        if key not in memo:
            memo[key] = _best_pair(lines, a, others, pick, budget, pr)
        found = memo[key]
        if found is None:
            continue
        i, j, total = found
        gain = float(lines[a].cost[pick[a]] + (lines[b].cost[pick[b]] if b < len(lines) else 0.0) - total)
        if gain > SHORTER_M and (best is None or gain > best[0]):
            best = (gain, [(a, i), (b, j)] if b < len(lines) else [(a, i)])
    return None if best is None else best[1]


def _best_pair(
    lines: Sequence[_Ends], a: int, others: tuple[int, ...], pick: list[int], budget: int, pr: lay.Promise
) -> tuple[int, int, float] | None:
    """The ways of lines ``a`` and ``a + 1`` (none where it is the last: one way, no images)
    that cost least with the lines ``others`` flown as ``pick`` has them, every kept face
    keeping the promise and no more than ``budget`` lines turning back: (a's way, the next
    line's, their cost), None where none does. Counted only on the faces the others leave
    short, over the ways each line may be flown."""
    la = lines[a]
    faces = la.counts.shape[1]
    if a + 1 < len(lines):
        lb = lines[a + 1]
        cb_all, cost_b, turns_b, ok_b = lb.counts, lb.cost, lb.turns, lb.ok
    else:
        cb_all, cost_b = np.zeros((1, faces), dtype=np.int32), np.zeros(1)
        turns_b, ok_b = np.zeros(1, dtype=bool), np.ones(1, dtype=bool)
    c = np.array([lines[t].counts[pick[t]] for t in others]).reshape(len(others), faces)
    fwd, sides = c.max(axis=0, initial=0), (c > 0).sum(axis=0)
    turns = sum(int(lines[t].turns[pick[t]]) for t in others)
    short = (fwd < pr.forward) | (sides < pr.side)  # the faces the others leave short
    fwd, sides = fwd[short], sides[short]
    rows = np.flatnonzero(la.ok & (turns + la.turns <= budget))
    cols = np.flatnonzero(ok_b & (turns + turns_b <= budget))
    ca, cb = la.counts[rows][:, short], cb_all[cols][:, short]
    seen = sides + (ca > 0)
    fine = ~(seen < pr.side - 1).any(axis=1)  # a way that leaves a face two strips short: none
    rows, ca, seen = rows[fine], ca[fine], seen[fine]
    if not len(rows) or not len(cols):
        return None
    # ways of a x faces: where line b must give the forward images, and be one of the strips
    short_fwd = np.maximum(ca, fwd) < pr.forward
    lacks = short_fwd.astype(np.float32) @ (cb < pr.forward).T.astype(np.float32)
    lacks += (seen < pr.side).astype(np.float32) @ (cb == 0).T.astype(np.float32)
    feas = (lacks == 0) & (turns + la.turns[rows][:, None].astype(int) + turns_b[cols][None, :].astype(int) <= budget)
    if not feas.any():
        return None
    total = np.where(feas, la.cost[rows][:, None] + cost_b[cols][None, :], np.inf)
    i, j = (int(n) for n in np.unravel_index(np.argmin(total), total.shape))
    return int(rows[i]), int(cols[j]), float(total[i, j])


def _drop_ends(
    passes: list[lay.Pass],
    k: int,
    vertex: tuple[float, float],
    half: tuple[float, float],
    pr: lay.Promise,
    area: BaseGeometry,
) -> list[lay.Pass]:
    """The passes without the stations about bend ``k`` that neither leg needs: each strip's
    dropped from the bend outwards, alternately from each leg, while every face keeps what it
    kept and the offset line still does not cross itself."""
    w = _Window.about(passes, None, vertex, 2.0 * math.hypot(*half), half, pr, area)
    if w is None:
        return passes
    for s, strip in enumerate(w.strips):
        hooks.checkpoint("the corridor's bends", counts=False)  # a strip at a time
        before = w.on.copy()
        ends = [w.ends(s, k, True), w.ends(s, k + 1, False)]
        stopped = [False, False]
        for step in range(MAX_DROP):
            for side in (0, 1):
                if stopped[side] or step >= len(ends[side]):
                    stopped[side] = True
                    continue
                n = ends[side][step]
                trial = w.trial(s, remove=[n])
                if w.holds(trial) and w.more_than_one_left(n):
                    w.counts, w.on[n] = trial, False
                else:
                    stopped[side] = True
        if (before != w.on).any() and _first_loop(w.applied(passes), int(strip)) is not None:
            w.on = before  # a shortcut across the bend that crosses the line: keep the stations
            w.recount()
    return w.applied(passes)


def _key(p: npt.ArrayLike, s: npt.ArrayLike, j: npt.ArrayLike) -> np.ndarray:
    key: np.ndarray = (np.asarray(p, dtype=np.int64) * 4096 + np.asarray(s, dtype=np.int64)) * 1_000_003 + np.asarray(j)
    return key


def _extensions(passes: Sequence[lay.Pass], ends: Iterable[tuple[int, int, bool]], n: int = MAX_EXTEND) -> _Stations:
    """Stations that could be added: for each (pass, strip, after), ``n`` lattice
    stations beyond the strip's last station on the pass (after) or before its first."""
    cols: dict[str, list[np.ndarray]] = {key: [] for key in COLUMNS}
    for pi, strip, after in ends:
        p = passes[pi]
        mine = [si for si, sg in enumerate(p.segments) if sg.strip == strip]
        if not mine:
            continue
        si = max(mine, key=lambda i: p.segments[i].u0) if after else min(mine, key=lambda i: p.segments[i].u0)
        sg = p.segments[si]
        step = np.arange(1, n + 1)
        _add(cols, p, pi, si, sg, sg.runs[-1][1] + step if after else sg.runs[0][0] - step)
    return _joined(cols)


class _Window:
    """The stations about a point (those flown and those that could be added), the faces
    their footprints' outlines cut the window into, and each strip's images in each face."""

    def __init__(self, st: _Stations, on: np.ndarray, movable: np.ndarray, member: np.ndarray, pr: lay.Promise) -> None:
        self.st, self.on, self.movable, self.member, self.pr = st, on, movable, member, pr
        self.extra = ~on  # the stations that could be added (none flown yet)
        self.strips, self.strip_of = np.unique(st["strip"], return_inverse=True)
        self.recount()
        self.kept = _keeps(self.counts, pr)  # what the legs' own layouts keep: kept to the end

    @classmethod
    def about(
        cls,
        passes: Sequence[lay.Pass],
        ext: _Stations | None,
        centre: tuple[float, float],
        movable_r: float,
        half: tuple[float, float],
        pr: lay.Promise,
        area: BaseGeometry,
        region: BaseGeometry | None = None,
    ) -> _Window | None:
        """The window about ``centre``: the stations within ``movable_r`` of it may change, the
        faces are those within the footprints' reach of them (and within ``region``)."""
        st = _stations(passes)
        n_on = len(st["x"])
        if ext is not None and len(ext["x"]):
            st = {key: np.concatenate([st[key], ext[key]]) for key in COLUMNS}
        diag = math.hypot(*half)
        dist = np.hypot(st["x"] - centre[0], st["y"] - centre[1])
        near = np.flatnonzero(dist <= movable_r + 3 * diag)  # every footprint that reaches the window
        if not len(near):
            return None
        window = shapely.intersection(area, shapely.Point(*centre).buffer(movable_r + 2 * diag, quad_segs=32))
        if region is not None:
            window = shapely.intersection(window, region)
        fps = shapely.polygons(footprint_corners(st["x"][near], st["y"][near], st["az"][near], *half))
        # noded on a millimetre grid: footprints edge to edge or corner to corner otherwise leave
        # slivers and self-touching rings that the polygonizer drops with the face beside them
        # (each outline cut first to a metre about the window: the faces outside it are none of
        # its, and an outline cut there still crosses its edge, noded with it)
        reaching = shapely.get_exterior_ring(fps[shapely.intersects(fps, window)])
        cut = shapely.intersection(reaching, shapely.buffer(window, 1.0, quad_segs=2))
        rings = shapely.set_precision(np.concatenate([cut, [shapely.boundary(window)]]), 1e-3)
        hooks.checkpoint("the corridor's bends", counts=False)
        lines = shapely.union_all(rings)
        hooks.checkpoint("the corridor's bends", counts=False)
        polys, _, _, invalid = shapely.polygonize_full(shapely.get_parts(lines))
        faces = shapely.get_parts(polys)
        hooks.checkpoint("the corridor's bends", counts=False)
        if not shapely.is_empty(invalid):  # a face whose ring touches itself (footprints corner to corner)
            rings = [shapely.Polygon(shapely.get_coordinates(r)) for r in shapely.get_parts(invalid)]
            mended = shapely.make_valid(np.array(rings, dtype=object))
            parts = shapely.get_parts(shapely.get_parts(mended))
            faces = np.concatenate([faces, parts[shapely.get_type_id(parts) == 3]])
        # the slivers the margin opens between consecutive footprints of a strip (2 tol wide:
        # the legs' layouts keep their images at the footprints' full size) are not ground
        faces = faces[shapely.area(faces) > SLIVER_TOLS * pr.tol * 0.5 * shapely.length(faces)]
        hooks.checkpoint("the corridor's bends", counts=False)
        if not len(faces):
            return None
        pts = shapely.get_coordinates(shapely.point_on_surface(faces))
        pts = pts[shapely.contains_xy(window, pts[:, 0], pts[:, 1])]
        hooks.checkpoint("the corridor's bends", counts=False)
        member = _inside(st["x"][near], st["y"][near], st["az"][near], half, pts)  # stations x faces
        on = near < n_on
        return cls({key: v[near] for key, v in st.items()}, on, dist[near] <= movable_r, member, pr)

    def recount(self) -> None:
        self.counts = np.zeros((len(self.strips), self.member.shape[1]), dtype=np.int32)
        np.add.at(self.counts, self.strip_of[self.on], self.member[self.on].astype(np.int32))

    def strip_index(self, strip: int) -> int:
        return int(np.searchsorted(self.strips, strip))

    def holds(self, counts: np.ndarray) -> bool:
        return bool((~self.kept | _keeps(counts, self.pr)).all())

    def trial(self, s: int, add: Iterable[int] = (), remove: Iterable[int] = ()) -> np.ndarray:
        c = self.counts.copy()
        for n in add:
            c[s] += self.member[n]
        for n in remove:
            c[s] -= self.member[n]
        return c

    def _mine(self, s: int, pi: int, on: bool) -> np.ndarray:
        """Strip ``s``'s stations of pass ``pi`` within reach: flown (on), or those that could
        extend its runs and are not yet added."""
        which = self.on if on else self.extra & ~self.on
        return np.flatnonzero((self.st["pass"] == pi) & (self.strip_of == s) & which & self.movable)

    def ends(self, s: int, pi: int, from_last: bool) -> np.ndarray:
        """Strip ``s``'s stations of pass ``pi`` within reach, from its last (or first) on."""
        mine = self._mine(s, pi, True)
        order = np.argsort(self.st["j"][mine])
        return mine[order[::-1] if from_last else order]

    def candidates(self, s: int, pi: int, after: bool) -> np.ndarray:
        """The stations that could extend strip ``s`` on pass ``pi``, outwards."""
        mine = self._mine(s, pi, False)
        order = np.argsort(self.st["j"][mine])
        return mine[order if after else order[::-1]]

    def deficit(self, counts: np.ndarray) -> tuple[int, int]:
        """How far the faces kept before are from keeping the promise now: the forward images
        their best strip lacks and the strips; then the images every strip lacks (so that a
        station on a strip not yet the best counts too)."""
        k = self.kept
        c = counts[:, k]
        short_fwd = np.maximum(0, self.pr.forward - c.max(axis=0))
        short_side = np.maximum(0, self.pr.side - (c > 0).sum(axis=0))
        failing = (short_fwd > 0) | (short_side > 0)
        return int(short_fwd.sum() + short_side.sum()), int(np.maximum(0, self.pr.forward - c[:, failing]).sum())

    def extend_run(self, front: np.ndarray) -> list[int] | None:
        """Stations of one run's extension added, outwards, until the faces keep what they
        kept; None where all of them do not."""
        for m, n in enumerate(front):
            if self.deficit(self.counts)[0] == 0:
                return [int(i) for i in front[:m]]
            self.counts[self.strip_of[n]] += self.member[n]
            self.on[n] = True
        return [int(i) for i in front] if self.deficit(self.counts)[0] == 0 else None

    def extend(self, fronts: list[np.ndarray]) -> list[int] | None:
        """Stations added, each the next of one front (a run's extension, outwards), the one
        that brings the faces nearest what they kept first, until they keep it; None where
        no front brings them nearer."""
        pos = [0] * len(fronts)
        added: list[int] = []
        need = self.deficit(self.counts)
        while need[0] > 0:
            hooks.checkpoint("the corridor's bends", counts=False)  # a station added at a time
            best = None
            for f, front in enumerate(fronts):
                if pos[f] >= len(front):
                    continue
                n = int(front[pos[f]])
                trial = self.counts.copy()
                trial[self.strip_of[n]] += self.member[n]
                d = self.deficit(trial)
                if d < need and (best is None or d < best[0]):
                    best = (d, f, n, trial)
            if best is None:
                return None
            need, f, n, self.counts = best
            pos[f] += 1
            self.on[n] = True
            added.append(n)
        return added

    def more_than_one_left(self, n: int) -> bool:
        """Whether station ``n``'s segment keeps a station without it (in this window)."""
        same = (self.st["pass"] == self.st["pass"][n]) & (self.st["seg"] == self.st["seg"][n])
        return int((same & self.on).sum()) > 1

    def applied(self, passes: Sequence[lay.Pass]) -> list[lay.Pass]:
        """The passes with this window's stations as they now are."""
        out = list(passes)
        for pi in unique_sorted(self.st["pass"]).astype(int):
            out[pi] = self._rebuilt(passes[pi], pi)
        return out

    def _rebuilt(self, p: lay.Pass, pi: int) -> lay.Pass:
        st = self.st
        runs: dict[int, list[tuple[int, int]]] = {}
        for si, sg in enumerate(p.segments):
            here = (st["pass"] == pi) & (st["seg"] == si)
            if not here.any():
                continue
            j = set(np.concatenate([np.arange(a, e + 1) for a, e in sg.runs]).tolist())
            j -= set(st["j"][here & ~self.on].astype(int).tolist())
            j |= set(st["j"][here & self.on].astype(int).tolist())
            ordered = np.array(sorted(j), dtype=int)
            cut = np.flatnonzero(np.diff(ordered) > 1) + 1
            runs[si] = [(int(r[0]), int(r[-1])) for r in np.split(ordered, cut)] if len(ordered) else []
        return with_runs(p, runs)


def _inside(x: np.ndarray, y: np.ndarray, az: np.ndarray, half: tuple[float, float], pts: np.ndarray) -> np.ndarray:
    """Which of the points ``pts`` (n x 2) lie inside each station's footprint (the
    rectangles of :func:`.model.footprint_corners`): stations x points, a chunk of stations
    at a time."""
    out = np.zeros((len(x), len(pts)), dtype=bool)
    a = np.radians(az)
    s, c = np.sin(a), np.cos(a)
    for lo in range(0, len(x), COVERAGE_CHUNK):
        n = slice(lo, lo + COVERAGE_CHUNK)
        dx, dy = pts[None, :, 0] - x[n, None], pts[None, :, 1] - y[n, None]
        u = dx * s[n, None] + dy * c[n, None]  # along (s, c), across (-c, s)
        v = dy * s[n, None] - dx * c[n, None]
        out[n] = (np.abs(u) < half[0]) & (np.abs(v) < half[1])
    return out


def _keeps(counts: np.ndarray, pr: lay.Promise) -> np.ndarray:
    """Which faces keep the promise (``counts``: each strip's images of each face)."""
    return keeps(counts.max(axis=0, initial=0), (counts >= 1).sum(axis=0), (pr.forward, pr.side))


def corridor_coverage(plan: Shots, pr: lay.Promise, max_cells: int = 4_000_000) -> Counted:
    """The promise of a corridor counted with every photo, a strip being its offset line on
    any leg: at the centres of a grid of cells over the corridor (as :func:`.plan.coverage`
    counts, an eighth of the smaller of base and spacing apart), each photo's footprint turned
    with its leg. Returns (figures, gaps as a UTM geometry or None)."""
    from ..promise import PromiseCount
    from ..results import Counted, Coverage
    from .coverage import coverage_record

    st = plan.stations
    area = plan.area.utm
    x0, y0, x1, y1 = area.bounds
    g = plan.figures
    cell = max(min(float(g.base_m), float(g.line_spacing_m)) / 8.0, math.sqrt((x1 - x0) * (y1 - y0) / max_cells))
    nx, ny = max(1, int(math.ceil((x1 - x0) / cell))), max(1, int(math.ceil((y1 - y0) / cell)))
    gx, gy = x0 + (np.arange(nx) + 0.5) * cell, y0 + (np.arange(ny) + 0.5) * cell
    inside = shapely.contains_xy(area, gx[None, :], gy[:, None])
    hu, hv = plan.footprint_half_sizes()
    k = plan.area.scale_factor
    ha, hc = np.asarray(hu, dtype=float) * k, np.asarray(hv, dtype=float) * k
    strips, strip_of = np.unique(np.asarray(st.strip), return_inverse=True)
    counts = np.zeros((len(strips), ny + 1, nx + 1), dtype=np.int32)  # the last row and column: off the grid
    # every station's square of cells about it, a chunk of stations at a time
    w = int(math.ceil(2.0 * float(np.hypot(ha, hc).max()) / cell)) + 2
    a = np.radians(np.asarray(st.grid_heading_deg, dtype=float))
    for lo in range(0, len(st), COVERAGE_CHUNK):
        hooks.checkpoint("coverage", counts=False)  # a chunk of stations at a time
        n = slice(lo, lo + COVERAGE_CHUNK)
        r = np.hypot(ha[n], hc[n])
        cols = np.floor((st.x[n] - r - x0) / cell).astype(int)[:, None] + np.arange(w)
        rows = np.floor((st.y[n] - r - y0) / cell).astype(int)[:, None] + np.arange(w)
        dx = (x0 + (cols + 0.5) * cell - st.x[n, None])[:, None, :]
        dy = (y0 + (rows + 0.5) * cell - st.y[n, None])[:, :, None]
        sa, ca = np.sin(a[n])[:, None, None], np.cos(a[n])[:, None, None]
        u, v = dx * sa + dy * ca, -dx * ca + dy * sa  # along the photo's strip, and across it
        hit = (np.abs(u) <= ha[n, None, None]) & (np.abs(v) <= hc[n, None, None])
        ok = (cols >= 0)[:, None, :] & (cols < nx)[:, None, :] & (rows >= 0)[:, :, None] & (rows < ny)[:, :, None]
        hit &= ok
        which, ri, ci = np.nonzero(hit)
        np.add.at(counts, (strip_of[n][which], rows[which, ri], cols[which, ci]), 1)
    if not inside.any():
        return Counted(Coverage(promised=0.0, cell_m=cell))
    count = PromiseCount(inside, (pr.forward, pr.side))  # the legs as one pass
    for of_strip in counts[:, :ny, :nx]:
        count.strip(of_strip)
    count.end_pass()
    gaps = count.gaps(x0, y0, cell, area)
    return Counted(coverage_record(count, pr, cell, gaps), gaps)
