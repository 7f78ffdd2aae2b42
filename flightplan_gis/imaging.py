"""The imaging setup: camera, lens, overlaps, trigger interval, and what they give at a height.

One validated record that the options table, the planner and the report share, so that a
figure means the same everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import photogrammetry as pg
from .camera import Camera
from .errors import InputError
from .fields import FIELDS, ref

#: Ranges of the physical inputs that real survey aircraft and cameras have.
HEIGHT_RANGE_M = (float(FIELDS["height_m"].low or 0.0), float(FIELDS["height_m"].high or 0.0))
#: an image measurement error or a motion blur, in pixels (the pixel error's field)
PIXEL_RANGE = (float(FIELDS["pixel_error"].low or 0.0), float(FIELDS["pixel_error"].high or 0.0))


def check_range(name: str, value: object, unit: str, low: float, high: float, flag: str = "") -> float:
    """A number within [low, high], or an error that names the range (NaN and inf fail)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        hint = f" ({flag})" if flag else ""
        raise InputError(f"{name}{hint} must be {low:g} to {high:g} {unit}, got {value!r}")
    return float(value)


def check_field(name: str, value: object) -> float:
    """The library's ``value`` of the field ``name`` (:mod:`.fields`) within its range, or an
    error that names the field and the range in the unit a user types."""
    f = FIELDS[name]
    lo, hi = f.value(f.low), f.value(f.high)
    number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if number and (lo is None or value >= lo) and (hi is None or value <= hi):  # type: ignore[operator]
        return float(value)  # type: ignore[arg-type]
    got = f"{value / f.scale:g}" if number else repr(value)  # type: ignore[operator]
    if f.low is not None and f.high is not None:
        span = f"{f.low:g} to {f.high:g}"
    elif f.low is not None:
        span = f"at least {f.low:g}"
    else:
        span = "a number"
    unit = f" {f.unit}" if f.unit and f.low is not None else ""
    raise InputError(f"{f.label.lower()} ({ref(name)}) must be {span}{unit}, got {got}")


def check_positive(name: str, value: object, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InputError(f"{name} must be a positive number of {unit}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class ImagingSetup:
    """Camera, lens and overlaps; fractions for the overlaps (0.8 = 80 %)."""

    camera: Camera
    focal_mm: float
    forward: float = 0.80
    side: float = 0.60
    epoch_s: float = 2.0
    long_side: str = "along"
    pixel_error: float = 0.5
    blur_px: float = 0.5

    def __post_init__(self) -> None:
        for name in ("focal_mm", "forward", "side", "epoch_s", "pixel_error"):
            check_field(name, getattr(self, name))
        check_range("motion blur", self.blur_px, "px", *PIXEL_RANGE)
        if self.long_side not in pg.LONG_SIDES:
            raise InputError(f"long side must be 'along' or 'across', got {self.long_side!r}")
        if self.camera.min_interval_s is not None and self.epoch_s < self.camera.min_interval_s - 1e-9:
            raise InputError(
                f"trigger interval {self.epoch_s:g} s is below the {self.camera.name}'s minimum of "
                f"{self.camera.min_interval_s:g} s; use ⟦epoch_s⟧ {self.camera.min_interval_s:g} or more"
            )

    @property
    def rays_along(self) -> int:
        return pg.rays_along_strip(self.forward)

    def at(self, height_m: float | np.ndarray, slack_m: float = 0.0) -> Figures:
        """Every figure of the thesis's method at one height or an array of heights.

        ``slack_m``: each photo may be taken up to this far from its station (the aircraft's
        position error). The base and the spacing are then the overlaps' or, where those leave
        less room, the widest that keep the promise on footprints ``slack_m`` smaller on every
        side: ``forward`` images within the footprint's length less twice the slack (80 %
        forward: 5 images, base (L - 2e) / 5 instead of L / 5), ``side`` strips within its
        width less twice the slack. The speed, shutter and height accuracy follow the base.
        """
        cam = self.camera
        d = np.asarray(height_m, dtype=float)
        lo, hi = HEIGHT_RANGE_M
        if not np.all((d >= lo) & (d <= hi)):  # NaN fails too
            bad = d[~((d >= lo) & (d <= hi))].ravel()[0]
            raise InputError(f"flying height must be {lo:g} to {hi:g} m above ground, got {bad:g} m")
        along, across = pg.footprint_m(d, cam.sensor_width_mm, cam.sensor_height_mm, self.focal_mm, self.long_side)
        gsd = pg.gsd_m(d, cam.sensor_width_mm, cam.image_width_px, self.focal_mm)
        base = pg.base_m(along, self.forward)
        spacing = pg.line_spacing_m(across, self.side)
        if slack_m > 0:
            if not np.all(2.0 * slack_m < 0.5 * np.minimum(along, across)):
                short = float(np.min(np.minimum(along, across)))
                raise InputError(
                    f"a position error of {slack_m:g} m is more than a quarter of the footprint's {short:.1f} m side: "
                    "give a smaller ⟦position_error_m⟧, or fly higher"
                )
            base = np.minimum(base, (along - 2.0 * slack_m) / pg.promised_views(self.forward))
            spacing = np.minimum(spacing, (across - 2.0 * slack_m) / pg.promised_views(self.side))
        sxy = pg.sigma_xy_m(gsd, self.pixel_error)
        sz = pg.sigma_z_m(d, base, sxy)
        vmax = pg.max_speed_ms(base, self.epoch_s)
        return Figures(
            height_m=d,
            footprint_along_m=along,
            footprint_across_m=across,
            gsd_m=gsd,
            base_m=base,
            line_spacing_m=spacing,
            sigma_xy_m=sxy,
            sigma_z_m=sz,
            sigma_z_all_rays_m=pg.sigma_z_all_rays_m(d, base, sxy, self.rays_along),
            max_speed_ms=vmax,
            shutter_s=pg.shutter_s(gsd, vmax, self.blur_px),
        )

    def height_for_gsd(self, gsd_m: float) -> float:
        check_positive("ground pixel size", gsd_m, "metres")
        cam = self.camera
        h = float(pg.height_for_gsd(gsd_m, cam.sensor_width_mm, cam.image_width_px, self.focal_mm))
        lo, hi = HEIGHT_RANGE_M
        if not lo <= h <= hi:
            g_lo = gsd_m * lo / h * 100
            g_hi = gsd_m * hi / h * 100
            raise InputError(
                f"a GSD of {gsd_m * 100:g} cm needs a flying height of {h:.4g} m with the {cam.name} at "
                f"{self.focal_mm:g} mm, outside {lo:g} to {hi:g} m; give ⟦gsd_m⟧ {g_lo:.3g} to {g_hi:.3g} cm"
            )
        return h


@dataclass(frozen=True)
class Figures:
    """The figures at one height (or arrays over heights); SI units."""

    height_m: np.ndarray
    footprint_along_m: np.ndarray
    footprint_across_m: np.ndarray
    gsd_m: np.ndarray
    base_m: np.ndarray
    line_spacing_m: np.ndarray
    sigma_xy_m: np.ndarray
    sigma_z_m: np.ndarray
    sigma_z_all_rays_m: np.ndarray
    max_speed_ms: np.ndarray
    shutter_s: np.ndarray

    @property
    def footprint_diagonal_half_m(self) -> np.ndarray:
        half: np.ndarray = 0.5 * np.hypot(self.footprint_along_m, self.footprint_across_m)
        return half
