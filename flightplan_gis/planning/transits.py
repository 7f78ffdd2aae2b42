"""Transits that keep out of no-fly zones: the shortest path around the zones' corners."""

from __future__ import annotations

import contextlib
import heapq
from collections.abc import Sequence
from typing import TypeVar

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry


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
            for ring in shapely.get_rings(shapely.get_parts(grown)):
                # the holes' corners too: a zone around the free ground (all but the area) is
                # flown round on the inside of its hole
                nodes.extend(shapely.get_coordinates(ring)[:-1].tolist())
            self.nodes = np.asarray(nodes, dtype=float)
        self._seen: dict[int, np.ndarray] = {}  # node -> which nodes it sees, found once a router
        # the searches' answers, kept: a plan's orders ask the same hops again and again
        self._from: dict[tuple[float, float], np.ndarray] = {}  # start -> its corners' distances
        self._ways: dict[tuple[float, float, float, float], float] = {}  # (start, end) -> length

    def _node_sight(self, k: int) -> np.ndarray:
        """Which corners the corner ``k`` sees (one vectorised test, kept for every search)."""
        row = self._seen.get(k)
        if row is None:
            nx, ny = self.nodes[k]
            row = self._sight_from((float(nx), float(ny)), self.nodes)
            self._seen[k] = row
        return row

    def _sight_from(self, p: Sequence[float], xy: np.ndarray) -> np.ndarray:
        """Whether the straight line from ``p`` to each point ``xy`` stays out of the zones."""
        if self.zone is None or not len(xy):
            return np.ones(len(xy), dtype=bool)
        seen: np.ndarray = ~shapely.intersects(self.core, _segments(p, xy[:, 0], xy[:, 1]))
        return seen

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether the straight line from each point ``a`` ((k, 2)) to the one beside it in
        ``b`` meets the zones (one vectorised test)."""
        if self.zone is None or not len(a):
            return np.zeros(len(a), dtype=bool)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        out: np.ndarray = shapely.intersects(self.core, lines)
        return out

    def _clear(self, p: Sequence[float], q: Sequence[float]) -> bool:
        if self.zone is None:
            return True
        return not self.core.intersects(LineString([p, q]))

    def lengths_from(self, p: Sequence[float], xs: ArrayLike, ys: ArrayLike) -> np.ndarray:
        """The shortest path lengths from ``p`` to every point (xs, ys) around the zones, as
        :meth:`path` flies them: a straight line where it is clear, else through the zones'
        corners (one shortest-path search from ``p``, then one vectorised visibility test a
        corner for the points whose straight line is blocked)."""
        xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
        d = np.hypot(xs - p[0], ys - p[1])
        if self.zone is None or not len(xs):
            return d
        if len(xs) == 1:  # one hop, as the orders ask them: its length kept
            key = (float(p[0]), float(p[1]), float(xs[0]), float(ys[0]))
            way = self._ways.get(key)
            if way is None:
                way = float(self._lengths_from(p, xs, ys, d)[0])
                _kept(self._ways, key, way)
            return np.array([way])
        return self._lengths_from(p, xs, ys, d)

    def _lengths_from(self, p: Sequence[float], xs: np.ndarray, ys: np.ndarray, d: np.ndarray) -> np.ndarray:
        blocked = shapely.intersects(self.core, _segments((float(p[0]), float(p[1])), xs, ys))
        if not blocked.any():
            return d
        node_d = self._node_distances((float(p[0]), float(p[1])))
        bi = np.flatnonzero(blocked)
        qx, qy = xs[bi], ys[bi]
        best = np.full(len(bi), np.inf)
        # the nearest corners first: a corner's sight is tested only to the points it would
        # bring nearer than the best way found
        reached = np.flatnonzero(np.isfinite(node_d))
        for k in reached[np.argsort(node_d[reached], kind="stable")].tolist():
            nx, ny = self.nodes[k]
            cand = node_d[k] + np.hypot(qx - nx, qy - ny)
            nearer = np.flatnonzero(cand < best)
            if not nearer.size:
                continue
            clear = ~shapely.intersects(self.core, _segments((nx, ny), qx[nearer], qy[nearer]))
            best[nearer[clear]] = cand[nearer[clear]]
        d[bi] = np.where(np.isfinite(best), best, d[bi])  # no way around: the straight line, as path()
        return d

    def _search(self, pts: Sequence[Sequence[float]], stop: int | None = None) -> tuple[np.ndarray, dict[int, int]]:
        """Dijkstra from ``pts[0]`` over the visibility graph of ``pts`` (the start, maybe a
        goal, then the zones' corners): each point's shortest distance (inf: unreachable) and
        its predecessor; stops early once ``stop`` is settled. What the start and the goal see
        is tested once a search, what the corners see once a router."""
        xy = np.asarray(pts, dtype=float)
        extra = len(pts) - len(self.nodes)  # the start, and the goal where there is one
        sight = [self._sight_from((xy[e, 0], xy[e, 1]), xy) for e in range(extra)]
        dist = np.full(len(pts), np.inf)
        dist[0] = 0.0
        prev: dict[int, int] = {}
        heap = [(0.0, 0)]
        done = np.zeros(len(pts), dtype=bool)
        while heap:
            d, i = heapq.heappop(heap)
            if done[i]:
                continue
            done[i] = True
            if i == stop:
                break
            cand = np.flatnonzero(~done)
            nd = d + np.hypot(xy[cand, 0] - xy[i, 0], xy[cand, 1] - xy[i, 1])
            nearer = nd < dist[cand]
            cand, nd = cand[nearer], nd[nearer]
            if not cand.size:
                continue
            if i < extra:
                row = sight[i]
            else:  # a corner: what it sees of the corners, and whether the start and goal see it
                row = np.concatenate([[sight[e][i] for e in range(extra)], self._node_sight(i - extra)])
            clear = row[cand]
            for j, v in zip(cand[clear].tolist(), nd[clear].tolist()):
                dist[j] = v
                prev[j] = i
                heapq.heappush(heap, (v, j))
        return dist, prev

    def _node_distances(self, p: tuple[float, float]) -> np.ndarray:
        """Shortest path lengths from ``p`` to each routing corner (inf where none reaches),
        kept for the next ask from ``p``."""
        got = self._from.get(p)
        if got is None:
            got = self._search([p] + [tuple(n) for n in self.nodes])[0][1:]
            got.flags.writeable = False  # kept for every later ask: no caller may change it
            _kept(self._from, p, got, max(16, KEPT_DISTANCES // max(1, len(self.nodes))))
        return got

    def path(self, p: Sequence[float], q: Sequence[float]) -> list[tuple[float, float]]:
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


#: The most hops' lengths a router keeps, and corner distances (of its searches' starts, each
#: a distance a corner); past them they are let go, the oldest first.
KEPT = 50_000
KEPT_DISTANCES = 2_000_000

_K = TypeVar("_K")
_V = TypeVar("_V")


def _kept(store: dict[_K, _V], key: _K, value: _V, most: int | None = None) -> None:
    """``store[key] = value``, the oldest let go where it holds ``most`` (:data:`KEPT`)."""
    if len(store) >= (KEPT if most is None else most):
        with contextlib.suppress(StopIteration, KeyError, RuntimeError):  # another thread let it go first
            del store[next(iter(store))]
    store[key] = value


def _segments(p: Sequence[float], xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Line segments from the point p to each (xs, ys), as one shapely array."""
    n = len(xs)
    starts = np.broadcast_to(np.asarray(p, dtype=float), (n, 2))
    lines: np.ndarray = shapely.linestrings(np.stack([starts, np.column_stack([xs, ys])], axis=1))
    return lines


def polyline_length(pts: Sequence[Sequence[float]]) -> float:
    a = np.asarray(pts, dtype=float)
    return float(np.hypot(*np.diff(a, axis=0).T).sum()) if len(a) > 1 else 0.0


def free_length(p: Sequence[float], u: Sequence[float], length: float, zone: BaseGeometry | None) -> float:
    """How far from ``p`` along the unit vector ``u`` (up to ``length``) stays out of ``zone``
    (no-fly zones), less half a metre where it meets one."""
    if length <= 0 or zone is None or zone.is_empty:
        return max(0.0, length)
    line = LineString([p, (p[0] + u[0] * length, p[1] + u[1] * length)])
    if not line.intersects(zone):
        return length
    hit = line.intersection(zone)
    first: float = min(line.project(shapely.Point(c)) for c in shapely.get_coordinates(hit))
    return max(0.0, first - 0.5)


class WithinReach:
    """Transits routed round a wider zone where they can (``soft``: the no-fly zones and the
    ground beyond the plan's reach), else round the no-fly zones alone (``hard``): a way the
    wider zone leaves no room for is never a way through a no-fly zone."""

    def __init__(self, soft: Router, hard: Router):
        self.soft, self.hard = soft, hard

    def path(self, p: Sequence[float], q: Sequence[float]) -> list[tuple[float, float]]:
        """:meth:`Router.path` round the wider zone, or round the no-fly zones where that
        one crosses them."""
        way = self.soft.path(p, q)
        if self.hard.zone is None or not self.hard.core.intersects(LineString(way)):
            return way
        return self.hard.path(p, q)

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether the straight line from each point ``a`` to the one beside it in ``b`` meets
        either zone."""
        out: np.ndarray = self.soft.blocked(a, b) | self.hard.blocked(a, b)
        return out

    def lengths_from(self, p: Sequence[float], xs: ArrayLike, ys: ArrayLike) -> np.ndarray:
        """The lengths of the ways :meth:`path` flies: a way round the wider zone is no
        shorter than one round the no-fly zones alone, and where the wider zone leaves none
        (its straight line, shorter) the one round the no-fly zones is flown."""
        d = self.soft.lengths_from(p, xs, ys)
        return d if self.hard.zone is None else np.maximum(d, self.hard.lengths_from(p, xs, ys))
