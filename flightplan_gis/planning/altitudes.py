"""Every station's height and every run's altitude profile: flat, or over a DEM in strip or
follow mode (:class:`Altitudes`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from .. import terrain as terrain_mod
from ..area import SurveyArea
from ..choices import TerrainMode
from ..errors import InputError
from ..imaging import Figures
from ..model import PlanSettings, footprint_corners
from ..said import Kind, Said
from .sequence import Sequence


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
    if settings.terrain != TerrainMode.FOLLOW:
        alt_amsl, zprof = _strip_altitudes(
            runs, dem, epsg, step, 0.5 * float(g.footprint_across_m), height, n, 0.5 * float(g.footprint_along_m)
        )
    else:
        alt_amsl, zprof, steepest = _follow_altitudes(
            seq, dem, epsg, step, height, settings.terrain_tolerance_m, ground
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
    if settings.terrain == TerrainMode.FOLLOW:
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
            Said(
                f"over the terrain the aircraft reaches {top:.0f} m above the ground under its footprints (the "
                f"target is {height:.0f} m), above {settings.height_warning_m:g} m: check the airspace rules",
                Kind.HIGH_ABOVE,
            )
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


def _follow_altitudes(seq: Sequence, dem, epsg: int, step: float, height: float, tol: float, ground=None):
    """Follow mode: ground + height along each run, fitted (Douglas-Peucker) within 0.8 x the
    tolerance; a station the fit leaves more than the tolerance off (the ground jumps between
    the profile's samples: a cliff edge) gets a vertex of its own at its ground + height. The
    stations' AMSL altitudes, each run's profile, and the steepest slope flown."""
    offset = seq.offset
    alt_amsl = np.empty(len(seq.x))
    zprof = []
    steepest = 0.0
    for r in seq.runs:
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
