"""A corridor's bends: each offset line's legs share the stations about the bend.

Each leg's runs keep the promise on the leg's own share, so both reach past the bend's
bisector as far as their own forward images need: an offset line's two pieces then cross,
and the line would loop back through the crossing where one leg hands over to the next.
Counted with every leg's photos (a strip is its offset line on any leg), the loop is taken
out: one leg's stations past the crossing are dropped and the other's run extended until every
piece of the corridor about it keeps what it kept, whichever costs fewer images, so each
offset line is flown without crossing itself. Then the stations at the two ends of each bend
that the promise no longer needs are dropped, the nearest the bend first, alternately from
each leg. The count is exact: the footprints' outlines cut a window about the bend into faces,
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
#: Faces thinner than this many of the promise's margins are slivers, not ground.
SLIVER_TOLS = 4
#: Stations whose footprints the corridor's coverage rasterises at once.
COVERAGE_CHUNK = 200

COLUMNS = ("x", "y", "az", "strip", "pass", "seg", "j")


def prune_joints(passes: list[lay.Pass], legs: Sequence[Leg], pr: lay.Promise, area: BaseGeometry) -> list[lay.Pass]:
    """The passes (one a leg, in order) with each offset line's loops about the bends taken
    out and the stations about each bend that the promise, counted with every leg's photos,
    does not need."""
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
    bend = abs(_signed(h0, h1))
    if bend > MAX_SWING_DEG:
        return False
    d = np.subtract(q, p)
    if math.hypot(*d) < 0.5:
        return True
    hc = math.degrees(math.atan2(d[0], d[1]))
    swing = abs(_signed(h0, hc)) + abs(_signed(hc, h1))
    return swing <= max(bend, min(bend + 2.0 * JOIN_SLACK_DEG, MAX_SWING_DEG)) + 1e-6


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
    """Every station as arrays: x, y, grid azimuth, strip, pass, segment, lattice index."""
    cols: dict[str, list[np.ndarray]] = {key: [] for key in COLUMNS}
    for pi, p in enumerate(passes):
        for si, sg in enumerate(p.segments):
            _add(cols, p, pi, si, sg, np.concatenate([np.arange(a, b + 1) for a, b in sg.runs]))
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


def _extensions(passes: Sequence[lay.Pass], ends: Iterable[tuple[int, int, bool]]) -> _Stations:
    """Stations that could be added: for each (pass, strip, after), MAX_EXTEND lattice
    stations beyond the strip's last station on the pass (after) or before its first."""
    cols: dict[str, list[np.ndarray]] = {key: [] for key in COLUMNS}
    for pi, strip, after in ends:
        p = passes[pi]
        mine = [si for si, sg in enumerate(p.segments) if sg.strip == strip]
        if not mine:
            continue
        si = max(mine, key=lambda i: p.segments[i].u0) if after else min(mine, key=lambda i: p.segments[i].u0)
        sg = p.segments[si]
        step = np.arange(1, MAX_EXTEND + 1)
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
    ) -> _Window | None:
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
        fps = shapely.polygons(footprint_corners(st["x"][near], st["y"][near], st["az"][near], *half))
        # noded on a millimetre grid: footprints edge to edge or corner to corner otherwise leave
        # slivers and self-touching rings that the polygonizer drops with the face beside them
        rings = shapely.set_precision(
            np.concatenate([shapely.get_exterior_ring(fps), [shapely.boundary(window)]]), 1e-3
        )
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
        member = np.array([shapely.contains_xy(f, pts[:, 0], pts[:, 1]) for f in fps])  # stations x faces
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
