"""The photos as flown: the track and its strips (a new strip where it turns by more than
30 degrees), each photo's attitude, speed and footprint, and the camera that took them."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import shapely

from ..aim import Aim
from ..choices import LongSide
from ..errors import InputError
from ..heights import Heights

if TYPE_CHECKING:
    from ..area import SurveyArea
    from ..camera import Camera, CameraDatabase
    from ..photos import Photo
    from ..terrain import Dem


TURN_DEG = 30.0  # a new strip where the track turns more


def _legs(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each leg's grid direction (deg) and length, from photo i to photo i + 1."""
    dx, dy = np.diff(x), np.diff(y)
    return np.degrees(np.arctan2(dx, dy)) % 360.0, np.hypot(dx, dy)


def _track_heading(x: np.ndarray, y: np.ndarray) -> np.ndarray:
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


def _turned(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    turned: np.ndarray = np.abs((a - b + 180.0) % 360.0 - 180.0) > TURN_DEG
    return turned


#: With whole-second photo times a strip's speed is its length over its duration, judged
#: only over this long a strip (s): the times' rounding is then a few per cent at most.
COARSE_STRIP_S = 10.0


def coarse_times(photos: Iterable[Photo]) -> bool:
    """Whether the photos' times are whole seconds (no SubSecTimeOriginal): too coarse for
    the speed between two photos taken a second or two apart."""
    times = [p.time for p in photos if p.time is not None]
    return bool(times) and all(t.microsecond == 0 for t in times)


def speeds(
    x: np.ndarray, y: np.ndarray, photos: Sequence[Photo], strip: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Ground speed at each photo (grid m/s) and whether it was judged: the aircraft's own
    record where it wrote one (DJI's FlightXSpeed/YSpeed); else from the times, the slower
    of its two legs; with whole-second times (:func:`coarse_times`), its strip's length over
    its duration, not judged on a strip shorter than ``COARSE_STRIP_S``. 0 without times."""
    times = np.array([p.time.timestamp() if p.time else np.nan for p in photos])
    d = np.hypot(np.diff(x), np.diff(y))
    dt = np.diff(times)
    leg = np.where(dt > 0, d / np.where(dt > 0, dt, 1), np.nan)
    before = np.concatenate([[np.nan], leg])
    after = np.concatenate([leg, [np.nan]])
    with np.errstate(invalid="ignore"):
        v = np.fmin(before, after)
    judged = np.isfinite(times)
    if strip is not None and coarse_times(photos):
        v = np.full(len(photos), np.nan)
        for s in np.unique(strip):
            k = np.flatnonzero(strip == s)
            span = np.nanmax(times[k]) - np.nanmin(times[k]) if np.isfinite(times[k]).any() else 0.0
            if len(k) > 1 and span >= COARSE_STRIP_S:
                v[k] = float(np.sum(np.hypot(np.diff(x[k]), np.diff(y[k])))) / span
        judged = np.isfinite(v)
    own = np.array([np.nan if p.speed_ms is None else p.speed_ms for p in photos], dtype=float)
    recorded = np.isfinite(own)
    v = np.where(recorded, own, v)
    return np.nan_to_num(v, nan=0.0), judged | recorded


def strips_of(x: np.ndarray, y: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Strip numbers in flight order: a new strip where the leg between two photos leaves the
    heading of either (the turn between two strips)."""
    if len(x) < 2:
        return np.ones(len(x), dtype=int)
    ang, _ = _legs(x, y)
    new = _turned(ang, heading[:-1]) | _turned(ang, heading[1:])
    return np.concatenate([[1], 1 + np.cumsum(new)]).astype(int)


def camera_of(db: CameraDatabase, photos: Iterable[Photo], hint: str = "⟦camera⟧") -> Camera:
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
            f"the photos come from {len(cams)} cameras ({', '.join(sorted(c.name for c in cams if c is not None))}); "
            "check each camera's photos in a folder of their own"
        )
    cam = cams.pop()
    assert cam is not None  # refused above
    return cam


def focal_of(camera: Camera, photos: Iterable[Photo]) -> float:
    """The lens: the photos' EXIF focal length (their median), unless the camera has one
    fixed lens that the EXIF does not match within 5 % (then the database's)."""
    exif = [p.focal_mm for p in photos if p.focal_mm]
    focal = float(np.median(exif)) if exif else None
    if focal is not None and len(camera.focal_mm) == 1 and abs(focal - camera.focal_mm[0]) > 0.05 * camera.focal_mm[0]:
        focal = None
    return camera.resolve_focal(focal)


#: Image sizes within this share of the camera's are the camera's (a few rows of a DNG).
SIZE_TOLERANCE = 0.02


def _median(values: Iterable[float | None]) -> float | None:
    v = [x for x in values if x]
    return float(np.median(v)) if v else None


def as_taken(
    db: CameraDatabase, photos: Sequence[Photo], camera: Camera, focal_mm: float, given_by: str = "the plan"
) -> tuple[Camera, float, tuple[str, ...]]:
    """The camera, lens and frame the photos were taken with, against ``camera`` and
    ``focal_mm`` (the plan's): the photos' own where their EXIF says otherwise, each change
    said in a note. A camera the EXIF names; a lens the EXIF focal length gives (a fixed
    lens kept); an image of another size than the camera's: a crop of the sensor where it
    keeps the long side (16:9 photos on a 4:3 sensor), else another camera of the same EXIF
    model with that size (the Sequoia's RGB and its bands), else the sensor the EXIF 35 mm
    equivalent gives. Returns ``(camera, focal_mm, notes)``."""
    notes: list[str] = []
    seen = {(p.make, p.model) for p in photos}
    named = {db.identify(make, model) for make, model in seen}
    if len(named) == 1 and None not in named:
        own = named.pop()
        assert own is not None  # None is not among them
        if own.name != camera.name:
            notes.append(
                f"the photos were taken with a {own.name} (EXIF model {', '.join(sorted(m for _, m in seen))}), "
                f"not {given_by}'s {camera.name}: checked with the photos' camera"
            )
            camera, focal_mm = own, float(own.focal_mm[0]) if own.fixed_lens else focal_mm
    exif = _median(p.focal_mm for p in photos)
    fixed_other = camera.fixed_lens and exif is not None and abs(exif - camera.focal_mm[0]) > 0.05 * camera.focal_mm[0]
    if exif is not None and abs(exif - focal_mm) > 0.05 * focal_mm and not fixed_other:
        notes.append(f"the photos' lens is {exif:g} mm (EXIF), not {given_by}'s {focal_mm:g} mm: checked with theirs")
        focal_mm = exif
    camera, focal_mm, said = _frame(db, photos, camera, focal_mm, {m.casefold() for _, m in seen})
    return camera, focal_mm, tuple(notes + said)


def _frame(
    db: CameraDatabase, photos: Sequence[Photo], camera: Camera, focal_mm: float, models: set[str]
) -> tuple[Camera, float, list[str]]:
    """The camera whose frame the photos' image size is (see :func:`as_taken`)."""
    import dataclasses

    sized = [(p.width_px, p.height_px) for p in photos if p.width_px and p.height_px]
    if not sized:
        return camera, focal_mm, []
    w = float(np.median([max(pw, ph) for pw, ph in sized]))
    h = float(np.median([min(pw, ph) for pw, ph in sized]))
    cw, ch = camera.image_width_px, camera.image_height_px
    same_long = abs(w / cw - 1.0) <= SIZE_TOLERANCE
    if same_long and abs(h / ch - 1.0) <= SIZE_TOLERANCE:
        return camera, focal_mm, []
    size = f"{int(w)} x {int(h)} px"
    if same_long and h < ch:  # a crop of the sensor's height: 16:9 on 4:3, or 3:2
        frame = dataclasses.replace(
            camera,
            name=f"{camera.name} ({int(w)}x{int(h)})",
            sensor_height_mm=camera.sensor_width_mm * h / w,
            image_height_px=int(h),
        )
        return (
            frame,
            focal_mm,
            [f"the photos are {size}, a crop of the {camera.name}'s {cw} x {ch}: checked as recorded"],
        )
    for other in db:
        same = (
            abs(other.image_width_px / w - 1.0) <= SIZE_TOLERANCE
            and abs(other.image_height_px / h - 1.0) <= SIZE_TOLERANCE
        )
        if same and {m.casefold() for m in other.exif_model} & models:
            f = float(other.focal_mm[0]) if other.fixed_lens else focal_mm
            return other, f, [f"the photos are {size}: those of the {other.name}, not the {camera.name}"]
    exif, f35 = _median(p.focal_mm for p in photos), _median(p.focal35_mm for p in photos)
    if f35 is None or exif is None:
        raise InputError(
            f"the photos are {size}, not the {camera.name}'s {cw} x {ch}, and their EXIF gives no 35 mm "
            "equivalent to tell the sensor: give the camera they were taken with (⟦camera⟧, or a camera file)"
        )
    from ..camera import FULL_FRAME_DIAGONAL_MM

    k = FULL_FRAME_DIAGONAL_MM * exif / f35 / float(np.hypot(w, h))  # mm a pixel
    frame = dataclasses.replace(
        camera,
        name=f"{camera.name} as recorded ({int(w)}x{int(h)})",
        sensor_width_mm=w * k,
        sensor_height_mm=h * k,
        image_width_px=int(w),
        image_height_px=int(h),
        focal_mm=(exif,),
    )
    return (
        frame,
        exif,
        [
            f"the photos are {size} at {exif:g} mm ({f35:g} mm equivalent), not the {camera.name}'s {cw} x {ch}: "
            f"checked with the sensor their EXIF gives ({w * k:.2f} x {h * k:.2f} mm)"
        ],
    )


def attitudes(
    photos: Sequence[Photo], x: np.ndarray, y: np.ndarray, convergence_deg: float, long_side: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The track's grid heading at every photo (the strips are found from it), and each
    camera's grid yaw, pitch and roll: the gimbal's yaw, else the aircraft's (FlightYawDegree:
    a camera fixed to the body looks where the body does, turned as the plan turned it),
    else the track's heading turned as the plan turns the camera (a quarter turn when the
    sensor's long side lies along the strip)."""
    track = _track_heading(x, y)
    gimbal = np.array([np.nan if p.yaw_deg is None else p.yaw_deg for p in photos], dtype=float)
    body = np.array([np.nan if p.flight_yaw_deg is None else p.flight_yaw_deg for p in photos], dtype=float)
    turn = 90.0 if long_side == LongSide.ALONG else 0.0
    recorded = np.where(np.isnan(gimbal), body, gimbal)
    yaw = np.where(np.isnan(recorded), (track + turn) % 360.0, (recorded - convergence_deg) % 360.0)
    pitch = np.array([p.pitch_deg for p in photos], dtype=float)
    roll = np.array([p.roll_deg for p in photos], dtype=float)
    return track, yaw, pitch, roll


def project(
    area: SurveyArea, x: np.ndarray, y: np.ndarray, aim: Aim, dem: Dem | None, heights: Heights
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Footprint polygons (UTM), each image centre's depth below the camera to the ground, and
    the cosine of its optical axis off nadir. Over a DEM, the rays from the camera's altitude
    meet the DEM; else the ground is level at the take-off point."""
    dx, dy = aim.descent(area.scale_factor, centre=True)  # the border, then the centre
    if heights.altitude is None:
        assert heights.above_home is not None
        t = np.broadcast_to(heights.above_home[:, None], dx.shape)
    else:
        from ..terrain import ray_depths

        assert dem is not None  # altitudes are the DEM's heights (photo_heights)
        t = ray_depths(dem, area.utm_epsg, x[:, None], y[:, None], heights.altitude[:, None], dx, dy)
    pts = np.stack([x[:, None] + dx[:, :-1] * t[:, :-1], y[:, None] + dy[:, :-1] * t[:, :-1]], axis=-1)
    return shapely.polygons(pts), t[:, -1], -np.atleast_2d(aim.axes()[0])[:, 2]
