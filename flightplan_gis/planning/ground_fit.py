"""The ground fit: over a DEM, the base and the strip spacing are narrowed where the ground
needs it, and the runs and outermost strips extended, until the promise holds on the real
ground: each cell of the DEM's ground projected into every image (:mod:`.ground`).

The fit is judged by the promise itself (every point seen by floor(1/(1-forward)) images of
one strip and from floor(1/(1-side)) strips), not by a pair measure: the share two unequal
footprints share of the larger one punishes a small photo lying wholly inside a large one,
and narrowing the whole plan by its worst pair cost many times the images the promise
needs (an 80 m cliff cut to 7 % of the flat base). A shortfall of images along the strips
narrows the base on the stretches of the lines whose photos see it, a shortfall of strips
closes up the strip pair beside it, 5 % at a time; the edges are
reached farther by the least share of its footprint any station reaches on the ground.
The pair overlaps on the ground are still measured and printed, as figures.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import shapely

from .. import hooks
from .. import photogrammetry as pg
from ..arrays import unique_sorted
from ..results import percent
from ..said import Kind, Said, without
from .ground_promise import (
    Framed,
    counted_passes,
    ground_footprints,
    in_sight_of,
    promise_on_the_ground,
    reach_shares,
)

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from ..imaging import Figures, ImagingSetup
    from ..model import FlightPlan, PlanSettings, Stations
    from ..promise import Measured

#: each narrowing step scales the base (or the spacing) by this
FIT_STEP = 0.95
#: at most this many narrowing steps (0.95^16: 44 % of the flat ground's base)
GROUND_FITS = 16
#: at most this many times the runs and outer strips are reached farther, never counting on
#: less than this share of the footprint
EDGE_FITS = 3
MIN_REACH = 0.5


#: a stretch of a layout line, the interval from its lattice station j to j + 1 (pass from 1,
#: the line's index among the pass's, j) -> the base there, as a share of the layout's
RunShares = dict[tuple[int, int, int], float]
#: a pair of neighbouring strips (pass from 1, the first strip's number) -> their spacing, as a
#: share of the layout's
GapShares = dict[tuple[int, int], float]


@dataclass(frozen=True)
class Edit:
    """A layout the fit asks the planner for, on the first plan's azimuth and figures: the
    speed, the shares of the footprint the runs' ends and the outermost strips count on, the
    stretches whose base is narrowed and the strip pairs closed up (a share of the layout's
    each). The fit yields it; the planner lays it out and sends the plan back."""

    speed_ms: float
    reach: tuple[float, float] = (1.0, 1.0)
    narrowed: RunShares = field(default_factory=dict)
    closer: GapShares = field(default_factory=dict)


#: The fit as the planner drives it: it yields the layouts it wants judged, is sent each one's
#: plan, and returns the plan fitted.
Refiner = Generator[Edit, "FlightPlan", "Fitted"]


def fit_to_the_ground(setup: ImagingSetup, settings: PlanSettings, g: Figures, plan: FlightPlan) -> Refiner:
    """The plan over a DEM: the first plan (``plan``, on the flat ground's figures ``g``)
    narrowed and extended until the promise holds on the ground (:data:`GROUND_FITS` steps
    at most). A refiner: each layout it tries is an :class:`Edit` it yields, and the planner
    sends back that layout's plan (on the first plan's azimuth); it returns the plan with the
    best promise, the first found, its promise and pair overlaps on the ground measured and
    said. The fit calls no stage of the planner itself."""
    chosen = settings
    survey_speed = plan.speed_ms
    shares: RunShares = {}
    closer: GapShares = {}
    best: OnTheGround | None = None
    for step in range(GROUND_FITS + 1):
        hooks.checkpoint("the promise on the ground")
        kf, ks = min(shares.values(), default=1.0), min(closer.values(), default=1.0)
        if step:
            slowest = min(float(pg.max_speed_ms(float(g.base_m) * kf, setup.epoch_s)), settings.max_speed_ms)
            if slowest < settings.min_speed_ms:  # a base narrower than the slowest survey speed allows
                break
            # the narrowed stretches are flown at their own speed, the rest at the first plan's
            plan = yield Edit(survey_speed, narrowed=dict(shares), closer=dict(closer))
        fitted = yield from kept_at_the_edges(counted_on_the_ground(replace(plan, settings=chosen)), (shares, closer))
        if fitted.plan.coverage.promised >= 1.0:  # said kept only on the fine cells
            fitted = counted_on_the_ground(fitted.plan, fine=True, footprints=fitted.footprints)
        plan = replace(
            fitted.plan, coverage=replace(fitted.plan.coverage, ground_narrowed=(round(kf, 4), round(ks, 4)))
        )
        if best is None or plan.coverage.promised > best.plan.coverage.promised:
            best = replace(fitted, plan=plan)
        cov = plan.coverage
        if cov.promised >= 1.0:
            break
        short_f, short_s = cov.images_min < cov.forward_images, cov.strips_min < cov.side_strips
        if not (short_f or short_s):
            break
        if best.framed is not None:  # not held through the next count (counted again if it stays best)
            best = replace(best, framed=None)
        if short_f:  # the stretches whose photos see a cell short along their strip, each 5 % denser
            for key in short_stretches(fitted):
                shares[key] = shares.get(key, 1.0) * FIT_STEP
        if short_s:  # the strip pairs beside a cell short of strips, each 5 % closer
            for gap in short_gaps(fitted):
                closer[gap] = closer.get(gap, 1.0) * FIT_STEP
    assert best is not None  # the loop's first pass always plans
    best = replace(best, plan=_said_narrowed(best.plan, closer))
    fwd, side = ground_overlaps(best.plan, best.footprints)
    cov = replace(
        best.plan.coverage,
        ground_forward_min=round(float(fwd.min()) if fwd.size else 1.0, 4),
        ground_side_min=round(float(side.min()) if side.size else 1.0, 4),
    )
    return Fitted(replace(best, plan=replace(best.plan, coverage=cov)))


@dataclass(frozen=True)
class Fitted:
    """A plan fitted to the ground, its promise counted in the images' frames; :meth:`seen`
    counts it on what the cameras see. Apart, so that of two plans (the sensor's two ways
    round) only the one kept is counted in sight: the choice between them does not depend
    on it."""

    counted: OnTheGround

    @property
    def plan(self) -> FlightPlan:
        return self.counted.plan

    def seen(self) -> FlightPlan:
        """The plan with its promise counted in the cameras' sight (:func:`in_sight`), and said."""
        out = in_sight(self.counted)
        cov = out.coverage
        if cov.promised < 1.0 and not cov.hidden:
            out = replace(
                out,
                warnings=without(out.warnings, Kind.PROMISE_SHORT)
                + (
                    Said(
                        f"the overlap promise ({cov.forward_images} images of one strip, {cov.side_strips} strips) is "
                        f"kept on {percent(cov.promised)} % of the area on the real ground (the DEM's cells "
                        "projected into the images), short of it where the ground rises or falls too steeply for this "
                        "height; fly higher. The gaps are in the outputs' promise_gaps layer",
                        Kind.PROMISE_SHORT,
                    ),
                ),
            )
        return out


@dataclass(frozen=True)
class OnTheGround:
    """A plan with its promise counted on the ground, the footprints it was counted on
    (cast once, used by the count, the edges' reach and the pair overlaps) and the cells
    short of images along a strip (:class:`.ground.GroundCount`)."""

    plan: FlightPlan
    footprints: np.ndarray
    short_along_xy: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    short_along_strip: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    short_across_xy: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    short_across_pass: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    fine: bool = False  # counted on the fine cells
    #: the count on what the cameras see, where it was counted with this one
    #: (:attr:`.ground_promise.GroundCount.in_sight`)
    in_sight: tuple[Measured, BaseGeometry | None, float | None] | None = None
    #: the fine count's pairs in the frames (:attr:`.ground_promise.GroundCount.framed`)
    framed: Framed | None = None


def short_gaps(counted: OnTheGround, chunk: int = 512) -> set[tuple[int, int]]:
    """The strip pairs to close up: for every cell short of strips, the two strips of its pass
    nearest it (the least distance to any of their stations), when they are neighbours."""
    pts, passes = counted.short_across_xy, counted.short_across_pass
    st = counted.plan.stations
    out: set[tuple[int, int]] = set()
    own_pass = counted_passes(counted.plan)
    for p in unique_sorted(passes) if len(passes) else ():
        mine = np.flatnonzero(own_pass == p)
        order = mine[np.argsort(st.strip[mine], kind="stable")]
        strips = st.strip[order]
        firsts = np.flatnonzero(np.concatenate([[True], strips[1:] != strips[:-1]]))
        if len(firsts) < 2:
            continue
        numbers = strips[firsts]
        cells = pts[passes == p]
        for c0 in range(0, len(cells), chunk):
            c = cells[c0 : c0 + chunk]
            d = np.hypot(c[:, :1] - st.x[order][None, :], c[:, 1:] - st.y[order][None, :])
            near = np.minimum.reduceat(d, firsts, axis=1)  # per cell, per strip
            two = np.argsort(near, axis=1)[:, :2]
            a, b = numbers[two[:, 0]], numbers[two[:, 1]]
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            out.update((int(p), int(k)) for k in lo[hi == lo + 1].tolist())
    return out


def short_stretches(counted: OnTheGround) -> set[tuple[int, int, int]]:
    """The stretches of the layout's lines to narrow, as lattice intervals (pass, line, j):
    for every cell short of images along its best strip (the strip whose photos would keep
    it), the intervals between the stations of that strip whose ground footprints see it,
    and one more on either side."""
    pts = counted.short_along_xy
    st, plan = counted.plan.stations, counted.plan
    if not len(pts) or st.lattice is None:
        return set()
    cell, fp = shapely.STRtree(counted.footprints).query(shapely.points(pts), predicate="intersects")
    own = st.strip[fp] == counted.short_along_strip[cell]
    cell, fp = cell[own], fp[own]
    lines = np.array([plan.segments[int(i)].key for i in st.segment[fp]], dtype=np.int64).reshape(-1, 2)
    at = st.lattice[fp]
    out: set[tuple[int, int, int]] = set()
    if not len(cell):
        return out
    order = np.lexsort((lines[:, 1], lines[:, 0], cell))  # by cell, then pass and line
    cell, lines, at = cell[order], lines[order], at[order]
    new = np.concatenate([[True], (np.diff(cell) != 0) | np.any(np.diff(lines, axis=0) != 0, axis=1)])
    starts = np.flatnonzero(new)
    lo = np.floor(np.minimum.reduceat(at, starts) + 1e-6).astype(np.int64) - 1
    hi = np.ceil(np.maximum.reduceat(at, starts) - 1e-6).astype(np.int64) + 1
    for (pn, line), a, b in zip(lines[starts].tolist(), lo.tolist(), hi.tolist()):
        out.update((pn, line, j) for j in range(a, b))
    return out


def _said_narrowed(plan: FlightPlan, closer: GapShares) -> FlightPlan:
    """The plan with a note of the stretches the fit narrowed and the strip pairs it closed
    up, if any, and the least base flown as a share of the layout's
    (``Coverage.ground_narrowed``'s first)."""
    base = float(plan.figures.base_m)
    narrow = [s for s in plan.segments if s.trigger_distance_m < base * (1 - 1e-9)]
    if closer and plan.coverage.ground_narrowed is not None:
        plan = replace(
            plan,
            notes=plan.notes
            + (
                f"the ground needs more strips between {len(closer)} strip pairs: they are flown closer, down to "
                f"{min(closer.values()) * 100:.0f} % of the spacing (the strips beyond them close up)",
            ),
        )
    if not narrow:
        return plan
    least = min(s.trigger_distance_m for s in plan.segments) / base
    lines = {s.key for s in narrow}
    photos = sum(s.last - s.first + 1 for s in narrow)
    note = (
        f"the ground needs more images along {len(lines)} of the {len({s.key for s in plan.segments})} flight "
        f"lines: {len(narrow)} stretches ({photos} of the {plan.images} photos) have a narrower base, down to "
        f"{least * 100:.0f} % of the flat ground's, each with its own trigger distance"
    )
    ks = (plan.coverage.ground_narrowed or (1.0, 1.0))[1]
    cov = replace(plan.coverage, ground_narrowed=(round(least, 4), ks))
    return replace(plan, notes=plan.notes + (note,), coverage=cov)


def counted_on_the_ground(
    plan: FlightPlan, fine: bool = False, sight: bool = False, footprints: np.ndarray | None = None
) -> OnTheGround:
    """The plan with the promise counted on the ground its images see (:mod:`.ground`) in
    place of the level rectangles the layout was drawn with; ``fine``: on the fine cells (the
    count a plan is said to keep the promise by); ``sight``: in sight of the cameras too;
    ``footprints``: the stations' footprints on the ground, where they are cast already."""
    fps = ground_footprints(plan) if footprints is None else footprints
    # the fine count's pairs are kept: the count in sight of the plan kept marches them
    count = promise_on_the_ground(plan, fps, fine, sight=sight, keep=fine and not sight)
    measured, gaps, top = count.measured, count.gaps, count.highest_above_m
    cov = replace(plan.coverage, **measured, on_ground=True)
    # the layout's warnings on level rectangles give way to the ground's
    warnings = without(plan.warnings, Kind.PROMISE_SHORT, Kind.HIGH_ABOVE)
    limit = plan.settings.height_warning_m
    if top > limit and top > plan.height_m + 1e-6:
        warnings += (
            Said(
                f"over the terrain the aircraft reaches {top:.0f} m above the lowest ground its photos see "
                f"(footprints cast onto the DEM; the target is {plan.height_m:.0f} m), above {limit:g} m: check "
                "the airspace rules",
                Kind.HIGH_ABOVE,
            ),
        )
    return OnTheGround(
        replace(plan, coverage=cov, promise_gaps=gaps, warnings=warnings),
        fps,
        count.short_along_xy,
        count.short_along_strip,
        count.short_across_xy,
        count.short_across_pass,
        fine,
        count.in_sight,
        count.framed,
    )


def in_sight(counted: OnTheGround) -> FlightPlan:
    """The plan with the promise counted on what its cameras see: where the DEM's roofs,
    walls, trees or crests hide ground in an image's frame from its camera
    (:func:`.ground_promise.promise_on_the_ground` with ``sight``), the coverage, its gaps and
    its warning are those of the ground in sight, and the share hidden is said. A plan with
    nothing hidden is returned as it is."""
    plan = counted.plan
    seen = counted.in_sight
    if seen is None and counted.framed is not None:
        seen = in_sight_of(plan, counted.framed)
    elif seen is None:
        seen = promise_on_the_ground(plan, counted.footprints, counted.fine, sight=True).in_sight
        assert seen is not None  # counted in sight
    measured, gaps, hidden = seen
    if all(plan.coverage.to_dict().get(k) == v for k, v in measured.items()):
        return plan
    cov = replace(plan.coverage, **measured, hidden=hidden)
    warnings = plan.warnings
    if hidden:
        warnings = without(warnings, Kind.PROMISE_SHORT) + (
            Said(
                f"the overlap promise ({cov.forward_images} images of one strip, {cov.side_strips} strips) is "
                f"kept on {percent(cov.promised)} % of the area on the ground its cameras see: the DEM's relief "
                f"(roofs, walls, trees, crests) hides {percent(hidden)} % of the area from the cameras whose "
                "images frame it; a higher flight or oblique photos see more of it. The gaps are "
                "in the outputs' promise_gaps layer",
                Kind.PROMISE_SHORT,
            ),
        )
    return replace(plan, coverage=cov, promise_gaps=gaps, warnings=warnings)


def kept_at_the_edges(
    counted: OnTheGround, denser: tuple[RunShares, GapShares]
) -> Generator[Edit, FlightPlan, OnTheGround]:
    """Where the ground at the area's edge rises above the ground under the last stations,
    their real footprints reach less far than the layout counted: the runs are extended and
    the outermost strips moved out by the shortfall (the least share of its nominal
    half-length and half-width any station's footprint reaches on the ground), up to
    :data:`EDGE_FITS` times, while the promise on the ground improves (each a layout yielded,
    as by :func:`fit_to_the_ground`)."""
    reach = (1.0, 1.0)
    for _ in range(EDGE_FITS):
        plan = counted.plan
        if plan.coverage.promised >= 1.0:
            break
        fa, fc = reach_shares(plan, counted.footprints)
        if (fa >= 0.999 or reach[0] <= MIN_REACH) and (fc >= 0.999 or reach[1] <= MIN_REACH):
            break
        reach = (max(reach[0] * min(fa, 0.999), MIN_REACH), max(reach[1] * min(fc, 0.999), MIN_REACH))
        speed = min(float(plan.figures.max_speed_ms), plan.settings.max_speed_ms)
        other = yield Edit(speed, reach, dict(denser[0]), dict(denser[1]))
        other_counted = counted_on_the_ground(replace(other, settings=plan.settings))
        if other_counted.plan.coverage.promised <= plan.coverage.promised:
            break
        counted = other_counted
    return counted


def ground_overlaps(plan: FlightPlan, fps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Over a DEM, the overlap on the real ground of each photo with the next of its run
    (forward) and with the nearest photo of the neighbouring strip (side): their footprints
    cast onto the DEM (``fps``, :func:`.ground.ground_footprints`), the shared area over each
    one's area, the smaller."""
    st = plan.stations
    same = st.segment[1:] == st.segment[:-1]
    fwd = _shared(fps[:-1][same], fps[1:][same])
    k = plan.area.scale_factor  # grid metres
    a, b = _side_neighbours(st, float(plan.figures.line_spacing_m) * k, float(plan.figures.base_m) * k)
    return fwd, _shared(fps[a], fps[b])


def _shared(fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    if len(fa) == 0:
        return np.array([])
    inter = shapely.area(shapely.intersection(fa, fb))
    return np.asarray(np.minimum(inter / shapely.area(fa), inter / shapely.area(fb)), dtype=float)


def _side_neighbours(st: Stations, spacing: float, base: float) -> tuple[np.ndarray, np.ndarray]:
    """Each station and the station of the next strip (same pass) beside it: the nearest along
    the strip, within half a base (a pass's stations share one lattice) and a strip and a half
    across; a strip's end with no neighbour beside it has no side pair."""
    pass_no = st.pass_no if st.pass_no is not None else np.ones(len(st.x), dtype=int)
    out_a, out_b = [], []
    for p in unique_sorted(pass_no):
        inp = pass_no == p
        h = math.radians(float(st.grid_heading_deg[np.flatnonzero(inp)[0]]))
        u = st.x * math.sin(h) + st.y * math.cos(h)  # along the strips
        for k in unique_sorted(st.strip[inp]):
            a = np.flatnonzero(inp & (st.strip == k))
            b = np.flatnonzero(inp & (st.strip == k + 1))
            if len(b) == 0:
                continue
            b = b[np.argsort(u[b])]
            j = np.clip(np.searchsorted(u[b], u[a]), 1, len(b) - 1) if len(b) > 1 else np.zeros(len(a), dtype=int)
            cand = np.stack([b[np.maximum(j - 1, 0)], b[j]], axis=1)
            d = np.hypot(st.x[cand] - st.x[a, None], st.y[cand] - st.y[a, None])
            near, dist = cand[np.arange(len(a)), d.argmin(axis=1)], d.min(axis=1)
            ok = (dist < 1.5 * spacing) & (np.abs(u[near] - u[a]) < 0.5 * base)  # beside it, not past its end
            out_a.append(a[ok])
            out_b.append(near[ok])
    if not out_a:
        return np.array([], dtype=int), np.array([], dtype=int)
    return np.concatenate(out_a), np.concatenate(out_b)
