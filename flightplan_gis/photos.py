"""Photos as flown: where each was taken from and where it looked (issue #16, first part).

:func:`read_photo` reads a JPEG's (or TIFF's) EXIF with Pillow, from the file's header only,
and DJI's XMP with a hardened XML parser (defusedxml); DJI writes its XMP fields both as
attributes of ``rdf:Description`` and as elements, and both are read:

- position: EXIF GPS latitude and longitude;
- altitude: DJI ``RelativeAltitude`` (above the take-off point) and ``AbsoluteAltitude``,
  else the EXIF GPS altitude;
- attitude: DJI ``GimbalPitchDegree``/``GimbalRollDegree``/``GimbalYawDegree`` (and
  ``FlightYawDegree``), else nadir;
- time (``DateTimeOriginal``), exposure time, focal length, make and model.

:func:`footprint` projects the image's border onto a horizontal ground through the camera's
attitude. The rotation is intrinsic z-x-y from a camera looking horizontally north with the
image's width to the east: first the yaw about the vertical (clockwise from north), then
the pitch about the camera's right axis (-90 looks straight down), then the roll about its
optical axis (positive: the image's right side down).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np

from .errors import InputError

DJI_NS = "http://www.dji.com/drone-dji/1.0/"
#: XMP sits in the file's first segments: the first read takes this much, and reads on (to
#: HEADER_BYTES at most) only while an XMP packet has begun and not ended.
FIRST_BYTES = 64 * 1024
HEADER_BYTES = 512 * 1024


@dataclass(frozen=True)
class Photo:
    path: str
    lon: float
    lat: float
    gps_alt_m: float | None  # EXIF GPS altitude (above the ellipsoid or the geoid, as the receiver says)
    rel_alt_m: float | None  # DJI: above the take-off point
    abs_alt_m: float | None  # DJI: absolute altitude
    pitch_deg: float  # gimbal pitch: -90 straight down
    roll_deg: float
    yaw_deg: float | None  # the camera's heading from true north; None: not recorded
    flight_yaw_deg: float | None
    time: datetime | None
    exposure_s: float | None
    focal_mm: float | None
    make: str
    model: str
    #: the image as recorded, its long side over its short (4000 x 2250: 1.78); None: unknown
    aspect: float | None = None


def _ratio(v) -> float:
    """An EXIF rational as a float; a ValueError for one that is no number (0/0, 1/0)."""
    try:
        out = float(v)
    except TypeError:  # (numerator, denominator)
        den = float(v[1])
        if den == 0:
            raise ValueError(f"the rational {v[0]}/{v[1]} has a zero denominator") from None
        out = float(v[0]) / den
    if not math.isfinite(out):
        raise ValueError(f"{v!r} is not a finite number")
    return out


def _optional_ratio(ifd, tag: int) -> float | None:
    """An optional EXIF number (exposure, focal length): None when absent or unreadable."""
    if tag not in ifd:
        return None
    try:
        return _ratio(ifd[tag])
    except (ValueError, TypeError, IndexError):
        return None


#: below this many pixels on its long side an image is a thumbnail or a preview (a DNG's first
#: image), not the camera's frame: its aspect is not taken for the footprint's
FRAME_MIN_PX = 640


def _aspect(size) -> float | None:
    """The image's long side over its short one; None for a size that is no size, or a thumbnail's."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        return None
    if min(w, h) <= 0 or max(w, h) < FRAME_MIN_PX:
        return None
    return max(w, h) / min(w, h)


def _dms(values, ref: str) -> float:
    if not isinstance(values, (tuple, list)) or len(values) != 3:
        n = len(values) if isinstance(values, (tuple, list)) else 1
        raise ValueError(f"it has {n} value(s) where EXIF gives degrees, minutes and seconds")
    d, m, s = (_ratio(v) for v in values)
    deg = d + m / 60.0 + s / 3600.0
    return -deg if ref in ("S", "W") else deg


def _xmp_fields(head: bytes) -> dict:
    """DJI's XMP fields (attributes and elements) by local name."""
    m = re.search(rb"<x:xmpmeta.*?</x:xmpmeta>", head, flags=re.S)
    if not m:
        return {}
    from defusedxml import ElementTree as SafeET

    try:
        root = SafeET.fromstring(m.group(0))
    except Exception:
        return {}
    out = {}
    for el in root.iter():
        for key, value in el.attrib.items():
            if key.startswith("{" + DJI_NS + "}"):
                out[key.split("}", 1)[1]] = value
        if el.tag.startswith("{" + DJI_NS + "}") and el.text and el.text.strip():
            out[el.tag.split("}", 1)[1]] = el.text.strip()
    return out


def _float(fields: dict, key: str) -> float | None:
    try:
        return float(str(fields[key]).replace("+", ""))
    except (KeyError, ValueError):
        return None


def read_photo(path) -> Photo:
    """One photo's position, altitude, attitude and exposure; an InputError names a photo
    without a GPS position."""
    from .errors import require

    require("PIL", "photos", "the photo check")
    from PIL import Image

    path = Path(path)
    with open(path, "rb") as fh:
        head = fh.read(FIRST_BYTES)
        if b"<x:xmpmeta" in head and b"</x:xmpmeta>" not in head:
            head += fh.read(HEADER_BYTES - FIRST_BYTES)
    try:
        with Image.open(path) as im:  # reads the header, not the pixels
            exif = im.getexif()
            gps = exif.get_ifd(0x8825)
            sub = exif.get_ifd(0x8769)
            # a TIFF's XMP is its tag 700, which may lie anywhere in the file: DJI's P4
            # Multispectral and XT2 TIFFs put it after the pixels, megabytes in
            packet = im.tag_v2.get(700) if hasattr(im, "tag_v2") else None
            size = (sub.get(0xA002), sub.get(0xA003)) if 0xA002 in sub and 0xA003 in sub else im.size
    except Exception as exc:
        raise InputError(f"{path.name}: not a readable image ({exc})") from None
    if isinstance(packet, (bytes, bytearray)) and b"<x:xmpmeta" in packet:
        head = bytes(packet)
    elif isinstance(packet, str) and "<x:xmpmeta" in packet:
        head = packet.encode("utf-8")
    if 2 not in gps or 4 not in gps:
        raise InputError(f"{path.name}: no GPS position in its EXIF")
    try:
        lat, lon = _dms(gps[2], str(gps.get(1, "N")).strip("\x00 ")), _dms(gps[4], str(gps.get(3, "E")).strip("\x00 "))
    except (ValueError, TypeError, IndexError) as exc:
        raise InputError(f"{path.name}: its EXIF GPS position cannot be read: {exc}") from None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 360.0):
        raise InputError(f"{path.name}: its EXIF GPS position ({lat:g}, {lon:g}) is off the globe")
    if str(gps.get(9, "A")).strip("\x00 ").upper() == "V":
        raise InputError(f"{path.name}: its GPS status is void (no fix when it was taken)")
    if lat == 0.0 and lon == 0.0:
        raise InputError(f"{path.name}: its GPS position is 0, 0 (a receiver without a fix writes that)")
    gps_alt = _optional_ratio(gps, 6)
    if gps_alt is not None and gps.get(5, 0) in (1, b"\x01"):
        gps_alt = -gps_alt
    x = _xmp_fields(head)
    when = sub.get(0x9003) or exif.get(0x0132)
    try:
        time = datetime.strptime(str(when).strip("\x00 "), "%Y:%m:%d %H:%M:%S") if when else None
    except ValueError:
        time = None
    pitch = _float(x, "GimbalPitchDegree")
    return Photo(
        path=str(path),
        lon=lon,
        lat=lat,
        gps_alt_m=gps_alt,
        rel_alt_m=_float(x, "RelativeAltitude"),
        abs_alt_m=_float(x, "AbsoluteAltitude"),
        pitch_deg=-90.0 if pitch is None else pitch,
        roll_deg=_float(x, "GimbalRollDegree") or 0.0,
        yaw_deg=_float(x, "GimbalYawDegree"),
        flight_yaw_deg=_float(x, "FlightYawDegree"),
        time=time,
        exposure_s=_optional_ratio(sub, 0x829A),
        focal_mm=_optional_ratio(sub, 0x920A),
        make=str(exif.get(0x010F, "")).strip("\x00 "),
        model=str(exif.get(0x0110, "")).strip("\x00 "),
        aspect=_aspect(size),
    )


def camera_axes(yaw_deg, pitch_deg, roll_deg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def image_rays(
    yaw_deg, pitch_deg, roll_deg, tan_width: float | np.ndarray, tan_height: float | np.ndarray, edge: int = 9
) -> np.ndarray:
    """Rays (east, north, up; not unit length) from each camera through its image border:
    shape (n, 4 * (edge - 1), 3), the corners and ``edge - 2`` points between them on every
    side; ``tan_width``/``tan_height`` are half the sensor's width/height over the focal
    length. An InputError when part of an image sees the sky."""
    rays = border_rays(yaw_deg, pitch_deg, roll_deg, tan_width, tan_height, edge)
    if np.any(sees_sky(rays)):
        raise InputError("part of the image sees the horizon: the camera is tilted too far for a ground footprint")
    return rays


def border_rays(
    yaw_deg, pitch_deg, roll_deg, tan_width: float | np.ndarray, tan_height: float | np.ndarray, edge: int = 9
) -> np.ndarray:
    """The rays of :func:`image_rays`, whether or not they reach the ground (``edge=2``: the
    corners alone)."""
    fwd, right, up = (np.atleast_2d(a) for a in camera_axes(yaw_deg, pitch_deg, roll_deg))
    t = np.linspace(-1.0, 1.0, edge)[:-1]
    one = np.ones(edge - 1)
    # the half-angles' tangents: one for every image, or one each (an image cropped from the sensor)
    tw = np.atleast_1d(np.asarray(tan_width, dtype=float))[:, None]
    th = np.atleast_1d(np.asarray(tan_height, dtype=float))[:, None]
    u = np.concatenate([t, one, -t, -one])[None, :] * tw
    v = np.concatenate([-one, t, one, -t])[None, :] * th
    return fwd[:, None, :] + u[:, :, None] * right[:, None, :] + v[:, :, None] * up[:, None, :]


def recorded_tangents(photos, tan_width: float, tan_height: float) -> tuple[np.ndarray, np.ndarray]:
    """Each photo's half-angle tangents as the image was recorded: an image of another aspect
    than the sensor's (16:9 on a 4:3 sensor, 4:3 on a 3:2 one) is a centred crop that keeps
    the sensor's width or its height, whichever the aspect allows; unknown: the full sensor."""
    sensor = tan_width / tan_height
    aspect = np.array([p.aspect if p.aspect else sensor for p in photos], dtype=float)
    wider = aspect >= sensor
    tw = np.where(wider, tan_width, tan_height * aspect)
    th = np.where(wider, tan_width / aspect, tan_height)
    return tw, th


def sees_sky(rays: np.ndarray) -> np.ndarray:
    """Per image: part of its border looks at or above the horizon (no ground footprint)."""
    return np.any(rays[..., 2] >= -1e-9, axis=-1)


def screen(photos, tan_width: float, tan_height: float) -> tuple[list[Photo], list[tuple[str, str]]]:
    """The photos a check can use, and the others with why, each by its file name: a copy of
    another photo (the same time, position and heights: ``DJI_0001 (1).JPG``), one taken at or
    below the take-off point (a RelativeAltitude of zero or less: on the ground, or a sign
    error), and one whose image sees the horizon (a gimbal-level test shot). Vectorised."""
    keep = np.ones(len(photos), dtype=bool)
    why: dict[int, str] = {}
    seen: dict[tuple, int] = {}
    for i, p in enumerate(photos):
        if p.time is not None:
            key = (p.time, round(p.lat, 8), round(p.lon, 8), p.rel_alt_m, p.abs_alt_m, p.gps_alt_m)
            if key in seen:
                why[i] = f"a copy of {Path(photos[seen[key]].path).name} (the same time, position and height)"
                continue
            seen[key] = i
        if p.rel_alt_m is not None and p.rel_alt_m <= 0:
            why[i] = f"taken at or below the take-off point (RelativeAltitude {p.rel_alt_m:+.1f} m)"
    if photos:
        yaw = [p.yaw_deg or 0.0 for p in photos]  # the yaw does not tilt a ray up or down
        rays = border_rays(yaw, [p.pitch_deg for p in photos], [p.roll_deg for p in photos], tan_width, tan_height, 2)
        for i in np.flatnonzero(sees_sky(rays)).tolist():
            why.setdefault(i, f"its image sees the horizon (gimbal pitch {photos[i].pitch_deg:.0f} deg): no footprint")
    keep[list(why)] = False
    dropped = [(Path(photos[i].path).name, why[i]) for i in sorted(why)]
    return [p for p, k in zip(photos, keep) if k], dropped


def footprints(
    x,
    y,
    height_m,
    yaw_deg,
    pitch_deg,
    roll_deg,
    tan_width: float | np.ndarray,
    tan_height: float | np.ndarray,
    edge: int = 9,
) -> np.ndarray:
    """The ground points (east, north) each image's border sees from cameras ``height_m``
    above a horizontal ground at (x, y): shape (n, 4 * (edge - 1), 2); see ``image_rays``."""
    x, y, h = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, height_m))
    rays = image_rays(yaw_deg, pitch_deg, roll_deg, tan_width, tan_height, edge)
    s = h[:, None] / -rays[..., 2]
    return np.stack([x[:, None] + s * rays[..., 0], y[:, None] + s * rays[..., 1]], axis=-1)


def footprint(
    x: float,
    y: float,
    height_m: float,
    yaw_deg: float,
    pitch_deg: float,
    roll_deg: float,
    tan_width: float,
    tan_height: float,
    edge: int = 9,
) -> np.ndarray:
    """One image's ground border, shape (4 * (edge - 1), 2): see ``footprints``."""
    return footprints(x, y, height_m, yaw_deg, pitch_deg, roll_deg, tan_width, tan_height, edge)[0]


#: The files a photo folder is searched for (any case).
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".tif", ".tiff", ".dng")


def read_photos(folder) -> tuple[list[Photo], list[tuple[str, str]]]:
    """Every photo in ``folder`` (not its subfolders) and the files skipped, each with why
    (no GPS position, not a readable image). An InputError when the folder has no photo
    that can be checked."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a folder of photos; give the folder the flight's photos were copied to")
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in PHOTO_SUFFIXES)
    if not files:
        raise InputError(
            f"{folder} has no photos ({', '.join(PHOTO_SUFFIXES)}); give the folder of the flight's photos"
        )
    photos, skipped = [], []
    for f in files:
        try:
            photos.append(read_photo(f))
        except InputError as exc:
            skipped.append((f.name, str(exc).split(": ", 1)[-1]))
    if not photos:
        why = sorted({w for _, w in skipped})
        raise InputError(f"none of the {len(files)} photos in {folder} can be checked: {'; '.join(why)}")
    return photos, skipped
