"""The strips' azimuth: candidate directions screened by a quick estimate, the best laid out
exactly and compared by flight time; the options table over a real area."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from .. import hooks
from ..area import SurveyArea, outline_of
from ..arrays import unique_sorted
from ..imaging import ImagingSetup
from ..model import DEFAULT_TURN_S
from . import layout as lay
from .dense_ends import LEAST_SHARE
from .figures import promise_of
from .layout import Pass, Promise, strip_lines
from .line_order import order_segments
from .scanlines import ring_edges, scanline

#: an azimuth laid out exactly: (its estimated flight time, its stations, the grid azimuth)
_Ranked = tuple[float, int, float]


def rank_azimuths(
    area_utm: BaseGeometry,
    pr: lay.Promise,
    speed: float,
    turn_s: float,
    no_fly: BaseGeometry | None = None,
    shortlist: int = 6,
    start_xy: tuple[float, float] | None = None,
    pace: Callable[[np.ndarray], np.ndarray] | None = None,
    outside_weight: float = 0.0,
) -> list[float]:
    """Grid azimuths, best first, by the flight time of their exact layouts (the first of
    :func:`rank_azimuths_both`)."""
    return rank_azimuths_both(area_utm, pr, speed, turn_s, no_fly, shortlist, start_xy, pace, outside_weight)[0]


def rank_azimuths_both(
    area_utm: BaseGeometry,
    pr: lay.Promise,
    speed: float,
    turn_s: float,
    no_fly: BaseGeometry | None = None,
    shortlist: int = 6,
    start_xy: tuple[float, float] | None = None,
    pace: Callable[[np.ndarray], np.ndarray] | None = None,
    outside_weight: float = 0.0,
    apart: bool | None = None,
) -> tuple[list[float], float]:
    """Grid azimuths, best first, by the flight time of their exact layouts, and the best by
    the flight time alone (the first, with no weight on the path outside); ``apart``: the
    layouts' strips flown in pieces where a hole or a bay parts them, or not
    (:func:`.layout.layout_pass`).

    The cost is the flight time with turns and the hops between lines (from and back to
    ``start_xy`` when given), each metre of it outside the area's outline (its holes filled)
    counted ``1 + outside_weight`` times, images the tie-break. Every edge direction and a 5-degree
    sweep are screened with a quick scanline estimate; the best ``shortlist`` and the four
    longest edge directions are laid out exactly, and the best is refined in half-degree
    steps. An edge direction within 1 % of the best time wins, so a rectangle is flown along
    its sides. ``pace``: in the wind, the speed at each grid azimuth that gives the battery
    its lines draw (the cost is then the battery's time, not the clock's). The best by time
    alone is the azimuth no weight would choose: it is refined before the weighed best is.
    """
    centre = (area_utm.centroid.x, area_utm.centroid.y)
    # a detailed outline is compared on a copy simplified far below the strip spacing (a
    # 100k-vertex outline costs what a few thousand do); the plan is laid out on the real one
    if shapely.get_num_coordinates(area_utm) > SEARCH_SIMPLIFY_ABOVE:
        area_utm = area_utm.simplify(SEARCH_TOLERANCE * min(pr.base, pr.spacing), preserve_topology=True)
    flown = area_utm.difference(no_fly) if no_fly is not None and not no_fly.is_empty else area_utm
    edges_xy = ring_edges(flown)
    outside = _Outside(outline_of(area_utm), pr) if outside_weight > 0.0 else None

    cache: dict[float, _Ranked] = {}  # by the cost, the path outside weighed
    by_time: dict[float, _Ranked] = {}  # by the flight time alone

    def exact(az: float) -> _Ranked:
        az = _key(az)
        if az not in cache:
            hooks.checkpoint("azimuth search", counts=False)
            p = lay.layout_pass(area_utm, az, pr, no_fly, centre, apart=apart)
            start = lay.turn(start_xy[0], start_xy[1], az, *centre) if start_xy is not None else None
            v = speed if pace is None else float(pace(np.array([az]))[0])
            # the shortest order (its path outside is estimated on it below; the sequence of
            # the layout kept weighs it in its order too)
            order = order_segments(list(p.segments), start)
            t = estimate_time(p, v, turn_s, start, order)
            weighed = t
            if outside is not None and math.isfinite(t):
                weighed += outside_weight * outside.of(p, az, centre, start, order) / v
            cache[az] = (round(weighed, 1), p.stations, az)
            by_time[az] = (round(t, 1), p.stations, az)
        return cache[az]

    coarse = candidate_azimuths(area_utm, sweep_deg=5.0)
    quick = quick_estimates(edges_xy, coarse, centre, pr, speed if pace is None else pace(coarse), turn_s)
    ranked = sorted((round(float(t), 1), float(a)) for t, a in zip(quick, coarse))
    edge_dirs = candidate_azimuths(area_utm, sweep_deg=None, max_edges=4)
    for _, a in ranked[:shortlist]:
        exact(a)
    for a in edge_dirs:
        exact(a)
    # refined by flight time alone first: the azimuths laid out so far are the ones no weight
    # would lay out, and the first of them by time is the one it would choose
    for a in min(by_time.values())[2] + np.arange(-2.0, 2.5, 0.5):
        exact(a)
    first_by_time = _ordered(by_time, edge_dirs)[0]
    if outside is not None:
        for a in min(cache.values())[2] + np.arange(-2.0, 2.5, 0.5):
            exact(a)
    return _ordered(cache, edge_dirs), first_by_time


#: A strip azimuth this close below 180 degrees is 0: the same strips, whose lattice would
#: otherwise start from the other end (an edge drawn a hair off north, as a reprojected and
#: densified outline has it, would mirror the plan).
WRAP_DEG = 1e-4


def _key(az: float) -> float:
    """An azimuth as the search keeps it: in [0, 180), to a millionth of a degree."""
    a = round(float(az) % 180.0, 6)
    return 0.0 if a >= 180.0 - WRAP_DEG else a


def _ordered(costs: dict[float, _Ranked], edge_dirs: np.ndarray) -> list[float]:
    """The azimuths laid out, the cheapest first; an edge direction within 1 % of the
    cheapest first of all."""
    best = min(costs.values())
    edges = [costs[_key(a)] for a in edge_dirs]
    near = [e for e in edges if e[0] <= best[0] * 1.01]
    order = sorted(costs.values())
    if near:
        top = min(near)
        order.remove(top)
        order.insert(0, top)
    return [o[2] for o in order]


def choose_azimuth(
    area_utm: BaseGeometry, pr: lay.Promise, speed: float, turn_s: float, no_fly: BaseGeometry | None = None
) -> float:
    """The best grid azimuth (see :func:`rank_azimuths`)."""
    return rank_azimuths(area_utm, pr, speed, turn_s, no_fly)[0]


def best_extent(area: SurveyArea, setup: ImagingSetup, height_m: float) -> tuple[float, float, float]:
    """Dx (along the strips) and Dy (across) of the area at its best azimuth, and the azimuth."""
    g = setup.at(height_m)
    az = choose_azimuth(area.utm, promise_of(setup, g), float(g.max_speed_ms), DEFAULT_TURN_S)
    dx, dy = lay.extent(area.utm, az)
    return dx, dy, az


#: The azimuth search simplifies an outline of more than this many vertices by this share of
#: the smaller of base and spacing.
SEARCH_SIMPLIFY_ABOVE = 5000
SEARCH_TOLERANCE = 0.005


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


#: The quick estimates turn at most this many edges (azimuths times the outline's) at once.
QUICK_BATCH_EDGES = 400_000


def quick_estimates(
    edges_xy: np.ndarray,
    azimuths: npt.ArrayLike,
    centre: tuple[float, float],
    pr: Promise,
    speed: float | np.ndarray,
    turn_s: float,
) -> np.ndarray:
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
        v = np.broadcast_to(np.asarray(speed, dtype=float), az.shape)
        return np.concatenate(
            [
                quick_estimates(edges_xy, az[:half], centre, pr, v[:half], turn_s),
                quick_estimates(edges_xy, az[half:], centre, pr, v[half:], turn_s),
            ]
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
    times: np.ndarray = (length + k * past + hops) / speed + turn_s * (k - 1)
    return times


def estimate_path(
    p: Pass,
    start_uv: tuple[float, float] | None = None,
    ends: tuple[np.ndarray, np.ndarray] | None = None,
    order: list[tuple[int, bool]] | None = None,
) -> np.ndarray:
    """The estimated path of a pass (strip frame, (n, 2)): its photo lines in flight order
    (``order``, else :func:`.order_segments`'s) and the straight hops between them (no no-fly
    detours), from and back to ``start_uv`` when given; ``ends``: each line's first and last
    place along, where not its segment's."""
    segs = list(p.segments)
    pts = [] if start_uv is None else [start_uv]
    for i, rev in order_segments(segs, start_uv) if order is None else order:
        s = segs[i]
        u0, u1 = (s.u0, s.u1) if ends is None else (float(ends[0][i]), float(ends[1][i]))
        a, b = (u1, u0) if rev else (u0, u1)
        pts += [(a, s.v), (b, s.v)]
    if start_uv is not None:
        pts.append(start_uv)
    return np.asarray(pts, dtype=float).reshape(-1, 2)


def estimate_time(
    p: Pass,
    speed: float,
    turn_s: float,
    start_uv: tuple[float, float] | None = None,
    order: list[tuple[int, bool]] | None = None,
) -> float:
    """Flight-time estimate of a pass: photo lines, turns and the hops between lines (no
    no-fly detours), from ``start_uv`` when given."""
    if not p.segments:
        return math.inf
    dist = float(np.hypot(*np.diff(estimate_path(p, start_uv, order=order), axis=0).T).sum())
    return dist / speed + turn_s * (len(p.segments) - 1)


#: The estimate of the path outside compares an outline of more than this many vertices on a
#: copy simplified by this share of the smaller of base and spacing.
OUTSIDE_SIMPLIFY_ABOVE = 500
OUTSIDE_TOLERANCE = 0.05


def outside_outline(outline: BaseGeometry, pr: Promise) -> BaseGeometry:
    """The outline the path outside is weighed on: of more than
    :data:`OUTSIDE_SIMPLIFY_ABOVE` vertices, simplified within :data:`OUTSIDE_TOLERANCE` of the
    smaller of the base and the spacing (a metre or so changes no choice)."""
    if shapely.get_num_coordinates(outline) > OUTSIDE_SIMPLIFY_ABOVE:
        return outline.simplify(OUTSIDE_TOLERANCE * min(pr.base, pr.spacing), preserve_topology=True)
    return outline


class _Outside:
    """The length (m) of a pass's estimated path (:func:`estimate_path`) outside the area's
    outline (its holes filled), leg by leg, each line's ends drawn in as the dense ends draw
    them (:mod:`.dense_ends`): to the outline grown by what a station's footprint reaches
    beyond its end stretch's forward images. The outline and its growth are made once, and
    turned to each azimuth."""

    def __init__(self, outline: BaseGeometry, pr: Promise):
        self.outline = outline = outside_outline(outline, pr)
        grow = max(0.0, pr.reach - (pr.forward - 1) * LEAST_SHARE * pr.base)
        self.grown = outline.buffer(grow) if grow > 0 else outline

    def of(
        self,
        p: Pass,
        az: float,
        centre: tuple[float, float],
        start_uv: tuple[float, float] | None = None,
        order: list[tuple[int, bool]] | None = None,
    ) -> float:
        if not p.segments:
            return 0.0
        outline, grown = (lay.turn_geom(g, az, *centre) for g in (self.outline, self.grown))
        shapely.prepare(outline)
        shapely.prepare(grown)
        segs = p.segments
        u0 = np.array([s.u0 for s in segs])
        u1 = np.array([s.u1 for s in segs])
        v = np.array([s.v for s in segs])
        lines = shapely.linestrings(np.stack([np.column_stack([u0, v]), np.column_stack([u1, v])], axis=1))
        a, b = u0.copy(), u1.copy()
        part = np.flatnonzero(~shapely.contains(grown, lines))  # the others keep their ends
        if len(part):
            box = shapely.bounds(shapely.intersection(lines[part], grown))
            seen = ~np.isnan(box[:, 0])  # a line wholly beyond is flown as laid out
            a[part[seen]], b[part[seen]] = box[seen, 0], box[seen, 2]
        pts = estimate_path(p, start_uv, (a, b), order)
        if len(pts) < 2:
            return 0.0
        legs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
        out = ~shapely.contains(outline, legs)
        return float(shapely.length(shapely.difference(legs[out], outline)).sum()) if out.any() else 0.0
