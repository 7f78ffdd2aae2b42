"""Dense line ends: a flight line's last stations drawn in towards the area's edge.

On the pass's lattice a line's first and last ``forward`` stations must lie so that the
area's edge sees ``forward`` images of the strip: the outermost station ends up a third of a
footprint or more past the edge, and the aircraft flies that far over the neighbours (and
turns out there). The same ``forward`` stations spaced closer, the last one drawn in ``k``
bases, keep the edge's images: a point sees a station within half a footprint of it, and the
stations between the line's ``forward``-th from its end and the end all lie within that of
the edge when they are drawn in towards it. No station is added: the end stretch holds its
``forward`` stations ``(m - k) / m`` of a base apart (``m = forward - 1``), flown at that share
of the survey speed (a photo every trigger interval), and the line is ``k`` bases shorter.

The draw is a proposal judged by the one promise counter (:mod:`flightplan_gis.promise`):
the pipeline counts the plan with every end drawn in, and where the promise falls short it
draws the ends near the gaps in one base less, until it holds (:func:`back_off`): first, of
the ends near each gap, only those drawn in the least, then all of them.

An end drawn in the most whose outermost station still lies outside the area is then slid in
off the lattice (:func:`slides`): its end stretch, a run of its own, moved in along the line
as far as it still lies outside, by at most half a base, so that its first station stays half
a base, and a trigger interval at the stretch's speed, from the station before it. A slide puts
footprint edges off the lattice, where a sliver between two of them may lie between the
raster's cells: every point that kept the promise must keep it, counted exactly as the run
ends are (:func:`.slides.sliding_losses`), and then the same counter judges them, those near a gap
taken back (:func:`slides_off`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import replace
from typing import TypeVar

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from . import layout as lay
from .scanlines import ring_edges

#: A line end is drawn in by at most this many bases (its end stretch then at half the base
#: with five images of a strip).
MOST_BASES = 2
#: An end stretch is never spaced closer than this share of the base (its speed's share).
LEAST_SHARE = 0.5
#: An end is slid in off the lattice only by more than this share of the base.
SLIDE_LEAST = 0.01

#: a line end: (pass index, segment index, 0 for its start or 1 for its end)
End = tuple[int, int, int]
#: each line end drawn in, by how many bases
Draw = dict[End, int]


def proposed(passes: list[lay.Pass], pr: lay.Promise, area: BaseGeometry) -> Draw:
    """How far to draw each line end in: its outermost station's distance outside the area,
    in bases rounded up, at most :data:`MOST_BASES`, and never so far that its end stretch
    is spaced closer than :data:`LEAST_SHARE` of the base (``pr.forward`` stations)."""
    m = pr.forward - 1
    most = min(MOST_BASES, int(np.floor(m * (1.0 - LEAST_SHARE) + 1e-9)))
    if most < 1:
        return {}
    keys: list[End] = []
    xy: list[np.ndarray] = []
    for pi, p in enumerate(passes):  # each line's two outermost stations, from the pass's frame
        js = np.array([(sg.runs[0][0], sg.runs[-1][1]) for sg in p.segments], dtype=float).reshape(-1, 2)
        vs = np.array([sg.v for sg in p.segments], dtype=float)
        x, y = lay.unturn((p.x0 + js * p.base).ravel(), np.repeat(vs, 2), p.azimuth_deg, *p.centre)
        xy.append(np.column_stack([x, y]))
        keys += [(pi, si, side) for si in range(len(p.segments)) for side in (0, 1)]
    if not keys:
        return {}
    out_m = distance_out(np.concatenate(xy), area)
    out: Draw = {}
    for key, d in zip(keys, out_m.tolist()):
        p = passes[key[0]]
        sg = p.segments[key[1]]
        k = min(most, int(np.ceil(d / p.base - 1e-9)))
        a, b = sg.runs[0] if key[2] == 0 else sg.runs[-1]
        if k > 0 and b - a >= 1:
            out[key] = k
    return _fitted(out, passes, m)


def _fitted(draw: Draw, passes: list[lay.Pass], m: int) -> Draw:
    """The draw with a line of one run too short for both its ends' draws (:func:`_stretches`:
    its stations, spaced evenly between its new ends, closer than :data:`LEAST_SHARE` of the
    base) drawn in as far as it can be: the end drawn in less given up first, a base at a
    time, so that the end farther out still comes in."""
    out = dict(draw)
    for pi, si, _ in [k for k in draw if k[2] == 0 and (k[0], k[1], 1) in draw]:
        sg = passes[pi].segments[si]
        if len(sg.runs) != 1:
            continue
        span = sg.runs[0][1] - sg.runs[0][0]
        if span >= 2 * m + 1:  # an end stretch of its own each
            continue
        ks, ke = out[(pi, si, 0)], out[(pi, si, 1)]
        while ks and ke and (span - ks - ke < 1 or (span - ks - ke) / span < LEAST_SHARE):
            if ke <= ks:
                ke -= 1
            else:
                ks -= 1
        for side, k in ((0, ks), (1, ke)):
            if k:
                out[(pi, si, side)] = k
            else:
                del out[(pi, si, side)]
    return out


def distance_out(xy: np.ndarray, area: BaseGeometry) -> np.ndarray:
    """Each point's distance (``xy``: an (n, 2) array) from ``area``, 0 inside it: the
    nearest of its boundary's edges in a tree, for an outline of many vertices."""
    out = np.zeros(len(xy))
    shapely.prepare(area)
    far = ~shapely.intersects_xy(area, xy[:, 0], xy[:, 1])
    if not far.any():
        return out
    edges = shapely.linestrings(ring_edges(area).reshape(-1, 2, 2))
    (which, _), dist = shapely.STRtree(edges).query_nearest(
        shapely.points(xy[far]), return_distance=True, all_matches=False
    )
    out[np.flatnonzero(far)[which]] = dist
    return out


def drawn_in(passes: list[lay.Pass], draw: Draw, forward: int) -> list[lay.Pass]:
    """The passes with each line end in ``draw`` drawn in by its bases: the line's end
    stretch of ``forward`` stations spaced closer (:attr:`.layout.Segment.narrowed`), the
    stations between it and the other end on the lattice as they were."""
    m = forward - 1
    return _each_line(passes, draw, 0, lambda sg, ks, ke, p: _drawn_segment(sg, ks, ke, m, p))


_V = TypeVar("_V", int, float)


def _each_line(
    passes: list[lay.Pass],
    ends: dict[End, _V],
    none: _V,
    edit: Callable[[lay.Segment, _V, _V, lay.Pass], lay.Segment],
) -> list[lay.Pass]:
    """The passes with every line that has an end in ``ends`` edited by ``edit`` (its
    segment, its first and its last end's value, ``none`` where it has none, its pass)."""
    if not ends:
        return passes
    out = []
    for pi, p in enumerate(passes):
        segs = list(p.segments)
        for si, sg in enumerate(segs):
            first, last = ends.get((pi, si, 0), none), ends.get((pi, si, 1), none)
            if first or last:
                segs[si] = edit(sg, first, last, p)
        out.append(replace(p, segments=tuple(segs)))
    return out


def _drawn_segment(sg: lay.Segment, ks: int, ke: int, m: int, p: lay.Pass) -> lay.Segment:
    runs = list(sg.runs)
    shares = list(sg.narrowed) if sg.narrowed else [1.0] * len(runs)
    if len(runs) == 1:
        pieces = _stretches(runs[0][0], runs[0][1], ks, ke, m)
        runs, shares = [(a, b) for a, b, _ in pieces], [s for _, _, s in pieces]
    else:
        first = _stretches(runs[0][0], runs[0][1], ks, 0, m)
        last = _stretches(runs[-1][0], runs[-1][1], 0, ke, m)
        middle = list(zip(runs[1:-1], shares[1:-1]))
        runs = [(a, b) for a, b, _ in first] + [r for r, _ in middle] + [(a, b) for a, b, _ in last]
        shares = [s for _, _, s in first] + [s for _, s in middle] + [s for _, _, s in last]
    j0, j1 = runs[0][0], runs[-1][1]
    narrowed = tuple(shares) if any(s < 1.0 for s in shares) else ()
    return replace(sg, runs=tuple(runs), narrowed=narrowed, j0=j0, j1=j1, u0=p.x0 + j0 * p.base, u1=p.x0 + j1 * p.base)


def _stretches(a: int, b: int, ks: int, ke: int, m: int) -> list[tuple[int, int, float]]:
    """Run (a, b) with its start drawn in ``ks`` bases and its end ``ke``: (first, last,
    share of the base) of each stretch, in order, the run's stations as many as before. An
    end stretch holds the ``m + 1`` stations from the end; a run too short for both its own
    is one stretch, its stations spaced evenly between its new ends."""
    if ks == 0 and ke == 0:
        return [(a, b, 1.0)]
    span = b - a
    if (ks and ke and span < 2 * m + 1) or span < m:  # no room for an end stretch of its own each
        left = span - ks - ke
        if left < 1 or left / span < LEAST_SHARE:
            return [(a, b, 1.0)]
        return [(a + ks, b - ke, left / span)]
    out: list[tuple[int, int, float]] = []
    lo, hi = a, b
    if ks:
        out.append((a + ks, a + m, (m - ks) / m))
        lo = a + m + 1
    tail = [(b - m, b - ke, (m - ke) / m)] if ke else []
    if ke:
        hi = b - m - 1
    if lo <= hi:
        out.append((lo, hi, 1.0))
    return out + tail


#: each line end slid in off the lattice: by what share of the base
Slide = dict[End, float]


def slides(drawn: list[lay.Pass], draw: Draw, area: BaseGeometry, forward: int) -> Slide:
    """How far to slide in, off the lattice, each end drawn in the most (``drawn``: the
    passes with ``draw`` drawn in) whose end stretch, spaced closer, is a run of its own and whose outermost
    station still lies outside ``area``: that far, and at most so far that the stretch's
    first station stays :data:`LEAST_SHARE` of the base, and a trigger interval at the
    stretch's speed, from the station before it (the stretch flown at ``(m - k) / m`` of the
    speed, its gap ``1 - s`` of a base: ``s <= k / m``)."""
    m = forward - 1
    keys = [k for k, n in draw.items() if n >= min(MOST_BASES, int(np.floor(m * (1.0 - LEAST_SHARE) + 1e-9)))]
    keys = [k for k in keys if _own_stretch(drawn[k[0]].segments[k[1]], k[2])]
    if not keys:
        return {}
    ends = end_points(drawn, dict.fromkeys(keys, 1))
    out_m = distance_out(np.array([ends[k] for k in keys], dtype=float), area)
    out: Slide = {}
    for key, d in zip(keys, out_m.tolist()):
        p = drawn[key[0]]
        most = min(1.0 - LEAST_SHARE, draw[key] / m)
        s = min(most, d / p.base)
        if s > SLIDE_LEAST:
            out[key] = _down(s)
    # a line of two runs whose both ends slide: the two share the gap between the runs, which
    # keeps LEAST_SHARE of the base and a trigger interval at the stretches' speed (the
    # stretches' share of it: the slower of the two is flown no faster than the closer)
    for pi, si, _ in [k for k in out if k[2] == 0 and (k[0], k[1], 1) in out]:
        sg = drawn[pi].segments[si]
        if len(sg.runs) != 2:
            continue
        room = max(0.0, sg.runs[1][0] - sg.runs[0][1] - max(LEAST_SHARE, *sg.narrowed))
        s0, s1 = out[(pi, si, 0)], out[(pi, si, 1)]
        if s0 + s1 > room:
            f = room / (s0 + s1)
            for key, s in (((pi, si, 0), s0), ((pi, si, 1), s1)):
                if s * f > SLIDE_LEAST:
                    out[key] = _down(s * f)
                else:
                    del out[key]
    return out


def _down(s: float) -> float:
    """``s`` rounded down to a millionth: a slide never more than it may be."""
    return float(np.floor(s * 1e6) / 1e6)


def _own_stretch(sg: lay.Segment, side: int) -> bool:
    """Whether the segment's first (``side`` 0) or last run is an end stretch drawn in (spaced
    closer than the base) with another run beside it."""
    if len(sg.runs) < 2 or not sg.narrowed:
        return False
    return sg.narrowed[0 if side == 0 else -1] < 1.0


def slid_in(passes: list[lay.Pass], slide: Slide) -> list[lay.Pass]:
    """The drawn passes with each end in ``slide`` moved in along its line by its share of the
    base: its end stretch (a run of its own) and the line's end with it."""
    return _each_line(
        passes,
        slide,
        0.0,
        lambda sg, s0, s1, p: replace(sg, shift=(s0, s1), u0=sg.u0 + s0 * p.base, u1=sg.u1 - s1 * p.base),
    )


def slides_off(slide: Slide, ends_xy: dict[End, tuple[float, float]], gaps: BaseGeometry | None, reach: float) -> Slide:
    """The slides less those of the ends near the promise's gaps (their outermost station
    within ``reach`` of one); none where there is no gap to go by."""
    if gaps is None or gaps.is_empty or not slide:
        return {}
    keys = list(slide)
    near = shapely.distance(shapely.points(np.array([ends_xy[k] for k in keys], dtype=float)), gaps) <= reach
    return {k: slide[k] for k, hit in zip(keys, near.tolist()) if not hit}


def back_off(
    draw: Draw,
    ends_xy: dict[End, tuple[float, float]],
    gaps: BaseGeometry | None,
    reach: float,
    least_first: bool = False,
) -> Draw:
    """The draw with the ends near the promise's gaps (their outermost station within
    ``reach`` of one) drawn in one base less; the rest as they were. ``least_first``: of the
    ends near each gap, only those drawn in the least (an edge line's end drawn in a base,
    beside a line whose end gives the edge its images drawn in two: the first is the one that
    took a corner's views, and the second the one that shortens the path most). With no gap
    to go by (``gaps`` empty), none is drawn in."""
    if gaps is None or gaps.is_empty or not draw:
        return {}
    keys = list(draw)
    pts = shapely.points(np.array([ends_xy[k] for k in keys], dtype=float))
    hit: set[End] = set()
    for gap in shapely.get_parts(gaps):
        near = np.flatnonzero(shapely.distance(pts, gap) <= reach)
        if least_first and len(near):
            least = min(draw[keys[i]] for i in near)
            near = near[[draw[keys[i]] == least for i in near]]
        hit.update(keys[i] for i in near)
    return drawn_less(draw, hit)


def drawn_less(draw: Draw, ends: Iterable[End]) -> Draw:
    """The draw with ``ends`` drawn in one base less (those drawn in a base, not at all)."""
    out = dict(draw)
    for key in ends:
        out[key] -= 1
        if out[key] <= 0:
            del out[key]
    return out


def end_points(passes: list[lay.Pass], draw: Draw) -> dict[End, tuple[float, float]]:
    """Where each line end in ``draw`` has its outermost station (UTM)."""
    out: dict[End, tuple[float, float]] = {}
    for pi, si, side in draw:
        p = passes[pi]
        sg = p.segments[si]
        u = sg.u0 if side == 0 else sg.u1
        x, y = lay.unturn(u, sg.v, p.azimuth_deg, p.centre[0], p.centre[1])
        out[(pi, si, side)] = (float(x), float(y))
    return out
