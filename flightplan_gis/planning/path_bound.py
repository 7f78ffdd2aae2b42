"""A lower bound on the flight path of any plan that flies this plan's strips and keeps the promise.

**What it bounds.** The plans that take their photos on the strips of this plan: its azimuth
and its lines' offsets across (any of its lines, any stretch of them; a crosshatch's two
passes each on its own); that keep the promise on this area (each point seen by ``forward``
images of one strip and from ``side`` strips, with each photo's nadir footprint
``along x across`` less the position error on every side, flat ground); whose photos on a
strip lie no closer than :data:`~flightplan_gis.planning.dense_ends.LEAST_SHARE` of the
base apart (the closest the planner spaces them); and that fly from the plan's home and back,
in any number of flights. Two assumptions about how they fly:

* *A strip is flown along between close photos of one stretch*: between two photos of one
  strip at most a footprint's length (and a cell) apart that see one stretch of the ground the
  strip must see (below: one interval of its line), the aircraft flies straight along the
  strip and takes no other strip's photo, unless a zone it keeps out of (a no-fly zone; with
  ``stay_inside`` the ground around the area) lies across the strip between them. Every strip
  plan flies so. The planner parts a strip's photos into lines of their own only where no
  ground of the strip's band lies between them (a hole or a bay across the band:
  :data:`~flightplan_gis.planning.layout.LINES_APART`), so never within an interval: the
  ground a line must see is ground of its band.
* *A crosshatch flies one pass and then the other.*

**The promise as it is counted.** The planner counts the promise at the centres of raster
cells (``coverage.cell_m``; :func:`~flightplan_gis.planning.cells.raster`). On one pass
the bound asks it at those centres, less the plan's promise gaps (where it does not keep
the promise, nor does this bound ask it), row by row (:class:`Rows`); each row's stretch of
centres asks for its whole length (its points a cell apart: the photos that see them are
at most a footprint and a cell apart). Where the cells are not at hand (a crosshatch), a
point of the area a half cell's diagonal in from its edge lies within half a cell, along
and across, of a counted centre, so the bound takes each footprint a cell longer and wider
and the area that far in from its edge.

**Which points a strip must see.** A point is seen by a strip only if it lies within half a
footprint across of the strip's line; where exactly ``side`` lines lie that close (between
two neighbouring lines at 60 % side overlap, the middle half of their gap, and the edge
beyond the outermost line), every one of them must see the point: have a photo within half
a footprint along of it. The rest of the area (near a line, where three lines reach) may be
seen by any ``side`` of its lines, and asks no line for anything here.

**The bound** (grid metres here; the caller gives ground metres) adds up three parts:

1. *Photo runs.* On each line the stretch it must see is a union of intervals ``[q0, q1]``
   (after cutting the line where it crosses a zone kept out of, each side of the zone asked
   only for what the other side's photos cannot see). The photos that see one interval are
   at most a footprint apart (a footprint and a cell, on a row of cell centres), so (first
   assumption) they are flown in one run, from at most ``q0 + along/2`` to at least
   ``q1 - along/2``: ``max(0, q1 - q0 - along)``. Two intervals
   of a line are flown in one run (the run then spans both) or in two (a transit more); each
   line takes the cheaper (a dynamic programme over its intervals).
2. *Forward images at the ends.* Where exactly ``side`` lines must see a stretch's end point
   ``u``, one of them must also give it ``forward`` images: ``forward`` photos within half a
   footprint of ``u``, spaced at least ``LEAST_SHARE * base``, so that line's run reaches
   ``(forward - 1) * LEAST_SHARE * base`` farther than seeing ``u`` needs. Which line does
   it is the plan's choice, and ends may share a line: a line that gives several ends their
   images reaches as far as the farthest of them asks, once. So at the lines' first ends, and
   again at their last, the bound adds the least total over every choice of a line for each
   end, each line paying the most its ends ask of it, an end at what its line would pay
   (:func:`_least_raise`: exact, by a dynamic programme along the lines; never less than
   the ends of disjoint windows of ``side`` neighbouring lines ask, which it falls back to
   where the programme's states would be too many). An end that lies in any of its lines'
   inner intervals asks nothing. On a slanted edge, where each line reaches a step beyond
   the one before, every end asks the next line for the step's shortfall.

   *2b. Short lines.* On a line whose stretch is a single interval ``[q0, q1]``, the photos
   that see it and those that give an end ``u`` its forward images lie within a footprint
   of each other, so in one run ``[x, y]``: ``x <= q0 + a/2``, ``y >= q1 - a/2`` (seeing
   the interval), and the ``forward`` photos within half a footprint of ``u`` span
   ``reach = (forward - 1) * LEAST_SHARE * base``, so ``y - x >= reach``,
   ``y >= u - a/2 + reach`` and ``x <= u + a/2 - reach``. The run is at least
   ``max(reach, max of the y's least - min of the x's most)`` long, and the end's gain is
   that less the interval's photo run of part 1 (at least the gain above; on an interval
   shorter than a footprint less ``reach`` the gain above is 0, this one ``reach``); not on
   a line a zone kept out of comes within a footprint of (its photos may lie in two runs). When
   the same line pays for its first and its last end, the one run holds both ends' photos
   and pays at least the same bound taken over both ends' constraints at once; the gains
   are then halved (each the larger of the half and the gain above), or left as above,
   whichever keeps every pair of the line's first and last ends within that. (A line of
   several intervals keeps the gains above: flown in one run, its gaps already give the
   run its length.)
3. *Transits and home.* Every run is flown, so at least ``runs - 1`` transits between runs of
   different lines, each at least the least spacing of the lines, and the legs from home to
   the nearest run and back; and, as the runs go along the strips, the transits and the
   legs home cross the strips at least twice the across extent of the runs and home:
   ``max((runs - 1) * spacing + 2 * home, 2 * across extent)``. A crosshatch adds its
   passes' runs and transits, and the legs home once.

   *3b. Along the strips* (one pass, no zone kept out of). A closed path crosses every place
   along the strips an even number of times, and each run over a place crosses it once; so
   where ``c`` runs lie over a place, the runs and the transits together fly along there at
   least ``2 * ceil(c / 2)`` times. Over every place lie at least its least runs (part 1),
   and one run more for each of the ends that share no line (part 2's windows) whose forward
   images reach there beyond every one of its lines' least runs: the line that takes them
   holds them in the run that sees its end interval (:func:`_forced_cover`). What that
   flies along beyond the runs' least length and the ends' forward images the transits fly,
   and as they also cross the strips twice their extent, they are at least the hypotenuse
   of the two (:func:`_odd`); more runs only add to both.

4. *The span.* Some photo gives the area's farthest point along the strips its forward
   images, so lies at least ``along/2 - (forward - 1) * LEAST_SHARE * base`` short of it,
   and so at the other end; a closed path through those two photos and home is at least
   twice their span along and twice the runs' and home's across, in length the hypotenuse
   of the two. This holds for any path and bounds areas shorter than a footprint, where
   the runs ask little. The bound is the largest of the sums of 1 to 3 and this one.

The bound is at most the path of any plan of that kind, and the planner's plans are of it
(``tests/test_path_bound.py`` checks it). What it leaves to the plan: the photo runs that no
point asks for on its own (the planner flies each line as far as its band's forward images
need, not only as far as its neighbours leave to it), the stretch a line is flown across a
gap of the area (camera off), the transits' length along the strips beyond what part 3b
asks, the turnaround run-in and run-out, and a flight's legs home beyond the first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from . import layout as lay
from .dense_ends import LEAST_SHARE

_Xy = npt.NDArray[np.float64]
#: Slack (m) on the comparisons of places along a line.
_EPS = 1e-6
#: How far in from the area's edge (in raster cells) every point lies within half a cell,
#: along and across, of a cell centre inside the area: half a cell's diagonal.
HALF_DIAGONAL = 0.5 * math.sqrt(2.0) * (1.0 + 1e-6)
#: The most states (the raises of a window's other lines) the forward images' programme keeps.
MAX_STATES = 20_000


@dataclass(frozen=True)
class Strips:
    """One pass's lines: its grid azimuth (deg) and each line's offset across (grid metres
    in the strip frame about ``centre``), sorted."""

    azimuth_deg: float
    centre: tuple[float, float]
    vs: _Xy


def strips_of(
    x: npt.ArrayLike, y: npt.ArrayLike, strip: npt.ArrayLike, pass_no: npt.ArrayLike, grid_heading_deg: npt.ArrayLike
) -> list[Strips]:
    """The passes' lines of a plan's stations (grid coordinates; each station's strip, pass
    and grid heading): each pass's azimuth from its stations' headings, each line's offset
    the mean of its stations'."""
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not len(xs):
        return []
    st, pn = np.asarray(strip), np.asarray(pass_no)
    hd = np.radians(np.asarray(grid_heading_deg, dtype=float))
    centre = (float(xs.mean()), float(ys.mean()))
    out = []
    for p in np.unique(pn).tolist():
        m = pn == p
        # the headings both ways along a line: their doubled angle's mean
        az = 0.5 * math.degrees(math.atan2(float(np.sin(2 * hd[m]).mean()), float(np.cos(2 * hd[m]).mean())))
        _, v = lay.turn(xs[m], ys[m], az % 180.0, *centre)
        keys, inv = np.unique(st[m], return_inverse=True)
        vs = np.bincount(inv, weights=v) / np.bincount(inv)
        out.append(Strips(az % 180.0, centre, np.sort(vs)))
    return out


@dataclass(frozen=True)
class _PassTerms:
    """One pass's parts of the bound (grid metres)."""

    runs_split: float  # every line's intervals each in a run of its own
    runs_and_transits: float  # the cheaper grouping with a spacing a run (one run a line: no transit)
    spacing: float  # the least spacing of the lines with runs (inf: one line)
    forward: float  # the ends' forward images
    home_m: float  # from home to the nearest run
    across_m: float  # the runs' and home's extent across the strips
    odd_m: float  # what the runs and the transits fly along beyond the least runs (:func:`_odd`)
    box_m: float  # a closed path round the places some photos must reach, and home


def path_bound(
    region: BaseGeometry,
    passes: list[Strips],
    along: float,
    across: float,
    base: float,
    forward: int,
    side: int,
    home_xy: tuple[float, float],
    keep_out: BaseGeometry | None = None,
    rows: Rows | None = None,
) -> float | None:
    """The bound (module docstring) on ``region`` (grid metres: the ground the promise is
    kept on) for the lines of ``passes`` with footprints ``along x across`` and photos at
    least ``LEAST_SHARE * base`` apart (grid metres), from ``home_xy`` and back; ``keep_out``:
    the zones the path keeps out of. ``rows``: instead of ``region``, the points the promise
    is kept at (one pass; :func:`cell_rows`). None where no line must see anything."""
    if rows is not None:
        if len(passes) != 1 or not len(rows.v):
            return None
    elif region.is_empty or not passes:
        return None
    else:
        shapely.prepare(region)
    terms = [_pass_terms(region, sp, along, across, base, forward, side, home_xy, keep_out, rows) for sp in passes]
    got = [t for t in terms if t is not None]
    if not got:
        return None
    home = min(t.home_m for t in got)
    box = max(t.box_m for t in got)
    if len(got) == 1:
        t = got[0]
        transits = t.runs_and_transits - (t.spacing if math.isfinite(t.spacing) else 0.0)
        crossings = math.hypot(max(0.0, t.odd_m - t.forward), 2.0 * t.across_m)
        return max(box, t.forward + max(transits + 2.0 * home, t.runs_split + crossings))
    # a crosshatch: each pass's runs and transits, one after the other, and home once
    passes_m = sum(t.forward + t.runs_and_transits - (t.spacing if math.isfinite(t.spacing) else 0.0) for t in got)
    return max(box, passes_m + 2.0 * home)


def _pass_terms(
    region: BaseGeometry,
    sp: Strips,
    a: float,
    across: float,
    base: float,
    forward: int,
    side: int,
    home_xy: tuple[float, float],
    keep_out: BaseGeometry | None,
    rows: Rows | None = None,
) -> _PassTerms | None:
    vs = np.asarray(sp.vs, dtype=float)
    if not len(vs):
        return None
    cx, cy = sp.centre
    got = _row_parts(rows, vs, across, side) if rows is not None else _region_parts(region, sp, vs, across, side)
    if got is None:
        return None
    pu0, pu1, start, (minu, maxu) = got
    win = start[:, None] + np.arange(side)[None, :]
    line = win.ravel()
    c_line, c0, c1 = _merged(line, np.repeat(pu0, side), np.repeat(pu1, side))
    if keep_out is not None and not keep_out.is_empty:
        c_line, c0, c1 = _cut(c_line, c0, c1, vs, a, lay.turn_geom(keep_out, sp.azimuth_deg, cx, cy), minu, maxu)
    if not len(c_line):
        return None
    n = len(vs)
    ext = np.maximum(0.0, c1 - c0 - a)
    used = np.unique(c_line)
    gaps = np.diff(vs[used])
    spacing = float(gaps.min()) if len(gaps) else math.inf
    # each line's first and last interval
    first = np.flatnonzero(np.r_[True, c_line[1:] != c_line[:-1]])
    last = np.r_[first[1:] - 1, len(c_line) - 1]
    grouped = 0.0
    for f, e in zip(first.tolist(), last.tolist()):
        grouped += _grouped(c0[f : e + 1], c1[f : e + 1], a, spacing)
    f0, f1, l0, l1 = (np.full(n, np.nan) for _ in range(4))
    f0[c_line[first]], f1[c_line[first]] = c0[first], c1[first]
    l0[c_line[last]], l1[c_line[last]] = c0[last], c1[last]
    reach = (forward - 1) * LEAST_SHARE * base
    # the gain each line of a part's window pays to give its end point the forward images
    wl = np.clip(win, 0, n - 1)
    with np.errstate(invalid="ignore"):
        ur = pu1[:, None]
        inside_r = (l0[wl] - _EPS <= ur) & (ur <= l1[wl] + _EPS)
        gain_r = np.maximum(0.0, ur + reach - l0[wl] - a) - np.maximum(0.0, l1[wl] - l0[wl] - a)
        ul = pu0[:, None]
        inside_l = (f0[wl] - _EPS <= ul) & (ul <= f1[wl] + _EPS)
        gain_l = np.maximum(0.0, f1[wl] - ul + reach - a) - np.maximum(0.0, f1[wl] - f0[wl] - a)
    single = _single_lines(c_line, first, last, (f0, f1), vs, a, _turned(keep_out, sp))
    gain_r, gain_l = _short_ends(wl, single, inside_r, inside_l, gain_r, gain_l, ur, ul, (f0, f1), a, reach)
    # the ends that lie in every line's end interval of their window, each line's raise the
    # most of the ends it serves, the ends shared out at the least total
    fwd = sum(
        _least_raise(start, np.where(ins, g, 0.0), ins.all(axis=1), side, n)
        for ins, g in ((inside_r, gain_r), (inside_l, gain_l))
    )
    # home: to the nearest place a run's photos may be
    hu, hv = lay.turn(home_xy[0], home_xy[1], sp.azimuth_deg, cx, cy)
    du = np.maximum(0.0, np.maximum(c0 - 0.5 * a - hu, hu - c1 - 0.5 * a))
    home = float(np.hypot(du, vs[c_line] - hv).min())
    top, bottom = max(float(vs[used].max()), hv), min(float(vs[used].min()), hv)
    # some photo gives the area's farthest point along its forward images, and so lies at least
    # that far out: a closed path through those photos and home spans both ways
    far, near = max(maxu - 0.5 * a + reach, float(hu)), min(minu + 0.5 * a - reach, float(hu))
    box = math.hypot(2.0 * max(0.0, far - near), 2.0 * (top - bottom))
    extra = None
    if keep_out is None or keep_out.is_empty:  # a zone may part a line's photos into two runs
        ins = (inside_r.all(axis=1), inside_l.all(axis=1))
        extra = _forced_cover(start, wl, ins, (pu0, pu1), (f0, f1, l0, l1), a, reach, side)
    return _PassTerms(float(ext.sum()), grouped, spacing, fwd, home, top - bottom, _odd(c0, c1, a, extra), box)


@dataclass(frozen=True)
class Rows:
    """Points the promise is kept at, as rows across the strips: each stretch of a row its
    place across ``v`` and its first and last point along, ``u0`` and ``u1`` (grid metres
    in one pass's strip frame). The points of a stretch lie a raster cell apart
    (:func:`cell_rows`), and the bound asks for the stretch's whole length: the photos that
    see them are at most a footprint and a cell apart (the module's first assumption)."""

    v: _Xy
    u0: _Xy
    u1: _Xy


#: What a pass's ground asks of its lines: each part's first and last place along, the first
#: of the ``side`` lines that must see it, and the ground's least and most place along.
_Parts = tuple[_Xy, _Xy, npt.NDArray[np.int64], tuple[float, float]]


def _region_parts(region: BaseGeometry, sp: Strips, vs: _Xy, across: float, side: int) -> _Parts | None:
    """The pieces of ``region`` (grid metres) where exactly ``side`` lines lie within half a
    footprint across, each with its bounds along the strips and its first line."""
    reg = lay.turn_geom(region, sp.azimuth_deg, *sp.centre)
    minu, minv, maxu, maxv = reg.bounds
    half = 0.5 * across
    # the stretches across where the lines within half a footprint stay the same
    bp = np.unique(np.concatenate([vs - half, vs + half, [minv, maxv]]))
    bp = bp[(bp >= minv) & (bp <= maxv)]
    lo, hi = bp[:-1], bp[1:]
    mid = 0.5 * (lo + hi)
    k0 = np.searchsorted(vs, mid - half, side="left")
    k1 = np.searchsorted(vs, mid + half, side="right")
    forced = np.flatnonzero((k1 - k0 == side) & (hi - lo > _EPS))
    if not len(forced):
        return None
    pieces = np.array(
        [shapely.clip_by_rect(reg, minu - 1.0, float(lo[i]), maxu + 1.0, float(hi[i])) for i in forced], dtype=object
    )
    parts, idx = shapely.get_parts(pieces, return_index=True)
    if not len(parts):
        return None
    keep = shapely.area(parts) > 0
    parts, idx = parts[keep], idx[keep]
    if not len(parts):
        return None
    pb = shapely.bounds(parts)
    return pb[:, 0], pb[:, 2], k0[forced][idx], (minu, maxu)


def _row_parts(rows: Rows, vs: _Xy, across: float, side: int) -> _Parts | None:
    """The stretches of ``rows`` that exactly ``side`` lines lie within half a footprint of
    (a line at that distance, to a hair, counted as within: it asks less), and their first
    line."""
    half = 0.5 * across + _EPS
    k0 = np.searchsorted(vs, rows.v - half, side="left")
    k1 = np.searchsorted(vs, rows.v + half, side="right")
    forced = np.flatnonzero(k1 - k0 == side)
    if not len(forced):
        return None
    return rows.u0[forced], rows.u1[forced], k0[forced], (float(rows.u0.min()), float(rows.u1.max()))


def cell_rows(
    mask: npt.NDArray[np.bool_], minu: float, minv: float, cell: float, frame: tuple[float, float, float], sp: Strips
) -> Rows | None:
    """The centres of the cells ``mask`` marks (``[row, column]``, ``cell`` wide from
    ``(minu, minv)`` in the strip frame ``frame`` = (grid azimuth, centre x, centre y)) as
    :class:`Rows` in the strip frame of ``sp``; None where the two frames' azimuths differ."""
    az, fx, fy = frame
    if abs((sp.azimuth_deg - az + 90.0) % 180.0 - 90.0) > 1e-9:  # a 10 km row then 2e-7 m askew
        return None
    padded = np.pad(mask, ((0, 0), (1, 1)))
    step = np.diff(padded.astype(np.int8), axis=1)
    r_on, c_on = np.nonzero(step == 1)  # row-major: each row's stretches in order
    r_off, c_off = np.nonzero(step == -1)
    u0 = minu + (c_on + 0.5) * cell
    u1 = minu + (c_off - 0.5) * cell
    v = minv + (r_on + 0.5) * cell
    # from the raster's frame to the pass's: the same azimuth, another centre (and, by the
    # doubled headings' mean, maybe the opposite sense)
    x0, y0 = lay.unturn(u0, v, az, fx, fy)
    x1, y1 = lay.unturn(u1, v, az, fx, fy)
    a0, b0 = lay.turn(x0, y0, sp.azimuth_deg, *sp.centre)
    a1, b1 = lay.turn(x1, y1, sp.azimuth_deg, *sp.centre)
    return Rows(0.5 * (b0 + b1), np.minimum(a0, a1), np.maximum(a0, a1))


def _turned(zones: BaseGeometry | None, sp: Strips) -> BaseGeometry | None:
    """``zones`` in the strip frame of ``sp``; None where there are none."""
    if zones is None or zones.is_empty:
        return None
    return lay.turn_geom(zones, sp.azimuth_deg, *sp.centre)


def _single_lines(
    c_line: npt.NDArray[np.int64],
    first: npt.NDArray[np.int64],
    last: npt.NDArray[np.int64],
    q: tuple[_Xy, _Xy],
    vs: _Xy,
    a: float,
    zones: BaseGeometry | None,
) -> npt.NDArray[np.bool_]:
    """The lines whose stretch is a single interval (``q``: each line's ``[q0, q1]``) that no
    zone kept out of (``zones``, in the strip frame) comes within a footprint of: a zone there
    may part its photos into two runs."""
    single = np.zeros(len(vs), dtype=bool)
    single[c_line[first[first == last]]] = True
    if zones is not None and single.any():
        ks = np.flatnonzero(single)
        near = np.stack([np.column_stack([q[0][ks] - a, vs[ks]]), np.column_stack([q[1][ks] + a, vs[ks]])], axis=1)
        single[ks[shapely.intersects(shapely.linestrings(near), zones)]] = False
    return single


def _short_ends(
    wl: npt.NDArray[np.int64],
    single: npt.NDArray[np.bool_],
    inside_r: npt.NDArray[np.bool_],
    inside_l: npt.NDArray[np.bool_],
    gain_r: _Xy,
    gain_l: _Xy,
    ur: _Xy,
    ul: _Xy,
    q: tuple[_Xy, _Xy],
    a: float,
    reach: float,
) -> tuple[_Xy, _Xy]:
    """The ends' gains (part x window line) on the lines of a single interval ``[q0, q1]``
    (``single``), raised to what the run pays to take the forward images at all (part 2b of the
    module docstring): a run ``[x, y]`` that sees the interval (``x <= q0 + a/2``,
    ``y >= q1 - a/2``) and holds ``forward`` photos within half a footprint of an end ``u``
    (``x <= u + a/2 - reach``, ``y >= u - a/2 + reach``, ``y - x >= reach``) is at least
    ``max(reach, max(y's) - min(x's))`` long. Where one line's two ends could share their
    photos, each end counts the larger of the old gain and half the new, or the old alone,
    whichever keeps every pair of its ends within what the one run must pay for both."""
    gr, gl = gain_r.copy(), gain_l.copy()
    s_, t_ = q[0] + 0.5 * a, q[1] - 0.5 * a
    for k in np.flatnonzero(single).tolist():
        s, t = float(s_[k]), float(t_[k])
        least = max(0.0, t - s)
        rp, rc = np.nonzero((wl == k) & inside_r)
        lp, lc = np.nonzero((wl == k) & inside_l)
        yr, xr = ur[rp, 0] - 0.5 * a + reach, ur[rp, 0] + 0.5 * a - reach
        yl, xl = ul[lp, 0] - 0.5 * a + reach, ul[lp, 0] + 0.5 * a - reach
        new_r = np.maximum(reach, np.maximum(t, yr) - np.minimum(s, xr)) - least
        new_l = np.maximum(reach, np.maximum(t, yl) - np.minimum(s, xl)) - least
        hi = np.maximum(np.maximum(t, yr)[:, None], yl[None, :])
        lo = np.minimum(np.minimum(s, xr)[:, None], xl[None, :])
        both = np.maximum(reach, hi - lo) - least  # (right end, left end): one run holds both
        old_r, old_l = gain_r[rp, rc], gain_l[lp, lc]
        for cand_r, cand_l in (
            (new_r, new_l),
            (np.maximum(old_r, 0.5 * new_r), np.maximum(old_l, 0.5 * new_l)),
            (old_r, old_l),
        ):
            if not len(cand_r) or not len(cand_l) or bool((cand_r[:, None] + cand_l[None, :] <= both + _EPS).all()):
                gr[rp, rc], gl[lp, lc] = np.maximum(old_r, cand_r), np.maximum(old_l, cand_l)
                break
    return gr, gl


def _odd(c0: _Xy, c1: _Xy, a: float, extra: tuple[_Xy, _Xy] | None = None) -> float:
    """What the runs and the transits (and the legs home) fly along the strips beyond the
    least runs ``[c0 + a/2, c1 - a/2]``: a closed path crosses every place along an even
    number of times, and the runs there at least as many times as there are least runs
    over it, and more where ``extra`` (intervals ``[e0, e1]``, each one run more over it:
    :func:`_forced_cover`) says; so it flies along at least ``2 * ceil(c / 2)`` at each place
    where ``c`` runs lie, and this is that less the least runs' length."""
    long = c1 - c0 > a
    s0, s1 = c0[long] + 0.5 * a, c1[long] - 0.5 * a
    least = float((s1 - s0).sum())
    if extra is not None:
        s0, s1 = np.concatenate([s0, extra[0]]), np.concatenate([s1, extra[1]])
    if not len(s0):
        return 0.0
    at = np.concatenate([s0, s1])
    step = np.concatenate([np.ones(len(s0)), -np.ones(len(s0))])
    order = np.argsort(at, kind="stable")
    count = np.round(np.cumsum(step[order])[:-1]).astype(np.int64)
    flown = float((np.diff(at[order]) * 2 * ((count + 1) // 2)).sum())
    return max(0.0, flown - least)


def _forced_cover(
    start: npt.NDArray[np.int64],
    wl: npt.NDArray[np.int64],
    ends: tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]],
    u: tuple[_Xy, _Xy],  # each part's first and last place along
    q: tuple[_Xy, _Xy, _Xy, _Xy],
    a: float,
    reach: float,
    side: int,
) -> tuple[_Xy, _Xy]:
    """The places along where the runs must lie over more than the least runs: (starts, ends)
    of intervals, each one run more (``ends``: the parts' last ends that ask, and their first
    ends that ask; ``q``: each line's first and last interval).

    An end ``u`` of a part (``ends``: those that lie in every line's end interval of their
    window ``start, .., start + side - 1``) is seen by every line of its window, and one of
    them gives it ``forward`` photos within half a footprint: that line's run holds them and
    the photo that sees ``u``, so it reaches from its end interval's least run out to at
    least ``u - a/2 + reach`` (a last end; a first end mirrored), where no least run of
    that line lies. Which line is the plan's, so what is sure is the stretch beyond every
    window line's least run end: ``[max(l0 + a/2, l1 - a/2), u - a/2 + reach]``. At each
    place the windows that share no line each add a run (two ends whose windows share a
    line may be served by one run), and a last end's and a first end's lines are never the
    same there (a line's first end lies before its last)."""
    f0, f1, l0, l1 = q
    reach_r = np.maximum(l0 + 0.5 * a, l1 - 0.5 * a)  # each line: beyond its last least run
    reach_l = np.minimum(f1 - 0.5 * a, f0 + 0.5 * a)
    out0: list[_Xy] = []
    out1: list[_Xy] = []
    for last, mine, uu in ((False, ends[1], u[0]), (True, ends[0], u[1])):
        if not mine.any():
            continue
        w = wl[mine]
        if last:
            lo, hi = reach_r[w].max(axis=1), uu[mine] - 0.5 * a + reach
        else:
            lo, hi = uu[mine] + 0.5 * a - reach, reach_l[w].min(axis=1)
        ok = hi > lo + _EPS
        if not ok.any():
            continue
        s0, g0, g1 = _window_unions(start[mine][ok], lo[ok], hi[ok])
        cuts = np.unique(np.concatenate([g0, g1]))
        mid = 0.5 * (cuts[:-1] + cuts[1:])
        on = (g0[None, :] < mid[:, None]) & (mid[:, None] < g1[None, :])  # (stretch, end)
        for k in np.flatnonzero(on.any(axis=1)).tolist():
            picked, free = 0, -1
            for s in np.unique(s0[on[k]]).tolist():  # the most windows sharing no line: earliest first
                if s > free:
                    picked, free = picked + 1, s + side - 1
            out0.append(np.full(picked, cuts[k]))
            out1.append(np.full(picked, cuts[k + 1]))
    if not out0:
        return np.empty(0), np.empty(0)
    return np.concatenate(out0), np.concatenate(out1)


def _window_unions(start: npt.NDArray[np.int64], g0: _Xy, g1: _Xy) -> tuple[npt.NDArray[np.int64], _Xy, _Xy]:
    """The intervals ``[g0, g1]`` of each window (its first line ``start``) merged where they
    overlap: a window adds one run over a place however many of its ends reach there."""
    order = np.lexsort((g0, start))
    s, a, b = start[order], g0[order], g1[order]
    keep_s: list[int] = []
    keep_a: list[float] = []
    keep_b: list[float] = []
    for k, x0, x1 in zip(s.tolist(), a.tolist(), b.tolist()):
        if keep_s and keep_s[-1] == k and x0 <= keep_b[-1]:
            keep_b[-1] = max(keep_b[-1], x1)
        else:
            keep_s.append(k)
            keep_a.append(x0)
            keep_b.append(x1)
    return np.asarray(keep_s, dtype=np.int64), np.asarray(keep_a), np.asarray(keep_b)


def _merged(line: npt.NDArray[np.int64], u0: _Xy, u1: _Xy) -> tuple[npt.NDArray[np.int64], _Xy, _Xy]:
    """Each line's intervals merged where they overlap or touch: (line, start, end) of each
    union's pieces, by line and then along it."""
    order = np.lexsort((u0, line))
    ln, a, b = line[order], u0[order] - u0.min(), u1[order] - u0.min()
    span = float(b.max()) + 1.0
    shift = ln.astype(float) * 2.0 * span  # every line's places above the last line's
    reach = np.maximum.accumulate(b + shift) - shift
    new = np.r_[True, (ln[1:] != ln[:-1]) | (a[1:] > reach[:-1] + _EPS)]
    s = np.flatnonzero(new)
    e = np.r_[s[1:] - 1, len(a) - 1]
    return ln[s], a[s] + u0.min(), reach[e] + u0.min()


def _cut(
    c_line: npt.NDArray[np.int64],
    c0: _Xy,
    c1: _Xy,
    vs: _Xy,
    a: float,
    zones: BaseGeometry,
    minu: float,
    maxu: float,
) -> tuple[npt.NDArray[np.int64], _Xy, _Xy]:
    """The intervals with each line cut where it crosses a zone ``[z0, z1]``: what only the
    photos on one side of it can see, each side on its own; the stretch
    ``(min(z0, z1 - a/2), max(z1, z0 + a/2))`` (seen from either side, or from neither) left out."""
    used = np.unique(c_line)
    ends = np.stack(
        [
            np.column_stack([np.full(len(used), minu - 2 * a), vs[used]]),
            np.column_stack([np.full(len(used), maxu + 2 * a), vs[used]]),
        ],
        axis=1,
    )
    hits = shapely.intersection(shapely.linestrings(ends), zones)
    parts, own = shapely.get_parts(hits, return_index=True)
    keep = ~shapely.is_empty(parts)
    parts, own = parts[keep], own[keep]
    if not len(parts):
        return c_line, c0, c1
    zb = shapely.bounds(parts)
    z0, z1 = zb[:, 0], zb[:, 2]
    r0, r1 = np.minimum(z0, z1 - 0.5 * a), np.maximum(z1, z0 + 0.5 * a)
    cut: dict[int, list[tuple[float, float]]] = {}
    for k, x0, x1 in zip(used[own].tolist(), r0.tolist(), r1.tolist()):
        cut.setdefault(int(k), []).append((x0, x1))
    out_l: list[int] = []
    out0: list[float] = []
    out1: list[float] = []
    for k, x0, x1 in zip(c_line.tolist(), c0.tolist(), c1.tolist()):
        pieces = [(x0, x1)]
        for r_lo, r_hi in cut.get(int(k), ()):
            pieces = [q for p in pieces for q in _minus(p, r_lo, r_hi)]
        for p0, p1 in pieces:
            out_l.append(int(k))
            out0.append(p0)
            out1.append(p1)
    return np.asarray(out_l, dtype=np.int64), np.asarray(out0, dtype=float), np.asarray(out1, dtype=float)


def _minus(p: tuple[float, float], lo: float, hi: float) -> list[tuple[float, float]]:
    """Interval ``p`` less the open interval ``(lo, hi)``."""
    a, b = p
    if hi <= a or lo >= b:
        return [p]
    return [q for q in ((a, lo), (hi, b)) if q[1] >= q[0]]


def _grouped(c0: _Xy, c1: _Xy, a: float, spacing: float) -> float:
    """The least over the ways of flying one line's intervals (sorted) in runs of
    neighbouring intervals of the runs' lengths and a spacing a run; one line alone (no
    spacing, ``inf``) flies them in one run."""
    if not math.isfinite(spacing):
        return max(0.0, float(c1[-1] - c0[0]) - a)
    best = np.zeros(len(c0) + 1)
    for t in range(1, len(c0) + 1):
        best[t] = float(np.min(best[:t] + np.maximum(0.0, c1[t - 1] - c0[:t] - a))) + spacing
    return float(best[-1])


def _least_raise(start: npt.NDArray[np.int64], gain: _Xy, ends: npt.NDArray[np.bool_], side: int, n: int) -> float:
    """The least total of the lines' raises ``c_k >= 0`` such that every end (``ends``: the
    rows of ``gain`` that ask) has a line ``start + i`` of its window with
    ``c_{start + i} >= gain[row, i]``: a line that gives several ends their forward images
    reaches as far as the farthest of them asks, once.

    Exact, by a dynamic programme along the lines whose state is the raises of the window's
    other ``side - 1`` lines; each line's raise is 0 or one of the gains asked of it. Where
    the states would be too many, the most that ends sharing no line ask
    (:func:`_scheduled`, at most the least total)."""
    rows = np.flatnonzero(ends & (gain.max(axis=1) > _EPS)) if len(gain) else np.empty(0, dtype=np.int64)
    if not len(rows):
        return 0.0
    rows = _undominated(rows, start, gain)
    g, s0 = gain[rows], start[rows]
    levels: list[list[float]] = [[0.0] for _ in range(n)]
    for i in range(side):
        for k, v in zip((s0 + i).tolist(), g[:, i].tolist()):
            if v > _EPS:
                levels[k].append(v)
    levels = [sorted(set(lv)) for lv in levels]
    closing: dict[int, list[int]] = {}  # the ends whose window's last line is k
    for r, k in enumerate((s0 + side - 1).tolist()):
        closing.setdefault(k, []).append(r)
    states: dict[tuple[float, ...], float] = {(0.0,) * (side - 1): 0.0}
    for k in range(n):
        nxt: dict[tuple[float, ...], float] = {}
        asks = closing.get(k, [])
        for state, cost in states.items():
            for c in levels[k]:
                window = (*state, c)
                if all(any(window[i] >= g[r, i] - _EPS for i in range(side)) for r in asks):
                    key = window[1:]
                    if cost + c < nxt.get(key, math.inf):
                        nxt[key] = cost + c
        states = nxt
        if len(states) > MAX_STATES:
            return _scheduled(s0, g.min(axis=1), side, n)
    return min(states.values())


def _undominated(rows: npt.NDArray[np.int64], start: npt.NDArray[np.int64], gain: _Xy) -> npt.NDArray[np.int64]:
    """Of the ends ``rows``, those no other end of the same window asks at least as much of
    on every line (a raise that serves it serves them; of equal ends, the first)."""
    keep = []
    for s in np.unique(start[rows]).tolist():
        mine = rows[start[rows] == s]
        g = gain[mine]
        ge = (g[None, :, :] >= g[:, None, :]).all(axis=2)  # [i, j]: j asks at least i's
        strict = (g[None, :, :] > g[:, None, :]).any(axis=2)  # exact: the order is transitive
        earlier = np.arange(len(mine))[None, :] < np.arange(len(mine))[:, None]
        beaten = (ge & (strict | earlier)).any(axis=1)
        keep.append(mine[~beaten])
    return np.concatenate(keep) if keep else rows


def _scheduled(start: npt.NDArray[np.int64], weight: _Xy, side: int, n: int) -> float:
    """The most the ends ask that share no line: windows ``[start, start + side)`` of
    ``weight`` each, at most one on a line (weighted interval scheduling over the lines)."""
    w = np.zeros(n + 1)
    if len(start):
        np.maximum.at(w, np.clip(start, 0, n), weight)
    best = np.zeros(n + side + 1)  # best[j]: the most from windows that end before line j
    for j in range(n):
        best[j + 1] = max(best[j + 1], best[j])
        if w[j] > 0:
            best[j + side] = max(best[j + side], best[j] + w[j])
    return float(best.max())
