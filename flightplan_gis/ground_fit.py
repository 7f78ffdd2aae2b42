"""The ground fit (issue #27): over a DEM, the base and the strip spacing are narrowed, and
the runs and outermost strips extended, until the promise holds on the real ground, counted
on the footprints cast onto the DEM (:mod:`.ground`).

The fit is judged by the promise itself (every point seen by floor(1/(1-forward)) images of
one strip and from floor(1/(1-side)) strips), not by a pair measure: the share two unequal
footprints share of the larger one punishes a small photo lying wholly inside a large one,
and narrowing the whole plan by its worst pair cost many times the images the promise
needs (an 80 m cliff cut to 7 % of the flat base). A shortfall of images along the strips
narrows the base, of strips across them the spacing, 5 % at a time; the edges are
reached farther by the least share of its footprint any station reaches on the ground.
The pair overlaps on the ground are still measured and printed, as figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np
import shapely

from . import hooks
from . import photogrammetry as pg
from .arrays import unique_sorted
from .ground import ground_footprints, promise_on_the_ground, reach_shares
from .results import percent

if TYPE_CHECKING:
    from .imaging import Figures, ImagingSetup
    from .model import FlightPlan, PlanSettings, Stations

#: each narrowing step scales the base (or the spacing) by this
FIT_STEP = 0.95
#: at most this many narrowing steps (0.95^16: 44 % of the flat ground's base)
GROUND_FITS = 16
#: at most this many times the runs and outer strips are reached farther, never counting on
#: less than this share of the footprint
EDGE_FITS = 3
MIN_REACH = 0.5
#: how the warning of a promise not kept everywhere begins
PROMISE_SHORT = "the overlap promise ("
#: how the height warning begins (the layout's, on level rectangles, is replaced by the ground's)
HIGH_ABOVE = "over the terrain the aircraft reaches "


class Replan(Protocol):
    """The pipeline's planner on other figures: the settings (the azimuth fixed), the layout's
    figures, the speed and the shares of the footprint the edges count on."""

    def __call__(
        self, fixed: PlanSettings, g: Figures, speed: float, reach: tuple[float, float] = ...
    ) -> FlightPlan: ...


def fit_to_the_ground(
    setup: ImagingSetup, settings: PlanSettings, g: Figures, plan: FlightPlan, replan: Replan
) -> FlightPlan:
    """The plan over a DEM: the first plan (``plan``, on the flat ground's figures ``g``)
    narrowed and extended until the promise holds on the ground (:data:`GROUND_FITS` steps
    at most), on the first plan's azimuth, by ``replan``; the plan with the best promise, the
    first found, is kept, its promise and pair overlaps on the ground measured and said."""
    chosen = settings
    fixed = settings if settings.azimuth_deg is not None else replace(settings, azimuth_deg=plan.azimuth_deg)
    kf = ks = 1.0
    best: OnTheGround | None = None
    for step in range(GROUND_FITS + 1):
        hooks.checkpoint("the promise on the ground")
        if step:
            g2 = narrowed(setup, g, kf, ks)
            speed = min(float(g2.max_speed_ms), settings.max_speed_ms)
            if speed < settings.min_speed_ms:  # a base narrower than the slowest survey speed allows
                break
            plan = replan(fixed, g2, speed)
        fitted = kept_at_the_edges(counted_on_the_ground(replace(plan, settings=chosen)), replan, fixed)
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
        kf *= FIT_STEP if short_f else 1.0
        ks *= FIT_STEP if short_s else 1.0
    assert best is not None  # the loop's first pass always plans
    fwd, side = ground_overlaps(best.plan, best.footprints)
    cov = replace(
        best.plan.coverage,
        ground_forward_min=round(float(fwd.min()) if fwd.size else 1.0, 4),
        ground_side_min=round(float(side.min()) if side.size else 1.0, 4),
    )
    out = replace(best.plan, coverage=cov)
    if cov.promised < 1.0:
        out = replace(
            out,
            warnings=tuple(w for w in out.warnings if not w.startswith(PROMISE_SHORT))
            + (
                f"{PROMISE_SHORT}{cov.forward_images} images of one strip, {cov.side_strips} strips) is kept on "
                f"{percent(cov.promised)} % of the area on the real ground (footprints cast onto the DEM), short "
                "of it where the ground rises or falls too steeply for this height; fly higher. The gaps are in "
                "the outputs' promise_gaps layer",
            ),
        )
    return out


@dataclass(frozen=True)
class OnTheGround:
    """A plan with its promise counted on the ground, and the footprints it was counted on
    (cast once, used by the count, the edges' reach and the pair overlaps)."""

    plan: FlightPlan
    footprints: np.ndarray


def counted_on_the_ground(plan: FlightPlan) -> OnTheGround:
    """The plan with the promise counted on its footprints cast onto the ground
    (:mod:`.ground`) in place of the level rectangles the layout was drawn with."""
    fps = ground_footprints(plan)
    measured, gaps, top = promise_on_the_ground(plan, fps)
    cov = replace(plan.coverage, **measured, on_ground=True)
    warnings = tuple(w for w in plan.warnings if not w.startswith((PROMISE_SHORT, HIGH_ABOVE)))
    limit = plan.settings.height_warning_m
    if top > limit and top > plan.height_m + 1e-6:
        warnings += (
            f"{HIGH_ABOVE}{top:.0f} m above the lowest ground its photos see (footprints cast onto the DEM; the "
            f"target is {plan.height_m:.0f} m), above {limit:g} m: check the airspace rules",
        )
    return OnTheGround(replace(plan, coverage=cov, promise_gaps=gaps, warnings=warnings), fps)


def kept_at_the_edges(counted: OnTheGround, replan: Replan, fixed: PlanSettings) -> OnTheGround:
    """Where the ground at the area's edge rises above the ground under the last stations,
    their real footprints reach less far than the layout counted: the runs are extended and
    the outermost strips moved out by the shortfall (the least share of its nominal
    half-length and half-width any station's footprint reaches on the ground), up to
    :data:`EDGE_FITS` times, while the promise on the ground improves."""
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
        other = replan(fixed, plan.figures, speed, reach)
        other_counted = counted_on_the_ground(replace(other, settings=plan.settings))
        if other_counted.plan.coverage.promised <= plan.coverage.promised:
            break
        counted = other_counted
    return counted


def narrowed(setup: ImagingSetup, g: Figures, kf: float, ks: float) -> Figures:
    """The layout's figures with the base and the strip spacing scaled (and the speed the
    shorter base allows)."""
    base = g.base_m * kf
    vmax = pg.max_speed_ms(base, setup.epoch_s)
    return replace(
        g,
        base_m=base,
        line_spacing_m=g.line_spacing_m * ks,
        max_speed_ms=vmax,
        shutter_s=pg.shutter_s(g.gsd_m, vmax, setup.blur_px),
        sigma_z_m=pg.sigma_z_m(g.height_m, base, g.sigma_xy_m),
        sigma_z_all_rays_m=pg.sigma_z_all_rays_m(g.height_m, base, g.sigma_xy_m, setup.rays_along),
    )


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


def _shared(fa, fb) -> np.ndarray:
    if len(fa) == 0:
        return np.array([])
    inter = shapely.area(shapely.intersection(fa, fb))
    return np.minimum(inter / shapely.area(fa), inter / shapely.area(fb))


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
