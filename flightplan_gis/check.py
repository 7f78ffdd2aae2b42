"""After the flight: the photos as flown against the overlap promise (issue #16).

Each photo's footprint is projected through its camera's attitude onto the ground (flat, at
the take-off point's level: its altitude is the DJI ``RelativeAltitude``); photos that cannot
serve the plan are flagged and left out of the count:

- ``too_high``: more than 10 % above the planned height (the GSD is that much coarser);
- ``tilted``: the optical axis more than 10 degrees off nadir;
- ``blurred``: the motion blur (speed from the neighbouring photos' positions and times,
  times the exposure, over the GSD) above 1.2 times the plan's 0.5 px.

The usable photos are grouped into strips (a new strip where the track turns by more than
30 degrees) and the promise is counted on a raster of the area: every cell seen by
floor(1/(1-forward)) photos of one strip and from floor(1/(1-side)) strips. The cells that
fail form the gaps; each gap is explained by the flagged photos over it, or else by missing
photos.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from . import photogrammetry as pg
from .errors import InputError
from .photos import Photo, camera_axes, footprints

TOO_HIGH = 1.10  # of the planned height
TILT_DEG = 10.0
BLUR_FACTOR = 1.2  # of the plan's blur limit
TURN_DEG = 30.0  # a new strip where the track turns more


@dataclass(frozen=True)
class CheckResult:
    photos: tuple[Photo, ...]
    x: np.ndarray  # UTM
    y: np.ndarray
    height_m: np.ndarray  # above the take-off point's level
    footprints: np.ndarray  # shapely polygons, UTM
    gsd_m: np.ndarray  # at the image centre
    blur_px: np.ndarray
    tilt_deg: np.ndarray
    strip: np.ndarray  # 1.. in flight order
    flags: tuple[tuple[str, ...], ...]  # per photo: too_high, tilted, blurred
    promised: float  # share of the area that keeps the promise
    gaps: tuple[tuple[object, str], ...]  # (polygon, cause) per gap
    outside: int  # photos whose footprint misses the area

    @property
    def usable(self) -> np.ndarray:
        return np.array([not f for f in self.flags])


def _legs(x, y) -> tuple[np.ndarray, np.ndarray]:
    """Each leg's grid direction (deg) and length, from photo i to photo i + 1."""
    dx, dy = np.diff(x), np.diff(y)
    return np.degrees(np.arctan2(dx, dy)) % 360.0, np.hypot(dx, dy)


def _track_heading(x, y) -> np.ndarray:
    """Each photo's grid heading from the shorter of its two legs (along a strip the legs
    are a base long; the legs of a turn are longer)."""
    if len(x) < 2:
        return np.zeros(len(x))
    ang, length = _legs(x, y)
    before = np.concatenate([[np.inf], length])
    after = np.concatenate([length, [np.inf]])
    a_before = np.concatenate([[ang[0]], ang])
    a_after = np.concatenate([ang, [ang[-1]]])
    return np.where(after <= before, a_after, a_before)


def _turned(a, b) -> np.ndarray:
    return np.abs((a - b + 180.0) % 360.0 - 180.0) > TURN_DEG


def _speeds(x, y, photos) -> np.ndarray:
    times = np.array([p.time.timestamp() if p.time else np.nan for p in photos])
    d = np.hypot(np.diff(x), np.diff(y))
    dt = np.diff(times)
    leg = np.where(dt > 0, d / np.where(dt > 0, dt, 1), np.nan)
    before = np.concatenate([[np.nan], leg])
    after = np.concatenate([leg, [np.nan]])
    with np.errstate(invalid="ignore"):
        return np.nan_to_num(np.fmin(before, after), nan=0.0)


def _strips(x, y, heading) -> np.ndarray:
    """Strip numbers in flight order: a new strip where the leg between two photos leaves the
    heading of either (the turn between two strips)."""
    if len(x) < 2:
        return np.ones(len(x), dtype=int)
    ang, _ = _legs(x, y)
    new = _turned(ang, heading[:-1]) | _turned(ang, heading[1:])
    return np.concatenate([[1], 1 + np.cumsum(new)]).astype(int)


def check_photos(photos, area, setup, planned_height_m: float, cell_m: float | None = None) -> CheckResult:
    """The photos (in any order; sorted by time here) against the promise over ``area``."""
    photos = sorted(photos, key=lambda p: (p.time is None, p.time or 0, p.path))
    if not photos:
        raise InputError("no photos to check")
    if any(p.rel_alt_m is None for p in photos):
        raise InputError("a photo has no height above the take-off point (DJI RelativeAltitude) to check against")
    x, y = area.xy([p.lon for p in photos], [p.lat for p in photos])
    x, y = np.asarray(x, float), np.asarray(y, float)
    k, conv = area.scale_factor, area.convergence_deg
    h = np.array([p.rel_alt_m for p in photos], dtype=float)
    track = _track_heading(x, y)
    flight = np.array([(p.flight_yaw_deg if p.flight_yaw_deg is not None else p.yaw_deg) for p in photos], dtype=float)
    heading = np.where(np.isnan(flight), track, (flight - conv) % 360.0)  # grid
    cam, f = setup.camera, setup.focal_mm
    tw, th = cam.sensor_width_mm / 2 / f, cam.sensor_height_mm / 2 / f
    yaw = np.array([np.nan if p.yaw_deg is None else p.yaw_deg for p in photos], dtype=float)
    yaw = np.where(np.isnan(yaw), heading, yaw - conv)  # grid
    pitch = np.array([p.pitch_deg for p in photos], dtype=float)
    roll = np.array([p.roll_deg for p in photos], dtype=float)
    fps = _polygons(x, y, footprints(0.0, 0.0, h, yaw, pitch, roll, tw, th) * k)
    nominal = _polygons(x, y, footprints(0.0, 0.0, np.full(len(h), planned_height_m), yaw, -90.0, 0.0, tw, th) * k)
    down = -camera_axes(yaw, pitch, roll)[0][:, 2]
    tilt = np.degrees(np.arccos(np.clip(down, -1.0, 1.0)))
    gsd = h / down * cam.pixel_pitch_mm / f
    exposure = np.array([p.exposure_s or 0.0 for p in photos])
    blur = _speeds(x, y, photos) * exposure / gsd
    flags = tuple(tuple(name for name, bad in (("too_high", h[i] > TOO_HIGH * planned_height_m),
                                               ("tilted", tilt[i] > TILT_DEG),
                                               ("blurred", blur[i] > BLUR_FACTOR * setup.blur_px)) if bad)
                  for i in range(len(photos)))
    strip = _strips(x, y, heading)
    promised, gaps = _promise(area.utm, fps, nominal, strip, flags, setup, cell_m)
    outside = int(np.sum(~shapely.intersects(fps, area.utm)))
    return CheckResult(tuple(photos), x, y, h, fps, gsd, blur, tilt, strip, flags, promised, gaps, outside)


def _polygons(x, y, rings) -> np.ndarray:
    """Footprint polygons from rings about each photo's ground point."""
    pts = rings + np.stack([x, y], axis=-1)[:, None, :]
    return shapely.polygons(pts)


def _promise(area_utm, fps, nominal, strip, flags, setup, cell_m):
    """The share of the area that keeps the promise with the usable photos, and the gaps,
    each explained by the flagged photos that were to cover most of it (their footprints
    at the planned height, looking down), else by missing photos."""
    usable = np.array([not f for f in flags])
    minx, miny, maxx, maxy = area_utm.bounds
    if cell_m is None:
        widths = shapely.bounds(fps)
        cell_m = max(0.2, float(np.median(np.minimum(widths[:, 2] - widths[:, 0], widths[:, 3] - widths[:, 1]))) / 40)
    nu, nv = max(1, int(math.ceil((maxx - minx) / cell_m))), max(1, int(math.ceil((maxy - miny) / cell_m)))
    cx, cy = np.meshgrid(minx + (np.arange(nu) + 0.5) * cell_m, miny + (np.arange(nv) + 0.5) * cell_m)
    inside = shapely.contains_xy(area_utm, cx, cy)
    best = np.zeros((nv, nu), dtype=np.int32)
    distinct = np.zeros((nv, nu), dtype=np.int32)
    for s in np.unique(strip[usable]):
        count = np.zeros((nv, nu), dtype=np.int32)
        for i in np.flatnonzero(usable & (strip == s)):
            x0, y0, x1, y1 = fps[i].bounds
            c0, c1 = max(0, int((x0 - minx) / cell_m)), min(nu, int((x1 - minx) / cell_m) + 1)
            r0, r1 = max(0, int((y0 - miny) / cell_m)), min(nv, int((y1 - miny) / cell_m) + 1)
            if c1 <= c0 or r1 <= r0:
                continue
            count[r0:r1, c0:c1] += shapely.contains_xy(fps[i], cx[r0:r1, c0:c1], cy[r0:r1, c0:c1])
        np.maximum(best, count, out=best)
        distinct += count > 0
    keeps = (best >= pg.promised_views(setup.forward)) & (distinct >= pg.promised_views(setup.side))
    fails = inside & ~keeps
    promised = 1.0 - float(fails.sum()) / max(1, int(inside.sum()))
    if not fails.any():
        return promised, ()
    geom = _cells_to_polygons(fails, minx, miny, cell_m).intersection(area_utm)
    gaps = []
    flagged = np.array([i for i, f in enumerate(flags) if f], dtype=int)
    for g in shapely.get_parts(geom):
        if g.is_empty or g.area < 4 * cell_m * cell_m:
            continue
        share = {}
        for i in flagged[shapely.intersects(nominal[flagged], g)] if len(flagged) else ():
            part = nominal[i].intersection(g).area / g.area
            for name in flags[i]:
                share[name] = share.get(name, 0.0) + part
        causes = sorted(name for name, s in share.items() if s >= 0.5)
        gaps.append((g, ", ".join(causes) if causes else "missing photos"))
    return promised, tuple(gaps)


def _cells_to_polygons(mask, minx, miny, cell_m):
    """The union of a raster mask's cells, as one box per run of cells in a row."""
    boxes = []
    for r in np.flatnonzero(mask.any(axis=1)):
        row = np.concatenate([[False], mask[r], [False]])
        edges = np.flatnonzero(row[1:] != row[:-1])
        for c0, c1 in zip(edges[::2], edges[1::2]):
            boxes.append((minx + c0 * cell_m, miny + r * cell_m, minx + c1 * cell_m, miny + (r + 1) * cell_m))
    if not boxes:
        return shapely.GeometryCollection()
    b = np.array(boxes)
    return shapely.union_all(shapely.box(b[:, 0], b[:, 1], b[:, 2], b[:, 3]))
