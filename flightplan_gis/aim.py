"""Where a camera looks: its attitude, the rays through its image's border, and where they
meet the ground.

The rotation is intrinsic z-x-y from a camera looking horizontally north with the image's
width to the east: first the yaw about the vertical (clockwise from north), then the pitch
about the camera's right axis (-90 looks straight down), then the roll about its optical
axis (positive: the image's right side down). East, north and up are the UTM grid's axes
where the rays are cast (a yaw from grid north).

An :class:`Aim` is the attitude and the half-angles of one camera or of many (arrays of one
value a photo). The photo check casts the photos' aims, the planner its stations' nadir
aims (:meth:`Aim.nadir`), both onto level ground (:func:`footprints`) or onto a DEM
(:func:`.terrain.ray_footprints`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import InputError

if TYPE_CHECKING:
    import numpy.typing as npt


@dataclass(frozen=True)
class Aim:
    """The attitude (degrees, this module's convention) and the half-angles of each image:
    ``tan_width``/``tan_height`` are half the image's width/height over the focal length.
    Each value is one for every image, or an array of one a photo."""

    yaw_deg: npt.ArrayLike
    pitch_deg: npt.ArrayLike
    roll_deg: npt.ArrayLike
    tan_width: npt.ArrayLike
    tan_height: npt.ArrayLike

    @classmethod
    def nadir(cls, heading_deg: npt.ArrayLike, tan_along: float, tan_across: float) -> Aim:
        """A camera looking straight down with its image's top to ``heading_deg`` (grid), the
        image's height along that heading: the planner's stations."""
        return cls(heading_deg, -90.0, 0.0, tan_across, tan_along)

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:func:`camera_axes` of this aim."""
        return camera_axes(self.yaw_deg, self.pitch_deg, self.roll_deg)

    def border(self, edge: int = 9) -> np.ndarray:
        """Rays (east, north, up; not unit length) from each camera through its image border,
        whether or not they reach the ground: shape (n, 4 * (edge - 1), 3), the corners and
        ``edge - 2`` points between them on every side (``edge=2``: the corners alone)."""
        fwd, right, up = (np.atleast_2d(a) for a in self.axes())
        t = np.linspace(-1.0, 1.0, edge)[:-1]
        one = np.ones(edge - 1)
        # the half-angles' tangents: one for every image, or one each (an image cropped from the sensor)
        tw = np.atleast_1d(np.asarray(self.tan_width, dtype=float))[:, None]
        th = np.atleast_1d(np.asarray(self.tan_height, dtype=float))[:, None]
        u = np.concatenate([t, one, -t, -one])[None, :] * tw
        v = np.concatenate([-one, t, one, -t])[None, :] * th
        out: np.ndarray = fwd[:, None, :] + u[:, :, None] * right[:, None, :] + v[:, :, None] * up[:, None, :]
        return out

    def rays(self, edge: int = 9, centre: bool = False) -> np.ndarray:
        """The rays of :meth:`border` (and, with ``centre``, the optical axis after them). An
        InputError when part of an image sees the sky."""
        rays = self.border(edge)
        if np.any(sees_sky(rays)):
            raise InputError("part of the image sees the horizon: the camera is tilted too far for a ground footprint")
        if centre:
            rays = np.concatenate([rays, np.atleast_2d(self.axes()[0])[:, None, :]], axis=1)
        return rays

    def descent(self, scale: float = 1.0, edge: int = 9, centre: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Per ray of :meth:`rays`, how far east and north (grid metres) it moves for every
        metre it descends: ``scale`` the grid's scale factor (grid over ground metres)."""
        rays = self.rays(edge, centre)
        down = -rays[..., 2]
        return rays[..., 0] / down * scale, rays[..., 1] / down * scale


def sees_sky(rays: np.ndarray) -> np.ndarray:
    """Per image: part of its border looks at or above the horizon (no ground footprint)."""
    sky: np.ndarray = np.any(rays[..., 2] >= -1e-9, axis=-1)
    return sky


def footprints(x: npt.ArrayLike, y: npt.ArrayLike, height_m: npt.ArrayLike, aim: Aim, edge: int = 9) -> np.ndarray:
    """The ground points (east, north) each image's border sees from cameras ``height_m``
    above a horizontal ground at (x, y): shape (n, 4 * (edge - 1), 2)."""
    x, y, h = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, height_m))
    dx, dy = aim.descent(edge=edge)
    out: np.ndarray = np.stack([x[:, None] + h[:, None] * dx, y[:, None] + h[:, None] * dy], axis=-1)
    return out


def footprint(x: float, y: float, height_m: float, aim: Aim, edge: int = 9) -> np.ndarray:
    """One image's ground border, shape (4 * (edge - 1), 2): see :func:`footprints`."""
    one: np.ndarray = footprints(x, y, height_m, aim, edge)[0]
    return one


def from_body_attitude(
    yaw_deg: npt.ArrayLike, pitch_deg: npt.ArrayLike, roll_deg: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A camera fixed looking down with its image's top toward the nose, on a body at the
    aircraft angles (yaw clockwise from north, pitch nose-up, roll right side down; applied
    yaw, pitch, roll): its (yaw, pitch, roll) in this module's convention, where -90 pitch
    looks straight down. Vectorised. Nose-up pitch turns the view forward, toward the image's
    top; a roll to the right turns it to the image's left."""
    y, p, r = (np.radians(np.asarray(v, dtype=float)) for v in (yaw_deg, pitch_deg, roll_deg))
    cy, sy, cp, sp, cr, sr = np.cos(y), np.sin(y), np.cos(p), np.sin(p), np.cos(r), np.sin(r)
    # the body's axes (nose, right, down) in north-east-down: the columns of Rz(y) Ry(p) Rx(r)
    nose = np.stack([cy * cp, sy * cp, -sp], axis=-1)
    down = np.stack([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr], axis=-1)
    enu = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # NED to ENU
    fwd, up = down @ enu.T, nose @ enu.T  # the optical axis, the image's up
    pitch = np.degrees(np.arcsin(np.clip(fwd[..., 2], -1.0, 1.0)))
    level = np.hypot(fwd[..., 0], fwd[..., 1]) > 1e-9
    # straight down the yaw is where the image's top points, the roll nil
    yaw = np.degrees(np.where(level, np.arctan2(fwd[..., 0], fwd[..., 1]), np.arctan2(up[..., 0], up[..., 1]))) % 360.0
    _, right0, up0 = camera_axes(yaw, pitch, np.zeros_like(yaw))
    roll = np.degrees(np.arctan2(np.sum(up * right0, axis=-1), np.sum(up * up0, axis=-1)))
    return yaw, pitch, roll


def camera_axes(
    yaw_deg: npt.ArrayLike, pitch_deg: npt.ArrayLike, roll_deg: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The camera's optical axis, image-right and image-up as east-north-up unit vectors
    (shape (3,) for scalars, (n, 3) for arrays of n photos), in the module's rotation order."""
    y, p, r = (np.radians(np.asarray(v, dtype=float)) for v in (yaw_deg, pitch_deg, roll_deg))
    zero = np.zeros_like(y + p + r)
    y, p, r = y + zero, p + zero, r + zero
    fwd = np.stack([np.sin(y) * np.cos(p), np.cos(y) * np.cos(p), np.sin(p)], axis=-1)
    right0 = np.stack([np.cos(y), -np.sin(y), zero], axis=-1)  # horizontal, right of the heading
    up0 = np.cross(right0, fwd)
    right = np.cos(r)[..., None] * right0 - np.sin(r)[..., None] * up0
    up = np.sin(r)[..., None] * right0 + np.cos(r)[..., None] * up0
    return fwd, right, up
