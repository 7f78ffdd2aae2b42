"""The photo lines in flight order: cells of adjacent strips joined one to one, flown
boustrophedon, the nearest cell's entry next (a grid of buckets keeps it near linear)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike

from .layout import Segment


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


def order_segments(segments: list[Segment], start_uv: ArrayLike | None = None) -> list[tuple[int, bool]]:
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

    def remove(self, idx: Iterable[int]) -> None:
        for i in idx:
            if self.alive[i]:
                self.alive[i] = False
                self.buckets[tuple(self.keys[i].tolist())].remove(i)

    def pop_nearest(self, pos: np.ndarray) -> int:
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
