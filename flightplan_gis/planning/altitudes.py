"""Every station's height and every run's altitude profile: flat, or over a DEM in strip or
follow mode (:class:`Altitudes`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from collections.abc import Sequence as Seq
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from .. import terrain as terrain_mod
from ..area import SurveyArea
from ..choices import TerrainMode
from ..errors import InputError
from ..imaging import Figures
from ..model import PlanSettings, footprint_corners
from ..said import Kind, Said
from .sequence import Run, Sequence

#: a run's altitude profile: distances along it (grid metres) and the altitudes there
_Profile = tuple[np.ndarray, np.ndarray]
#: a slow stretch of a run: (from, to along the run in grid metres, m/s)
_Stretch = tuple[float, float, float]


@dataclass(frozen=True)
class Altitudes:
    """Heights of every station and the altitude profile of every run."""

    agl: np.ndarray
    alt_rel: np.ndarray
    ground: np.ndarray | None
    alt_amsl: np.ndarray | None
    home_ground: float | None
    profiles: list[_Profile]  # per run: (distance along the run, altitude above home)
    speed: float  # the survey speed (m/s over the ground)
    warnings: tuple[str, ...]
    #: per run, the stretches flown slower than ``speed`` (follow mode over steep ground):
    #: (from, to along the run in grid metres, m/s), in order; () : the whole run at ``speed``
    stretches: tuple[tuple[_Stretch, ...], ...] = ()
    #: per run, the speed of the leg into it from the run before it on its line, where that
    #: leg is flown slower than ``speed`` (None: at ``speed``); () : none is
    gaps: tuple[float | None, ...] = ()

    def run_stretches(self, k: int) -> tuple[_Stretch, ...]:
        """Run ``k``'s slow stretches."""
        return self.stretches[k] if self.stretches else ()

    def gap_speed(self, k: int) -> float | None:
        """The speed of the leg into run ``k`` from the run before it on its line (None: ``speed``)."""
        return self.gaps[k] if self.gaps else None


def altitudes(
    seq: Sequence,
    area: SurveyArea,
    settings: PlanSettings,
    g: Figures,
    height: float,
    speed: float,
    home_xy: tuple[float, float],
    caps: Seq[float | None] = (),
) -> Altitudes:
    """Station heights: constant over flat ground, or fitted to the DEM (strip or follow).
    ``caps``: per run, the most it may be flown at (m/s; None: ``speed``), a run whose base is
    narrower than the layout's taking a photo every trigger interval; a run capped below
    ``speed`` is flown slower from :data:`SLOW_LEAD_S` before it to as long after it, as a
    slow stretch of its line, the rest of the plan at ``speed``."""
    n = len(seq.x)
    runs = seq.runs
    run_len = np.array([r.length_m for r in runs])
    flat = [(np.array([0.0, L]), np.array([height, height])) for L in run_len]
    dem = settings.dem
    capped = any(c is not None and c < speed for c in caps)
    if dem is None:
        stretches: tuple[tuple[_Stretch, ...], ...] = ()
        gaps: tuple[float | None, ...] = ()
        if capped:  # level lines: only the capped runs slow them
            flat, stretches, gaps = _slow_stretches(flat, speed, math.inf, runs, caps)
        return Altitudes(np.full(n, height), np.full(n, height), None, None, None, flat, speed, (), stretches, gaps)
    epsg = area.utm_epsg
    ground = dem.sample_checked(seq.x, seq.y, epsg, "camera stations")
    home_ground = float(dem.sample_checked([home_xy[0]], [home_xy[1]], epsg, "home point")[0])
    step = terrain_mod.profile_step(dem)
    warnings: list[str] = []
    stretches = ()
    gaps = ()
    if settings.terrain != TerrainMode.FOLLOW:
        alt_amsl, zprof = _strip_altitudes(
            runs, dem, epsg, step, 0.5 * float(g.footprint_across_m), height, n, 0.5 * float(g.footprint_along_m)
        )
        if capped:  # a strip's altitude is level along its line: only the capped runs slow it
            zprof, stretches, gaps = _slow_stretches(zprof, speed, math.inf, runs, caps)
    else:
        alt_amsl, zprof, steepest = _follow_altitudes(
            seq, dem, epsg, step, height, settings.terrain_tolerance_m, ground
        )
        level = zprof
        zprof, stretches, gaps = _slow_stretches(level, speed, settings.max_climb_ms, runs)
        slowest = min([v for st in stretches for _, _, v in st] + [g for g in gaps if g is not None], default=speed)
        if slowest < settings.min_speed_ms:
            raise InputError(
                f"following this terrain (slopes up to {math.degrees(math.atan(steepest)):.0f} deg) at no more "
                f"than {settings.max_climb_ms:g} m/s climb needs a speed of {slowest:.2f} m/s, below the "
                f"{settings.min_speed_ms:g} m/s the aircraft holds (⟦min_speed_ms⟧): use ⟦terrain⟧ strip, raise "
                "⟦max_climb_ms⟧, or fly higher"
            )
        if slowest < speed:
            count = sum(len(st) for st in stretches)
            slow_m = sum(s1 - s0 for st in stretches for s0, s1, _ in st)
            warnings.append(
                Said(
                    f"speed lowered to as little as {slowest:.2f} m/s on {count} stretch{'es' if count > 1 else ''} "
                    f"of the photo lines ({slow_m / max(float(run_len.sum()), 1e-9) * 100:.0f} % of their length) "
                    f"so that following the terrain (slopes up to {math.degrees(math.atan(steepest)):.0f} deg) "
                    f"needs no more than {settings.max_climb_ms:g} m/s climb; {speed:.2f} m/s elsewhere",
                    Kind.SLOW_STRETCHES,
                )
            )
        if capped:  # the climbs' stretches and the capped runs', together
            zprof, stretches, gaps = _slow_stretches(level, speed, settings.max_climb_ms, runs, caps)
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
    return Altitudes(
        agl, alt_amsl - home_ground, ground, alt_amsl, home_ground, profiles, speed, tuple(warnings), stretches, gaps
    )


def _strip_altitudes(
    runs: Seq[Run],
    dem: terrain_mod.Dem,
    epsg: int,
    step: float,
    half: float,
    height: float,
    n: int,
    half_along: float = 0.0,
) -> tuple[np.ndarray, list[_Profile]]:
    """Strip mode: each strip at the highest ground under its footprints (every DEM cell of
    the band the run's footprints cover, ``half`` each side and ``half_along`` past its end
    stations) plus the height. The stations' AMSL altitudes and each run's profile."""
    strip_top: dict[tuple[int, int], float] = {}  # (pass, strip): a corridor's strip flies each leg at its own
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
        strip_top[r.key[0], r.strip] = max(strip_top.get((r.key[0], r.strip), -math.inf), top)
    alt_amsl = np.empty(n)
    zprof: list[_Profile] = []
    for r in runs:
        z = strip_top[r.key[0], r.strip] + height
        alt_amsl[r.first : r.last + 1] = z
        zprof.append((np.array([0.0, r.length_m]), np.array([z, z])))
    return alt_amsl, zprof


def _follow_altitudes(
    seq: Sequence,
    dem: terrain_mod.Dem,
    epsg: int,
    step: float,
    height: float,
    tol: float,
    ground: np.ndarray | None = None,
) -> tuple[np.ndarray, list[_Profile], float]:
    """Follow mode: ground + height along each run, fitted (Douglas-Peucker) within 0.8 x the
    tolerance; a station the fit leaves more than the tolerance off (the ground jumps between
    the profile's samples: a cliff edge) gets a vertex of its own at its ground + height. The
    stations' AMSL altitudes, each run's profile, and the steepest slope flown."""
    offset = seq.offset
    alt_amsl = np.empty(len(seq.x))
    zprof: list[_Profile] = []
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


#: a slow stretch starts this long (at the survey speed) before the steep ground it is for,
#: and ends as long after it: the aircraft slows down before the climb, not on it
SLOW_LEAD_S = 2.0
#: two slow stretches of a run less than this apart (seconds at the survey speed) are flown
#: as one: the aircraft does not speed up for a few seconds between them
SLOW_MERGE_S = 5.0
#: a slow stretch's end this close to its run's end (m along the run) is taken at the run's
#: end: no waypoint a few millimetres from a station (DJI and Litchi take no leg under 0.6 m)
SNAP_M = 1.0


def _slow_stretches(
    zprof: list[_Profile],
    speed: float,
    climb: float,
    runs: Seq[Run] | None = None,
    caps: Seq[float | None] = (),
) -> tuple[list[_Profile], tuple[tuple[_Stretch, ...], ...], tuple[float | None, ...]]:
    """Where follow mode must fly slower than ``speed`` (m/s) to climb or descend no faster
    than ``climb`` (m/s): on the profile legs steeper than ``climb / speed``, each stretch of
    them (with :data:`SLOW_LEAD_S` before and after, and stretches closer than
    :data:`SLOW_MERGE_S` joined) at the speed its steepest leg allows, rounded down to the
    cm/s. The runs flown on straight along one line (``runs``: their :class:`Run` records;
    None: every profile a line of its own) are taken as one profile, the legs between them
    included. ``caps``: per run, the most it may be flown at (None: ``speed``): a run capped
    below ``speed`` is a stretch of its line too, from :data:`SLOW_LEAD_S` before it to as
    long after it, at its cap rounded down to the cm/s.

    The profiles with a vertex at every stretch's ends inside a run (the altitudes
    unchanged); per run its stretches ``(from, to, m/s)`` along it; and per run the speed of
    the leg into it from the run before on its line (None: the survey speed). ``()`` for
    both where no leg is steep."""
    n = len(zprof)
    chains: list[list[int]] = []
    for k in range(n):
        if k and runs is not None and runs[k].continues:
            chains[-1].append(k)
        else:
            chains.append([k])
    out_prof = list(zprof)
    out_st: list[tuple[_Stretch, ...]] = [()] * n
    gaps: list[float | None] = [None] * n
    for chain in chains:
        offs = _chain_offsets([runs[k] for k in chain] if runs is not None else [])
        ws = np.concatenate([zprof[k][0] + o for k, o in zip(chain, offs)])
        wz = np.concatenate([zprof[k][1] for k in chain])
        line = _line_stretches(ws, wz, speed, climb)
        if caps:
            ends = [(float(zprof[k][0][0]) + o, float(zprof[k][0][-1]) + o, caps[k]) for k, o in zip(chain, offs)]
            line = _with_caps(line, ends, speed, float(ws[0]), float(ws[-1]))
        if not line:
            continue
        for j, (k, o) in enumerate(zip(chain, offs)):
            ps, pz = zprof[k]
            lo, hi = float(ps[0]) + o, float(ps[-1]) + o
            mine = tuple(
                (lo - o if a < lo + SNAP_M else a - o, hi - o if b > hi - SNAP_M else b - o, v)
                for a, b, v in line
                if b > lo + SNAP_M and a < hi - SNAP_M
            )
            if mine:
                cuts = np.array([c for a, b, _ in mine for c in (a, b)])
                ns = np.unique(np.concatenate([ps, cuts]))
                out_prof[k] = (ns, np.interp(ns, ps, pz))
                out_st[k] = mine
            if j:  # the leg into this run from the last one's end
                g0 = float(zprof[chain[j - 1]][0][-1]) + offs[j - 1]
                over = [v for a, b, v in line if b > g0 + 1e-6 and a < lo - 1e-6]
                gaps[k] = min(over) if over else None
    if not any(out_st) and not any(g is not None for g in gaps):
        return out_prof, (), ()
    return out_prof, tuple(out_st), tuple(gaps)


def _chain_offsets(chain: Seq[Run]) -> list[float]:
    """Where each run of a chain flown on along one line starts, in metres flown from the
    first's start: each run's length and the leg from its end to the next one's start added
    up. On a straight line that is each start's distance from the first's; a corridor's line
    flown on through a bend turns there, and the straight distance would fall short of what is
    flown (and run backwards after a second bend)."""
    offs = [0.0]
    for prev, r in zip(chain[:-1], chain[1:]):
        flown = offs[-1] + prev.length_m + math.dist(prev.end, r.start)
        straight = math.dist(chain[0].start, r.start)
        offs.append(straight if abs(flown - straight) <= 1e-6 * max(1.0, flown) else flown)
    return offs


def _line_stretches(ws: np.ndarray, wz: np.ndarray, speed: float, climb: float) -> list[_Stretch]:
    """One line's slow stretches ``(from, to, m/s)`` along its profile (``ws`` ascending)."""
    if len(ws) < 2:
        return []
    lead, join = SLOW_LEAD_S * speed, SLOW_MERGE_S * speed
    slope = np.abs(np.diff(wz)) / np.maximum(np.diff(ws), 1e-9)
    with np.errstate(divide="ignore"):
        need = np.where(slope > 0, climb / slope, np.inf)
    steep = np.flatnonzero(need < speed - 1e-9).tolist()
    return _joined(
        (
            (max(float(ws[0]), float(ws[k]) - lead), min(float(ws[-1]), float(ws[k + 1]) + lead), _cm(float(need[k])))
            for k in steep
        ),
        join,
    )


def _cm(v: float) -> float:
    """A speed rounded down to the cm/s."""
    return math.floor(v * 100.0 + 1e-9) / 100.0


def _joined(stretches: Iterable[_Stretch], join: float) -> list[_Stretch]:
    """Stretches ``(from, to, m/s)`` in order of their starts, those less than ``join`` apart
    flown as one, at the slower."""
    found: list[list[float]] = []  # [from, to, speed]
    for s0, s1, v in stretches:
        if found and s0 - found[-1][1] < join:
            found[-1][1] = max(found[-1][1], s1)
            found[-1][2] = min(found[-1][2], v)
        else:
            found.append([s0, s1, v])
    return [(a, b, v) for a, b, v in found]


def _with_caps(
    line: list[_Stretch], runs: list[tuple[float, float, float | None]], speed: float, first: float, last: float
) -> list[_Stretch]:
    """A line's slow stretches (``line``, in order) with those of its runs capped below
    ``speed`` (``runs``: each run's (from, to) along the line and its cap): each from
    :data:`SLOW_LEAD_S` before the run to as long after it (within the line, ``first`` to
    ``last``), at its cap rounded down to the cm/s; stretches closer than
    :data:`SLOW_MERGE_S` flown as one, at the slower."""
    lead, join = SLOW_LEAD_S * speed, SLOW_MERGE_S * speed
    added = [(max(first, a - lead), min(last, b + lead), _cm(c)) for a, b, c in runs if c is not None and c < speed]
    return _joined(sorted([*line, *added]), join) if added else line


def speed_along(stretches: Iterable[_Stretch], s: npt.ArrayLike, speed: float) -> np.ndarray:
    """The speed (m/s) at distances ``s`` along a run with these slow stretches; at a
    stretch's ends the slower."""
    s = np.asarray(s, dtype=float)
    v = np.full(s.shape, float(speed))
    for s0, s1, vs in stretches:
        v = np.where((s >= s0 - 1e-6) & (s <= s1 + 1e-6), np.minimum(v, vs), v)
    return v


def time_lost(stretches: Iterable[_Stretch], s: npt.ArrayLike, speed: float, scale: float = 1.0) -> np.ndarray:
    """The seconds the slow stretches add to flying from a run's start to distances ``s``
    along it (grid metres; ``scale`` grid metres a ground metre) over flying it at ``speed``."""
    s = np.asarray(s, dtype=float)
    out = np.zeros(s.shape)
    for s0, s1, vs in stretches:
        out += np.clip(s - s0, 0.0, s1 - s0) / scale * (1.0 / vs - 1.0 / speed)
    return out


def _highest_above_ground(
    seq: Sequence, alt_amsl: np.ndarray, agl: np.ndarray, dem: terrain_mod.Dem, epsg: int, g: Figures
) -> float:
    """The greatest height above the ground any station reaches over the lowest ground under
    its footprint (the station and its four corners on the DEM)."""
    scale = agl / float(g.height_m)  # footprints grow with the height above the ground
    corners = footprint_corners(
        seq.x, seq.y, seq.heading, 0.5 * float(g.footprint_along_m) * scale, 0.5 * float(g.footprint_across_m) * scale
    )
    z = dem.sample(corners[..., 0].ravel(), corners[..., 1].ravel(), epsg).reshape(-1, 4)
    lowest = np.fmin(alt_amsl - agl, np.nanmin(np.where(np.isnan(z), np.inf, z), axis=1))  # NaN: off the DEM
    return float(np.max(alt_amsl - lowest))
