"""The route: transits around no-fly zones, the battery split, path lengths (ground metres)
and times."""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import shapely

from .. import hooks
from ..errors import InputError
from ..model import Flight, FlightSegment, PlanSettings
from ..wind import Kinematics
from .altitudes import Altitudes, speed_along, time_lost
from .line_order import OUTSIDE_WORK, legs_outside
from .scanlines import ring_edges
from .sequence import Sequence
from .transits import Router, WithinReach, free_length, polyline_length

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

#: a run's turnaround: where its run-in starts and its run-out ends, and their lengths
_Lead = tuple[tuple[float, float], tuple[float, float], float, float]


def flight_of(flights: Iterable[Flight], n: int) -> np.ndarray:
    out = np.zeros(n, dtype=int)
    for f in flights:
        out[f.first : f.last + 1] = f.number
    return out


#: The routers of the last few zones: a plan's layouts (azimuths, sensor sides, ground fits)
#: route round the same zones, and a router keeps what each of its corners sees.
_ROUTERS: dict[bytes, Router] = {}
_ROUTERS_KEPT = 2
_ROUTERS_LOCK = threading.Lock()


def transit_router(settings: PlanSettings) -> Router | WithinReach:
    """What the transits are routed with: round the no-fly zones, and round the ground beyond
    the plan's reach too where a way round it is found."""
    hard = _router(settings.avoid)
    wide = settings.avoid_transits
    return hard if wide is settings.avoid else WithinReach(_router(wide), hard)


def _router(zone: BaseGeometry | None) -> Router:
    """The router round ``zone`` (no-fly zones; None: none), made once for the same zones."""
    if zone is None or zone.is_empty:
        return Router(None)
    key = shapely.to_wkb(zone)
    with _ROUTERS_LOCK:  # plans may run in threads at once (the QGIS plugin's algorithms)
        router = _ROUTERS.pop(key, None) or Router(zone)
        _ROUTERS[key] = router  # the last used, last
        while len(_ROUTERS) > _ROUTERS_KEPT:
            del _ROUTERS[next(iter(_ROUTERS))]
    return router


def _leads(seq: Sequence, lead: float, zone: BaseGeometry | None = None) -> list[_Lead]:
    """Turnaround run-in and run-out of every run: only where a flight line starts or ends,
    each stopped short of the no-fly zones (``zone``)."""
    runs = seq.runs
    out: list[_Lead] = []
    for k, r in enumerate(runs):
        a = math.radians(r.heading_deg)
        dx, dy = math.sin(a), math.cos(a)
        li_len = 0.0 if r.continues else free_length(r.start, (-dx, -dy), lead, zone)
        lo_len = 0.0 if k + 1 < len(runs) and runs[k + 1].continues else free_length(r.end, (dx, dy), lead, zone)
        out.append(
            (
                (r.start[0] - li_len * dx, r.start[1] - li_len * dy),
                (r.end[0] + lo_len * dx, r.end[1] + lo_len * dy),
                li_len,
                lo_len,
            )
        )
    return out


def _shift(p: tuple[float, float], grid_heading_deg: float, d: float) -> tuple[float, float]:
    a = math.radians(grid_heading_deg)
    return (p[0] + d * math.sin(a), p[1] + d * math.cos(a))


@dataclass(frozen=True)
class Pace:
    """How fast the aircraft goes over the grid on each track, and the battery it draws
    there: in calm air the one speed and the calm draw (1), in the wind its kinematics'.
    Speeds in grid metres a second; headings from grid north (true = grid + ``conv_deg``)."""

    speed: float
    kinematics: Kinematics | None = None
    scale: float = 1.0
    conv_deg: float = 0.0

    def on(self, grid_heading_deg: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(ground speed in grid m/s, battery draw) on each grid heading."""
        h = np.asarray(grid_heading_deg, dtype=float)
        if self.kinematics is None:
            return np.full(h.shape, self.speed), np.ones(h.shape)
        true = h + self.conv_deg
        return self.kinematics.ground_speed(true) * self.scale, self.kinematics.burn(true)

    def path(self, pts: Seq[Seq[float]]) -> tuple[float, float]:
        """(time, battery seconds) of flying the polyline ``pts`` (grid metres)."""
        if self.kinematics is None:
            t = polyline_length(pts) / self.speed
            return t, t
        a = np.asarray(pts, dtype=float)
        if len(a) < 2:
            return 0.0, 0.0
        d = np.diff(a, axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        gs, burn = self.on(np.degrees(np.arctan2(d[:, 0], d[:, 1])))
        t = length / gs
        return float(t.sum()), float((t * burn).sum())

    def turn_burn(self) -> float:
        return 1.0 if self.kinematics is None else self.kinematics.hover_burn

    def between(
        self, p: Seq[float], xs: npt.ArrayLike, ys: npt.ArrayLike, lengths: np.ndarray, outward: bool
    ) -> np.ndarray:
        """Battery seconds from ``p`` to each point (``outward``) or back, over ``lengths``
        (the router's): straight lines in their own wind, or, where a no-fly detour makes
        the path longer than the straight line, at the slowest ground speed and the most
        draw of any track."""
        if self.kinematics is None:
            return lengths / self.speed
        dx, dy = np.asarray(xs, dtype=float) - p[0], np.asarray(ys, dtype=float) - p[1]
        h = np.degrees(np.arctan2(dx, dy)) + (0.0 if outward else 180.0)
        gs, burn = self.on(h)
        straight = np.hypot(dx, dy)
        worst = lengths / (self.kinematics.slowest() * self.scale) * self.kinematics.most_burn()
        return np.where(lengths <= straight + 1e-6, lengths / gs * burn, worst)


@dataclass(frozen=True)
class Route:
    """The flights (one a battery), their photo segments in flight order, and the whole
    path's length (ground metres) and time (s)."""

    flights: list[Flight]
    segments: list[FlightSegment]
    length_m: float
    time_s: float


def route(
    seq: Sequence,
    alt: Altitudes,
    settings: PlanSettings,
    home_xy: tuple[float, float],
    base: float,
    scale: float = 1.0,
    kinematics: Kinematics | None = None,
    conv_deg: float = 0.0,
    outline: BaseGeometry | None = None,
) -> Route:
    """Transits around no-fly zones, the battery split, and each flight's path and time.
    Paths are drawn on the UTM grid, where a ground metre is ``scale`` grid metres: speeds
    and the turnaround become grid metres for the times, lengths are reported in ground metres.
    ``kinematics``: the aircraft in the plan's wind (None: calm air), true headings being grid
    headings plus ``conv_deg``; the battery split counts the battery each leg draws, and
    chooses its cuts with each metre of the legs home outside ``outline`` (the area's, its
    holes filled) weighed as the plan weighs it."""
    router = transit_router(settings)
    runs = seq.runs
    speed = alt.speed * scale  # grid metres a second
    pace = Pace(speed, kinematics, scale, conv_deg)
    leads = _leads(seq, settings.turnaround_m * scale, settings.avoid)
    run_len = np.array([r.length_m for r in runs])
    run_gs, run_burn = pace.on([r.heading_deg for r in runs])
    transit = np.zeros(len(runs))  # grid metres (calm air) or battery seconds (wind)
    prev_end = home_xy
    for k in range(len(runs)):
        if k:
            hop = router.path(prev_end, leads[k][0])
            transit[k] = polyline_length(hop) if kinematics is None else pace.path(hop)[1]
        prev_end = leads[k][1]
    li = np.array([x[2] for x in leads])
    lo = np.array([x[3] for x in leads])
    per_m = run_burn / run_gs  # battery seconds a grid metre on each run
    # battery seconds before each run's first station (the out leg from home excluded)
    if kinematics is None:
        before = np.concatenate([[0.0], np.cumsum(li[:-1] + run_len[:-1] + lo[:-1])]) + np.cumsum(transit) + li
        t_station = (before[seq.run] + seq.offset) / speed
    else:
        flown = (li + run_len + lo) * per_m
        before = np.concatenate([[0.0], np.cumsum(flown[:-1])]) + np.cumsum(transit) + li * per_m
        t_station = before[seq.run] + seq.offset * per_m[seq.run]
    line = np.array([r.line for r in runs])
    t_station = t_station + (line[seq.run] - line[0]) * settings.turn_s * pace.turn_burn()
    if alt.stretches or alt.gaps:  # the seconds the slow stretches add (in the wind at the run's draw)
        t_station = t_station + _lost_before(seq, alt, scale) * run_burn[seq.run]
    last = np.flatnonzero(np.diff(seq.run) != 0)  # each run's last station but the sequence's
    flights_idx = _split_flights(seq.x, seq.y, t_station, home_xy, speed, settings, router, pace, outline, last)
    flight = np.zeros(len(seq.x), dtype=int)
    for fnum, (i0, i1) in enumerate(flights_idx, start=1):
        flight[i0 : i1 + 1] = fnum
    segments = _cut_runs(seq, alt, flights_idx, flight, leads, base, settings.turnaround_m * scale, scale)
    flights = _flights(segments, flights_idx, home_xy, router, settings, pace, alt, scale)
    no_fly = settings.avoid
    if no_fly is not None and not no_fly.is_empty:
        inside = no_fly.buffer(-1e-3)  # along a zone's edge is outside it
        for fl in flights:
            if inside.intersection(shapely.LineString(fl.path)).length > 1e-3:
                raise InputError(
                    f"flight {fl.number} cannot reach every segment without crossing a no-fly zone; "
                    "move the home point or split the area"
                )
    return Route(flights, segments, sum(f.length_m for f in flights), sum(f.time_s for f in flights))


def runs_as_segments(
    seq: Sequence, alt: Altitudes, settings: PlanSettings, base: float, scale: float = 1.0
) -> list[FlightSegment]:
    """The runs as photo segments before the route: one a run, uncut by any battery, in no
    flight yet (flight 0); their turnarounds and profiles as :func:`route` gives them."""
    n = len(seq.x)
    lead = settings.turnaround_m * scale
    leads = _leads(seq, lead, settings.avoid)
    return _cut_runs(seq, alt, [(0, n - 1)], np.zeros(n, dtype=int), leads, base, lead, scale)


def _flights(
    segments: list[FlightSegment],
    flights_idx: list[tuple[int, int]],
    home_xy: tuple[float, float],
    router: Router | WithinReach,
    settings: PlanSettings,
    pace: Pace,
    alt: Altitudes,
    scale: float,
) -> list[Flight]:
    """Each flight's record: its path from home through its segments and back, its time."""
    flights = []
    by_flight: dict[int, list[FlightSegment]] = {}
    for s in segments:
        by_flight.setdefault(s.flight, []).append(s)
    for fnum, (i0, i1) in enumerate(flights_idx, start=1):
        segs = by_flight[fnum]
        path = list(router.path(home_xy, _lead(segs[0].lead_in)))
        prevs: list[FlightSegment | None] = [None, *segs[:-1]]
        for s_prev, s in zip(prevs, segs):
            if s_prev is not None:
                path.extend(router.path(_lead(s_prev.lead_out), _lead(s.lead_in))[1:])
            for pt in (s.start, s.end, s.lead_out):
                if pt is not None and pt != path[-1]:
                    path.append(pt)
        path.extend(router.path(_lead(segs[-1].lead_out), home_xy)[1:])
        turns = settings.turn_s * (len({s.line for s in segs}) - 1)
        slow = sum(segment_time_lost(s, alt.speed, scale) for s in segs)
        for s_prev, s in zip(segs[:-1], segs[1:]):  # the slow legs between the runs of a line
            if s.speed_in is not None:
                slow += math.dist(s_prev.end, s.start) / scale * (1.0 / s.speed_in - 1.0 / alt.speed)
        flights.append(_flight(fnum, i0, i1, path, turns, pace, slow))
    return flights


def _lead(p: tuple[float, float] | None) -> tuple[float, float]:
    """A segment's run-in start or run-out end: the route's segments have both (:func:`_cut_runs`)."""
    assert p is not None
    return p


def _lost_before(seq: Sequence, alt: Altitudes, scale: float) -> np.ndarray:
    """The seconds the slow stretches add before each station, over the whole sequence."""
    runs = seq.runs
    lost_in = np.zeros(len(seq.x))
    lost_run = np.zeros(len(runs))
    lost_gap = np.zeros(len(runs))
    for k, r in enumerate(runs):
        st = alt.run_stretches(k)
        if st:
            lost_in[r.first : r.last + 1] = time_lost(st, seq.offset[r.first : r.last + 1], alt.speed, scale)
            lost_run[k] = float(time_lost(st, [r.length_m], alt.speed, scale)[0])
        v = alt.gap_speed(k)
        if v is not None and k:  # the leg into it from the run before on its line
            lost_gap[k] = math.dist(runs[k - 1].end, r.start) / scale * (1.0 / v - 1.0 / alt.speed)
    lost_before = np.concatenate([[0.0], np.cumsum(lost_run[:-1])]) + np.cumsum(lost_gap)
    lost: np.ndarray = lost_before[seq.run] + lost_in
    return lost


def _flight(
    number: int, i0: int, i1: int, path: list[tuple[float, float]], turns_s: float, pace: Pace, slow_s: float = 0.0
) -> Flight:
    """A flight's record: its path's length (ground metres), time and, in the wind, battery.
    ``slow_s``: the seconds its slow stretches add (drawn, in the wind, at the calm draw)."""
    length = polyline_length(path)
    if pace.kinematics is None:
        return Flight(number, i0, i1, tuple(path), length / pace.scale, length / pace.speed + turns_s + slow_s)
    t, burnt = pace.path(path)
    burnt += turns_s * pace.turn_burn() + slow_s
    return Flight(number, i0, i1, tuple(path), length / pace.scale, t + turns_s + slow_s, burnt)


def segment_time_lost(seg: FlightSegment, speed: float, scale: float = 1.0) -> float:
    """The seconds a segment's slower legs add over flying it at ``speed`` (m/s)."""
    if not seg.speeds:
        return 0.0
    p = np.asarray(seg.profile, dtype=float)
    legs = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1])) / scale
    return float(np.sum(legs * (1.0 / np.asarray(seg.speeds, dtype=float) - 1.0 / speed)))


def _cut_runs(
    seq: Sequence,
    alt: Altitudes,
    flights_idx: list[tuple[int, int]],
    flight: np.ndarray,
    leads: list[_Lead],
    base: float,
    lead: float,
    scale: float,
) -> list[FlightSegment]:
    """FlightSegments: the runs, cut where a flight ends, with their altitude profiles."""
    offset = seq.offset
    segments: list[FlightSegment] = []
    starts = np.array([i0 for i0, _ in flights_idx])
    cut_at = set(starts[1:].tolist())  # the stations a flight after the first starts at
    for k, r in enumerate(seq.runs):
        ps, pz = alt.profiles[k]
        p0, p1 = r.start, r.end
        inner = starts[np.searchsorted(starts, r.first, side="right") : np.searchsorted(starts, r.last, side="right")]
        cuts = [r.first] + inner.tolist() + [r.last + 1]
        for a, b in zip(cuts[:-1], cuts[1:]):
            sa, sb = offset[a], offset[b - 1]
            inner = (ps > sa + 1e-6) & (ps < sb - 1e-6)
            svals = np.concatenate([[sa], ps[inner], [sb]])
            zvals = np.concatenate([[alt.alt_rel[a]], pz[inner], [alt.alt_rel[b - 1]]])
            run_m = r.length_m if r.length_m > 0 else 1.0
            prof = tuple(
                (float(p0[0] + (p1[0] - p0[0]) * sv / run_m), float(p0[1] + (p1[1] - p0[1]) * sv / run_m), float(zv))
                for sv, zv in zip(svals, zvals)
            )
            start, end = (float(seq.x[a]), float(seq.y[a])), (float(seq.x[b - 1]), float(seq.y[b - 1]))
            # a flight cut inside a run, or between two runs of one line (the one flown on into
            # the other), turns there: a run-in and a run-out of their own
            cut_in = a != r.first or (r.continues and a in cut_at)
            cut_out = b != r.last + 1 or (k + 1 < len(seq.runs) and seq.runs[k + 1].continues and b in cut_at)
            lead_in = _shift(start, r.heading_deg, -lead) if cut_in else leads[k][0]
            lead_out = _shift(end, r.heading_deg, lead) if cut_out else leads[k][1]
            trigger = r.spacing_m / scale if r.spacing_m else base  # a narrowed run's own, in ground metres
            st = alt.run_stretches(k)
            # each profile leg's speed, where a slow stretch lies on the segment
            speeds = tuple(speed_along(st, 0.5 * (svals[1:] + svals[:-1]), alt.speed).tolist()) if st else ()
            if speeds and min(speeds) >= alt.speed:
                speeds = ()
            segments.append(
                FlightSegment(
                    int(flight[a]),
                    r.strip,
                    a,
                    b - 1,
                    start,
                    end,
                    r.heading_deg,
                    trigger,
                    prof,
                    lead_in,
                    lead_out,
                    r.line,
                    r.key,
                    speeds,
                    alt.gap_speed(k) if a == r.first and r.continues else None,
                )
            )
    return segments


#: A plan of at most this many stations may cut a flight at any of them (the programme then
#: compares every station with every other a battery reaches); a larger one at its runs' ends
#: and where each battery flown as far as it goes would cut.
SPLIT_STATIONS = 2_000


def _edges(geom: BaseGeometry) -> int:
    """How many edges the rings of ``geom`` have."""
    return len(ring_edges(geom))


def _split_flights(
    x: np.ndarray,
    y: np.ndarray,
    t_station: np.ndarray,
    home_xy: tuple[float, float],
    speed: float,
    settings: PlanSettings,
    router: Router | WithinReach,
    pace: Pace,
    outline: BaseGeometry | None = None,
    run_ends: npt.ArrayLike = (),
) -> list[tuple[int, int]]:
    """Station index ranges of the flights that each fit a battery (with the reserve): the
    fewest flights, and of those the least battery in all, each metre of their legs home
    outside ``outline`` (straight) counted ``1 + outside_weight`` times at the plan's speed
    (where stations times the outline's edges are at most :data:`.line_order.OUTSIDE_WORK`,
    as for the lines' hops; past that, the battery alone).
    ``t_station``: the battery seconds drawn before each station, counted along the whole
    sequence (in calm air its time).

    A flight from station ``i`` to station ``j`` draws the leg out to ``i``, the sequence from
    ``i`` to ``j`` and the leg back from ``j``; it may end at any station up to the first it
    cannot get back from. A dynamic programme over each flight's first station finds the cuts,
    at any station of a plan of at most :data:`SPLIT_STATIONS`, else each at a run's end
    (``run_ends``: each run's last station) or where flying each battery as far as it goes
    would cut: that cuts the sequence wherever the battery runs out, and the
    legs home from there and out again may be long where an earlier cut, nearer home, costs
    no flight more."""
    n = len(x)
    if settings.endurance_min is None or n == 0:
        return [(0, n - 1)] if n else []
    usable = settings.endurance_min * 60.0 * (1.0 - settings.reserve)
    # out and back as the route flies them: around the no-fly zones, not straight through
    lengths = router.lengths_from(home_xy, x, y)
    back = pace.between(home_xy, x, y, lengths, outward=False)
    there = back if pace.kinematics is None else pace.between(home_xy, x, y, lengths, outward=True)
    alone = np.flatnonzero(there + back > usable)
    if len(alone):  # a station no flight can fly out to and back from
        i0 = int(alone[0])
        slow = ""
        if pace.kinematics is not None:
            slow += f"; in the {pace.kinematics.wind} wind that takes {(there[i0] + back[i0]) / 60:.0f} min of battery"
        raise InputError(
            f"a {settings.endurance_min:g} min battery ({(1 - settings.reserve) * 100:.0f} % usable) cannot "
            f"fly out at {speed:.2f} m/s to a station {lengths[i0] / 1000:.1f} km from the take-off point "
            f"and back ({2 * lengths[i0] / speed / 60:.0f} min): take off closer to it, plan the area in parts, "
            f"or raise ⟦endurance_min⟧{slow}"
        )
    if bool(np.all(there[0] + (t_station - t_station[0]) + back <= usable)):  # one flight, home from each
        return [(0, n - 1)]
    # what a cut costs besides the battery: the legs home outside the outline, weighed
    extra = np.zeros(n)
    w = settings.outside_weight
    if outline is not None and w > 0.0 and not outline.is_empty and n * _edges(outline) <= OUTSIDE_WORK:
        extra = w * legs_outside(home_xy, x, y, outline) / speed
    # a flight ends at any station of a plan of at most SPLIT_STATIONS; else at a run's last
    # station, or where flying each battery as far as it goes would end it (the cuts that way
    # are always among those compared)
    if n <= SPLIT_STATIONS:
        run_ends = np.arange(n)
    ends = np.union1d(_farthest_ends(t_station, there, back, usable), np.asarray(run_ends, dtype=np.int64))
    ends = ends[(ends >= 0) & (ends < n)]
    ends = np.union1d(ends, [n - 1])
    flights, start = _cuts(ends, t_station, there, back, extra, usable)
    if flights[-1] > 10000:
        raise InputError("more than 10000 flights: raise ⟦endurance_min⟧")
    out: list[tuple[int, int]] = []
    k = len(ends) - 1
    while True:
        s0 = int(start[k])
        out.append((s0, int(ends[k])))
        if s0 == 0:
            break
        k = int(np.searchsorted(ends, s0 - 1))
    return out[::-1]


#: The most first stations times ends the battery split weighs at once (:func:`_cuts`).
CUT_CHUNK = 2_000_000


def _cuts(
    ends: np.ndarray,
    t_station: np.ndarray,
    there: np.ndarray,
    back: np.ndarray,
    extra: np.ndarray,
    usable: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The dynamic programme of :func:`_split_flights` over the flights' last stations
    ``ends`` (sorted, the last station among them): for each end, the fewest flights that fly
    the stations up to it, the last ending there (its largest integer where none does), and
    the first station of the last of them in the way of least cost (each flight's battery, out
    to its first station ``s``, along to its last ``e`` and back, and the extra cost of both:
    ``there[s] - t[s] + extra[s]`` and ``t[e] + back[e] + extra[e]`` apart). A flight from
    ``s`` may end at any end up to the first station it cannot get back from
    (:func:`_last_stations`). The flights are added a layer at a time: every end not reached yet
    that a flight from after an end the last layer reached reaches, at the least cost (one
    within 1e-9 s of it from the earliest first station)."""
    n_ends = len(ends)
    never = np.iinfo(np.int64).max
    flights = np.full(n_ends, never, dtype=np.int64)
    drawn = np.full(n_ends, np.inf)
    start = np.zeros(n_ends, dtype=np.int64)
    firsts = np.concatenate([[0], ends[:-1] + 1])  # a flight's first station: 0, or after an end
    last = _last_stations(firsts, t_station, there, back, usable)
    a = there[firsts] - t_station[firsts] + extra[firsts]
    b = t_station[ends] + back[ends] + extra[ends]
    before = np.r_[-1, np.arange(n_ends - 1)]  # the end each first station follows (-1: none)
    sources = np.array([0])  # the first stations of the next layer's flights (indices of firsts)
    value = a[:1].copy()  # each one's cost: the flights before it, and its own leg out
    f = 0
    while len(sources):
        hooks.poll()
        f += 1
        open_ = np.flatnonzero(flights == never)
        if not len(open_):
            break
        e = ends[open_]
        best = np.full(len(open_), np.inf)
        arg = np.zeros(len(open_), dtype=np.int64)
        step = max(1, CUT_CHUNK // len(open_))
        for k in range(0, len(sources), step):
            src = sources[k : k + step]
            ok = (e[None, :] >= firsts[src, None]) & (e[None, :] <= last[src, None])
            cand = np.where(ok, value[k : k + step, None], np.inf)
            i = np.argmin(cand, axis=0)
            got = cand[i, np.arange(len(open_))]
            nearer = got < best - 1e-9
            best[nearer], arg[nearer] = got[nearer], src[i[nearer]]
        reached = np.isfinite(best)
        hit = open_[reached]
        flights[hit], drawn[hit], start[hit] = f, best[reached] + b[hit], firsts[arg[reached]]
        sources = np.flatnonzero(np.isin(before, hit))
        value = drawn[before[sources]] + a[sources]
    return flights, start


def _last_stations(
    firsts: np.ndarray, t_station: np.ndarray, there: np.ndarray, back: np.ndarray, usable: float
) -> np.ndarray:
    """For each first station ``s`` of ``firsts``, the last station a flight from it may end
    at: the one before the first ``k >= s`` it cannot get back from
    (``there[s] + t[k] - t[s] + back[k] > usable``; ``s`` itself always fits), found for all at
    once by halving over a sparse table of the most of ``t + back`` in each stretch."""
    g = t_station + back
    n = len(g)
    limit = usable - there[firsts] + t_station[firsts]
    table = [g]  # table[j][i]: the most of g over the 2 ** j stations from i
    while (1 << len(table)) <= n:
        prev, half = table[-1], 1 << (len(table) - 1)
        table.append(np.maximum(prev[:-half], prev[half:]))
    pos = firsts.astype(np.int64).copy()  # every station from s up to pos (not included) fits
    for j in range(len(table) - 1, -1, -1):
        can = pos + (1 << j) <= n
        ok = np.zeros(len(pos), dtype=bool)
        ok[can] = table[j][pos[can]] <= limit[can]
        pos[ok] += 1 << j
    out: np.ndarray = pos - 1
    return out


def _farthest_ends(t_station: np.ndarray, there: np.ndarray, back: np.ndarray, usable: float) -> np.ndarray:
    """The last station of each flight where each battery is flown as far as it goes (every
    station one flight can fly out to and back from)."""
    n, out, i0 = len(t_station), [], 0
    while i0 < n:
        i1 = i0 + len(_reach(i0, t_station, there, back, usable)) - 1
        out.append(i1)
        i0 = i1 + 1
    return np.asarray(out, dtype=np.int64)


def _reach(s0: int, t_station: np.ndarray, there: np.ndarray, back: np.ndarray, usable: float) -> np.ndarray:
    """The battery a flight from station ``s0`` draws, out and back, ending at each station it
    may end at: up to the first it cannot get back from (``s0`` itself always fits). Only
    stations reached within the usable time are looked at: a window."""
    end = min(len(t_station), int(np.searchsorted(t_station, t_station[s0] + usable, side="right")) + 1)
    total = there[s0] + (t_station[s0:end] - t_station[s0]) + back[s0:end]
    bad = np.flatnonzero(total > usable)
    out: np.ndarray = total[: int(bad[0])] if len(bad) else total
    return out
