"""The plan's figures: the height it flies, the figures of its layout and of its target, the speed
and the warnings they give, and the promise the layout keeps (grid metres)."""

from __future__ import annotations

from dataclasses import dataclass

from .. import photogrammetry as pg
from ..choices import TerrainMode
from ..errors import InputError
from ..imaging import Figures, ImagingSetup
from ..model import PlanSettings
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
    narrowed: tuple = ()
    #: the ground fit's closer strip pairs: ((pass, first strip), share of the spacing) pairs
    closer: tuple = ()


def figures_for(setup: ImagingSetup, settings: PlanSettings) -> Flying:
    """The height, the layout's and the target's figures, the speed and their warnings."""
    height = _resolve_height(setup, settings)
    slack = settings.position_error_m or 0.0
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
    return Flying(height, g, target, speed, tuple(warnings))
