"""Direct georeferencing budget: how good GNSS/IMU data must be to skip ground control.

Wade (2014) section 2.4: the camera's exterior orientation measured in flight (GNSS
position, IMU attitude) replaces ground control points when it is good enough. Each error
source is carried to the ground as a standard deviation (metres):

- position: the GNSS sigma, horizontal and vertical, 1:1 on the ground;
- tilt (roll/pitch): the ray leaves nadir by sigma, so the ground point moves D*tan(sigma);
- yaw: a rotation about the vertical moves the image corner by r*tan(sigma), r the
  ground distance from nadir to the footprint's corner (half its diagonal);
- synchronisation: the position is taken dt after the exposure, v*dt along track
  (0.1 s at 5 m/s puts the station 0.5 m off, section 2.4.2);
- vertically, a tilted bundle also tilts the model: the footprint's corner is r*tan(sigma)
  too high or too low.

The terms are independent and add in quadrature. The inverse splits what the target
leaves after the GNSS term equally among tilt, yaw and synchronisation.

The lever arm (eqs. 4, 5): the camera's perspective centre x0 = xa - R*e, with xa the
antenna's position, e the vector from the camera to the antenna in the body frame
(x forward, y right, z down) and R the body-to-local-level (north, east, down) rotation
R = Rz(yaw) @ Ry(pitch) @ Rx(roll): roll about x first, then pitch about y, then yaw about z
(the aerospace z-y-x sequence).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .errors import InputError


@dataclass(frozen=True)
class GeorefBudget:
    position_h_m: float
    position_v_m: float
    tilt_m: float
    yaw_m: float
    sync_m: float
    tilt_v_m: float
    horizontal_m: float
    vertical_m: float
    corner_distance_m: float | None

    @property
    def position_m(self) -> float:
        """The horizontal GNSS term (the JSON key ``position_m``)."""
        return self.position_h_m

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["position_m"] = self.position_m
        return d


def _check(name: str, value: float, allow_zero: bool = True) -> float:
    if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise InputError(f"{name} must be a number {bound}, got {value!r}")
    return float(value)


def budget(
    height_m: float,
    speed_ms: float,
    gnss_h_m: float,
    gnss_v_m: float,
    roll_pitch_deg: float,
    yaw_deg: float,
    sync_s: float,
    corner_distance_m: float | None = None,
) -> GeorefBudget:
    """The ground error of each term and combined (standard deviations in metres).

    ``corner_distance_m`` is the ground distance from nadir to the footprint's corner;
    without it the yaw and vertical tilt terms cannot be computed, so a non-zero yaw sigma
    needs it.
    """
    height_m = _check("flying height", height_m, allow_zero=False)
    speed_ms = _check("speed", speed_ms)
    gnss_h_m = _check("GNSS horizontal sigma", gnss_h_m)
    gnss_v_m = _check("GNSS vertical sigma", gnss_v_m)
    rp = math.radians(_check("roll/pitch sigma", roll_pitch_deg))
    yw = math.radians(_check("yaw sigma", yaw_deg))
    sync_s = _check("synchronisation error", sync_s)
    if rp >= math.pi / 2 or yw >= math.pi / 2:
        raise InputError("attitude sigmas must be below 90 degrees")
    if corner_distance_m is None and yaw_deg > 0:
        raise InputError("the yaw term needs the footprint: give ⟦camera⟧ (and ⟦focal_mm⟧)")
    r = corner_distance_m or 0.0
    tilt = height_m * math.tan(rp)
    yaw = r * math.tan(yw)
    sync = speed_ms * sync_s
    tilt_v = r * math.tan(rp)
    horizontal = math.sqrt(gnss_h_m**2 + tilt**2 + yaw**2 + sync**2)
    vertical = math.sqrt(gnss_v_m**2 + tilt_v**2)
    return GeorefBudget(
        position_h_m=gnss_h_m,
        position_v_m=gnss_v_m,
        tilt_m=tilt,
        yaw_m=yaw,
        sync_m=sync,
        tilt_v_m=tilt_v,
        horizontal_m=horizontal,
        vertical_m=vertical,
        corner_distance_m=corner_distance_m,
    )


@dataclass(frozen=True)
class GeorefRequirement:
    """What the attitude and timing must reach for a target horizontal accuracy."""

    target_m: float
    share_m: float
    roll_pitch_deg: float
    yaw_deg: float | None
    sync_ms: float | None

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def requirement(
    target_m: float, height_m: float, speed_ms: float, gnss_h_m: float, corner_distance_m: float | None = None
) -> GeorefRequirement:
    """Inverse budget: the attitude and sync accuracy that meet ``target_m`` horizontally.

    What the target leaves after the GNSS term is split equally among tilt, yaw and sync
    (each gets remaining/sqrt(3)); without a footprint the yaw term is left out and the
    split is between tilt and sync.
    """
    target_m = _check("target accuracy", target_m, allow_zero=False)
    height_m = _check("flying height", height_m, allow_zero=False)
    speed_ms = _check("speed", speed_ms)
    gnss_h_m = _check("GNSS horizontal sigma", gnss_h_m)
    if gnss_h_m >= target_m:
        raise InputError(
            f"the GNSS alone ({gnss_h_m:g} m) uses up the target ({target_m:g} m): "
            "use RTK/PPK positioning or ground control"
        )
    remaining = math.sqrt(target_m**2 - gnss_h_m**2)
    terms = 3 if corner_distance_m else 2
    share = remaining / math.sqrt(terms)
    return GeorefRequirement(
        target_m=target_m,
        share_m=share,
        roll_pitch_deg=math.degrees(math.atan(share / height_m)),
        yaw_deg=math.degrees(math.atan(share / corner_distance_m)) if corner_distance_m else None,
        sync_ms=share / speed_ms * 1000.0 if speed_ms > 0 else None,
    )


def rotation_body_to_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """R = Rz(yaw) @ Ry(pitch) @ Rx(roll), body (forward, right, down) to north-east-down."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    r: np.ndarray = rz @ ry @ rx
    return r


def camera_centre_from_antenna(
    antenna_ned: np.ndarray | list[float],
    lever_arm_body: np.ndarray | list[float],
    roll_deg: float = 0.0,
    pitch_deg: float = 0.0,
    yaw_deg: float = 0.0,
) -> np.ndarray:
    """Lever-arm correction x0 = xa - R*e (eqs. 4, 5), all in metres, NED axes.

    ``antenna_ned`` may be one position (3,) or many (n, 3) with one attitude.
    """
    r = rotation_body_to_ned(math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg))
    centre: np.ndarray = np.asarray(antenna_ned, dtype=float) - r @ np.asarray(lever_arm_body, dtype=float)
    return centre
