"""The plan's figures: the height it flies, the figures of its layout and of its target, the speed
and the warnings they give, and the promise the layout keeps (grid metres)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from .. import photogrammetry as pg
from ..choices import Airframe, TerrainMode
from ..errors import InputError
from ..imaging import Figures, ImagingSetup
from ..model import PlanSettings
from ..wind import Kinematics, Wind
from . import layout as lay


def _resolve_height(setup: ImagingSetup, settings: PlanSettings) -> float:
    if settings.height_m is not None:
        return float(settings.height_m)
    assert settings.gsd_m is not None  # PlanSettings asks for exactly one of them
    return setup.height_for_gsd(settings.gsd_m)


def promise_of(setup: ImagingSetup, g: Figures, k: float = 1.0, slack_m: float = 0.0) -> lay.Promise:
    """The overlaps' promise with the layout's figures at the flying height ``g``, in grid
    metres: ground metres times the UTM scale factor ``k`` (the layout is drawn on the grid).
    ``slack_m``: the position error each photo may have; the layout counts on footprints that
    much smaller on every side (the figures' base and spacing leave room for it,
    :meth:`ImagingSetup.at`)."""
    return lay.Promise(
        pg.promised_views(setup.forward),
        pg.promised_views(setup.side),
        float(g.base_m) * k,
        float(g.line_spacing_m) * k,
        (float(g.footprint_along_m) - 2.0 * slack_m) * k,
        (float(g.footprint_across_m) - 2.0 * slack_m) * k,
    )


@dataclass(frozen=True)
class Flying:
    """What a plan flies at: its height above the ground, the figures its layout is drawn
    with (in follow mode the smallest footprint's, so that the overlap never drops below
    the target), the figures at the height, the speed, and the warnings they give."""

    height_m: float
    layout: Figures
    target: Figures
    speed_ms: float
    warnings: tuple[str, ...] = ()
    #: the ground fit's narrower stretches: ((pass, line, lattice interval), share of the base) pairs
    narrowed: tuple[tuple[tuple[int, int, int], float], ...] = ()
    #: the ground fit's closer strip pairs: ((pass, first strip), share of the spacing) pairs
    closer: tuple[tuple[tuple[int, int], float], ...] = ()
    #: the strips moved across by this share (-1 to 1) of the room their count leaves
    #: (:func:`.layout.strip_lines`); 0: centred on the area
    strips_shift: float = 0.0
    #: a strip's pieces a hole or a bay parts lines of their own (:data:`.layout.LINES_APART`), or not;
    #: None: as the layout's switch says
    lines_apart: bool | None = None
    #: a run's inner stretch the promise does not need dropped and its line parted there
    #: (:func:`.run_ends.pruned_both`), or not
    inner_stretches: bool = True
    #: how the aircraft goes over the ground in the plan's wind (its speed: ``speed_ms``); None: calm air
    kinematics: Kinematics | None = None
    #: how much smaller on every side the promise counts each footprint (m): the position
    #: error, and a fixed wing's crab in the wind
    slack_m: float = 0.0
    #: of which the crab's (m)
    crab_slack_m: float = 0.0


def crab_slack_m(along_m: float, across_m: float, crab_deg: float) -> float:
    """How much smaller on every side a footprint ``along_m`` x ``across_m`` must be counted
    for the rectangle the layout counts on to lie inside it turned by ``crab_deg``: the
    largest rectangle of that shape less the same margin on every side that the turned one
    holds (each of its corners inside both pairs of the turned rectangle's sides)."""
    c = math.radians(abs(crab_deg))
    if c == 0.0:
        return 0.0
    a, b = 0.5 * along_m, 0.5 * across_m
    co, si = math.cos(c), math.sin(c)
    return max(0.0, (a * (co - 1.0) + b * si) / (co + si), (a * si + b * (co - 1.0)) / (co + si))


def figures_for(setup: ImagingSetup, settings: PlanSettings, tracks_deg: ArrayLike | None = None) -> Flying:
    """The height, the layout's and the target's figures, the speed and their warnings.
    ``tracks_deg``: in the wind, the true tracks the photos are taken on (a fixed wing's
    airspeed and crab are then theirs); None: any track."""
    height = _resolve_height(setup, settings)
    slack = settings.position_error_m or 0.0
    wind = settings.wind
    if wind is not None and not wind.calm:
        return _in_the_wind(setup, settings, height, slack, wind, tracks_deg)
    return _flying(setup, settings, height, slack)


def _flying(setup: ImagingSetup, settings: PlanSettings, height: float, slack: float, tail_ms: float = 0.0) -> Flying:
    """The figures at ``height`` with ``slack``; ``tail_ms``: the tail wind a fixed wing's
    ground speed may gain over its airspeed (the speed is an airspeed that keeps the photos'
    rate with it)."""
    target = setup.at(height, slack)
    follow = settings.dem is not None and settings.terrain == TerrainMode.FOLLOW
    tol = settings.terrain_tolerance_m
    if follow and tol >= height:
        raise InputError(
            f"a terrain tolerance of {tol:g} m at {height:g} m above ground would let the aircraft touch the ground; "
            "use a smaller ⟦terrain_tolerance_m⟧"
        )
    # base and spacing for the smallest footprint: the overlap never drops below the target
    g = setup.at(height - tol, slack) if follow else target
    warnings = []
    if height > settings.height_warning_m:
        warnings.append(
            f"flying height {height:.0f} m is above {settings.height_warning_m:g} m above ground: check the "
            "airspace rules"
        )
    vmax = float(g.max_speed_ms)
    speed = min(vmax - tail_ms, settings.max_speed_ms)
    if speed < settings.min_speed_ms:
        if tail_ms:
            raise InputError(
                f"one photo every {setup.epoch_s:g} s at a {float(g.base_m):.2f} m base allows {vmax:.3g} m/s over "
                f"the ground; downwind a fixed wing gains the {tail_ms:g} m/s wind, so it would have to fly "
                f"{vmax - tail_ms:.3g} m/s through the air, slower than its {settings.min_speed_ms:g} m/s "
                "(⟦min_speed_ms⟧): fly higher, shorten ⟦epoch_s⟧, or fly in less wind"
            )
        raise InputError(
            f"one photo every {setup.epoch_s:g} s at a {float(g.base_m):.2f} m base needs {vmax:.3g} m/s, slower than "
            f"the {settings.min_speed_ms:g} m/s the aircraft holds on a survey line (⟦min_speed_ms⟧); "
            "shorten ⟦epoch_s⟧ or fly higher"
        )
    if vmax - tail_ms > settings.max_speed_ms:
        warnings.append(
            f"speed limited to {settings.max_speed_ms:g} m/s by the aircraft (the trigger interval allows "
            f"{vmax - tail_ms:.1f} m/s" + (" through the air with the tail wind)" if tail_ms else ")")
        )
    return Flying(height, g, target, speed, tuple(warnings), slack_m=slack)


def _in_the_wind(
    setup: ImagingSetup,
    settings: PlanSettings,
    height: float,
    slack: float,
    wind: Wind,
    tracks_deg: ArrayLike | None = None,
) -> Flying:
    """The figures in ``wind``. A multirotor flies the calm plan's ground speed where its
    airspeed allows. A fixed wing flies an airspeed at which the tail wind's ground speed
    still gives a photo every base, and its footprints are counted smaller by its crab, on
    ``tracks_deg`` (None: the most any track can take, straight down and across the wind);
    both found by fixed-point steps."""
    w = wind.speed_ms
    if tracks_deg is None:
        tail, cross = w, w
    else:
        w_along, w_across = wind.components(np.asarray(tracks_deg, dtype=float))
        tail, cross = max(0.0, float(w_along.max())), float(np.abs(w_across).max())
    limit = settings.max_wind_ms
    if limit is not None and w > limit + 1e-9:
        raise InputError(
            f"a wind of {w:g} m/s is above the {limit:g} m/s the aircraft is rated to fly in (⟦max_wind_ms⟧): "
            "fly another day"
        )
    top = settings.max_airspeed_ms if settings.max_airspeed_ms is not None else settings.max_speed_ms
    if settings.airframe == Airframe.MULTIROTOR:
        fly = _flying(setup, settings, height, slack)
        top = max(top, fly.speed_ms)
        if w >= top:
            raise InputError(
                f"a {w:g} m/s wind is as fast as the aircraft's {top:g} m/s top airspeed (⟦max_airspeed_ms⟧): it "
                "cannot make way into it"
            )
        return replace(fly, kinematics=Kinematics(wind, Airframe.MULTIROTOR, fly.speed_ms, top))
    crab = 0.0
    for _ in range(50):
        fly = _flying(setup, settings, height, slack + crab, tail_ms=tail)
        if cross >= fly.speed_ms:
            raise InputError(
                f"a {w:g} m/s wind is as fast as the {fly.speed_ms:.3g} m/s airspeed the photos allow: the aircraft "
                "cannot hold a track across it; fly higher, or in less wind"
            )
        g = fly.layout
        along, across = float(g.footprint_along_m), float(g.footprint_across_m)
        angle = math.degrees(math.asin(cross / fly.speed_ms))
        again = crab_slack_m(along, across, angle)
        if 2.0 * (slack + again) >= 0.5 * min(along, across):
            raise InputError(
                f"across a {w:g} m/s wind a fixed wing at {fly.speed_ms:.3g} m/s crabs {angle:.0f}°: its footprints, "
                f"turned that much, hold a rectangle {again:.1f} m smaller on every side, too little of the "
                f"{min(along, across):.0f} m footprint to keep the overlaps; fly higher, or in less wind"
            )
        if abs(again - crab) < 1e-4:
            break
        crab = again
    else:
        raise InputError(f"no airspeed keeps the photos' rate and the crab in a {w:g} m/s wind; fly in less wind")
    fly = _flying(setup, settings, height, slack + again, tail_ms=tail)
    kin = Kinematics(wind, Airframe.FIXED_WING, fly.speed_ms, max(top, fly.speed_ms))
    return replace(fly, kinematics=kin, crab_slack_m=again)
