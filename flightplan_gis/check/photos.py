"""The photos as flown: the track and its strips (a new strip where it turns by more than
30 degrees), each photo's attitude, speed and footprint, and the camera that took them."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import shapely

from ..aim import Aim
from ..choices import LongSide
from ..errors import InputError
from ..heights import Heights

if TYPE_CHECKING:
    pass


TURN_DEG = 30.0  # a new strip where the track turns more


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


def speeds(x, y, photos) -> np.ndarray:
    """Ground speed at each photo (grid m/s), the slower of its two legs; 0 without times."""
    times = np.array([p.time.timestamp() if p.time else np.nan for p in photos])
    d = np.hypot(np.diff(x), np.diff(y))
    dt = np.diff(times)
    leg = np.where(dt > 0, d / np.where(dt > 0, dt, 1), np.nan)
    before = np.concatenate([[np.nan], leg])
    after = np.concatenate([leg, [np.nan]])
    with np.errstate(invalid="ignore"):
        return np.nan_to_num(np.fmin(before, after), nan=0.0)


def strips_of(x, y, heading) -> np.ndarray:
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


def attitudes(photos, x, y, convergence_deg, long_side: str):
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


def project(area, x, y, aim: Aim, dem, heights: Heights):
    """Footprint polygons (UTM), each image centre's depth below the camera to the ground, and
    the cosine of its optical axis off nadir. Over a DEM, the rays from the camera's altitude
    meet the DEM; else the ground is level at the take-off point."""
    dx, dy = aim.descent(area.scale_factor, centre=True)  # the border, then the centre
    if heights.altitude is None:
        assert heights.above_home is not None
        t = np.broadcast_to(heights.above_home[:, None], dx.shape)
    else:
        from ..terrain import ray_depths

        t = ray_depths(dem, area.utm_epsg, x[:, None], y[:, None], heights.altitude[:, None], dx, dy)
    pts = np.stack([x[:, None] + dx[:, :-1] * t[:, :-1], y[:, None] + dy[:, :-1] * t[:, :-1]], axis=-1)
    return shapely.polygons(pts), t[:, -1], -np.atleast_2d(aim.axes()[0])[:, 2]
