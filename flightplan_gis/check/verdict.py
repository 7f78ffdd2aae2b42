"""The verdict: the flags, the promise counted on a raster of the area, each gap put down
to its cause, planned against taken per strip, and the area to fly again."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from .. import hooks
from .. import photogrammetry as pg
from ..aim import Aim, footprints
from ..errors import InputError
from ..heights import photo_heights
from ..photos import Photo, one_band_per_capture, recorded_tangents, screen
from ..promise import PromiseCount
from .faults import ONE_BY_ONE, Fault, Gap
from .photos import attitudes, project, speeds, strips_of

if TYPE_CHECKING:
    from ..area import SurveyArea
    from ..imaging import ImagingSetup
    from ..terrain import Dem


TOO_HIGH = 1.10  # of the planned height


TILT_DEG = 10.0


BLUR_FACTOR = 1.2  # of the plan's blur limit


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
    flags: tuple[Fault, ...]  # per photo: none, or why it cannot serve the plan
    promised: float  # share of the area that keeps the promise
    gaps: tuple[Gap, ...]  # UTM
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

    def rules(self) -> dict[Fault, str]:
        """Each fault's threshold, in words."""
        return {
            Fault.TOO_HIGH: f"> {100 * TOO_HIGH:.0f} % of the height",
            Fault.TILTED: f"> {TILT_DEG:g} deg off nadir",
            Fault.BLURRED: f"> {self.blur_limit_px:.2f} px",
        }

    def flagged(self, fault: Fault) -> int:
        """How many photos have this fault (among others)."""
        return sum(fault in f for f in self.flags)

    def gap_area_m2(self, cause: Fault | None = None) -> float:
        """The gaps' area: all of them, or those put down to ``cause`` (``Fault(0)``: missing photos)."""
        return float(sum(g.area_m2 for g in self.gaps if cause is None or g.put_down_to(cause)))


def check_photos(
    photos: Sequence[Photo],
    area: SurveyArea,
    setup: ImagingSetup,
    planned_height_m: float | None,
    dem: Dem | None = None,
    home_ground_m: float | None = None,
    cell_m: float | None = None,
    crosshatch: bool = False,
    slack_m: float = 0.0,
    strips: Mapping[str, int] | None = None,
) -> CheckResult:
    """The photos (in any order; sorted by time here) against the promise over ``area``,
    for the camera and overlaps of ``setup`` flown at ``planned_height_m`` above ground
    (None: the photos' median height above the ground). ``crosshatch``: the plan flew a second
    pass at 90 degrees, and the promise is kept in each pass. ``slack_m``: the promise is
    counted on every footprint shrunk by this much (a photo off its place by up to that
    keeps it; the missions as flown, :mod:`flightplan_gis.flown`). ``strips``: each photo's
    strip by its path, where the caller knows them (a corridor's offset line is one strip
    through its bends, which the track's turns would cut)."""
    hooks.checkpoint("the photo check", counts=False)
    photos = sorted(photos, key=lambda p: (p.time is None, p.time or 0, p.path))
    if not photos:
        raise InputError("no photos to check")
    photos, notes = one_band_per_capture(photos)
    cam, f = setup.camera, setup.focal_mm
    tw0, th0 = cam.sensor_width_mm / 2 / f, cam.sensor_height_mm / 2 / f
    photos, dropped = screen(photos, tw0, th0)
    hooks.checkpoint("the photo check", counts=False)
    if not photos:
        from ..photos import why_each

        raise InputError(f"none of the {len(dropped)} photos can be checked: {why_each(dropped)}")
    x, y = (np.asarray(v, dtype=float) for v in area.xy([p.lon for p in photos], [p.lat for p in photos]))
    track, yaw, pitch, roll = attitudes(photos, x, y, area.convergence_deg, setup.long_side)
    tw, th = recorded_tangents(photos, tw0, th0)  # each image as recorded: a 16:9 one is a crop
    heights = photo_heights(photos, dem, home_ground_m, x, y, area.utm_epsg)
    hooks.checkpoint("the photo check", counts=False)
    fps, h, down = project(area, x, y, Aim(yaw, pitch, roll, tw, th), dem, heights)
    hooks.checkpoint("the photo check", counts=False)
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
    strip = strips_of(x, y, track) if strips is None else np.array([strips[p.path] for p in photos], dtype=int)
    speed, judged = speeds(x, y, photos, strip)
    blur = speed * exposure / gsd
    blur_limit = BLUR_FACTOR * setup.blur_px
    bad = {
        Fault.TOO_HIGH: h > TOO_HIGH * planned_height_m,
        Fault.TILTED: tilt > TILT_DEG,
        Fault.BLURRED: blur > blur_limit,
    }
    flags = tuple(_faults(bad, i) for i in range(len(photos)))
    # what each flagged photo was to cover: its footprint at the planned height, looking down
    nominal = np.full(len(photos), None, dtype=object)
    fl = np.flatnonzero([bool(f) for f in flags])
    if fl.size:
        nominal[fl] = shapely.polygons(
            footprints(x[fl], y[fl], np.full(fl.size, planned_height_m), Aim(yaw[fl], -90.0, 0.0, tw[fl], th[fl]))
        )
    pass_no = _passes(track, strip) if crosshatch else np.ones(len(strip), dtype=int)
    fwd_views, side_views = pg.promised_views(setup.forward), pg.promised_views(setup.side)
    usable = np.array([not f for f in flags])
    if cell_m is None:  # 40 cells across the median footprint's short side
        b = shapely.bounds(fps)
        cell_m = max(0.2, float(np.median(np.minimum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]))) / 40)
    counted = _shrunk(fps, slack_m) if slack_m > 0 else fps
    promised, fails = _promise(
        area.utm, counted, usable, strip, pass_no, 2 if crosshatch else 1, (fwd_views, side_views), cell_m
    )
    hooks.checkpoint("the photo check", counts=False)
    gaps = _put_down(fails, nominal, flags, cell_m)
    hooks.checkpoint("the photo check", counts=False)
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
        _unchecked(photos, inside, None if dem is not None else h, judged) + tuple(notes),
        dropped=tuple(dropped),
        heights=heights.how,
    )


def _unchecked(
    photos: Sequence[Photo],
    inside: npt.NDArray[np.bool_],
    level_heights: np.ndarray | None = None,
    judged: npt.ArrayLike | None = None,
) -> tuple[str, ...]:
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
    from .photos import COARSE_STRIP_S, coarse_times

    if coarse_times(photos):
        unjudged = 0 if judged is None else int(np.sum(~np.asarray(judged)))
        short = (
            f"; motion blur not judged for {unjudged} photos on strips under {COARSE_STRIP_S:g} s" if unjudged else ""
        )
        out.append(
            "the photos' times are whole seconds (no SubSecTimeOriginal): speeds are each strip's length over its "
            f"duration, not photo to photo{short}"
        )
    stated = [p.pitch_deg for p in photos if p.attitude_from == "stated"]
    if stated:
        out.append(
            f"{len(stated)} of {n} photos record no camera attitude: checked at the mounting stated, pitch "
            f"{stated[0]:g} deg (⟦mount_pitch_deg⟧)"
        )
    no_attitude = sum(p.attitude_from == "none" for p in photos)
    if no_attitude:
        out.append(
            f"{no_attitude} of {n} photos record no camera attitude (no DJI gimbal angles, or all of them zero as "
            "DJI's Mini 2 and Mini 3 write them; no Camera:Pitch/Roll, no senseFly attitude; ⟦mount_pitch_deg⟧ "
            "states another mounting): "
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


def _shrunk(fps: np.ndarray, slack_m: float, block: int = 2048) -> np.ndarray:
    """Every footprint shrunk by ``slack_m`` on every side, ``block`` footprints a poll."""
    out = np.empty(len(fps), dtype=object)
    for i in range(0, len(fps), block):
        hooks.checkpoint("the photo check", counts=False)
        out[i : i + block] = shapely.buffer(fps[i : i + block], -slack_m, join_style="mitre")
    return out


#: the raster's cells tested against the area between two polls for a cancel
CELLS_A_POLL = 250_000


def _raster(area_utm: BaseGeometry, cell_m: float) -> tuple[np.ndarray, np.ndarray, npt.NDArray[np.bool_]]:
    """The centres of a raster of ``cell_m`` cells over the area's bounds, and which lie in it."""
    minx, miny, maxx, maxy = area_utm.bounds
    nu, nv = max(1, int(math.ceil((maxx - minx) / cell_m))), max(1, int(math.ceil((maxy - miny) / cell_m)))
    cx, cy = np.meshgrid(minx + (np.arange(nu) + 0.5) * cell_m, miny + (np.arange(nv) + 0.5) * cell_m)
    inside = np.empty((nv, nu), dtype=bool)
    rows = max(1, CELLS_A_POLL // nu)
    for r0 in range(0, nv, rows):  # the area's cells, a block of rows a poll
        hooks.checkpoint("the photo check", counts=False)
        inside[r0 : r0 + rows] = shapely.contains_xy(area_utm, cx[r0 : r0 + rows], cy[r0 : r0 + rows])
    return cx, cy, inside


def _count_pass(
    count: PromiseCount,
    cells: tuple[np.ndarray, np.ndarray, float, float],
    fps: np.ndarray,
    strip: np.ndarray,
    cell_m: float,
) -> None:
    """One pass's photos (``fps``, their strips ``strip``) counted, a strip at a time: each
    photo's cells that its footprint contains (``cells``: the raster's centres and its lower
    left corner)."""
    cx, cy, minx, miny = cells
    nv, nu = cx.shape
    boxes = shapely.bounds(fps)
    for s in np.unique(strip):
        mine = np.zeros((nv, nu), dtype=np.int32)
        for i in np.flatnonzero(strip == s):
            hooks.checkpoint("the photo check", counts=False)  # a photo's cells at a time
            x0, y0, x1, y1 = boxes[i]
            c0, c1 = max(0, int((x0 - minx) / cell_m)), min(nu, int((x1 - minx) / cell_m) + 1)
            r0, r1 = max(0, int((y0 - miny) / cell_m)), min(nv, int((y1 - miny) / cell_m) + 1)
            if c1 > c0 and r1 > r0:
                mine[r0:r1, c0:c1] += shapely.contains_xy(fps[i], cx[r0:r1, c0:c1], cy[r0:r1, c0:c1])
        count.strip(mine)
    count.end_pass()


def _passes(heading: np.ndarray, strip: np.ndarray) -> npt.NDArray[np.int_]:
    """Each photo's pass of a crosshatch flight: 1 for the strips along the first strip's
    direction (either way), 2 for those across it."""
    along = np.array([np.median(heading[strip == s] % 180.0) for s in np.unique(strip)])
    first = along[0]
    off = np.abs((along - first + 90.0) % 180.0 - 90.0)
    by_strip = dict(zip(np.unique(strip), np.where(off < 45.0, 1, 2)))
    return np.array([by_strip[s] for s in strip], dtype=int)


def _faults(bad: dict[Fault, np.ndarray], i: int) -> Fault:
    out = Fault(0)
    for fault, b in bad.items():
        if b[i]:
            out |= fault
    return out


def _promise(
    area_utm: BaseGeometry,
    fps: np.ndarray,
    usable: npt.NDArray[np.bool_],
    strip: np.ndarray,
    pass_no: np.ndarray,
    n_passes: int,
    views: tuple[int, int],
    cell_m: float,
) -> tuple[float, BaseGeometry | None]:
    """The share of the area that keeps the promise with the usable photos (in each of the
    ``n_passes`` passes), and where it fails (polygons, UTM; None where it holds)."""
    cx, cy, inside = _raster(area_utm, cell_m)
    count = PromiseCount(inside, views)
    hooks.checkpoint("the photo check", counts=False)
    shapely.prepare(fps)  # many points a polygon: prepared, in place (the same geometries)
    minx, miny = area_utm.bounds[:2]
    for p in range(1, n_passes + 1):
        mine = usable & (pass_no == p)
        _count_pass(count, (cx, cy, minx, miny), fps[mine], strip[mine], cell_m)
    return count.promised, count.gaps(minx, miny, cell_m, area_utm)


def _put_down(
    fails: BaseGeometry | None, nominal: np.ndarray, flags: Sequence[Fault], cell_m: float
) -> tuple[Gap, ...]:
    """Each gap (a part of ``fails`` of four cells or more), put down to the faults of the
    flagged photos that were to cover at least half of it (their ``nominal`` footprints)."""
    if fails is None:
        return ()
    flagged = np.flatnonzero([bool(f) for f in flags])
    gaps = []
    for g in shapely.get_parts(fails):
        hooks.checkpoint("the photo check", counts=False)  # a gap at a time
        if g.is_empty or g.area < 4 * cell_m * cell_m:
            continue
        near = flagged[shapely.intersects(nominal[flagged], g)]
        # each fault's share of the gap: the part its photos were to cover, counted once where
        # their footprints overlap; the rest had no photo (missing)
        share: dict[Fault, float] = {}
        for fault in ONE_BY_ONE:
            mine = [nominal[i] for i in near if fault in flags[i]]
            if mine:
                share[fault] = shapely.union_all(mine).intersection(g).area / g.area
        covered = shapely.union_all(list(nominal[near])).intersection(g).area / g.area if len(near) else 0.0
        share[Fault(0)] = 1.0 - covered
        causes = Fault(0)
        for fault, s in share.items():
            if fault and s >= 0.5:
                causes |= fault
        order = tuple(sorted(((f, round(v, 3)) for f, v in share.items() if v > 0), key=lambda fv: -fv[1]))
        gaps.append(Gap(g, causes, order))
    return tuple(gaps)


def planned_vs_taken(
    result: CheckResult, x: npt.ArrayLike, y: npt.ArrayLike, strip: npt.ArrayLike, base_m: float
) -> list[tuple[int, int, int]]:
    """Per planned strip: (strip, stations planned, stations with a photo taken within half a
    base of them), from a plan's stations (UTM x, y and strip)."""
    x, y, strip = (np.asarray(v) for v in (x, y, strip))
    tree = shapely.STRtree(shapely.points(result.x, result.y))
    _, dist = tree.query_nearest(shapely.points(x, y), return_distance=True, all_matches=False)
    taken = dist <= base_m / 2
    return [(int(s), int(np.sum(strip == s)), int(np.sum(taken & (strip == s)))) for s in np.unique(strip)]


def reflight_area(result: CheckResult, area: SurveyArea) -> SurveyArea | None:
    """The gaps as a survey area of their own (in the area's UTM zone), for a plan that flies
    them alone; None when there is no gap."""
    from shapely.geometry import MultiPolygon

    from ..area import SurveyArea

    polys = [p for g in result.gaps for p in getattr(g.polygon, "geoms", [g.polygon]) if p.geom_type == "Polygon"]
    if not polys:
        return None
    wgs = shapely.transform(MultiPolygon(polys), lambda xy: np.column_stack(area.lonlat(xy[:, 0], xy[:, 1])))
    return SurveyArea.from_geometry(
        wgs, name=f"{area.name}_reflight", source="the check's gaps", utm_epsg=area.utm_epsg
    )
