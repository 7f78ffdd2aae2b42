"""After the flight: the photos as flown against the overlap promise.

Each photo's footprint is its image border projected through the camera's attitude (see
:mod:`.photos` for the rotation order) onto the ground: the DEM where one is given, else a
level ground at the take-off point's height. The photo's height above the take-off point is
DJI's ``RelativeAltitude``, else its EXIF GPS altitude less the take-off point's ground
(``home_ground_m``). Photos that cannot serve the plan are flagged and left out of the count:

- ``too_high``: more than 10 % above the planned height over the ground (the GSD is that
  much coarser);
- ``tilted``: the optical axis more than 10 degrees off nadir;
- ``blurred``: the motion blur (speed from the neighbouring photos' positions and times,
  times the exposure, over the GSD) above 1.2 times the plan's 0.5 px.

The usable photos are grouped into strips (a new strip where the track turns by more than 30
degrees; the aircraft's yaw is not the track's when it flies crabbed to turn the camera) and the
promise is counted on a raster of the area: every
cell seen by floor(1/(1-forward)) photos of one strip and from floor(1/(1-side)) strips. The
cells that fail form the gaps; each gap is put down to the flagged photos that were to
cover at least half of it (their footprints at the planned height, looking down), else to
missing photos.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely

from . import photogrammetry as pg
from .errors import InputError
from .heights import Heights, photo_heights
from .photos import Photo, camera_axes, footprints, image_rays, one_band_per_capture, recorded_tangents, screen

if TYPE_CHECKING:
    from .area import SurveyArea
    from .setup import ImagingSetup
    from .terrain import Dem

TOO_HIGH = 1.10  # of the planned height
TILT_DEG = 10.0
BLUR_FACTOR = 1.2  # of the plan's blur limit
TURN_DEG = 30.0  # a new strip where the track turns more


@dataclass(frozen=True)
class CheckResult:
    """The verdict: per photo (in time order) and over the area."""

    photos: tuple[Photo, ...]
    x: np.ndarray  # UTM
    y: np.ndarray
    height_m: np.ndarray  # above the ground below the image centre
    footprints: np.ndarray  # shapely polygons, UTM
    gsd_m: np.ndarray  # at the image centre
    blur_px: np.ndarray
    tilt_deg: np.ndarray
    strip: np.ndarray  # 1.. in flight order
    flags: tuple[tuple[str, ...], ...]  # per photo: too_high, tilted, blurred
    promised: float  # share of the area that keeps the promise
    gaps: tuple[tuple[shapely.Geometry, str], ...]  # (polygon, cause) per gap, UTM
    inside: np.ndarray  # per photo: its footprint meets the area
    planned_height_m: float
    planned_gsd_m: float
    forward_views: int
    side_views: int
    blur_limit_px: float  # above it a photo is blurred
    #: what could not be checked and was assumed, each a sentence
    warnings: tuple[str, ...] = ()
    #: photos left out before the check, each (file name, why): copies, ones on the ground,
    #: ones whose image sees the horizon (photos.screen)
    dropped: tuple[tuple[str, str], ...] = ()
    #: which heights were combined, on which datums (:func:`photo_heights`)
    heights: str = ""

    @property
    def usable(self) -> np.ndarray:
        return np.array([not f for f in self.flags])

    @property
    def outside(self) -> int:
        """Photos whose footprints miss the area."""
        return int(np.sum(~self.inside))

    def rules(self) -> dict[str, str]:
        """Each flag's threshold, in words."""
        return {
            "too_high": f"> {100 * TOO_HIGH:.0f} % of the height",
            "tilted": f"> {TILT_DEG:g} deg off nadir",
            "blurred": f"> {self.blur_limit_px:.2f} px",
        }

    def gap_area_m2(self, cause: str | None = None) -> float:
        return float(sum(g.area for g, c in self.gaps if cause is None or cause in c.split(", ")))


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
    """Ground speed at each photo (grid m/s), the slower of its two legs; 0 without times."""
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


def camera_of(db, photos, hint: str = "⟦camera⟧"):
    """The database's camera that the photos' EXIF make and model name (``exif_model``); an
    InputError when it names none, or several."""
    seen = {(p.make, p.model) for p in photos}
    cams = {db.identify(make, model) for make, model in seen}
    if None in cams or not cams:
        names = ", ".join(sorted(f"{m} {n}".strip() or "none" for m, n in seen))
        raise InputError(
            f"cannot tell the camera from the photos' EXIF make and model ({names}); give {hint} "
            "(`flightplan cameras` lists them) or add exif_model to your camera file"
        )
    if len(cams) > 1:
        raise InputError(
            f"the photos come from {len(cams)} cameras ({', '.join(sorted(c.name for c in cams))}); "
            "check each camera's photos in a folder of their own"
        )
    return cams.pop()


def focal_of(camera, photos) -> float:
    """The lens: the photos' EXIF focal length (their median), unless the camera has one
    fixed lens that the EXIF does not match within 5 % (then the database's)."""
    exif = [p.focal_mm for p in photos if p.focal_mm]
    focal = float(np.median(exif)) if exif else None
    if focal is not None and len(camera.focal_mm) == 1 and abs(focal - camera.focal_mm[0]) > 0.05 * camera.focal_mm[0]:
        focal = None
    return camera.resolve_focal(focal)


def _attitudes(photos, x, y, convergence_deg, long_side: str):
    """The track's grid heading at every photo (the strips are found from it), and each
    camera's grid yaw, pitch and roll: the gimbal's yaw, else the aircraft's (FlightYawDegree:
    a camera fixed to the body looks where the body does, turned as the plan turned it),
    else the track's heading turned as the plan turns the camera (a quarter turn when the
    sensor's long side lies along the strip)."""
    track = _track_heading(x, y)
    gimbal = np.array([np.nan if p.yaw_deg is None else p.yaw_deg for p in photos], dtype=float)
    body = np.array([np.nan if p.flight_yaw_deg is None else p.flight_yaw_deg for p in photos], dtype=float)
    turn = 90.0 if long_side == "along" else 0.0
    recorded = np.where(np.isnan(gimbal), body, gimbal)
    yaw = np.where(np.isnan(recorded), (track + turn) % 360.0, (recorded - convergence_deg) % 360.0)
    pitch = np.array([p.pitch_deg for p in photos], dtype=float)
    roll = np.array([p.roll_deg for p in photos], dtype=float)
    return track, yaw, pitch, roll


def _project(area, x, y, yaw, pitch, roll, tw, th, dem, heights: Heights):
    """Footprint polygons (UTM), each image centre's depth below the camera to the ground, and
    the cosine of its optical axis off nadir. Over a DEM, the rays from the camera's altitude
    meet the DEM; else the ground is level at the take-off point."""
    k = area.scale_factor
    fwd = np.atleast_2d(camera_axes(yaw, pitch, roll)[0])
    rays = np.concatenate([image_rays(yaw, pitch, roll, tw, th), fwd[:, None, :]], axis=1)  # the border, the centre
    dx, dy = rays[..., 0] / -rays[..., 2] * k, rays[..., 1] / -rays[..., 2] * k  # grid metres per metre of descent
    if heights.altitude is None:
        assert heights.above_home is not None
        t = np.broadcast_to(heights.above_home[:, None], dx.shape)
    else:
        from .terrain import ray_depths

        t = ray_depths(dem, area.utm_epsg, x[:, None], y[:, None], heights.altitude[:, None], dx, dy)
    pts = np.stack([x[:, None] + dx[:, :-1] * t[:, :-1], y[:, None] + dy[:, :-1] * t[:, :-1]], axis=-1)
    return shapely.polygons(pts), t[:, -1], -fwd[:, 2]


def check_photos(
    photos: Sequence[Photo],
    area: SurveyArea,
    setup: ImagingSetup,
    planned_height_m: float | None,
    dem: Dem | None = None,
    home_ground_m: float | None = None,
    cell_m: float | None = None,
    crosshatch: bool = False,
) -> CheckResult:
    """The photos (in any order; sorted by time here) against the promise over ``area``,
    for the camera and overlaps of ``setup`` flown at ``planned_height_m`` above ground
    (None: the photos' median height above the ground). ``crosshatch``: the plan flew a second
    pass at 90 degrees, and the promise is kept in each pass."""
    photos = sorted(photos, key=lambda p: (p.time is None, p.time or 0, p.path))
    if not photos:
        raise InputError("no photos to check")
    photos, notes = one_band_per_capture(photos)
    cam, f = setup.camera, setup.focal_mm
    tw0, th0 = cam.sensor_width_mm / 2 / f, cam.sensor_height_mm / 2 / f
    photos, dropped = screen(photos, tw0, th0)
    if not photos:
        why = "; ".join(sorted({w.split(" (")[0] for _, w in dropped}))
        raise InputError(f"none of the photos can be checked: {why}")
    x, y = (np.asarray(v, dtype=float) for v in area.xy([p.lon for p in photos], [p.lat for p in photos]))
    track, yaw, pitch, roll = _attitudes(photos, x, y, area.convergence_deg, setup.long_side)
    tw, th = recorded_tangents(photos, tw0, th0)  # each image as recorded: a 16:9 one is a crop
    heights = photo_heights(photos, dem, home_ground_m, x, y, area.utm_epsg)
    fps, h, down = _project(area, x, y, yaw, pitch, roll, tw, th, dem, heights)
    if planned_height_m is None:
        planned_height_m = float(np.median(h))
    if not planned_height_m > 0:
        raise InputError(
            f"the photos' median height above the ground is {planned_height_m:.1f} m: their altitudes are not "
            "above this ground (check the DEM's datum and ⟦home_alt_m⟧), or give the planned height (⟦height_m⟧)"
        )
    tilt = np.degrees(np.arccos(np.clip(down, -1.0, 1.0)))
    gsd = h / down * cam.pixel_pitch_mm / f  # along the slant range to the image centre
    exposure = np.array([p.exposure_s or 0.0 for p in photos])
    blur = _speeds(x, y, photos) * exposure / gsd
    blur_limit = BLUR_FACTOR * setup.blur_px
    bad = {"too_high": h > TOO_HIGH * planned_height_m, "tilted": tilt > TILT_DEG, "blurred": blur > blur_limit}
    flags = tuple(tuple(name for name, b in bad.items() if b[i]) for i in range(len(photos)))
    # what each flagged photo was to cover: its footprint at the planned height, looking down
    nominal = np.full(len(photos), None, dtype=object)
    fl = np.flatnonzero([bool(f) for f in flags])
    if fl.size:
        nominal[fl] = shapely.polygons(
            footprints(x[fl], y[fl], np.full(fl.size, planned_height_m), yaw[fl], -90.0, 0.0, tw[fl], th[fl])
        )
    strip = _strips(x, y, track)
    pass_no = _passes(track, strip) if crosshatch else np.ones(len(strip), dtype=int)
    fwd_views, side_views = pg.promised_views(setup.forward), pg.promised_views(setup.side)
    promised, gaps = _promise(
        area.utm, fps, nominal, strip, flags, (fwd_views, side_views), cell_m, pass_no, 2 if crosshatch else 1
    )
    planned_gsd = planned_height_m * cam.pixel_pitch_mm / f
    inside = shapely.intersects(fps, area.utm)
    return CheckResult(
        tuple(photos),
        x,
        y,
        h,
        fps,
        gsd,
        blur,
        tilt,
        strip,
        flags,
        promised,
        gaps,
        inside,
        planned_height_m,
        planned_gsd,
        fwd_views,
        side_views,
        blur_limit,
        _unchecked(photos, inside, None if dem is not None else h) + tuple(notes),
        dropped=tuple(dropped),
        heights=heights.how,
    )


def _unchecked(photos, inside, level_heights=None) -> tuple[str, ...]:
    """What the check had to assume, said rather than passed over; ``level_heights``: the
    heights above the take-off point when the ground was taken as level (no DEM)."""
    out = []
    if level_heights is not None and len(level_heights) > 1:
        lo, hi = np.percentile(level_heights, [25, 75])  # the middle half: a few photos too high are flagged, not this
        if hi - lo > 0.1 * max(float(np.median(level_heights)), 1.0):
            out.append(
                f"the photos' heights above the take-off point vary (the middle half from {lo:.0f} to "
                f"{hi:.0f} m): a terrain-following flight or hilly ground; the ground was taken as level, so "
                "give the DEM (⟦dem⟧) to check heights and footprints over the real ground"
            )
    n = len(photos)
    no_time = sum(p.time is None for p in photos)
    no_exposure = sum(not p.exposure_s for p in photos)
    if no_time or no_exposure:
        out.append(
            f"motion blur not checked for {max(no_time, no_exposure)} of {n} photos: "
            f"{no_time} have no time (DateTimeOriginal), {no_exposure} no exposure time"
        )
    no_attitude = sum(p.attitude_from == "none" for p in photos)
    if no_attitude:
        out.append(
            f"{no_attitude} of {n} photos record no camera attitude (no DJI gimbal angles, no Camera:Pitch/Roll): "
            "checked as looking straight down, so a tilt is not found; MicaSense's DLS angles describe its light "
            "sensor, not the camera, and are not taken"
        )
    no_yaw = sum(p.yaw_deg is None and p.flight_yaw_deg is None for p in photos)
    if no_yaw:
        out.append(
            f"{no_yaw} of {n} photos record no gimbal yaw (nor the aircraft's): their footprints are turned "
            "along the track"
        )
    if not inside.all():
        out.append(f"{int((~inside).sum())} of {n} photos do not see the area (another site, or the transit legs)")
    return tuple(out)


def _counts(area_utm, fps, strip, usable, cell_m):
    """On a raster of the area: the most photos of one strip and the strips seeing each cell."""
    minx, miny, maxx, maxy = area_utm.bounds
    nu, nv = max(1, int(math.ceil((maxx - minx) / cell_m))), max(1, int(math.ceil((maxy - miny) / cell_m)))
    cx, cy = np.meshgrid(minx + (np.arange(nu) + 0.5) * cell_m, miny + (np.arange(nv) + 0.5) * cell_m)
    inside = shapely.contains_xy(area_utm, cx, cy)
    best = np.zeros((nv, nu), dtype=np.int32)
    distinct = np.zeros((nv, nu), dtype=np.int32)
    boxes = shapely.bounds(fps)
    for s in np.unique(strip[usable]):
        count = np.zeros((nv, nu), dtype=np.int32)
        for i in np.flatnonzero(usable & (strip == s)):
            x0, y0, x1, y1 = boxes[i]
            c0, c1 = max(0, int((x0 - minx) / cell_m)), min(nu, int((x1 - minx) / cell_m) + 1)
            r0, r1 = max(0, int((y0 - miny) / cell_m)), min(nv, int((y1 - miny) / cell_m) + 1)
            if c1 > c0 and r1 > r0:
                count[r0:r1, c0:c1] += shapely.contains_xy(fps[i], cx[r0:r1, c0:c1], cy[r0:r1, c0:c1])
        np.maximum(best, count, out=best)
        distinct += count > 0
    return inside, best, distinct, (minx, miny)


def _passes(heading, strip) -> np.ndarray:
    """Each photo's pass of a crosshatch flight: 1 for the strips along the first strip's
    direction (either way), 2 for those across it."""
    along = np.array([np.median(heading[strip == s] % 180.0) for s in np.unique(strip)])
    first = along[0]
    off = np.abs((along - first + 90.0) % 180.0 - 90.0)
    by_strip = dict(zip(np.unique(strip), np.where(off < 45.0, 1, 2)))
    return np.array([by_strip[s] for s in strip], dtype=int)


def _promise(area_utm, fps, nominal, strip, flags, views, cell_m, pass_no=None, n_passes: int = 1):
    """The share of the area that keeps the promise with the usable photos (in every pass),
    and the gaps, each with its cause."""
    usable = np.array([not f for f in flags])
    if cell_m is None:  # 40 cells across the median footprint's short side
        b = shapely.bounds(fps)
        cell_m = max(0.2, float(np.median(np.minimum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]))) / 40)
    pass_no = np.ones(len(fps), dtype=int) if pass_no is None else pass_no
    keeps: np.ndarray | None = None
    for p in range(1, n_passes + 1):
        inside, best, distinct, (minx, miny) = _counts(area_utm, fps, strip, usable & (pass_no == p), cell_m)
        this = (best >= views[0]) & (distinct >= views[1])
        keeps = this if keeps is None else keeps & this
    assert keeps is not None  # n_passes >= 1
    fails = inside & ~keeps
    promised = 1.0 - float(fails.sum()) / max(1, int(inside.sum()))
    if not fails.any():
        return promised, ()
    from .raster import cells_to_polygons

    geom = cells_to_polygons(fails, minx, miny, cell_m).intersection(area_utm)
    flagged = np.flatnonzero(~usable)
    gaps = []
    for g in shapely.get_parts(geom):
        if g.is_empty or g.area < 4 * cell_m * cell_m:
            continue
        share: dict[str, float] = {}
        for i in flagged[shapely.intersects(nominal[flagged], g)]:
            part = nominal[i].intersection(g).area / g.area
            for name in flags[i]:
                share[name] = share.get(name, 0.0) + part
        causes = sorted(name for name, s in share.items() if s >= 0.5)
        gaps.append((g, ", ".join(causes) if causes else "missing photos"))
    return promised, tuple(gaps)


def planned_vs_taken(result: CheckResult, x, y, strip, base_m: float) -> list[tuple[int, int, int]]:
    """Per planned strip: (strip, stations planned, stations with a photo taken within half a
    base of them), from a plan's stations (UTM x, y and strip)."""
    x, y, strip = (np.asarray(v) for v in (x, y, strip))
    tree = shapely.STRtree(shapely.points(result.x, result.y))
    _, dist = tree.query_nearest(shapely.points(x, y), return_distance=True, all_matches=False)
    taken = dist <= base_m / 2
    return [(int(s), int(np.sum(strip == s)), int(np.sum(taken & (strip == s)))) for s in np.unique(strip)]


def reflight_area(result: CheckResult, area):
    """The gaps as a survey area of their own (in the area's UTM zone), for a plan that flies
    them alone; None when there is no gap."""
    from shapely.geometry import MultiPolygon

    from .area import SurveyArea

    polys = [p for g, _ in result.gaps for p in getattr(g, "geoms", [g]) if p.geom_type == "Polygon"]
    if not polys:
        return None
    wgs = shapely.transform(MultiPolygon(polys), lambda xy: np.column_stack(area.lonlat(xy[:, 0], xy[:, 1])))
    return SurveyArea.from_geometry(
        wgs, name=f"{area.name}_reflight", source="the check's gaps", utm_epsg=area.utm_epsg
    )
