"""plan_survey(): an area, a camera setup and the survey's wishes in, a FlightPlan out; the
stages in order (:mod:`flightplan_gis.planning`)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING, TypeVar

import numpy as np
import shapely

from .. import hooks
from .. import photogrammetry as pg
from ..area import SurveyArea, outline_of
from ..arrays import unique_sorted
from ..choices import Airframe, LongSide
from ..errors import InputError
from ..imaging import ImagingSetup
from ..model import MAX_STATIONS, FlightPlan, FlightSegment, PlanSettings, Shots, Stations
from ..results import Counted, percent
from ..said import Kind, Said
from . import bends as joints
from . import dense_ends as dense
from . import image_bound as bound
from . import inside, slides
from . import layout as lay
from . import run_ends as prune_mod
from .altitudes import Altitudes, altitudes
from .azimuth import outside_outline, rank_azimuths_both
from .coverage import coverage
from .figures import Flying, figures_for, promise_of
from .route import Route, flight_of, route, runs_as_segments, transit_router
from .sequence import Sequence, in_order, sequence_corridor, sequence_stations

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from ..corridor import Leg
    from ..wind import Kinematics
    from .ground_fit import Fitted

#: the ground fit's strip pairs closed up: ((pass, first strip numbered over the plan), share of the spacing)
GapPairs = tuple[tuple[tuple[int, int], float], ...]

#: A take-off point farther from the area than this is a typing error, not a plan.
HOME_MAX_KM = 50.0


def _distance_to_area_m(area: SurveyArea, lon: float, lat: float) -> float:
    """How far a point is from the area: on the UTM grid near it, on the ellipsoid (to the
    area's centre, less its radius) when it is far enough for the grid to mislead."""
    from pyproj import Geod

    c = area.utm.centroid
    clon, clat = (float(v[0]) for v in area.lonlat([c.x], [c.y]))
    _, _, d = Geod(ellps="WGS84").inv(clon, clat, lon, lat)
    radius = float(shapely.hausdorff_distance(c, area.utm))
    if d > radius + 2 * HOME_MAX_KM * 1000:
        return float(d) - radius
    return float(area.utm.distance(shapely.Point(*(float(v[0]) for v in area.xy([lon], [lat])))))


def _home(area: SurveyArea, settings: PlanSettings) -> tuple[float, float] | None:
    if settings.home_lonlat is None:
        return None
    lon, lat = settings.home_lonlat
    far = _distance_to_area_m(area, lon, lat) if -90.0 <= lat <= 90.0 else math.inf
    if not far <= HOME_MAX_KM * 1000:
        swapped = _distance_to_area_m(area, lat, lon) if -90.0 <= lon <= 90.0 else math.inf
        if swapped <= HOME_MAX_KM * 1000:
            raise InputError(
                f"the home point's latitude and longitude are the wrong way round: as given it is "
                f"{'off the globe' if not math.isfinite(far) else f'{far / 1000:,.0f} km from the area'}, swapped "
                f"{swapped / 1000:,.1f} km from it (the command line's ⟦home_lonlat⟧ is LAT,LON; a dialog's point "
                "is x,y: LON,LAT)"
            )
        raise InputError(
            f"the home point ({lat:.5f}, {lon:.5f}) is {far / 1000:,.0f} km from the area; a take-off point must be "
            f"within {HOME_MAX_KM:g} km of it (is ⟦home_lonlat⟧ given as LAT,LON?)"
        )
    hx, hy = area.xy([lon], [lat])
    home_xy = (float(hx[0]), float(hy[0]))
    no_fly = settings.avoid
    if no_fly is not None and not no_fly.is_empty and no_fly.contains(shapely.Point(home_xy)):
        raise InputError("the home point lies inside a no-fly zone; take off elsewhere")
    return home_xy


def _passes(
    area: SurveyArea,
    pr: lay.Promise,
    az: float,
    settings: PlanSettings,
    closer: GapPairs = (),
    shift: float = 0.0,
    apart: bool | None = None,
) -> list[lay.Pass]:
    """The passes' layouts; ``closer``: the ground fit's strip pairs ((pass, first strip
    numbered over the plan), share of the spacing); ``shift``: the strips moved across by
    that share of their room (not a corridor's); ``apart``: a strip's pieces a hole or a
    bay parts lines of their own, or not (None: :data:`.layout.LINES_APART`)."""
    gaps = dict(closer)
    utm = area.utm
    centre = (utm.centroid.x, utm.centroid.y)
    if settings.corridor is not None:
        # one pass a leg, on the leg's share, its strips centred on the leg; the ground fit's
        # strip pairs closed up on every leg (the promise counts the legs as one pass)
        legs = _flown_legs(settings)
        mine = {k: v for (pn, k), v in gaps.items() if pn == 1}
        passes = [
            lay.layout_pass(leg.part, leg.azimuth_deg, pr, settings.avoid_photos, leg.centre, mine) for leg in legs
        ]
        if not any(p.segments for p in passes):
            raise InputError(_nothing_laid_out(settings, "corridor"))
        return passes
    mine = {k: v for (pn, k), v in gaps.items() if pn == 1}
    passes = [lay.layout_pass(utm, az, pr, settings.avoid_photos, centre, mine, shift, apart)]
    if settings.crosshatch:  # its strips numbered on from the first pass's
        mine = {k - passes[0].strips: v for (pn, k), v in gaps.items() if pn == 2}
        passes.append(lay.layout_pass(utm, (az + 90.0) % 360.0, pr, settings.avoid_photos, centre, mine, shift, apart))
    if not any(p.segments for p in passes):
        raise InputError(_nothing_laid_out(settings, "area"))
    return passes


def _nothing_laid_out(settings: PlanSettings, what: str) -> str:
    if settings.stay_inside:
        return (
            f"no photo can be taken inside the {what}'s outline on this layout (⟦stay_inside⟧): it is too small for "
            "the footprints' spacing; fly lower, or leave out ⟦stay_inside⟧"
        )
    return f"no photo segment could be laid out (is the {what} inside a no-fly zone?)"


def _azimuths(
    area: SurveyArea,
    pr: lay.Promise,
    speed: float,
    settings: PlanSettings,
    home_xy: tuple[float, float] | None,
    kinematics: Kinematics | None = None,
    apart: bool | None = None,
) -> tuple[list[float], float | None]:
    """The grid azimuths to try, best first, and the best by flight time alone where the
    weight on the path outside put another first (None: the same, or nothing weighed);
    ``apart``: as the layouts lay their strips out (:func:`.layout.layout_pass`)."""
    no_fly = settings.avoid_photos
    if no_fly is not None and not no_fly.is_empty and area.utm.difference(no_fly).area < 1e-6 * area.utm.area:
        raise InputError("the no-fly zones cover the whole survey area: nothing can be flown")
    if settings.corridor is not None:
        return [settings.corridor.legs[0].azimuth_deg % 180.0], None  # each leg flies its own
    if settings.azimuth_deg is not None:
        return [(float(settings.azimuth_deg) - area.convergence_deg) % 180.0], None
    pace = None if kinematics is None else _line_pace(kinematics, area)
    # a crosshatch flies both of an azimuth's passes whichever is first: its outside is not
    # the first pass's, and the azimuth is chosen by flight time (the sensor's side weighs it);
    # a path kept inside has nothing outside to weigh
    many = shapely.get_num_coordinates(area.utm) > WEIGHED_VERTICES
    weight = 0.0 if settings.crosshatch or settings.stay_inside or many else settings.outside_weight
    ranked, by_time = rank_azimuths_both(
        area.utm, pr, speed, settings.turn_s, no_fly, start_xy=home_xy, pace=pace, outside_weight=weight, apart=apart
    )
    if settings.stay_inside:
        # strips along the outline's longest sides lose the least ground at their ends: tried first
        edges = inside.long_sides(area.utm, INSIDE_SIDES)
        return [*edges, *(a for a in ranked if all(_turn_deg(a, e) > 0.25 for e in edges))], None
    return ranked, (by_time if weight > 0.0 and abs(by_time - ranked[0]) > 1e-9 else None)


def _line_pace(kin: Kinematics, area: SurveyArea) -> Callable[[np.ndarray], np.ndarray]:
    """The speed that gives the battery a line draws at each grid azimuth, its lines flown
    both ways in turn: a metre costs the mean of each way's draw over its ground speed (grid
    metres a second)."""
    k, conv = area.scale_factor, area.convergence_deg

    def pace(grid_az: np.ndarray) -> np.ndarray:
        a = np.asarray(grid_az, dtype=float) + conv
        cost = 0.5 * (kin.burn(a) / kin.ground_speed(a) + kin.burn(a + 180.0) / kin.ground_speed(a + 180.0))
        return k / cost

    return pace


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
    sides = 2 if settings.long_side == LongSide.AUTO else 1
    with hooks.running(progress, cancelled, total=sides * (len(STAGES) + 1)):
        settings, hole_note = _dem_holes_filled(settings)
        settings, endurance_note = _endurance(setup, settings)
        settings, position_note = _position_error(setup, settings)
        settings, wind_note = _wind_limit(setup, settings)
        settings = _kept_inside(area, settings)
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
        notes=plan.notes
        + ((hole_note,) if hole_note else ())
        + ((endurance_note,) if endurance_note else ())
        + ((position_note,) if position_note else ())
        + ((wind_note,) if wind_note else ())
        + _wind_notes(plan)
        + _corridor_notes(settings)
        + _inside_notes(plan),
    )


def _kept_inside(area: SurveyArea, settings: PlanSettings) -> PlanSettings:
    """With ``stay_inside``, what the path stays in: the ground around it is kept out of as a
    no-fly zone is (``PlanSettings.avoid``)."""
    if not settings.stay_inside:
        return settings
    parts = len(shapely.get_parts(outline_of(area.utm)))
    if parts > 1:
        raise InputError(
            f"the area is {parts} pieces apart from each other: a path that stays inside it (⟦stay_inside⟧) cannot go "
            "from one to the next; plan each piece on its own, or leave out ⟦stay_inside⟧"
        )
    home = _home(area, settings)
    lane = inside.way_in(area.utm, home) if home is not None else None
    return replace(settings, inside_of=outline_of(area.utm), way_in=lane)


def _inside_notes(plan: FlightPlan) -> tuple[str, ...]:
    """What staying inside cost, in a sentence: the way in from outside, the promise lost."""
    if not plan.settings.stay_inside:
        return ()
    text = "the flight path stays inside the area's outline (⟦stay_inside⟧)"
    out_m, _ = plan.outside_figures()
    if out_m > 0.5:
        text += f", but for {out_m:,.0f} m to and from the take-off point outside it"
    gaps = plan.promise_gaps
    nf = plan.settings.no_fly
    if plan.coverage.promised < 1.0 and nf is not None and not nf.is_empty:
        text += (
            f": the promise is kept on {percent(plan.coverage.promised)} % of the area, short along its edge and "
            "where the no-fly zones take the photos"
        )
    elif plan.coverage.promised < 1.0 and gaps is not None and not gaps.is_empty:
        edge = plan.area.utm.boundary
        deep = float(shapely.distance(shapely.points(shapely.get_coordinates(gaps)), edge).max())
        text += (
            f": the promise is kept on {percent(plan.coverage.promised)} % of the area; the ground it misses lies "
            f"up to {deep / plan.area.scale_factor:.0f} m in from the area's edge, which only stations "
            "outside it reach (leave out ⟦stay_inside⟧ to keep the promise there)"
        )
    return (text,)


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


#: The position error of an aircraft with a standalone GNSS (m): DJI's published horizontal
#: hovering accuracy with GNSS positioning (±1.5 m, e.g. the Phantom 4's specifications).
GNSS_POSITION_ERROR_M = 1.5


def _position_error(setup: ImagingSetup, settings: PlanSettings) -> tuple[PlanSettings, str | None]:
    """The position error the promise is kept with: the one given, else the aircraft's (the
    camera database's), else a standalone GNSS's (said in a note)."""
    if settings.position_error_m is not None:
        return settings, None
    own = setup.camera.position_error_m
    e = own if own is not None else GNSS_POSITION_ERROR_M
    why = f"the {setup.camera.name}'s hovering accuracy" if own is not None else "a standalone GNSS's hovering accuracy"
    note = (
        f"the promise is kept with each photo up to {e:g} m from its station ({why}; ⟦position_error_m⟧ to change it)"
    )
    return replace(settings, position_error_m=e), note


def _wind_limit(setup: ImagingSetup, settings: PlanSettings) -> tuple[PlanSettings, str | None]:
    """The strongest wind the aircraft flies in: the one given, else the aircraft's (the
    camera database's); with no limit known, a note says the plan cannot check it."""
    w = settings.wind
    if w is None or w.calm or settings.max_wind_ms is not None:
        return settings, None
    own = setup.camera.max_wind_ms
    if own is None:
        return settings, (
            f"no wind limit is known for the aircraft of the {setup.camera.name}: check that it flies in "
            f"{w.speed_ms:g} m/s (⟦max_wind_ms⟧ to have the plan check it)"
        )
    return replace(settings, max_wind_ms=own), None


def _wind_notes(plan: FlightPlan) -> tuple[str, ...]:
    """What the wind does to the plan, in a sentence: the ground speeds on its lines, the
    airspeed, the crab and the battery."""
    kin = plan.kinematics
    if kin is None:
        return ()
    heads = np.unique(np.round(plan.stations.heading_deg, 1))
    gs = kin.ground_speed(heads)
    air = kin.airspeed(heads)
    w = kin.wind
    off = (plan.azimuth_deg - w.from_deg) % 180.0
    off = min(off, 180.0 - off)
    lines = "along" if off < 30 else "across" if off > 60 else "at an angle to"
    over = f"{gs.min():.1f}" if gs.max() - gs.min() < 0.05 else f"{gs.min():.1f} to {gs.max():.1f}"
    text = (
        f"in a wind of {w} the strips run {lines} it ({off:.0f}° off its line): "
        f"{over} m/s over the ground on them, up to {air.max():.1f} m/s through the air"
    )
    if plan.settings.azimuth_deg is None and plan.settings.corridor is None:
        pace = _line_pace(kin, plan.area)
        here, square = (float(v) for v in pace(np.array([plan.grid_azimuth_deg, plan.grid_azimuth_deg + 90.0])))
        if abs(here / square - 1.0) > 0.005:
            text += (
                f"; a metre of strip this way takes {abs(1.0 - square / here) * 100:.0f} % "
                + ("less" if here > square else "more")
                + " battery than one at right angles (the azimuth search weighs it with the turns and the strips' "
                "count)"
            )
    if kin.holds_ground_speed:
        text += "; a multirotor keeps its camera on the track (no crab)"
    elif np.abs(kin.crab_deg(heads)).max() >= 0.05:
        crab = np.abs(kin.crab_deg(heads)).max()
        text += (
            f"; a fixed wing crabs up to {crab:.1f}° on them (its footprints counted {plan.crab_slack_m:.1f} m "
            "smaller on every side for it)"
        )
    battery = sum(f.battery_s or f.time_s for f in plan.flights)
    if battery > plan.flight_time_s * 1.0005:
        text += (
            f"; the battery drawn is that of {round(battery / 60.0, 2):.1f} min in calm air for "
            f"{round(plan.flight_time_s / 60.0, 2):.1f} min of flight (the power at each leg's airspeed)"
        )
    return (text,)


def _promise_bound(plan: FlightPlan) -> int | None:
    """The fewest images any plan of parallel strips needs to keep the promise on this area
    (:mod:`.bound`); each pass of a crosshatch keeps it on its own. None over a DEM, where the
    footprints are not the flat ones the bound counts on."""
    if plan.settings.dem is not None:
        return None
    g = plan.figures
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
STAGES = ("strips", "stations", "altitudes", "coverage", "route")


def _plan_sides(area: SurveyArea, setup: ImagingSetup, settings: PlanSettings) -> FlightPlan:
    """The plan, with the sensor's long side as asked, or of both ways round the cheaper
    (:func:`cost_key`: the faster, its path outside weighed; then the fewer images); over a
    DEM only the plan kept is counted in its cameras' sight. Each side's plan is routed once
    (:class:`Tail`): the layouts tried on the way are not, but for the azimuths the weight
    compares as flown (:func:`_cheapest_as_flown`)."""
    if settings.long_side == LongSide.AUTO:
        sides = [replace(setup, long_side=side) for side in pg.LONG_SIDES]
        figures = [figures_for(side, settings) for side in sides]
        # a metre outside weighs the same time on either side: at the faster side's speed
        speed = max(f.speed_ms for f in figures)
        firsts = [_first(area, side, settings, speed, f) for side, f in zip(sides, figures)]
        cheaper = cost_key(speed)
        if settings.dem is None:
            return min((first for _, first in firsts), key=lambda c: cheaper(c.routed())).finished()
        # over a DEM the cheaper first plan is fitted to the ground first; the fit never makes a
        # plan cheaper (it narrows the base, so flies slower, and reaches farther), so the other
        # is fitted only where its first plan is not already dearer than the fitted one
        (fly, first), (other_fly, other) = sorted(firsts, key=lambda f: cheaper(f[1].routed()))
        fitted = [_fitted(area, first.plan.setup, settings, fly, first)]
        if cheaper(other.routed()) <= cheaper(fitted[0].routed()):
            fitted.append(_fitted(area, other.plan.setup, settings, other_fly, other))
        kept = min(fitted, key=lambda f: cheaper(f.routed()))
        fitted.clear()  # the other's pairs kept for its sight count are let go before this one's
        return kept.seen()
    if settings.long_side is not None:
        setup = replace(setup, long_side=settings.long_side)
    return _plan(area, setup, settings)


def cost_key(speed_ms: float) -> Callable[[FlightPlan], tuple[float, int]]:
    """Which of two routed plans is kept: the one of least flight time with each metre of its
    path outside the area's outline counted ``1 + outside_weight`` times at ``speed_ms`` (one
    speed for every plan compared: a metre outside weighs the same whichever flies it), then
    the one of fewer images. Along a corridor the flight time alone: its legs fix its
    azimuths, and the weight chooses nothing there."""

    def key(plan: FlightPlan) -> tuple[float, int]:
        w = 0.0 if plan.settings.corridor is not None else plan.settings.outside_weight
        outside_s = w * plan.outside_length_m() / speed_ms if w > 0.0 and speed_ms > 0.0 else 0.0
        return round(plan.flight_time_s + outside_s, 1), plan.images

    return key


@dataclass(frozen=True)
class Tail:
    """What routes a layout once it is chosen: its stations' sequence and altitudes, and the
    figures the route flies them with. The route (transits, the battery split, the flights'
    paths and times) is made once, on the first ask (:attr:`route`), whichever of the plan's
    versions (counted on the ground, in sight) it is asked for."""

    seq: Sequence
    alt: Altitudes
    settings: PlanSettings
    home_xy: tuple[float, float]
    base: float  # the trigger distance of a run on the layout's base (ground metres)
    scale: float  # grid metres a ground metre
    kinematics: Kinematics | None
    grid_conv_deg: float  # the area's grid convergence (true = grid + it)
    conv: np.ndarray  # each station's own convergence
    outline: BaseGeometry | None = None  # the area's, its holes filled: the battery split weighs its legs outside

    @cached_property
    def route(self) -> Route:
        hooks.checkpoint("route")
        return route(
            self.seq,
            self.alt,
            self.settings,
            self.home_xy,
            self.base,
            self.scale,
            self.kinematics,
            self.grid_conv_deg,
            self.outline,
        )

    def routed(self, plan: FlightPlan) -> FlightPlan:
        """``plan`` (this layout's, as laid out or counted since) with its route: each
        station's segment (a run the battery split cut in two is two segments) and flight,
        the segments, the flights, the path's length and time."""
        way, n = self.route, len(self.seq.x)
        seg_first = np.array([s.first for s in way.segments], dtype=np.int_)
        stations = replace(
            plan.stations,
            segment=np.searchsorted(seg_first, np.arange(n), side="right") - 1,
            flight=flight_of(way.flights, n),
        )
        return replace(
            plan,
            stations=stations,
            segments=self.true_headings(way.segments),
            flights=tuple(way.flights),
            path_length_m=way.length_m,
            flight_time_s=way.time_s,
        )

    def true_headings(self, segments: list[FlightSegment]) -> tuple[FlightSegment, ...]:
        """The segments' headings from true north (each at its first station's convergence)."""
        return tuple(replace(s, heading_deg=(s.heading_deg + self.conv[s.first]) % 360.0) for s in segments)


@dataclass(frozen=True)
class Candidate:
    """A layout laid out and its promise counted, not routed: its segments are its runs (no
    battery cuts them), it has no flights, and its path and time are not known (NaN). The
    planner's choices between layouts (azimuths, the ground fit's edits) read the promise;
    only the layout chosen goes through its :class:`Tail`."""

    plan: FlightPlan
    tail: Tail
    #: the layout's stations in the order not woven (:func:`.sequence.sequence_stations`),
    #: made when asked; None: the plan's order is the only one
    other: Callable[[], Sequenced] | None = None
    #: the layout's stations in its order searched again from perturbations
    #: (:func:`.line_order.kicked`), made when asked; None: not searched so
    kick: Callable[[], Sequenced] | None = None
    #: with a weight on the path outside, the order searched so by flight time alone: the
    #: search's perturbations go their own way with and without the weight, and the weight
    #: never gives a dearer order than flight time alone; None: no weight, or not searched
    kick_by_time: Callable[[], Sequenced] | None = None
    #: some line is parted where an inner stretch of its run went (:func:`.run_ends.pruned_both`)
    parted: bool = False

    def routed(self) -> FlightPlan:
        """The plan routed; where it is cut into more than one flight and there is another
        order, that one routed too, and the cheaper as flown kept (:func:`cost_key`; ties: the
        plan's): the closed path the woven order shortens is not the one the battery split
        flies."""
        plan = self.tail.routed(self.plan)
        if self.other is None or len(plan.flights) <= 1:
            return plan
        other = self._other_routed
        return plan if other is None else min((plan, other), key=cost_key(plan.speed_ms))

    @cached_property
    def _other_routed(self) -> FlightPlan | None:
        assert self.other is not None
        return self._in(self.other())

    def finished(self) -> FlightPlan:
        """The plan kept: as :meth:`routed`, or in its order searched again from perturbations
        (:func:`.line_order.kicked`; with a weight on the path outside, by flight time alone
        too), routed, where that is cheaper as flown (:func:`cost_key`; ties: as routed, then
        as searched with the weight). Asked of the plan kept alone: the search is the slowest of the
        order's, and the layouts compared on the way are routed without it."""
        plan = self.routed()
        searched = [self._in(k()) for k in (self.kick, self.kick_by_time) if k is not None]
        return min([plan, *(p for p in searched if p is not None)], key=cost_key(plan.speed_ms))

    def _in(self, laid: Sequenced) -> FlightPlan | None:
        """The plan with its stations in ``laid``'s order, routed; None where that is its own
        order, or cannot be routed (with no home point each order's home is its own first
        station, and a battery that flies the plan's flights may not reach the other's)."""
        mine = self.plan.stations
        if np.array_equal(laid.stations.x, mine.x) and np.array_equal(laid.stations.y, mine.y):
            return None
        try:
            return laid.tail.routed(laid.on(self.plan))
        except InputError:
            return None


@dataclass(frozen=True)
class FittedCandidate:
    """A plan fitted to the ground (:class:`.ground_fit.Fitted`) and the tail of the layout it
    is."""

    fitted: Fitted
    tail: Tail

    def routed(self) -> FlightPlan:
        return self.tail.routed(self.fitted.plan)

    def seen(self) -> FlightPlan:
        """Routed, its promise counted in its cameras' sight."""
        return self.tail.routed(self.fitted.seen())


#: An auto azimuth whose plan misses the promise is replaced by the next of this many.
AZIMUTH_RETRIES = 3
#: With a weight on the path outside, this many azimuths after the best by the weighed
#: estimate (each this far from the others) are routed beside it and the best by flight time
#: alone, and the cheapest as flown is kept.
ROUTED_AZIMUTHS = 2
ROUTED_APART_DEG = 1.0
#: An outline of more than this many vertices has its azimuth chosen by flight time alone
#: (each layout compared costs more, and its edges are too short to turn the strips to).
WEIGHED_VERTICES = 5000


def _turn_deg(a: float, b: float) -> float:
    """How far apart two strip azimuths are (deg, 0 to 90: a strip has no direction)."""
    return abs((a - b + 90.0) % 180.0 - 90.0)


#: With ``stay_inside``, the directions of this many of the outline's longest sides are tried
#: too (before the fastest), and the plan keeping the promise on the most ground wins.
INSIDE_SIDES = 3


def _plan(area: SurveyArea, setup: ImagingSetup, settings: PlanSettings) -> FlightPlan:
    """The plan on the setup's figures, routed; over a DEM fitted to the ground and counted in
    its cameras' sight."""
    fly, first = _first(area, setup, settings)
    if settings.dem is None:
        return first.finished()
    return _fitted(area, setup, settings, fly, first).seen()


def _first(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    speed_ms: float | None = None,
    figures: Flying | None = None,
) -> tuple[Flying, Candidate]:
    """The setup's figures (``figures``, else made here) and the layout on them, before any
    fit to the ground; ``speed_ms``: the speed a metre outside the area is weighed at
    (:func:`cost_key`; None: the figures')."""
    fly = figures_for(setup, settings) if figures is None else figures
    weigh = fly.speed_ms if speed_ms is None else speed_ms
    return fly, plan_with(area, setup, _within_reach(area, settings, fly), fly, weigh_ms=weigh)


#: the share of the transits' reach the outline is thinned by before it is grown by the rest
REACH_THIN = 0.02


def _within_reach(area: SurveyArea, settings: PlanSettings, fly: Flying) -> PlanSettings:
    """The settings with the ground the transits keep within (``PlanSettings.reach_of``):
    the outline grown by half the footprint's length, which no station's photos see past
    along its strip; not along a corridor (its own bends), for a fixed wing (its turns need
    their room) or inside the outline (``stay_inside``: stricter)."""
    if settings.corridor is not None or settings.stay_inside or settings.airframe == Airframe.FIXED_WING:
        return settings
    half = 0.5 * float(fly.layout.footprint_along_m) * area.scale_factor
    # an outline of many vertices thinned first (by a fiftieth of the reach, given back in the
    # growth), so the router has few corners; the reach stays within half a footprint
    thin = REACH_THIN * half
    outline = shapely.simplify(area.outline, thin)
    return replace(settings, reach_of=shapely.buffer(outline, half - thin, quad_segs=4))


def _fitted(
    area: SurveyArea, setup: ImagingSetup, settings: PlanSettings, fly: Flying, first: Candidate
) -> FittedCandidate:
    """The first layout over a DEM fitted to the ground: each layout the fit asks for
    (:class:`.ground_fit.Edit`: a speed, the edges' reach, the stretches narrowed and the
    strip pairs closed up) laid out on the first plan's azimuth and sent back to it, until it
    returns its plan (:func:`.ground_fit.fit_to_the_ground`), with the tail of the layout that
    plan is."""
    from . import ground_fit

    plan = first.plan
    fixed = settings if settings.azimuth_deg is not None else replace(settings, azimuth_deg=plan.azimuth_deg)
    fixed = _within_reach(area, fixed, fly)
    # the layouts sent, by their stations: the fit returns one of them, counted
    tails = [(plan.stations, first.tail)]
    fit = ground_fit.fit_to_the_ground(setup, settings, fly.layout, plan)
    try:  # only the fit's own end is caught: a StopIteration from a stage is an error
        edit = next(fit)
    except StopIteration as done:
        return FittedCandidate(done.value, first.tail)
    while True:
        again = replace(
            fly,
            speed_ms=edit.speed_ms,
            narrowed=tuple(sorted(edit.narrowed.items())),
            closer=tuple(sorted(edit.closer.items())),
        )
        laid_out = plan_with(area, setup, fixed, again, edit.reach)
        tails.append((laid_out.plan.stations, laid_out.tail))
        try:
            edit = fit.send(laid_out.plan)
        except StopIteration as done:
            fitted: Fitted = done.value
            break
    tail = next((t for st, t in tails if st is fitted.plan.stations), None)
    assert tail is not None, "the ground fit returned a plan it was not sent"
    return FittedCandidate(fitted, tail)


def plan_with(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    fly: Flying,
    reach: tuple[float, float] = (1.0, 1.0),
    weigh_ms: float | None = None,
) -> Candidate:
    """The layout on the figures ``fly.layout``, counted, not routed (but where the azimuth by
    flight time alone is compared with the one the path outside weighed chose, both routed at
    ``weigh_ms``, :func:`cost_key`; None: the figures' speed); ``reach``: the shares of the
    footprint's length and width the layout counts on at the runs' ends and the outermost
    strips (below 1 over ground that rises at the edges: the runs reach farther, the strips
    lie farther out)."""
    pr = promise_of(setup, fly.layout, area.scale_factor, fly.slack_m)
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
    best: Candidate | None = None
    retries = AZIMUTH_RETRIES + (INSIDE_SIDES if settings.stay_inside else 0)
    # ranked on the layouts with each strip's runs joined, as they were before the lines stood
    # apart: the estimate counts a turn for each line, and a strip's pieces flown one into
    # the other make none
    ranked, by_time = _azimuths(area, pr, fly.speed_ms * area.scale_factor, settings, home_xy, fly.kinematics, False)

    def laid_at(az: float) -> Candidate:
        mine, pr_az = _on_its_tracks(area, setup, settings, fly, pr, az, reach)
        return _assemble(area, setup, settings, pr_az, az, home_xy, mine)

    best_az = ranked[0]
    for az in ranked[:retries]:
        laid = laid_at(az)
        if best is None or laid.plan.coverage.promised > best.plan.coverage.promised + 1e-9:
            best, best_az = laid, az
        if laid.plan.coverage.promised >= 1.0:
            break
    assert best is not None  # _azimuths gives at least one azimuth
    if by_time is not None:
        # the path outside was weighed on estimates: the azimuth by flight time alone and the
        # next best by the weighed cost are routed too, and the cheapest as flown kept, so the
        # weight never gives a dearer plan than flight time alone
        key = cost_key(fly.speed_ms if weigh_ms is None else weigh_ms)
        others = [
            by_time,
            *(a for a in ranked[1:] if min(_turn_deg(a, b) for b in (best_az, by_time)) > ROUTED_APART_DEG),
        ]
        best = _cheapest_as_flown(best, best_az, others[: 1 + ROUTED_AZIMUTHS], laid_at, key)
    kept_shift, shift_note = fly.strips_shift, None
    if _shifts_tried(area, settings, fly, expected):
        # the strips moved across within their room, the cheapest as flown kept: at the
        # azimuth kept, and at the one flight time alone chooses (so the weight never gives a
        # plan dearer than weight 0, which moves its strips there)
        key = cost_key(fly.speed_ms if weigh_ms is None else weigh_ms)
        azimuths = [best.plan.grid_azimuth_deg]
        if by_time is not None and _turn_deg(by_time, azimuths[0]) > 1e-9:
            azimuths.append(by_time)

        tracks = {az: _on_its_tracks(area, setup, settings, fly, pr, az, reach) for az in azimuths}

        def shifted(at: tuple[float, float]) -> Candidate:
            az, shift = at
            mine, pr_az = tracks[az]
            return _assemble(area, setup, settings, pr_az, az, home_xy, replace(mine, strips_shift=shift))

        # each centred was routed already; an azimuth whose strips have no room is not moved
        tries = [(az, s) for az in azimuths if _room_m(area, tracks[az][1], az) for s in STRIP_SHIFTS]
        best, (az_kept, shift) = _cheapest_shift(best, tries, shifted, key)
        kept_shift = shift
        if shift:
            shift_note = _shift_note(area, tracks[az_kept][1], shift, az_kept)
    best = _lines_compared(area, setup, settings, fly, pr, reach, home_xy, best, kept_shift, weigh_ms)
    if shift_note is not None:  # on the layout kept, joined or not
        best = replace(best, plan=replace(best.plan, notes=best.plan.notes + (shift_note,)))
    plan = best.plan
    if plan.coverage.promised < 1.0:
        plan = replace(
            plan,
            warnings=plan.warnings
            + (
                Said(
                    f"the overlap promise ({pr.forward} images of one strip, {pr.side} strips) is kept on "
                    f"{percent(plan.coverage.promised)} % of the area; the gaps are in the outputs' promise_gaps "
                    "layer",
                    Kind.PROMISE_SHORT,
                ),
            ),
        )
    return replace(best, plan=plan)


#: Whether the plan kept, where its layout flies some strip in pieces (:data:`.layout.LINES_APART`),
#: is routed with those pieces joined too, and the cheaper as flown kept
#: (:func:`_joined_if_cheaper`).
JOINED_COMPARED = True


def _joined_if_cheaper(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    fly: Flying,
    pr: lay.Promise,
    reach: tuple[float, float],
    home_xy: tuple[float, float] | None,
    best: Candidate,
    shift: float,
    key: Callable[[FlightPlan], tuple[float, int]],
) -> Candidate:
    """``best``, or its layout (its azimuth, its strips moved across by ``shift``) with each
    strip's runs joined as they were before the lines stood apart, where that keeps the
    promise as well and is cheaper routed (``key``; ties: ``best``): a strip flown on across a
    hole may take fewer photos (its pieces' ends each take their forward images, and give
    fewer run-end stations to their neighbours) at no more flight time. Where the layout
    parts no strip (a convex area's never does) ``best`` alone, nothing more laid out or
    routed."""
    if not lay.LINES_APART or not _may_part(area, fly):
        return best
    az = best.plan.grid_azimuth_deg
    mine, pr_az = _on_its_tracks(area, setup, settings, fly, pr, az, reach)
    parts = [len(p.segments) for p in _passes(area, pr_az, az, settings, mine.closer, shift, True)]
    if parts == [len(p.segments) for p in _passes(area, pr_az, az, settings, mine.closer, shift, False)]:
        return best
    joined = replace(mine, strips_shift=shift, lines_apart=False)
    return _cheapest(best, [joined], lambda f: _assemble(area, setup, settings, pr_az, az, home_xy, f), key)[0]


#: Whether the plan kept, where a line of it is parted where an inner stretch of its run went
#: (:func:`.run_ends.pruned_both`), is routed with every line whole too, and the cheaper as
#: flown kept (:func:`_lines_compared`).
WHOLE_COMPARED = True


def _lines_compared(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    fly: Flying,
    pr: lay.Promise,
    reach: tuple[float, float],
    home_xy: tuple[float, float] | None,
    best: Candidate,
    shift: float,
    weigh_ms: float | None,
) -> Candidate:
    """``best``, or its layout with a strip's pieces joined (:func:`_joined_if_cheaper`), and
    then, where a line of the one kept is parted where an inner stretch went, with every line
    whole: the cheapest routed (:func:`cost_key` at ``weigh_ms``)."""
    key = cost_key(fly.speed_ms if weigh_ms is None else weigh_ms)
    apart = fly.lines_apart
    if JOINED_COMPARED and fly.lines_apart is None and settings.dem is None and settings.corridor is None:
        laid_apart = best
        best = _joined_if_cheaper(area, setup, settings, fly, pr, reach, home_xy, best, shift, key)
        apart = None if best is laid_apart else False
    if not (best.parted and WHOLE_COMPARED):
        return best
    # a parted line's pieces' ends each take their forward images, and it turns once more: the
    # same layout (its azimuth, its shift, its strips' pieces apart or joined) with every line
    # whole, the cheaper routed kept (ties: whole)
    az = best.plan.grid_azimuth_deg
    mine, pr_az = _on_its_tracks(area, setup, settings, replace(fly, lines_apart=apart), pr, az, reach)
    try:
        whole = _assemble(
            area, setup, settings, pr_az, az, home_xy, replace(mine, strips_shift=shift, inner_stretches=False)
        )
    except InputError:  # nothing laid out whole
        return best
    if whole.plan.coverage.promised < best.plan.coverage.promised - 1e-9:
        return best  # as _cheapest keeps a try: the promise kept as well first
    return _cheapest(whole, [best], lambda c: c, key)[0]


def _may_part(area: SurveyArea, fly: Flying) -> bool:
    """Whether a strip may be flown in two lines at some azimuth (:data:`.layout.LINES_APART`):
    only where a piece of the area's convex hull outside it (a hole, a bay, the ground between
    its parts) spans, corner to corner, at least the footprint's length less two bases. A
    strip's two pieces stand apart only where their stations do, the ground between them
    along it some footprint less a base or more, and that ground lies in one such piece."""
    outside = shapely.get_parts(shapely.difference(shapely.convex_hull(area.utm), area.utm))
    if not len(outside):
        return False
    g = fly.layout
    least = (float(g.footprint_along_m) - 2.0 * float(g.base_m)) * area.scale_factor
    b = shapely.bounds(outside)
    return bool((np.hypot(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]) >= least).any())


def _cheapest_as_flown(
    best: Candidate,
    best_az: float,
    others: list[float],
    laid_at: Callable[[float], Candidate],
    key: Callable[[FlightPlan], tuple[float, int]],
) -> Candidate:
    """Of ``best`` and the layouts at the azimuths ``others`` that keep the promise as well,
    the cheapest routed (``key``); one that cannot be routed (a no-fly zone in the way, a
    battery short of a station) or laid out is no choice, and where even ``best`` cannot be,
    the one kept says why when it is routed."""
    return _cheapest(best, [az for az in others if _turn_deg(az, best_az) >= 1e-9], laid_at, key)[0]


_T = TypeVar("_T")


def _cost_as_flown(c: Candidate, key: Callable[[FlightPlan], tuple[float, int]]) -> tuple[bool, float, int] | None:
    """``key`` of the candidate routed, after whether its path goes farther out of the outline
    than its transits keep within (:func:`_beyond_reach`: a plan that stays within beats one
    that does not); None where it cannot be routed."""
    try:
        plan = c.routed()
    except InputError:
        return None
    return (_beyond_reach(plan), *key(plan))


def _beyond_reach(plan: FlightPlan) -> bool:
    """Whether the plan's path goes farther out of the area's outline than half a footprint's
    length, the reach its transits keep within (``PlanSettings.reach_of``): a line over a
    notch of the outline, or its end station, may, at one azimuth and not at another."""
    if plan.settings.reach_of is None:
        return False
    _, far = plan.outside_figures()
    return far > 0.5 * float(plan.figures.footprint_along_m) + 1e-6


def _cheapest(
    best: Candidate,
    tries: list[_T],
    laid_at: Callable[[_T], Candidate],
    key: Callable[[FlightPlan], tuple[float, int]],
) -> tuple[Candidate, int | None]:
    """Of ``best`` and the layouts ``laid_at`` each of ``tries`` that keep the promise as well,
    the cheapest routed (``key``), and the index of its try (None: ``best``); a layout that
    cannot be laid out or routed is no choice, and a ``best`` that cannot be routed gives way
    to any that can."""
    cost: tuple[bool, float, int] | None = _cost_as_flown(best, key)
    kept: int | None = None
    for i, at in enumerate(tries):
        try:
            alt = laid_at(at)
        except InputError:  # nothing laid out there
            continue
        if alt.plan.coverage.promised < best.plan.coverage.promised - 1e-9:
            continue
        alt_cost = _cost_as_flown(alt, key)
        if alt_cost is not None and (cost is None or alt_cost < cost):
            best, cost, kept = alt, alt_cost, i
    return best, kept


def _shifts_tried(area: SurveyArea, settings: PlanSettings, fly: Flying, expected: float) -> bool:
    """Whether the strips are moved across within their room (:data:`STRIP_SHIFTS`): on flat
    ground (a DEM's ground fit lays out its own), for an area of at most :data:`SHIFT_STATIONS`
    stations as the base and spacing tile it (``expected``: the same whatever the weight on
    the path outside) and an outline of at most :data:`WEIGHED_VERTICES` vertices (the
    layouts and routes it adds are a plan's own cost again, for what is a small share of a
    large plan)."""
    return (
        settings.dem is None
        and settings.corridor is None
        and not fly.closer
        and fly.strips_shift == 0.0
        and expected <= SHIFT_STATIONS
        and shapely.get_num_coordinates(area.utm) <= WEIGHED_VERTICES
        and _concave(area)
    )


def _concave(area: SurveyArea) -> bool:
    """Whether the area has a hole or its outline is concave (short of its convex hull by more
    than :data:`CONVEX_SHARE` of it): only there does a strip's place across decide what it
    must fly, a sliver of an arm or of a hole's rim; across a convex field moving the strips
    moves their ends along the edges, and the layouts it adds would cost the plan's time
    again for little."""
    parts = shapely.get_parts(area.utm)
    if any(shapely.get_num_interior_rings(p) for p in parts):
        return True
    return bool(area.outline.area < (1.0 - CONVEX_SHARE) * shapely.convex_hull(area.outline).area)


def _room_m(area: SurveyArea, pr: lay.Promise, az: float) -> float:
    """How far (grid metres) the strips at grid azimuth ``az`` may move across either way
    (:func:`.layout.strip_room`)."""
    utm = area.utm
    _, minv, _, maxv = lay.turn_geom(utm, az, utm.centroid.x, utm.centroid.y).bounds
    return lay.strip_room((minv, maxv), pr)


def _cheapest_shift(
    best: Candidate,
    tries: list[tuple[float, float]],
    laid_at: Callable[[tuple[float, float]], Candidate],
    key: Callable[[FlightPlan], tuple[float, int]],
) -> tuple[Candidate, tuple[float, float]]:
    """Of ``best`` and the layouts ``tries`` (each a grid azimuth and the share of their room
    its strips are moved across by) that keep the promise as well, the cheapest routed
    (``key``), and its azimuth and shift; a layout that cannot be routed or laid out is no
    choice, and a ``best`` that cannot be routed is kept (it says why when it is)."""
    if _cost_as_flown(best, key) is None:
        return best, (best.plan.grid_azimuth_deg, 0.0)
    kept, won = _cheapest(best, tries, laid_at, key)
    return kept, (kept.plan.grid_azimuth_deg, 0.0) if won is None else tries[won]


def _shift_note(area: SurveyArea, pr: lay.Promise, shift: float, az: float) -> str:
    """What moving the strips across did, in a sentence."""
    moved = abs(shift) * _room_m(area, pr, az) / area.scale_factor
    return (
        f"the strips moved {moved:.1f} m across from centred on the area, within the room their count leaves "
        "(the cheapest as flown of the placements tried: centred, and a half and the whole of that room either way)"
    )


def _on_its_tracks(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    fly: Flying,
    pr: lay.Promise,
    az: float,
    reach: tuple[float, float],
) -> tuple[Flying, lay.Promise]:
    """A fixed wing's figures in the wind for the strips at grid azimuth ``az``: its airspeed
    and crab on their tracks (both ways, and the crosshatch's) instead of the worst any track
    takes; the figures as they are otherwise (calm air, a multirotor, a DEM's ground fit, a
    corridor's legs)."""
    kin = fly.kinematics
    if kin is None or kin.holds_ground_speed or settings.dem is not None or settings.corridor is not None:
        return fly, pr
    true = (az + area.convergence_deg) + np.array([0.0, 180.0] + ([90.0, 270.0] if settings.crosshatch else []))
    mine = replace(
        figures_for(setup, settings, tracks_deg=true % 360.0),
        lines_apart=fly.lines_apart,
        inner_stretches=fly.inner_stretches,
    )
    pr_az = promise_of(setup, mine.layout, area.scale_factor, mine.slack_m)
    if reach != (1.0, 1.0):
        pr_az = replace(pr_az, along=pr_az.along * reach[0], across=pr_az.across * reach[1])
    return mine, pr_az


def _assemble(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    pr: lay.Promise,
    az: float,
    home_xy: tuple[float, float] | None,
    fly: Flying,
) -> Candidate:
    """One layout at the grid azimuth ``az``: its strips and stations (the run ends and a
    corridor's bends pruned), sequence and altitudes, and the promise counted on it; routed
    only if it is chosen (:class:`Tail`)."""
    hooks.checkpoint("strips")
    passes = _passes(area, pr, az, settings, fly.closer, fly.strips_shift, fly.lines_apart)
    if fly.narrowed:  # the ground fit's runs with a base of their own
        passes = _narrowed_runs(passes, dict(fly.narrowed))
    laid_out = sum(p.stations for p in passes)
    pruned = _prunable(settings) and (len(passes) == 1 or settings.corridor is not None)
    parted: str | None = None  # what parting lines where an inner stretch went did
    if pruned and settings.corridor is None and prune_mod.INNER_STRETCHES and fly.inner_stretches:
        inner, ends = prune_mod.pruned_both(passes[0], pr, area.utm)
        if inner is not ends:
            parted = _parted_note(ends, inner, area.scale_factor)
        passes = [inner]
    elif pruned:
        # one frame a pass: the whole area, or each corridor leg's share
        parts = [leg.part for leg in _flown_legs(settings)] if settings.corridor is not None else [area.utm]
        passes = [prune_mod.prune_run_ends(p, pr, part) for p, part in zip(passes, parts)]
        if settings.corridor is not None:  # and about the bends, counted with both legs' photos
            passes = joints.prune_joints(passes, _flown_legs(settings), pr, area.utm)

    def counted(ps: list[lay.Pass]) -> Candidate:
        return _counted(area, setup, settings, pr, az, home_xy, fly, ps, laid_out)

    def checked(ps: list[lay.Pass]) -> Counted:  # the promise alone, on flat ground
        return _promise_on(area, setup, pr, az, fly, ps)

    # a fixed wing flies no slower for an end stretch; a DEM's and a corridor's ends stay on the lattice
    dense_ok = (
        settings.dense_ends
        and settings.dem is None
        and settings.corridor is None
        and settings.airframe != Airframe.FIXED_WING
    )
    laid = (_dense_ends(passes, pr, area.utm, counted, checked) if dense_ok else None) or counted(passes)
    if parted is not None:
        laid = replace(laid, plan=replace(laid.plan, notes=laid.plan.notes + (parted,)), parted=True)
    if pruned and laid.plan.coverage.promised < 1.0:
        # the run ends dropped were counted exactly; a plan short of the promise anyway (a
        # no-fly zone) is laid out again as it was, and the better of the two kept
        whole = _assemble(area, setup, replace(settings, stagger_ends=False), pr, az, home_xy, fly)
        if whole.plan.coverage.promised > laid.plan.coverage.promised:
            return whole
    return laid


def _parted_note(whole: lay.Pass, parted: lay.Pass, k: float) -> str:
    """What parting lines where an inner stretch went did, in a sentence (``k``: grid metres
    a ground metre)."""
    lines = len(parted.segments) - len(whole.segments)
    # the gaps between a strip's lines that the whole layout has not (a hole's or a bay's)
    apart = {(a.strip, a.j1) for a, b in zip(whole.segments[:-1], whole.segments[1:]) if a.strip == b.strip}
    widest = max(
        (
            (b.u0 - a.u1) / k
            for a, b in zip(parted.segments[:-1], parted.segments[1:])
            if a.strip == b.strip and b.u0 > a.u1 and (a.strip, a.j1) not in apart
        ),
        default=0.0,
    )
    one = lines == 1
    return (
        f"{lines} line{'' if one else 's'} parted where the strips each side see to the ground under "
        f"{whole.stations - parted.stations} of {'its' if one else 'their'} stations "
        f"({'a gap' if one else 'gaps up to'} {widest:.0f} m long between photos): {'its' if one else 'their'} "
        f"pieces are flown as lines of their own, which flies cheaper than {'the line' if one else 'each line'} whole"
    )


#: The shares of their room the strips are moved across by, at the azimuth kept, and the
#: cheapest as flown kept (:func:`_cheapest_shift`).
STRIP_SHIFTS = (-1.0, -0.5, 0.5, 1.0)
#: The most stations a plan may have for its strips to be moved across (:func:`_shifts_tried`).
SHIFT_STATIONS = 5_000
#: An outline short of its convex hull by at most this share of it is taken as convex: its
#: strips stay centred (:func:`_concave`).
CONVEX_SHARE = 0.01

#: The most stations a plan may have for its ends to be slid in off the lattice: the exact
#: count of a larger one's cells is mostly too large to make (:func:`.run_ends.lost_cells`),
#: and the slides a small share of its path.
SLIDE_STATIONS = 5_000

#: How many times the ends' slides off the lattice are counted, those near a gap taken back
#: each time, before the plan keeps its ends on the lattice.
SLIDE_TRIES = 2


#: How many times the promise's shortfall with the ends drawn in takes back, at each gap, only
#: the ends near it drawn in the least (:func:`.dense_ends.back_off`), before it takes back
#: every end near a gap.
LEAST_FIRST = 1


#: Whether the line ends drawn in that keep the promise at the raster's cells are checked
#: exactly too, those by which a point loses it drawn in less (:func:`_drawn_exactly`).
EXACT_DRAWS = True


def _dense_ends(
    passes: list[lay.Pass],
    pr: lay.Promise,
    area: BaseGeometry,
    counted: Callable[[list[lay.Pass]], Candidate],
    checked: Callable[[list[lay.Pass]], Counted],
) -> Candidate | None:
    """The layout with its line ends drawn in towards the edge of ``area`` (UTM;
    :mod:`.dense_ends`), where that keeps the promise everywhere: every end drawn in as far as
    it lies outside, its promise counted (``checked``: on flat ground, :func:`_promise_on`), and
    the ends near a gap drawn in a base less until it holds (the first time only those drawn in
    the least, at each gap); where it holds, the ends by which a point loses it, counted
    exactly, drawn in less (:func:`_drawn_exactly`). The passes found ``counted`` (sequenced).
    None where no end lies outside, or the promise is not kept with any drawn in."""
    draw = dense.proposed(passes, pr, area)
    reach = 0.5 * math.hypot(pr.along, pr.across)
    for tried in range(LEAST_FIRST + dense.MOST_BASES + 1):
        if not draw:
            return None
        drawn = dense.drawn_in(passes, draw, pr.forward)
        got = checked(drawn)
        exactly = True
        if got.coverage.promised >= 1.0 and EXACT_DRAWS:
            exact, drawn, exactly = _drawn_exactly(passes, draw, pr, area)
            if exact != draw:
                if not exact:
                    return None
                draw, got = exact, checked(drawn)
        if got.coverage.promised >= 1.0:
            drawn, slide = _slid_in(drawn, draw, pr, area, checked)
            laid = counted(drawn)
            note = _dense_note(laid.plan, draw, slide, exactly)
            return replace(laid, plan=replace(laid.plan, notes=laid.plan.notes + (note,)))
        ends = dense.end_points(drawn, draw)
        draw = dense.back_off(draw, ends, got.gaps, reach, least_first=tried < LEAST_FIRST)
    return None


def _drawn_exactly(
    passes: list[lay.Pass], draw: dense.Draw, pr: lay.Promise, area: BaseGeometry
) -> tuple[dense.Draw, list[lay.Pass], bool]:
    """``draw`` with the ends by which a point of ``area`` that keeps the promise with the
    lines' ends on the lattice (``passes``) loses it, counted exactly
    (:func:`.slides.sliding_losses`), drawn in a base less until none does, the passes so
    drawn in, and whether the count was made: an end stretch spaced closer puts its
    footprints' edges off the lattice, and a sliver between two edges (a neighbour's end
    drawn in off an edge its footprints just reached) may lie between the cells of the raster
    that counts the plan. Unchecked (False) where the exact count cannot be made (the cells
    of a band of strips too many: :func:`.run_ends.lost_cells`). The area is counted two tolerances
    (``pr.tol``) inside its edge: the footprints are counted one smaller, and a lattice
    footprint's edge on the area's (a few millimetres off where the outline was drawn in
    degrees) leaves no ground between them."""
    inner = area.buffer(-2.0 * pr.tol, join_style="mitre")
    while True:
        drawn = dense.drawn_in(passes, draw, pr.forward)
        if not draw:
            return draw, drawn, True
        lost = slides.sliding_losses(passes, drawn, draw, pr, inner, margin=False)
        if not lost:
            return draw, drawn, lost is not None
        draw = dense.drawn_less(draw, lost)


def _slid_in(
    drawn: list[lay.Pass],
    draw: dense.Draw,
    pr: lay.Promise,
    area: BaseGeometry,
    checked: Callable[[list[lay.Pass]], Counted],
) -> tuple[list[lay.Pass], dense.Slide]:
    """The passes ``drawn`` (keeping the promise; at most :data:`SLIDE_STATIONS` stations) with
    the ends drawn in the most slid in off the lattice as far as they still lie outside
    (:func:`.dense_ends.slides`), where that
    keeps the promise: every point that kept it keeps it, counted exactly (the slides by a
    lost point taken back, :func:`.slides.sliding_losses`), and ``checked``, the slides
    near a gap taken back until it holds; and the slides."""
    if sum(p.stations for p in drawn) > SLIDE_STATIONS:  # the exact count would not be made
        return drawn, {}
    slide = dense.slides(drawn, draw, area, pr.forward)
    reach = 0.5 * math.hypot(pr.along, pr.across)
    tries = 0
    while slide and tries < SLIDE_TRIES:
        slid = dense.slid_in(drawn, slide)
        lost = slides.sliding_losses(drawn, slid, slide, pr, area)  # a sliver between the raster's cells
        if lost is None:
            break
        if lost:
            slide = {k: s for k, s in slide.items() if k not in lost}
            continue
        tries += 1
        got = checked(slid)
        if got.coverage.promised >= 1.0:
            return slid, slide
        slide = dense.slides_off(slide, dense.end_points(slid, dict.fromkeys(slide, 1)), got.gaps, reach)
    return drawn, {}


def _dense_note(plan: FlightPlan, draw: dense.Draw, slide: dense.Slide | None = None, checked: bool = True) -> str:
    """What drawing the line ends in did, in a sentence; and, where they were not counted
    exactly (``checked`` False: :func:`_drawn_exactly`), what that leaves unsaid."""
    base = float(plan.figures.base_m)
    closest = min(s.trigger_distance_m for s in plan.segments)
    slowest = min((v for s in plan.segments for v in s.speeds), default=plan.speed_ms)  # as flown
    slid = (
        f", {len(slide)} of them a further {max(slide.values()) * base:.1f} m or less, off the lattice" if slide else ""
    )
    return (
        f"{len(draw)} line ends drawn in towards the area's edge by up to {max(draw.values())} bases{slid} "
        f"(⟦dense_ends⟧): their last {plan.coverage.forward_images} photos down to {closest:.2f} m apart "
        f"({closest / base * 100:.0f} % of the base), flown at down to {min(slowest, plan.speed_ms):.2f} m/s"
        + (
            ""
            if checked
            else f"; counted at the raster's cells alone ({plan.coverage.cell_m:.2f} m), too many to count them "
            "exactly: ground narrower than a cell by a drawn-in end may be seen from fewer strips"
        )
    )


#: Whether the plan kept has its lines' order searched again from perturbations
#: (:meth:`Candidate.finished`).
KICK = True

#: Whether the lines' order counts its hops as the transits fly them (routed round the ground
#: beyond the plan's reach and the no-fly zones), once its order holds them.
FLOWN_HOPS = True

#: Whether the lines' cells are woven before their order is shortened (:func:`.line_order.woven`),
#: or not; None: both, the cheaper closed path kept (and, in a plan cut into flights, the
#: cheaper as flown of it and the order not woven: :class:`Candidate`).
WEAVE: bool | None = None


@dataclass(frozen=True)
class Sequenced:
    """A layout's stations in one flight order: what the order changes in its plan (the
    stations, their runs as segments, the altitudes' figures, home where none is given: the
    first station) and the tail that routes it."""

    stations: Stations
    segments: tuple[FlightSegment, ...]
    home_xy: tuple[float, float]
    speed_ms: float
    home_ground_m: float | None
    warnings: tuple[str, ...]
    kinematics: Kinematics | None
    tail: Tail

    def on(self, plan: FlightPlan) -> FlightPlan:
        """``plan`` (of the same layout, counted on flat ground) with its stations in this
        order; its warnings and notes as they are (what the count and the choices since added
        to them holds in any order, as do the altitudes' on flat ground)."""
        return replace(
            plan,
            stations=self.stations,
            segments=self.segments,
            home_xy=self.home_xy,
            speed_ms=self.speed_ms,
            home_ground_m=self.home_ground_m,
            kinematics=self.kinematics,
        )


def _sequenced(
    seq: Sequence,
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    fly: Flying,
    home_xy: tuple[float, float] | None,
    weighed_on: BaseGeometry | None,
) -> Sequenced:
    """The stations of ``seq`` at their altitudes, and the tail that routes them."""
    g, height, speed = fly.layout, fly.height_m, fly.speed_ms
    if home_xy is None:
        home_xy = (float(seq.x[0]), float(seq.y[0]))
    # a photo every trigger interval on a run narrowed to a base of its own: that run (and the
    # seconds before and after it) flown slower, the rest at the survey speed
    caps = [
        float(pg.max_speed_ms(r.spacing_m / area.scale_factor, setup.epoch_s)) if r.spacing_m else None
        for r in seq.runs
    ]
    hooks.checkpoint("altitudes")
    alt = altitudes(seq, area, settings, g, height, speed, home_xy, caps)
    kin = None if fly.kinematics is None else replace(fly.kinematics, speed_ms=alt.speed)
    n = len(seq.x)
    lon, lat = area.lonlat(seq.x, seq.y)
    conv = area.convergence_at(lon, lat)  # each station's own: true heading = grid heading + it
    tail = Tail(
        seq, alt, settings, home_xy, float(g.base_m), area.scale_factor, kin, area.convergence_deg, conv, weighed_on
    )
    stations = Stations(
        seq=np.arange(1, n + 1),
        strip=seq.strip,
        segment=np.asarray(seq.run, dtype=np.int_),  # until it is routed, a segment is a run
        flight=np.zeros(n, dtype=np.int_),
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
        lattice=seq.lattice,
        crab_deg=None if kin is None or kin.holds_ground_speed else kin.crab_deg((seq.heading + conv) % 360.0),
    )
    segments = tail.true_headings(runs_as_segments(seq, alt, settings, float(g.base_m), area.scale_factor))
    return Sequenced(stations, segments, home_xy, alt.speed, alt.home_ground, fly.warnings + alt.warnings, kin, tail)


def _counted(
    area: SurveyArea,
    setup: ImagingSetup,
    settings: PlanSettings,
    pr: lay.Promise,
    az: float,
    home_xy: tuple[float, float] | None,
    fly: Flying,
    passes: list[lay.Pass],
    laid_out: int,
) -> Candidate:
    """The passes' stations in sequence, at their altitudes, and the promise counted on them.
    Its lines in the order of the cheaper closed path (their cells woven or not:
    :func:`.sequence.sequence_stations`), and, where it may be cut into flights, in the order
    not woven as well (:class:`Candidate`)."""
    g, height = fly.layout, fly.height_m
    hooks.checkpoint("stations")
    # the outline the path outside is weighed on (along a corridor, none: its time alone)
    weighed_on = None if settings.corridor is not None else outside_outline(area.outline, pr)
    other: Callable[[], Sequenced] | None = None
    kick: Callable[[], Sequenced] | None = None
    kick_by_time: Callable[[], Sequenced] | None = None
    if settings.corridor is not None:
        seq = sequence_corridor(passes, home_xy)
    else:
        router = transit_router(settings) if FLOWN_HOPS else None
        # a turn saved where two lines of a strip are flown one into the other: its seconds
        # at the survey speed, in grid metres of hop
        join_m = settings.turn_s * fly.speed_ms * area.scale_factor
        seq = sequence_stations(passes, home_xy, weighed_on, settings.outside_weight, WEAVE, router, join_m=join_m)
        if KICK and settings.dem is None:

            @functools.cache  # once for this layout, whichever of its candidates asks
            def kick() -> Sequenced:
                again = sequence_stations(
                    passes, home_xy, weighed_on, settings.outside_weight, WEAVE, router, True, join_m
                )
                return _sequenced(again, area, setup, settings, fly, home_xy, weighed_on)

            if weighed_on is not None and settings.outside_weight > 0.0:

                @functools.cache
                def kick_by_time() -> Sequenced:
                    again = sequence_stations(passes, home_xy, None, 0.0, WEAVE, router, True, join_m)
                    return _sequenced(again, area, setup, settings, fly, home_xy, weighed_on)

        if WEAVE is None and settings.endurance_min is not None and settings.dem is None:

            @functools.cache  # once for this layout, whichever of its candidates asks
            def other() -> Sequenced:
                plain = sequence_stations(
                    passes, home_xy, weighed_on, settings.outside_weight, False, router, join_m=join_m
                )
                return _sequenced(plain, area, setup, settings, fly, home_xy, weighed_on)

    laid = _sequenced(seq, area, setup, settings, fly, home_xy, weighed_on)
    stations = laid.stations
    grid_conv = area.convergence_deg
    pieces = [(leg.part, leg.azimuth_deg) for leg in _flown_legs(settings)] if settings.corridor else [(area.utm, az)]
    images_thesis = sum(
        int(pg.images_thesis(*lay.extent(poly, a), float(g.base_m), float(g.line_spacing_m))[2]) for poly, a in pieces
    )
    hooks.checkpoint("coverage")
    shots = Shots(area, setup, g, stations, slack_m=fly.slack_m, turned=False)
    if settings.corridor is not None:
        counted = joints.corridor_coverage(shots, pr)
    else:
        counted = coverage(shots, az, pr)
    cov = counted.coverage
    plan = FlightPlan(
        area=area,
        setup=setup,
        settings=settings,
        figures=g,
        target=fly.target,
        height_m=height,
        azimuth_deg=float((az + grid_conv) % 180.0),
        grid_azimuth_deg=float(az),
        # the strips flown: the lattice's strips that hold stations (two parcels far apart
        # leave lattice strips between them empty, and no file holds those)
        strips=int(len(unique_sorted(stations.strip))),
        stations=stations,
        segments=laid.segments,
        flights=(),
        home_xy=laid.home_xy,
        speed_ms=laid.speed_ms,
        path_length_m=math.nan,  # the tail's
        flight_time_s=math.nan,
        images_thesis=images_thesis,
        coverage=cov,
        promise_gaps=counted.gaps,
        home_ground_m=laid.home_ground_m,
        warnings=laid.warnings,
        images_own_bands=sum(p.lower_bound for p in passes),
        images_laid_out=laid_out,
        notes=_narrow_notes(passes, float(g.line_spacing_m), pr.side, area.scale_factor),
        kinematics=laid.kinematics,
        crab_slack_m=fly.crab_slack_m,
    )
    return Candidate(plan, laid.tail, other, kick, kick_by_time)


def _promise_on(
    area: SurveyArea, setup: ImagingSetup, pr: lay.Promise, az: float, fly: Flying, passes: list[lay.Pass]
) -> Counted:
    """The promise counted on the passes' stations over flat ground (every station at
    ``fly.height_m``), as :func:`_counted` counts it, with none of the rest of a plan: the
    stations in the order laid out (:func:`.sequence.in_order`; no order changes what each
    point sees), neither sequenced nor at their altitudes."""
    seq = in_order(passes)
    n = len(seq.x)
    agl = np.full(n, fly.height_m)
    stations = Stations(
        seq=np.arange(1, n + 1),
        strip=seq.strip,
        segment=np.asarray(seq.run, dtype=np.int_),
        flight=np.zeros(n, dtype=np.int_),
        x=seq.x,
        y=seq.y,
        lon=np.zeros(n),
        lat=np.zeros(n),
        height_agl_m=agl,
        alt_rel_home_m=agl,
        ground_m=None,
        alt_amsl_m=None,
        heading_deg=seq.heading,
        grid_heading_deg=seq.heading,
        pass_no=seq.pass_no,
    )
    return coverage(Shots(area, setup, fly.layout, stations, slack_m=fly.slack_m, turned=False), az, pr)


def _narrowed_runs(passes: list[lay.Pass], shares: dict[tuple[int, int, int], float]) -> list[lay.Pass]:
    """The passes with the stretches the ground fit narrowed (``shares``: (pass from 1, line,
    j) -> the base between lattice stations j and j + 1, as a share of the pass's): each run
    cut into its stretches, a narrowed one holding both its ends, flown on along the line."""
    lines = {(pn, i) for pn, i, _ in shares}
    out = []
    for pn, p in enumerate(passes, start=1):
        segs = []
        for i, s in enumerate(p.segments):
            if (pn, i) not in lines:
                segs.append(s)
                continue
            runs: list[tuple[int, int]] = []
            narrowed: list[float] = []
            for a, b in s.runs:
                for lo, hi, share in _stretches(a, b, [shares.get((pn, i, j), 1.0) for j in range(a, b)]):
                    runs.append((lo, hi))
                    narrowed.append(share)
            segs.append(replace(s, runs=tuple(runs), narrowed=tuple(narrowed)))
        out.append(replace(p, segments=tuple(segs)))
    return out


def _stretches(a: int, b: int, interval_shares: list[float]) -> list[tuple[int, int, float]]:
    """Run (a, b) cut where its intervals' shares change: (first, last, share) in order; a
    narrowed stretch keeps both its ends, a lattice one gives them up to it."""
    if b == a:
        return [(a, b, 1.0)]
    # neighbouring narrowed intervals make one stretch, at the least of their shares (two
    # stretches evenly spaced on their own would both hold the lattice station between them)
    interval_shares = list(interval_shares)
    k = 0
    while k < len(interval_shares):
        if interval_shares[k] < 1.0:
            e = k
            while e + 1 < len(interval_shares) and interval_shares[e + 1] < 1.0:
                e += 1
            least = min(interval_shares[k : e + 1])
            interval_shares[k : e + 1] = [least] * (e + 1 - k)
            k = e + 1
        else:
            k += 1
    cuts = [0] + [k for k in range(1, b - a) if interval_shares[k] != interval_shares[k - 1]] + [b - a]
    parts = [(a + lo, a + hi, interval_shares[lo]) for lo, hi in zip(cuts[:-1], cuts[1:])]
    out = []
    for n, (lo, hi, share) in enumerate(parts):
        if share >= 1.0:  # the lattice stretch's ends that a narrowed neighbour holds
            lo += n > 0 and parts[n - 1][2] < 1.0
            hi -= n + 1 < len(parts) and parts[n + 1][2] < 1.0
            if hi < lo:
                continue
        out.append((lo, hi, share))
    return out


def _dem_holes_filled(settings: PlanSettings) -> tuple[PlanSettings, str | None]:
    """The DEM with its holes (nodata enclosed by data) filled from their rims' highest
    ground (:meth:`~flightplan_gis.terrain.Dem.with_holes_filled`), and the note that says
    so; the settings as they are without a DEM or holes."""
    if settings.dem is None:
        return settings, None
    dem, m2 = settings.dem.with_holes_filled()
    if not m2:
        return settings, None
    return replace(settings, dem=dem), (
        f"the DEM has no data over {m2:,.0f} m² inside its data (water, or gaps between tiles): planned over "
        "with the highest ground of each hole's rim"
    )


def _prunable(settings: PlanSettings) -> bool:
    """Run ends are dropped where the neighbours see to it (:mod:`.prune`) on flat ground, in
    one pass or on each corridor leg's share: over a DEM the ground fit counts the promise on
    the real footprints itself, and a crosshatch's passes are two frames over one area."""
    return settings.stagger_ends and settings.dem is None and not settings.crosshatch


def _narrow_notes(passes: list[lay.Pass], spacing: float, side: int, k: float) -> tuple[str, ...]:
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


def _flown_legs(settings: PlanSettings) -> list[Leg]:
    """The corridor's legs that have a share of it (one pass each, in order)."""
    assert settings.corridor is not None
    return [leg for leg in settings.corridor.legs if not leg.part.is_empty]
