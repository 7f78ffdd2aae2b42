"""plan_survey(): an area, a camera setup and the survey's wishes in, a FlightPlan out."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from . import bound, hooks, joints
from . import layout as lay
from . import photogrammetry as pg
from . import prune as prune_mod
from . import terrain as terrain_mod
from .area import SurveyArea
from .arrays import unique_sorted
from .errors import InputError
from .model import (
    DEFAULT_TURN_S,
    MAX_STATIONS,
    Flight,
    FlightPlan,
    FlightSegment,
    PlanSettings,
    Stations,
    footprint_corners,
)
from .raster import cells_to_polygons
from .results import Coverage, percent
from .setup import (
    Figures,
    ImagingSetup,
)

# --- the planner ------------------------------------------------------------------------------


def _resolve_height(setup: ImagingSetup, settings: PlanSettings) -> float:
    if settings.height_m is not None:
        return float(settings.height_m)
    assert settings.gsd_m is not None  # PlanSettings asks for exactly one of them
    return setup.height_for_gsd(settings.gsd_m)


def promise_of(setup: ImagingSetup, g: Figures, k: float = 1.0) -> lay.Promise:
    """The overlaps' promise with the layout's figures at the flying height ``g``, in grid
    metres: ground metres times the UTM scale factor ``k`` (the layout is drawn on the grid)."""
    return lay.Promise(
        pg.promised_views(setup.forward),
        pg.promised_views(setup.side),
        float(g.base_m) * k,
        float(g.line_spacing_m) * k,
        float(g.footprint_along_m) * k,
        float(g.footprint_across_m) * k,
    )


def rank_azimuths(
    area_utm, pr: lay.Promise, speed: float, turn_s: float, no_fly=None, shortlist: int = 6, start_xy=None
) -> list[float]:
    """Grid azimuths, best first, by the flight time of their exact layouts.

    The cost is the flight time with turns and the hops between lines (from and back to
    ``start_xy`` when given), images the tie-break. Every edge direction and a 5-degree
    sweep are screened with a quick scanline estimate; the best ``shortlist`` and the four
    longest edge directions are laid out exactly, and the best is refined in half-degree
    steps. An edge direction within 1 % of the best time wins, so a rectangle is flown along
    its sides.
    """
    centre = (area_utm.centroid.x, area_utm.centroid.y)
    # a detailed outline is compared on a copy simplified far below the strip spacing (a
    # 100k-vertex outline costs what a few thousand do); the plan is laid out on the real one
    if shapely.get_num_coordinates(area_utm) > SEARCH_SIMPLIFY_ABOVE:
        area_utm = area_utm.simplify(SEARCH_TOLERANCE * min(pr.base, pr.spacing), preserve_topology=True)
    flown = area_utm.difference(no_fly) if no_fly is not None and not no_fly.is_empty else area_utm
    edges_xy = lay.ring_edges(flown)

    cache: dict[float, tuple] = {}

    def exact(az):
        az = round(float(az) % 180.0, 6)
        if az not in cache:
            hooks.checkpoint("azimuth search", counts=False)
            p = lay.layout_pass(area_utm, az, pr, no_fly, centre)
            start = lay.turn(start_xy[0], start_xy[1], az, *centre) if start_xy is not None else None
            cache[az] = (round(lay.estimate_time(p, speed, turn_s, start), 1), p.stations, az)
        return cache[az]

    coarse = lay.candidate_azimuths(area_utm, sweep_deg=5.0)
    quick = lay.quick_estimates(edges_xy, coarse, centre, pr, speed, turn_s)
    ranked = sorted((round(float(t), 1), float(a)) for t, a in zip(quick, coarse))
    edge_dirs = lay.candidate_azimuths(area_utm, sweep_deg=None, max_edges=4)
    for _, a in ranked[:shortlist]:
        exact(a)
    for a in edge_dirs:
        exact(a)
    best = min(cache.values())
    for a in best[2] + np.arange(-2.0, 2.5, 0.5):
        exact(a)
    best = min(cache.values())
    edges = [cache[round(float(a) % 180.0, 6)] for a in edge_dirs]
    near = [e for e in edges if e[0] <= best[0] * 1.01]
    order = sorted(cache.values())
    if near:
        top = min(near)
        order.remove(top)
        order.insert(0, top)
    return [o[2] for o in order]


def choose_azimuth(area_utm, pr: lay.Promise, speed: float, turn_s: float, no_fly=None) -> float:
    """The best grid azimuth (see :func:`rank_azimuths`)."""
    return rank_azimuths(area_utm, pr, speed, turn_s, no_fly)[0]


def best_extent(area: SurveyArea, setup: ImagingSetup, height_m: float):
    """Dx (along the strips) and Dy (across) of the area at its best azimuth, and the azimuth."""
    g = setup.at(height_m)
    az = choose_azimuth(area.utm, promise_of(setup, g), float(g.max_speed_ms), DEFAULT_TURN_S)
    dx, dy = lay.extent(area.utm, az)
    return dx, dy, az


def area_options(area: SurveyArea, setup: ImagingSetup, min_height_m: float, step_m: float = 5.0, count: int = 8):
    """The options table for a real area: Dx, Dy along and across its best azimuth, and an
    ``images`` column with the count the layout really plans at each height."""
    from .options import flight_options

    dx, dy, az_grid = best_extent(area, setup, min_height_m)
    az = az_grid + area.convergence_deg

    def planned(h):
        return plan_survey(area, setup, PlanSettings(height_m=h, azimuth_deg=az)).images

    return flight_options(setup, dx, dy, min_height_m, step_m, count, planned_images=planned)


@dataclass(frozen=True)
class Run:
    """A photo run as flown: consecutive stations of one flight line (trigger on to off)."""

    line: int  # flight line, counted in flight order over the plan
    strip: int
    first: int  # index of its first station
    last: int  # index of its last station (inclusive)
    heading_deg: float  # grid heading
    start: tuple[float, float]
    end: tuple[float, float]
    continues: bool  # the previous run is on the same line: flown on straight, no turn

    @property
    def length_m(self) -> float:
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class Sequence:
    """Every station of every pass in flight order, and the photo runs that hold them."""

    x: np.ndarray
    y: np.ndarray
    strip: np.ndarray
    heading: np.ndarray  # grid heading
    run: np.ndarray  # index into runs
    pass_no: np.ndarray
    runs: tuple[Run, ...]
    offset: np.ndarray  # distance of each station from its run's first station (m)


def _stations_of_pass(p: lay.Pass, order, strip_offset: int, line_offset: int):
    """One pass's stations in flight order (strip frame), vectorised per photo run."""
    runs: list[tuple[int, int, int, bool, int]] = []  # (line, lattice start, lattice end, reversed, segment)
    for li, (i, rev) in enumerate(order):
        rs = p.segments[i].runs[::-1] if rev else p.segments[i].runs
        runs.extend((li + line_offset, a, b, rev, i) for a, b in rs)
    ja = np.array([r[1] for r in runs], dtype=np.int64)
    jb = np.array([r[2] for r in runs], dtype=np.int64)
    rev = np.array([r[3] for r in runs], dtype=bool)
    seg = np.array([r[4] for r in runs], dtype=np.int_)
    counts = jb - ja + 1
    run_of = np.repeat(np.arange(len(runs)), counts)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    k = np.arange(counts.sum()) - np.repeat(starts, counts)  # index within the run
    j = np.where(rev[run_of], jb[run_of] - k, ja[run_of] + k)
    u = p.x0 + j * p.base
    v = np.array([s.v for s in p.segments])[seg][run_of]
    strip = np.array([s.strip for s in p.segments])[seg][run_of] + strip_offset
    heading = np.where(rev[run_of], (p.azimuth_deg + 180.0) % 360.0, p.azimuth_deg % 360.0)
    lines = np.array([r[0] for r in runs], dtype=np.int_)
    return u, v, strip, heading, run_of, counts, lines


def _nearer_home(p: lay.Pass, order, home_uv):
    """The order or its reverse, whichever starts and ends nearer home (the lines between are
    the same length both ways)."""

    def ends(o):
        (i, r), (k, q) = o[0], o[-1]
        a, b = p.segments[i], p.segments[k]
        entry = (a.u1 if r else a.u0, a.v)
        exit_ = (b.u0 if q else b.u1, b.v)
        return math.dist(home_uv, entry) + math.dist(exit_, home_uv)

    back = [(i, not r) for i, r in reversed(order)]
    return back if ends(back) < ends(order) - 1e-6 else order


def sequence_stations(passes: list[lay.Pass], home_xy) -> Sequence:
    """Order every pass's lines (nearest to home first) and lay out their stations."""
    blocks: list[tuple] = []
    strip_offset = line_offset = n_done = 0
    pos_xy = home_xy
    for pass_no, p in enumerate(passes, start=1):
        if not p.segments:
            continue
        start_uv = lay.turn(pos_xy[0], pos_xy[1], p.azimuth_deg, *p.centre) if pos_xy is not None else None
        order = lay.order_segments(list(p.segments), start_uv)
        if start_uv is not None and len(passes) == 1:
            order = _nearer_home(p, order, start_uv)
        block = _block(p, order, strip_offset, line_offset, n_done, pass_no, sum(len(b[5]) for b in blocks))
        blocks.append(block)
        n_done += len(block[0])
        strip_offset += p.strips
        line_offset += len(order)
        pos_xy = (float(block[0][-1]), float(block[1][-1]))
    return _sequence_of(blocks)


def sequence_corridor(passes: list[lay.Pass], home_xy) -> Sequence:
    """A corridor's offset lines in order: strip 0 of every leg from the first leg to the
    last, strip 1 back from the last to the first, and so on; strip ``i`` of each leg keeps
    the number ``i`` (the same offset from the centreline), each leg is a pass."""
    blocks: list[tuple] = []
    n_done = line_offset = 0
    numbers = sorted({sg.strip for p in passes for sg in p.segments})
    for n, i in enumerate(numbers):
        back = n % 2 == 1
        legs = list(enumerate(passes, start=1))
        for pass_no, p in reversed(legs) if back else legs:
            mine = sorted((k for k, sg in enumerate(p.segments) if sg.strip == i), key=lambda k: p.segments[k].u0)
            if not mine:
                continue
            order = [(k, back) for k in (reversed(mine) if back else mine)]
            block = _block(p, order, 0, line_offset, n_done, pass_no, sum(len(b[5]) for b in blocks))
            blocks.append(block)
            n_done += len(block[0])
            line_offset += len(order)
    if not blocks:
        raise InputError("no photo segment could be laid out along the corridor")
    return _sequence_of(blocks)


def _block(p: lay.Pass, order, strip_offset: int, line_offset: int, n_done: int, pass_no: int, runs_before: int):
    """One pass's lines in ``order``: (x, y, strip, heading, run index, runs, pass numbers)."""
    u, v, strip, heading, run_of, counts, lines = _stations_of_pass(p, order, strip_offset, line_offset)
    x, y = lay.unturn(u, v, p.azimuth_deg, *p.centre)
    ends = np.cumsum(counts) - 1
    firsts = ends - counts + 1
    runs = []
    for r in range(len(counts)):
        f, l_ = int(firsts[r]), int(ends[r])
        runs.append(
            Run(
                int(lines[r]),
                int(strip[f]),
                n_done + f,
                n_done + l_,
                float(heading[f]),
                (float(x[f]), float(y[f])),
                (float(x[l_]), float(y[l_])),
                bool(r > 0 and lines[r] == lines[r - 1]),
            )
        )
    return x, y, strip, heading, run_of + runs_before, runs, np.full(len(x), pass_no)


def _sequence_of(blocks) -> Sequence:
    runs: list[Run] = [r for b in blocks for r in b[5]]
    x, y = np.concatenate([b[0] for b in blocks]), np.concatenate([b[1] for b in blocks])
    run = np.concatenate([b[4] for b in blocks]).astype(int)
    first = np.array([r.first for r in runs])[run]
    return Sequence(
        x,
        y,
        np.concatenate([b[2] for b in blocks]).astype(int),
        np.concatenate([b[3] for b in blocks]),
        run,
        np.concatenate([b[6] for b in blocks]),
        tuple(runs),
        np.hypot(x - x[first], y - y[first]),
    )


@dataclass(frozen=True)
class Altitudes:
    """Heights of every station and the altitude profile of every run."""

    agl: np.ndarray
    alt_rel: np.ndarray
    ground: np.ndarray | None
    alt_amsl: np.ndarray | None
    home_ground: float | None
    profiles: list  # per run: (distance along the run, altitude above home)
    speed: float
    warnings: tuple[str, ...]


def _figures(setup: ImagingSetup, settings: PlanSettings):
    """Flying height, the layout's figures, the target figures, the speed and its warnings."""
    height = _resolve_height(setup, settings)
    target = setup.at(height)
    follow = settings.dem is not None and settings.terrain == "follow"
    tol = settings.terrain_tolerance_m
    if follow and tol >= height:
        raise InputError(
            f"a terrain tolerance of {tol:g} m at {height:g} m above ground would let the aircraft touch the ground; "
            "use a smaller ⟦terrain_tolerance_m⟧"
        )
    # base and spacing for the smallest footprint: the overlap never drops below the target
    g = setup.at(height - tol) if follow else target
    warnings = []
    if height > settings.height_warning_m:
        warnings.append(
            f"flying height {height:.0f} m is above {settings.height_warning_m:g} m above ground: check the "
            "airspace rules"
        )
    vmax = float(g.max_speed_ms)
    speed = min(vmax, settings.max_speed_ms)
    if speed < settings.min_speed_ms:
        raise InputError(
            f"one photo every {setup.epoch_s:g} s at a {float(g.base_m):.2f} m base needs {vmax:.3g} m/s, slower than "
            f"the {settings.min_speed_ms:g} m/s the aircraft holds on a survey line (⟦min_speed_ms⟧); "
            "shorten ⟦epoch_s⟧ or fly higher"
        )
    if vmax > settings.max_speed_ms:
        warnings.append(
            f"speed limited to {settings.max_speed_ms:g} m/s by the aircraft (the trigger interval allows "
            f"{vmax:.1f} m/s)"
        )
    return height, g, target, speed, warnings


#: A take-off point farther from the area than this is a typing error, not a plan.
HOME_MAX_KM = 50.0


def _distance_to_area_m(area: SurveyArea, lon: float, lat: float) -> float:
    """How far a point is from the area: on the UTM grid near it, on the ellipsoid (to the
    area's centre, less its radius) when it is far enough for the grid to mislead."""
    from pyproj import Geod

    c = area.utm.centroid
    clon, clat = (float(v[0]) for v in area.lonlat([c.x], [c.y]))
    _, _, d = Geod(ellps="WGS84").inv(clon, clat, lon, lat)
    radius = shapely.hausdorff_distance(c, area.utm)
    if d > radius + 2 * HOME_MAX_KM * 1000:
        return d - radius
    return area.utm.distance(shapely.Point(*(float(v[0]) for v in area.xy([lon], [lat]))))


def _home(area: SurveyArea, settings: PlanSettings):
    if settings.home_lonlat is None:
        return None
    lon, lat = settings.home_lonlat
    far = _distance_to_area_m(area, lon, lat)
    if not far <= HOME_MAX_KM * 1000:
        raise InputError(
            f"the home point ({lat:.5f}, {lon:.5f}) is {far / 1000:,.0f} km from the area; a take-off point must be "
            f"within {HOME_MAX_KM:g} km of it (is ⟦home_lonlat⟧ given as LAT,LON?)"
        )
    hx, hy = area.xy([lon], [lat])
    home_xy = (float(hx[0]), float(hy[0]))
    no_fly = settings.no_fly
    if no_fly is not None and not no_fly.is_empty and no_fly.contains(shapely.Point(home_xy)):
        raise InputError("the home point lies inside a no-fly zone; take off elsewhere")
    return home_xy


def _passes(area: SurveyArea, pr: lay.Promise, az: float, settings: PlanSettings) -> list[lay.Pass]:
    utm = area.utm
    centre = (utm.centroid.x, utm.centroid.y)
    if settings.corridor is not None:
        # one pass a leg, on the leg's share, its strips centred on the leg
        legs = _flown_legs(settings)
        passes = [lay.layout_pass(leg.part, leg.azimuth_deg, pr, settings.no_fly, leg.centre) for leg in legs]
        if not any(p.segments for p in passes):
            raise InputError("no photo segment could be laid out (is the corridor inside a no-fly zone?)")
        return passes
    passes = [lay.layout_pass(utm, az, pr, settings.no_fly, centre)]
    if settings.crosshatch:
        passes.append(lay.layout_pass(utm, (az + 90.0) % 360.0, pr, settings.no_fly, centre))
    if not any(p.segments for p in passes):
        raise InputError("no photo segment could be laid out (is the area inside a no-fly zone?)")
    return passes


def _azimuths(area: SurveyArea, pr: lay.Promise, speed: float, settings: PlanSettings, home_xy) -> list[float]:
    no_fly = settings.no_fly
    if no_fly is not None and not no_fly.is_empty and area.utm.difference(no_fly).area < 1e-6 * area.utm.area:
        raise InputError("the no-fly zones cover the whole survey area: nothing can be flown")
    if settings.corridor is not None:
        return [settings.corridor.legs[0].azimuth_deg % 180.0]  # each leg flies its own
    if settings.azimuth_deg is not None:
        return [(float(settings.azimuth_deg) - area.convergence_deg) % 180.0]
    return rank_azimuths(area.utm, pr, speed, settings.turn_s, no_fly, start_xy=home_xy)


def plan_survey(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    progress: hooks.Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> FlightPlan:
    """Lay out strips and camera stations over ``area`` and predict what the survey gives.

    With ``settings.long_side == "auto"`` both sensor orientations are planned and the one
    that flies the area faster (fewer images on a tie) is returned. ``progress(stage, done,
    total)`` hears every stage; ``cancelled()`` returning True stops the run with
    :class:`~flightplan_gis.errors.Cancelled` (see :mod:`flightplan_gis.hooks`).
    """
    sides = 2 if settings.long_side == "auto" else 1
    settings, endurance_note = _endurance(setup, settings)
    with hooks.running(progress, cancelled, total=sides * (len(STAGES) + 1)):
        plan = _plan_sides(area, setup, settings)
    warnings = plan.warnings
    if settings.endurance_min is None and plan.flight_time_s > UNSPLIT_WARNING_S:
        warnings += (
            f"the {plan.flight_time_s / 60:.1f} min flight is not split into batteries: no endurance is known "
            f"for the {setup.camera.name}; give ⟦endurance_min⟧",
        )
    return replace(
        plan,
        images_promise_bound=_promise_bound(plan),
        warnings=warnings,
        notes=plan.notes + ((endurance_note,) if endurance_note else ()) + _corridor_notes(settings),
    )


def _corridor_notes(settings: PlanSettings) -> tuple[str, ...]:
    c = settings.corridor
    if c is None:
        return ()
    bends = c.bends_deg()
    return (
        f"a corridor {c.width_m:g} m wide: strips parallel to its {len(c.legs)} straight leg(s)"
        + (f", bends of up to {max(bends):.0f}°" if bends else "")
        + "; the azimuth printed is the first leg's, and a strip is its offset line on every leg",
    )


#: A flight longer than this (s) that no endurance splits is warned of.
UNSPLIT_WARNING_S = 15 * 60.0


def _endurance(setup: ImagingSetup, settings: PlanSettings) -> tuple[PlanSettings, str | None]:
    """The battery endurance to split flights by: the one given, else the rated flight time
    of the aircraft the camera is built into (said in a note)."""
    if settings.endurance_min is not None or setup.camera.endurance_min is None:
        return settings, None
    m = setup.camera.endurance_min
    note = (
        f"flights split by a {m:g} min battery, the {setup.camera.name}'s rated flight time, "
        f"{settings.reserve * 100:.0f} % kept in reserve (⟦endurance_min⟧ to change it)"
    )
    return replace(settings, endurance_min=m), note


def _promise_bound(plan: FlightPlan) -> int | None:
    """The fewest images any plan of parallel strips needs to keep the promise on this area
    (:mod:`.bound`); each pass of a crosshatch keeps it on its own. None over a DEM, where the
    footprints are not the flat ones the bound counts on."""
    if plan.settings.dem is not None:
        return None
    g = plan.geometry
    one = bound.images_lower_bound(
        plan.area.utm,
        plan.area.area_m2,
        float(g.footprint_along_m),
        float(g.footprint_across_m),
        pg.promised_views(plan.setup.forward),
        pg.promised_views(plan.setup.side),
        plan.area.scale_factor,
    )
    return one * (2 if plan.settings.crosshatch else 1)


#: The stages of one layout, in order (each a :func:`hooks.checkpoint`).
STAGES = ("strips", "stations", "altitudes", "route", "coverage")


def _plan_sides(area: SurveyArea, setup: ImagingSetup, settings: PlanSettings) -> FlightPlan:
    if settings.long_side == "auto":
        plans = [_plan(area, replace(setup, long_side=side), settings) for side in pg.LONG_SIDES]
        return min(plans, key=lambda p: (round(p.flight_time_s, 1), p.images))
    if settings.long_side is not None:
        setup = replace(setup, long_side=settings.long_side)
    return _plan(area, setup, settings)


#: The azimuth search simplifies an outline of more than this many vertices by this share of
#: the smaller of base and spacing.
SEARCH_SIMPLIFY_ABOVE = 5000
SEARCH_TOLERANCE = 0.005
#: An auto azimuth whose plan misses the promise is replaced by the next of this many.
AZIMUTH_RETRIES = 3


def _plan(area: SurveyArea, setup: ImagingSetup, settings: PlanSettings) -> FlightPlan:
    height, g, target, speed, warnings = _figures(setup, settings)
    plan = plan_with(area, setup, settings, height, g, target, speed, warnings)
    if settings.dem is None:
        return plan
    from .ground_fit import fit_to_the_ground

    def replan(fixed: PlanSettings, g: Figures, speed: float, reach: tuple[float, float] = (1.0, 1.0)) -> FlightPlan:
        return plan_with(area, setup, fixed, height, g, target, speed, warnings, reach)

    return fit_to_the_ground(setup, settings, g, plan, replan)


def plan_with(area, setup, settings, height, g, target, speed, warnings, reach=(1.0, 1.0)) -> FlightPlan:
    """The plan on the layout's figures ``g``; ``reach``: the shares of the footprint's length
    and width the layout counts on at the runs' ends and the outermost strips (below 1 over
    ground that rises at the edges: the runs reach farther, the strips lie farther out)."""
    pr = promise_of(setup, g, area.scale_factor)
    if reach != (1.0, 1.0):
        pr = replace(pr, along=pr.along * reach[0], across=pr.across * reach[1])
    expected = area.utm.area / (pr.base * pr.spacing) * (2 if settings.crosshatch else 1)
    if expected > MAX_STATIONS:
        raise InputError(
            f"this plan would take about {expected:,.0f} images, more than the {MAX_STATIONS:,} a plan may have; "
            "fly higher, or split the area"
        )
    home_xy = _home(area, settings)
    hooks.checkpoint("azimuth search")
    best: FlightPlan | None = None
    for az in _azimuths(area, pr, speed * area.scale_factor, settings, home_xy)[:AZIMUTH_RETRIES]:
        plan = _assemble(area, setup, settings, pr, az, home_xy, height, g, target, speed, warnings)
        if best is None or plan.coverage.promised > best.coverage.promised + 1e-9:
            best = plan
        if plan.coverage.promised >= 1.0:
            break
    assert best is not None  # _azimuths gives at least one azimuth
    if best.coverage.promised < 1.0:
        best = replace(
            best,
            warnings=best.warnings
            + (
                f"the overlap promise ({pr.forward} images of one strip, {pr.side} strips) is kept on "
                f"{percent(best.coverage.promised)} % of the area; the gaps are in the outputs' promise_gaps layer",
            ),
        )
    return best


def _assemble(area, setup, settings, pr, az, home_xy, height, g, target, speed, warnings) -> FlightPlan:
    hooks.checkpoint("strips")
    passes = _passes(area, pr, az, settings)
    laid_out = sum(p.stations for p in passes)
    pruned = _prunable(settings) and (len(passes) == 1 or settings.corridor is not None)
    if pruned:
        # one frame a pass: the whole area, or each corridor leg's share
        parts = [leg.part for leg in _flown_legs(settings)] if settings.corridor is not None else [area.utm]
        passes = [prune_mod.prune_run_ends(p, pr, part) for p, part in zip(passes, parts)]
        if settings.corridor is not None:  # and about the bends, counted with both legs' photos
            passes = joints.prune_joints(passes, _flown_legs(settings), pr, area.utm)
    hooks.checkpoint("stations")
    seq = sequence_corridor(passes, home_xy) if settings.corridor is not None else sequence_stations(passes, home_xy)
    if home_xy is None:
        home_xy = (float(seq.x[0]), float(seq.y[0]))
    hooks.checkpoint("altitudes")
    alt = altitudes(seq, area, settings, g, height, speed, home_xy)
    hooks.checkpoint("route")
    flights, segments, total_len, total_t = route(seq, alt, settings, home_xy, float(g.base_m), area.scale_factor)
    n = len(seq.x)
    lon, lat = area.lonlat(seq.x, seq.y)
    conv = area.convergence_at(lon, lat)  # each station's own: true heading = grid heading + it
    # each station's segment of FlightPlan.segments: a run the battery split cut in two is two
    # segments, so the run's index is not it
    seg_first = np.array([s.first for s in segments], dtype=np.int_)
    stations = Stations(
        seq=np.arange(1, n + 1),
        strip=seq.strip,
        segment=np.searchsorted(seg_first, np.arange(n), side="right") - 1,
        flight=_flight_of(flights, n),
        x=seq.x,
        y=seq.y,
        lon=lon,
        lat=lat,
        height_agl_m=alt.agl,
        alt_rel_home_m=alt.alt_rel,
        ground_m=alt.ground,
        alt_amsl_m=alt.alt_amsl,
        heading_deg=(seq.heading + conv) % 360.0,
        grid_heading_deg=seq.heading,
        pass_no=seq.pass_no,
    )
    segments = [replace(s, heading_deg=(s.heading_deg + conv[s.first]) % 360.0) for s in segments]
    conv = area.convergence_deg
    pieces = [(leg.part, leg.azimuth_deg) for leg in _flown_legs(settings)] if settings.corridor else [(area.utm, az)]
    images_thesis = sum(
        int(pg.images_thesis(*lay.extent(poly, a), float(g.base_m), float(g.line_spacing_m))[2]) for poly, a in pieces
    )
    plan = FlightPlan(
        area=area,
        setup=setup,
        settings=settings,
        geometry=g,
        target=target,
        height_m=height,
        azimuth_deg=float((az + conv) % 180.0),
        grid_azimuth_deg=float(az),
        # the strips flown: the lattice's strips that hold stations (two parcels far apart
        # leave lattice strips between them empty, and no file holds those)
        strips=int(len(unique_sorted(stations.strip))),
        stations=stations,
        segments=tuple(segments),
        flights=tuple(flights),
        home_xy=home_xy,
        speed_ms=alt.speed,
        path_length_m=total_len,
        flight_time_s=total_t,
        images_thesis=images_thesis,
        coverage=Coverage(promised=0.0),
        home_ground_m=alt.home_ground,
        warnings=tuple(warnings) + alt.warnings,
        images_own_bands=sum(p.lower_bound for p in passes),
        images_laid_out=laid_out,
        notes=_narrow_notes(passes, float(g.line_spacing_m), pr.side, area.scale_factor),
    )
    hooks.checkpoint("coverage")
    if settings.corridor is not None:
        cov, gaps = joints.corridor_coverage(plan, pr)
    else:
        cov, gaps = coverage(plan, az, pr)
    if pruned and cov.promised < 1.0:
        # the run ends dropped were counted exactly; a plan short of the promise anyway (a
        # no-fly zone) is laid out again as it was, and the better of the two kept
        whole = _assemble(
            area, setup, replace(settings, stagger_ends=False), pr, az, home_xy, height, g, target, speed, warnings
        )
        if whole.coverage.promised > cov.promised:
            return whole
    return replace(plan, coverage=cov, promise_gaps=gaps)


def _prunable(settings: PlanSettings) -> bool:
    """Run ends are dropped where the neighbours see to it (:mod:`.prune`) on flat ground, in
    one pass or on each corridor leg's share: over a DEM the ground fit counts the promise on
    the real footprints itself, and a crosshatch's passes are two frames over one area."""
    return settings.stagger_ends and settings.dem is None and not settings.crosshatch


def _narrow_notes(passes, spacing: float, side: int, k: float) -> tuple[str, ...]:
    """A pass across an extent narrower than a footprint flies its strips closer together
    than the nominal spacing (:meth:`.layout.Promise.spacing_for`; ``k``: the UTM scale factor
    of the layout's grid metres): said, in ground metres."""
    return tuple(
        dict.fromkeys(  # a corridor's legs say it once
            f"narrower than a footprint across the strips: {p.strips} strips {p.spacing / k:.1f} m apart where the "
            f"spacing is {spacing:.2f} m, the fewest that give every point {side} strips"
            for p in passes
            if p.strips > 1 and p.spacing < spacing * k - 1e-6
        )
    )


def _flight_of(flights, n: int) -> np.ndarray:
    out = np.zeros(n, dtype=int)
    for f in flights:
        out[f.first : f.last + 1] = f.number
    return out


def altitudes(
    seq: Sequence, area: SurveyArea, settings: PlanSettings, g: Figures, height: float, speed: float, home_xy
) -> Altitudes:
    """Station heights: constant over flat ground, or fitted to the DEM (strip or follow)."""
    n = len(seq.x)
    runs = seq.runs
    run_len = np.array([r.length_m for r in runs])
    flat = [(np.array([0.0, L]), np.array([height, height])) for L in run_len]
    dem = settings.dem
    if dem is None:
        return Altitudes(np.full(n, height), np.full(n, height), None, None, None, flat, speed, ())
    epsg = area.utm_epsg
    ground = dem.sample_checked(seq.x, seq.y, epsg, "camera stations")
    home_ground = float(dem.sample_checked([home_xy[0]], [home_xy[1]], epsg, "home point")[0])
    step = terrain_mod.profile_step(dem)
    warnings = []
    if settings.terrain != "follow":
        alt_amsl, zprof = _strip_altitudes(
            runs, dem, epsg, step, 0.5 * float(g.footprint_across_m), height, n, 0.5 * float(g.footprint_along_m)
        )
    else:
        alt_amsl, zprof, steepest = _follow_altitudes(
            runs, dem, epsg, step, height, settings.terrain_tolerance_m, seq.offset, n, ground
        )
        if steepest > 0 and speed * steepest > settings.max_climb_ms:
            slow = settings.max_climb_ms / steepest
            if slow < settings.min_speed_ms:
                raise InputError(
                    f"following this terrain (slopes up to {math.degrees(math.atan(steepest)):.0f} deg) at no more "
                    f"than {settings.max_climb_ms:g} m/s climb needs a speed of {slow:.2f} m/s, below the "
                    f"{settings.min_speed_ms:g} m/s the aircraft holds (⟦min_speed_ms⟧): use ⟦terrain⟧ strip, raise "
                    "⟦max_climb_ms⟧, or fly higher"
                )
            warnings.append(
                f"speed lowered to {slow:.2f} m/s so that following the terrain (slopes up to "
                f"{math.degrees(math.atan(steepest)):.0f} deg) needs no more than {settings.max_climb_ms:g} m/s climb"
            )
            speed = slow
    agl = alt_amsl - ground
    if np.any(agl <= 0):
        raise InputError("at this height the aircraft would be below the ground somewhere; fly higher")
    if settings.terrain == "follow":
        off = np.abs(agl - height) > settings.terrain_tolerance_m + 0.01
        if off.any():
            worst = int(np.argmax(np.abs(agl - height)))
            warnings.append(
                f"{int(off.sum())} of {n} stations are more than {settings.terrain_tolerance_m:g} m off {height:.0f} m "
                f"above the ground under them (worst {agl[worst]:.1f} m, station {worst + 1}): the ground changes "
                "faster than the aircraft can follow there"
            )
    top = _highest_above_ground(seq, alt_amsl, agl, dem, epsg, g)
    if top > settings.height_warning_m and top > height + 1e-6:
        warnings.append(
            f"over the terrain the aircraft reaches {top:.0f} m above the ground under its footprints (the "
            f"target is {height:.0f} m), above {settings.height_warning_m:g} m: check the airspace rules"
        )
    profiles = [(ps, pz - home_ground) for ps, pz in zprof]
    return Altitudes(agl, alt_amsl - home_ground, ground, alt_amsl, home_ground, profiles, speed, tuple(warnings))


def _strip_altitudes(runs, dem, epsg: int, step: float, half: float, height: float, n: int, half_along: float = 0.0):
    """Strip mode: each strip at the highest ground under its footprints (every DEM cell of
    the band the run's footprints cover, ``half`` each side and ``half_along`` past its end
    stations) plus the height. The stations' AMSL altitudes and each run's profile."""
    strip_top: dict[int, float] = {}
    for r in runs:
        a_rad = math.radians(r.heading_deg)
        ux, uy = math.sin(a_rad), math.cos(a_rad)  # along the strip
        nx, ny = -math.cos(a_rad), math.sin(a_rad)  # across the strip
        sx, sy = r.start[0] - half_along * ux, r.start[1] - half_along * uy
        ex, ey = r.end[0] + half_along * ux, r.end[1] + half_along * uy
        band = shapely.Polygon(
            [
                (sx + half * nx, sy + half * ny),
                (ex + half * nx, ey + half * ny),
                (ex - half * nx, ey - half * ny),
                (sx - half * nx, sy - half * ny),
            ]
        )
        centre = float(terrain_mod.strip_profile(dem, r.start, r.end, epsg, step)[3].max())  # the bilinear ground
        top = max(centre, dem.highest_under(band, epsg, f"strip {r.strip}'s footprints"))
        strip_top[r.strip] = max(strip_top.get(r.strip, -math.inf), top)
    alt_amsl = np.empty(n)
    zprof = []
    for r in runs:
        z = strip_top[r.strip] + height
        alt_amsl[r.first : r.last + 1] = z
        zprof.append((np.array([0.0, r.length_m]), np.array([z, z])))
    return alt_amsl, zprof


def _follow_altitudes(runs, dem, epsg: int, step: float, height: float, tol: float, offset, n: int, ground=None):
    """Follow mode: ground + height along each run, fitted (Douglas-Peucker) within 0.8 x the
    tolerance; a station the fit leaves more than the tolerance off (the ground jumps between
    the profile's samples: a cliff edge) gets a vertex of its own at its ground + height. The
    stations' AMSL altitudes, each run's profile, and the steepest slope flown."""
    alt_amsl = np.empty(n)
    zprof = []
    steepest = 0.0
    for r in runs:
        sd, _, _, gz = terrain_mod.strip_profile(dem, r.start, r.end, epsg, step)
        want = gz + height
        keep = terrain_mod.douglas_peucker(sd, want, 0.8 * tol)
        ws, wz = sd[keep], want[keep]
        if ground is not None:
            st_s, st_g = offset[r.first : r.last + 1], ground[r.first : r.last + 1]
            off = np.abs(np.interp(st_s, ws, wz) - st_g - height) > tol
            if off.any():
                ws = np.concatenate([st_s[off], ws])  # the stations first: at a tie, theirs is kept
                wz = np.concatenate([st_g[off] + height, wz])
                order = np.argsort(ws, kind="stable")
                ws, wz = ws[order], wz[order]
                ws, first = np.unique(ws, return_index=True)  # one altitude a place: the station's wins
                wz = wz[first]
        if len(ws) > 1:
            steepest = max(steepest, float(np.max(np.abs(np.diff(wz) / np.maximum(np.diff(ws), 1e-9)))))
        alt_amsl[r.first : r.last + 1] = np.interp(offset[r.first : r.last + 1], ws, wz)
        zprof.append((ws, wz))
    return alt_amsl, zprof, steepest


def _highest_above_ground(seq: Sequence, alt_amsl, agl, dem, epsg: int, g: Figures) -> float:
    """The greatest height above the ground any station reaches over the lowest ground under
    its footprint (the station and its four corners on the DEM)."""
    scale = agl / float(g.height_m)  # footprints grow with the height above the ground
    corners = footprint_corners(
        seq.x, seq.y, seq.heading, 0.5 * float(g.footprint_along_m) * scale, 0.5 * float(g.footprint_across_m) * scale
    )
    z = dem.sample(corners[..., 0].ravel(), corners[..., 1].ravel(), epsg).reshape(-1, 4)
    lowest = np.fmin(alt_amsl - agl, np.nanmin(np.where(np.isnan(z), np.inf, z), axis=1))  # NaN: off the DEM
    return float(np.max(alt_amsl - lowest))


def _leads(seq: Sequence, lead: float):
    """Turnaround run-in and run-out of every run: only where a flight line starts or ends."""
    runs = seq.runs
    out = []
    for k, r in enumerate(runs):
        a = math.radians(r.heading_deg)
        dx, dy = math.sin(a), math.cos(a)
        li_len = 0.0 if r.continues else lead
        lo_len = 0.0 if k + 1 < len(runs) and runs[k + 1].continues else lead
        out.append(
            (
                (r.start[0] - li_len * dx, r.start[1] - li_len * dy),
                (r.end[0] + lo_len * dx, r.end[1] + lo_len * dy),
                li_len,
                lo_len,
            )
        )
    return out


def _shift(p, grid_heading_deg: float, d: float):
    a = math.radians(grid_heading_deg)
    return (p[0] + d * math.sin(a), p[1] + d * math.cos(a))


def route(seq: Sequence, alt: Altitudes, settings: PlanSettings, home_xy, base: float, scale: float = 1.0):
    """Transits around no-fly zones, the battery split, and each flight's path and time.
    Paths are drawn on the UTM grid, where a ground metre is ``scale`` grid metres: speeds
    and the turnaround become grid metres for the times, lengths are reported in ground metres."""
    router = lay.Router(settings.no_fly)
    runs = seq.runs
    speed = alt.speed * scale  # grid metres a second
    leads = _leads(seq, settings.turnaround_m * scale)
    run_len = np.array([r.length_m for r in runs])
    transit = np.zeros(len(runs))
    prev_end = home_xy
    for k in range(len(runs)):
        transit[k] = lay.polyline_length(router.path(prev_end, leads[k][0])) if k else 0.0
        prev_end = leads[k][1]
    li = np.array([x[2] for x in leads])
    lo = np.array([x[3] for x in leads])
    # distance flown before each run's first station (the out leg from home excluded)
    before = np.concatenate([[0.0], np.cumsum(li[:-1] + run_len[:-1] + lo[:-1])]) + np.cumsum(transit) + li
    offset = seq.offset
    line = np.array([r.line for r in runs])
    t_station = (before[seq.run] + offset) / speed + (line[seq.run] - line[0]) * settings.turn_s
    flights_idx = _split_flights(seq.x, seq.y, t_station, home_xy, speed, settings, router)
    flight = np.zeros(len(seq.x), dtype=int)
    for fnum, (i0, i1) in enumerate(flights_idx, start=1):
        flight[i0 : i1 + 1] = fnum
    segments = _cut_runs(seq, alt, flights_idx, flight, leads, base, offset, settings.turnaround_m * scale)
    flights = []
    by_flight: dict[int, list[FlightSegment]] = {}
    for s in segments:
        by_flight.setdefault(s.flight, []).append(s)
    for fnum, (i0, i1) in enumerate(flights_idx, start=1):
        segs = by_flight[fnum]
        path = list(router.path(home_xy, segs[0].lead_in))
        prevs: list[FlightSegment | None] = [None, *segs[:-1]]
        for s_prev, s in zip(prevs, segs):
            if s_prev is not None:
                path.extend(router.path(s_prev.lead_out, s.lead_in)[1:])
            for pt in (s.start, s.end, s.lead_out):
                if pt is not None and pt != path[-1]:
                    path.append(pt)
        path.extend(router.path(segs[-1].lead_out, home_xy)[1:])
        length = lay.polyline_length(path)
        lines = len({s.line for s in segs})
        flights.append(
            Flight(fnum, i0, i1, tuple(path), length / scale, length / speed + settings.turn_s * (lines - 1))
        )
    no_fly = settings.no_fly
    if no_fly is not None and not no_fly.is_empty:
        inside = no_fly.buffer(-1e-3)  # along a zone's edge is outside it
        for fl in flights:
            if inside.intersection(shapely.LineString(fl.path)).length > 1e-3:
                raise InputError(
                    f"flight {fl.number} cannot reach every segment without crossing a no-fly zone; "
                    "move the home point or split the area"
                )
    return flights, segments, sum(f.length_m for f in flights), sum(f.time_s for f in flights)


def _cut_runs(seq: Sequence, alt: Altitudes, flights_idx, flight, leads, base: float, offset, lead: float) -> list:
    """FlightSegments: the runs, cut where a flight ends, with their altitude profiles."""
    segments: list[FlightSegment] = []
    starts = np.array([i0 for i0, _ in flights_idx])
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
            lead_in = leads[k][0] if a == r.first else _shift(start, r.heading_deg, -lead)
            lead_out = leads[k][1] if b == r.last + 1 else _shift(end, r.heading_deg, lead)
            segments.append(
                FlightSegment(
                    int(flight[a]), r.strip, a, b - 1, start, end, r.heading_deg, base, prof, lead_in, lead_out, r.line
                )
            )
    return segments


def _split_flights(x, y, t_station, home_xy, speed, settings: PlanSettings, router):
    """Station index ranges of the flights that each fit a battery (with the reserve)."""
    n = len(x)
    if settings.endurance_min is None:
        return [(0, n - 1)]
    usable = settings.endurance_min * 60.0 * (1.0 - settings.reserve)
    # out and back as the route flies them: around the no-fly zones, not straight through
    back = router.lengths_from(home_xy, x, y) / speed
    out = []
    i0 = 0
    while i0 < n:
        t_out = back[i0]
        # only stations reached within the usable time can be in this flight: a window
        end = min(n, int(np.searchsorted(t_station, t_station[i0] + usable, side="right")) + 1)
        total = t_out + (t_station[i0:end] - t_station[i0]) + back[i0:end]
        ok = total <= usable
        if not ok[0]:
            raise InputError(
                f"a {settings.endurance_min:g} min battery ({(1 - settings.reserve) * 100:.0f} % usable) cannot "
                f"fly out to a station {back[i0] * speed / 1000:.1f} km from the take-off point and back: take off "
                "closer to it, plan the area in parts, or raise ⟦endurance_min⟧"
            )
        bad = np.flatnonzero(~ok)
        i1 = i0 + (int(bad[0]) - 1 if len(bad) else end - 1 - i0)
        out.append((i0, i1))
        i0 = i1 + 1
        if len(out) > 10000:
            raise InputError("more than 10000 flights: raise ⟦endurance_min⟧")
    return out


def coverage(plan: FlightPlan, az: float, pr: lay.Promise, max_cells: int = 4_000_000):
    """The promise, measured: the share of the area (holes excluded) seen by at least
    ``pr.forward`` images of one strip and from at least ``pr.side`` strips, in every pass;
    and the shares seen by one and by two images. Returns (figures, gaps as a UTM geometry
    or None).

    Rasterised in the first pass's strip frame, where every footprint (of either pass) is an
    axis-aligned rectangle: a 2D difference array a strip counts its images exactly at each
    cell centre.
    """
    st = plan.stations
    c = plan.area.utm.centroid
    a = lay.turn_geom(plan.area.utm, az, c.x, c.y)
    minu, minv, maxu, maxv = a.bounds
    g = plan.geometry
    cell = max(
        min(float(g.base_m), float(g.line_spacing_m)) / 8.0, math.sqrt((maxu - minu) * (maxv - minv) / max_cells)
    )
    nu = max(1, int(math.ceil((maxu - minu) / cell)))
    nv = max(1, int(math.ceil((maxv - minv) / cell)))
    inside = _inside_cells(a, minu, minv, cell, nu, nv)
    cells = int(inside.sum())
    if cells == 0:
        return Coverage(promised=0.0, cell_m=cell), None
    u, v = lay.turn(st.x, st.y, az, c.x, c.y)
    hu, hv = plan.footprint_half_sizes()
    k = plan.area.scale_factor  # ground metres on the grid
    crossed = np.abs((np.asarray(st.grid_heading_deg) - az) % 180.0 - 90.0) < 45.0  # turned by 90 degrees
    eu, ev = np.where(crossed, hv, hu) * k, np.where(crossed, hu, hv) * k
    i0 = np.clip(np.ceil((u - eu - minu) / cell - 0.5), 0, nu).astype(int)
    i1 = np.clip(np.floor((u + eu - minu) / cell - 0.5), -1, nu - 1).astype(int)
    j0 = np.clip(np.ceil((v - ev - minv) / cell - 0.5), 0, nv).astype(int)
    j1 = np.clip(np.floor((v + ev - minv) / cell - 0.5), -1, nv - 1).astype(int)
    passes = st.pass_no if st.pass_no is not None else np.ones(len(st), dtype=int)
    keeps, total, worst_images, worst_strips = _counted(passes, st.strip, pr, (i0, i1, j0, j1), inside, nu, nv)
    seen = total[inside]
    fails = inside & ~keeps
    promised = 1.0 - float(fails.sum()) / cells
    gaps = _gap_geometry(fails, minu, minv, cell, az, c, plan.area.utm) if fails.any() else None
    return Coverage(
        promised=round(promised, 6),
        forward_images=pr.forward,
        side_strips=pr.side,
        images_min=int(worst_images),
        strips_min=int(worst_strips),
        seen_1=round(float((seen >= 1).mean()), 6),
        seen_2=round(float((seen >= 2).mean()), 6),
        cell_m=round(cell, 3),
        cells=cells,
        gap_m2=round(float(gaps.area), 1) if gaps is not None else None,
    ), gaps


def _flown_legs(settings: PlanSettings):
    """The corridor's legs that have a share of it (one pass each, in order)."""
    assert settings.corridor is not None
    return [leg for leg in settings.corridor.legs if not leg.part.is_empty]


def _counted(passes: np.ndarray, strips: np.ndarray, pr: lay.Promise, cells_of, inside, nu: int, nv: int):
    """Per pass, each cell's images of its best strip and the strips that see it: where the
    promise holds in every pass, all images a cell is in, and the worst cell's images and strips."""
    i0, i1, j0, j1 = cells_of
    total = np.zeros((nv, nu), dtype=np.int32)
    keeps = np.ones((nv, nu), dtype=bool)
    worst_images, worst_strips = math.inf, math.inf
    for pno in unique_sorted(passes):
        best = np.zeros((nv, nu), dtype=np.int32)  # images of the best strip
        distinct = np.zeros((nv, nu), dtype=np.int32)  # strips that see the cell
        sel = np.flatnonzero(passes == pno)
        order = sel[np.argsort(strips[sel], kind="stable")]
        for idx in np.split(order, np.flatnonzero(np.diff(strips[order])) + 1):
            idx = idx[(i1[idx] >= i0[idx]) & (j1[idx] >= j0[idx])]
            if not len(idx):
                continue
            # the strip's own block of cells: its rows and its columns
            r0, r1 = int(j0[idx].min()), int(j1[idx].max())
            c0, c1 = int(i0[idx].min()), int(i1[idx].max())
            count = _rect_counts(i0[idx] - c0, i1[idx] - c0, j0[idx] - r0, j1[idx] - r0, r1 - r0 + 1, c1 - c0 + 1)
            block = (slice(r0, r1 + 1), slice(c0, c1 + 1))
            np.maximum(best[block], count, out=best[block])
            distinct[block] += count > 0
            total[block] += count
        keeps &= (best >= pr.forward) & (distinct >= pr.side)
        worst_images = min(worst_images, int(best[inside].min()))
        worst_strips = min(worst_strips, int(distinct[inside].min()))
    return keeps, total, worst_images, worst_strips


def _rect_counts(i0, i1, j0, j1, nrows: int, ncols: int) -> np.ndarray:
    """How many of the rectangles [i0..i1] x [j0..j1] (cell indices) cover each cell."""
    diff = np.zeros((nrows + 1, ncols + 1), dtype=np.int32)
    np.add.at(diff, (j0, i0), 1)
    np.add.at(diff, (j0, i1 + 1), -1)
    np.add.at(diff, (j1 + 1, i0), -1)
    np.add.at(diff, (j1 + 1, i1 + 1), 1)
    return diff.cumsum(axis=0).cumsum(axis=1)[:nrows, :ncols]


def _inside_cells(a, minu, minv, cell, nu, nv) -> np.ndarray:
    """Cells whose centre lies in the (turned) area, by a scanline (even-odd rule)."""
    cv = minv + (np.arange(nv) + 0.5) * cell
    row, ua, ub = lay.scanline(lay.ring_edges(a), cv)
    ia = np.clip(np.ceil((ua - minu) / cell - 0.5), 0, nu).astype(int)
    ib = np.clip(np.ceil((ub - minu) / cell - 0.5), 0, nu).astype(int)
    mark = np.zeros((nv, nu + 1), dtype=np.int32)
    np.add.at(mark, (row, ia), 1)
    np.add.at(mark, (row, ib), -1)
    return mark.cumsum(axis=1)[:, :nu] > 0


def _gap_geometry(fails: np.ndarray, minu, minv, cell, az, c, area_utm) -> BaseGeometry:
    """The failing cells as polygons (UTM): row runs merged, turned back from the strip
    frame, clipped to the area."""
    merged = cells_to_polygons(fails, minu, minv, cell)
    coords = np.asarray(shapely.get_coordinates(merged))
    x, y = lay.unturn(coords[:, 0], coords[:, 1], az, c.x, c.y)
    back = shapely.set_coordinates(merged, np.column_stack([x, y]))
    return shapely.intersection(back, area_utm)
