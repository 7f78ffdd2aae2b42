"""The photogrammetric formulas of Wade (2014), chapter 3, and their inverses.

Pure functions of numbers or numpy arrays: every function takes the flying height (or a
value derived from it) as a scalar or an array and returns the same shape, so one call
computes a whole options table. SI units inside (metres, seconds); where a name carries
another unit it says so (``focal_mm``, ``coc_mm``). Depends on nothing but numpy.

Symbols as in the thesis: D flying height above ground, f focal length, Ssx and Ssy the
sensor width (long side) and height, px pixels across the width, p forward and q side
overlap (fractions here, 0..1).

The sensor side that lies along the strip is a setting: ``"along"`` puts the long side
along the strip, as the thesis does (eq. 9 uses Wx); ``"across"`` puts it across, the
usual "landscape" mounting of ground-station software: fewer strips, shorter base.
"""

from __future__ import annotations

import math

import numpy as np

from .choices import SENSOR_SIDES, LongSide

LONG_SIDES = SENSOR_SIDES  # the sensor long side along or across the strip

#: a number or a numpy array of them: every formula takes either and returns the same shape
Num = float | np.ndarray

#: Standard full-stop f-numbers, to round a computed aperture to one a camera offers.
F_STOPS = (1.4, 2.0, 2.8, 4.0, 5.6, 8.0, 11.0, 16.0, 22.0, 32.0)

#: Wavelength for the diffraction limit: green light, 550 nm, in mm.
GREEN_MM = 550e-6

_EPS = 1e-9


def _ceil(x: Num) -> np.ndarray:
    """ceil() that ignores floating-point dust: 100/10 is 10 strips, not 11."""
    return np.ceil(np.asarray(x, dtype=float) - _EPS).astype(int)


def sensor_along_across_mm(
    sensor_width_mm: float, sensor_height_mm: float, long_side: str = "along"
) -> tuple[float, float]:
    """The sensor's extent along and across the strip (mm) for a mounting."""
    if long_side == LongSide.ALONG:
        return sensor_width_mm, sensor_height_mm
    if long_side == LongSide.ACROSS:
        return sensor_height_mm, sensor_width_mm
    raise ValueError(f"long_side must be 'along' or 'across', got {long_side!r}")


def footprint_m(
    height_m: Num, sensor_width_mm: float, sensor_height_mm: float, focal_mm: Num, long_side: str = "along"
) -> tuple[np.ndarray, np.ndarray]:
    """Ground footprint of one nadir image (eq. 7): (along strip, across strip) in metres."""
    along_mm, across_mm = sensor_along_across_mm(sensor_width_mm, sensor_height_mm, long_side)
    d = np.asarray(height_m, dtype=float)
    return d * along_mm / focal_mm, d * across_mm / focal_mm


def half_angles(
    sensor_width_mm: float, sensor_height_mm: float, focal_mm: float, long_side: str = "along"
) -> tuple[float, float]:
    """The image's half-extent over the focal length (the tangents of its half-angles), along
    the strip and across it."""
    along_mm, across_mm = sensor_along_across_mm(sensor_width_mm, sensor_height_mm, long_side)
    return along_mm / 2 / focal_mm, across_mm / 2 / focal_mm


def in_image(
    dx: Num,
    dy: Num,
    depth: Num,
    heading_rad: Num | None,
    tan_along: float,
    tan_across: float,
    slack_m: float = 0.0,
    sin_cos: tuple[Num, Num] | None = None,
) -> np.ndarray:
    """Whether ground points ``dx``, ``dy`` (ground metres east and north of the camera) and
    ``depth`` below it lie inside a nadir image turned to ``heading_rad`` (from grid north):
    the ray to each within the image's half-angles, less ``slack_m`` on every side.
    ``sin_cos``: the heading's sine and cosine, where they are known (``heading_rad`` unused)."""
    if sin_cos is None:
        assert heading_rad is not None, "in_image needs the heading or its sine and cosine"
        s: Num = np.sin(heading_rad)
        c: Num = np.cos(heading_rad)
    else:
        s, c = sin_cos
    u = dx * s + dy * c  # along the heading
    v = dx * c - dy * s  # to its right
    with np.errstate(invalid="ignore"):
        return (depth > 0) & (np.abs(u) <= tan_along * depth - slack_m) & (np.abs(v) <= tan_across * depth - slack_m)


def gsd_m(height_m: Num, sensor_width_mm: float, image_width_px: float, focal_mm: Num) -> np.ndarray:
    """Ground pixel size Gp = D*Ssx/(f*px) in metres (eq. 11); sensor width over image width."""
    return np.asarray(height_m, dtype=float) * sensor_width_mm / (focal_mm * image_width_px)


def base_m(footprint_along_m: Num, forward: Num) -> np.ndarray:
    """Distance between exposures along a strip, (1-p)*W_along (eq. 9)."""
    return (1.0 - forward) * np.asarray(footprint_along_m, dtype=float)


def line_spacing_m(footprint_across_m: Num, side: Num) -> np.ndarray:
    """Distance between strips, (1-q)*W_across (eq. 10)."""
    return (1.0 - side) * np.asarray(footprint_across_m, dtype=float)


def images_thesis(dx_m: Num, dy_m: Num, base: Num, spacing: Num) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The thesis's image count (eq. 8): ceil(Dx/dx) images a strip times ceil(Dy/dy) strips.

    No photo at the strip ends and no margin: an estimate, kept to compare with the thesis.
    Returns (images per strip, strips, images).
    """
    per_strip = _ceil(np.asarray(dx_m, dtype=float) / base)
    strips = _ceil(np.asarray(dy_m, dtype=float) / spacing)
    return per_strip, strips, per_strip * strips


def sigma_xy_m(gsd: Num, pixel_error: float = 0.5) -> np.ndarray:
    """Planimetric standard deviation, Gp * sigma_px (eq. 12; sigma_px = 0.5 px by default)."""
    return np.asarray(gsd, dtype=float) * pixel_error


def sigma_z_m(height_m: Num, base: Num, sigma_xy: Num) -> np.ndarray:
    """Height standard deviation (D/dx) * sigma_xy (eq. 13): the neighbouring pair's base."""
    return np.asarray(height_m, dtype=float) / base * sigma_xy


def rays_along_strip(forward: Num) -> int:
    """Images along one strip that see every ground point: floor(1/(1-p)) (5 at 80 %)."""
    return max(2, int(math.floor(1.0 / (1.0 - forward) + _EPS)))


def promised_views(overlap: Num) -> int:
    """The overlap's promise: floor(1 / (1 - overlap)) views of every ground point, at least 1.

    Forward overlap: images of one strip that see a point (5 at 80 %); side overlap: strips
    that see it (2 at 60 %). The small epsilon keeps 1 / (1 - 0.8) = 4.999... at 5.
    """
    return max(1, int(math.floor(1.0 / (1.0 - overlap) + _EPS)))


def sigma_z_all_rays_m(height_m: Num, base: Num, sigma_xy: Num, rays: Num) -> np.ndarray:
    """Height standard deviation from all ``rays`` images of a strip that see a point.

    Least-squares intersection of n rays from stations spaced ``base`` apart: the depth
    follows from the slope of image coordinate against station position, so its variance
    falls with the spread sum((x_i - mean)^2) = base^2 * n(n^2-1)/12 of the stations.
    Scaled so that n = 2 gives the thesis's eq. 13 exactly:
    sigma_z = D * sigma_xy / sqrt(2 * sum((x_i - mean)^2)).
    An extra, labelled figure: it assumes every ray is measured as well as a pair's.
    """
    n = int(rays)
    spread = np.asarray(base, dtype=float) ** 2 * n * (n * n - 1) / 12.0
    return np.asarray(height_m, dtype=float) * sigma_xy / np.sqrt(2.0 * spread)


def max_speed_ms(base: Num, epoch_s: Num) -> np.ndarray:
    """Highest ground speed that keeps the forward overlap at a trigger interval (eq. 14)."""
    return np.asarray(base, dtype=float) / epoch_s


def shutter_s(gsd: Num, speed_ms: Num, blur_px: float = 0.5) -> np.ndarray:
    """Longest exposure for a motion blur of ``blur_px`` pixels: blur*Gp/v (eqs. 17, 18).

    With v the maximum speed this does not depend on the height: Gp and the base both grow
    linearly with D, so one shutter setting serves a whole options table (section 3.5.2).
    """
    return blur_px * np.asarray(gsd, dtype=float) / speed_ms


def flight_time_thesis_s(dx_m: Num, strips: Num, speed_ms: Num) -> np.ndarray:
    """Time on the strips at the maximum speed: strips * Dx / v (section 3.4; no turns).

    A minimum, as the thesis says: the plan's own flight time adds turns and transits.
    """
    return np.asarray(strips, dtype=float) * dx_m / speed_ms


# --- inverses -----------------------------------------------------------------------------


def height_for_gsd(gsd: Num, sensor_width_mm: float, image_width_px: float, focal_mm: Num) -> np.ndarray:
    """Flying height that gives a ground pixel size (metres in, metres out)."""
    return np.asarray(gsd, dtype=float) * focal_mm * image_width_px / sensor_width_mm


def height_for_sigma_xy(
    sigma_xy: Num, sensor_width_mm: float, image_width_px: float, focal_mm: Num, pixel_error: float = 0.5
) -> np.ndarray:
    """Flying height that gives a planimetric standard deviation."""
    return height_for_gsd(np.asarray(sigma_xy, dtype=float) / pixel_error, sensor_width_mm, image_width_px, focal_mm)


def height_for_sigma_z(
    sigma_z: Num,
    sensor_width_mm: float,
    sensor_height_mm: float,
    image_width_px: float,
    forward: Num,
    long_side: str = "along",
    pixel_error: float = 0.5,
) -> np.ndarray:
    """Flying height that gives a height standard deviation (eq. 13 solved for D).

    sigma_z = sigma_px * D * Ssx / ((1-p) * S_along * px): independent of the focal length,
    which is the thesis's finding in section 3.3.2.
    """
    along_mm, _ = sensor_along_across_mm(sensor_width_mm, sensor_height_mm, long_side)
    return (
        np.asarray(sigma_z, dtype=float) * (1.0 - forward) * along_mm * image_width_px / (pixel_error * sensor_width_mm)
    )


# --- depth of field (section 3.5.3) ---------------------------------------------------------


def hyperfocal_m(focal_mm: Num, f_number: Num, coc_mm: Num) -> np.ndarray:
    """Hyperfocal distance H = f^2/(N*c) + f, in metres."""
    return (focal_mm * focal_mm / (np.asarray(f_number, dtype=float) * coc_mm) + focal_mm) / 1000.0


def depth_of_field_m(focus_m: Num, focal_mm: Num, f_number: Num, coc_mm: Num) -> tuple[np.ndarray, np.ndarray]:
    """Near and far limits of acceptable sharpness (m) when focused at ``focus_m``.

    The far limit is infinite at and beyond the hyperfocal distance.
    """
    h = hyperfocal_m(focal_mm, f_number, coc_mm)
    f = focal_mm / 1000.0
    s = np.asarray(focus_m, dtype=float)
    near = s * (h - f) / (h + s - 2 * f)
    with np.errstate(divide="ignore"):
        far = np.where(s < h, s * (h - f) / np.maximum(h - s, 1e-300), np.inf)
    return near, far


def min_f_number_for_ground(nearest_ground_m: Num, focal_mm: Num, coc_mm: Num) -> np.ndarray:
    """Smallest f-number that keeps everything from ``nearest_ground_m`` to infinity sharp.

    Focused at the hyperfocal distance H, the near limit is H/2; H/2 <= D gives
    N >= f^2 / (c * (2D - f)).
    """
    d_mm = np.asarray(nearest_ground_m, dtype=float) * 1000.0
    return focal_mm * focal_mm / (coc_mm * (2.0 * d_mm - focal_mm))


def max_f_number_for_diffraction(coc_mm: float) -> float:
    """Largest f-number whose Airy disc (2.44*lambda*N) stays within the circle of confusion."""
    return coc_mm / (2.44 * GREEN_MM)


def round_up_f_stop(n: float) -> float | None:
    """The smallest standard full stop at or above ``n``; None beyond f/32."""
    for stop in F_STOPS:
        if stop >= n - 1e-9:
            return stop
    return None
