"""Photos as flown: where each was taken from and where it looked.

:func:`read_photo` reads a JPEG's (or TIFF's) EXIF with Pillow, from the file's header only
(a TIFF's XMP from its tag 700, wherever it lies), and the makers' XMP with a hardened XML
parser (defusedxml); fields are read as attributes of ``rdf:Description``, as elements, and
as the items of an ``rdf:Seq``:

- position: EXIF GPS latitude and longitude;
- altitude: DJI ``RelativeAltitude`` (above the take-off point) and ``AbsoluteAltitude``
  (above the WGS84 ellipsoid), and the EXIF GPS altitude: above the ellipsoid where DJI
  wrote it (it writes its AbsoluteAltitude there), else above sea level as EXIF defines it
  (``gps_alt_datum``; :mod:`.geoid` converts);
- attitude: DJI ``GimbalPitchDegree``/``GimbalRollDegree``/``GimbalYawDegree`` (and
  ``FlightYawDegree``); else the Pix4D camera namespace's ``Camera:Yaw``/``Pitch``/``Roll``
  that Parrot (Sequoia) and MicaSense write, the attitude of a camera looking down with its
  image's top forward (yaw clockwise from north, pitch nose-up, roll right side down; all
  zero: straight down, as orthority reads them with no offset where DJI's gimbal pitch
  needs +90), converted by :func:`from_body_attitude`; else nadir;
- the band and capture of a multispectral rig (``Camera:BandName``, ``MicaSense:CaptureId``,
  DJI's and the Sequoia's ``CaptureUUID``), for :func:`one_band_per_capture`;
- time (``DateTimeOriginal`` with ``SubSecTimeOriginal``), exposure time, focal length,
  make and model, and the image's size as recorded.

The attitude is in :mod:`.aim`'s convention, where the footprints are cast.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from .aim import Aim, from_body_attitude, sees_sky
from .errors import InputError

DJI_NS = "http://www.dji.com/drone-dji/1.0/"
#: the XMP namespaces read, by the prefix the fields are keyed with (DJI's fields bare); the
#: Pix4D camera namespace is written with and without its trailing slash
XMP_NAMESPACES = {
    DJI_NS: "",
    # DJI's older namespace (the Zenmuse XT S, early Phantoms): the same field names
    "http://www.dji.com": "",
    "http://www.dji.com/": "",
    "http://pix4d.com/camera/1.0/": "Camera:",
    "http://pix4d.com/camera/1.0": "Camera:",
    "http://pix4d.com/1.0": "Camera:",  # MicaSense's RedEdge-M
    "http://pix4d.com/1.0/": "Camera:",
    "http://micasense.com/MicaSense/1.0/": "MicaSense:",
}
#: senseFly (eBee) writes its own namespace, whose URI has varied: any URI naming senseFly
SENSEFLY = "senseFly:"
RDF_LI = "{http://www.w3.org/1999/02/22-rdf-syntax-ns#}li"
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
    #: the datum of ``gps_alt_m``: "ellipsoid" (WGS84) or "geoid" (sea level)
    gps_alt_datum: str = "geoid"
    #: a multispectral rig's band (``Camera:BandName``) and capture id; None: not one
    band: str | None = None
    capture: str | None = None
    #: where the attitude came from: "gimbal" (DJI), "camera" (Pix4D namespace), "body"
    #: (senseFly's aircraft attitude, its camera fixed), "none" (nadir assumed)
    attitude_from: str = "none"
    #: the image as recorded (pixels, as the EXIF gives them; None: unknown) and its EXIF
    #: 35 mm-equivalent focal length
    width_px: int | None = None
    height_px: int | None = None
    focal35_mm: float | None = None
    #: the photo's own ground speed (m/s) where the aircraft recorded it (DJI FlightXSpeed/YSpeed)
    speed_ms: float | None = None


def _ratio(v: Any) -> float:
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


def _optional_ratio(ifd: Mapping[int, Any], tag: int) -> float | None:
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


def _aspect(size: Iterable[Any]) -> float | None:
    """The image's long side over its short one; None for a size that is no size, or a thumbnail's."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        return None
    if min(w, h) <= 0 or max(w, h) < FRAME_MIN_PX:
        return None
    return max(w, h) / min(w, h)


def _dms(values: object, ref: str) -> float:
    if not isinstance(values, (tuple, list)) or len(values) != 3:
        n = len(values) if isinstance(values, (tuple, list)) else 1
        raise ValueError(f"it has {n} value(s) where EXIF gives degrees, minutes and seconds")
    d, m, s = (_ratio(v) for v in values)
    deg = d + m / 60.0 + s / 3600.0
    return -deg if ref in ("S", "W") else deg


def _xmp_fields(head: bytes) -> dict[str, str]:
    """The XMP fields of :data:`XMP_NAMESPACES` (attributes, elements, the items of an
    ``rdf:Seq``/``rdf:Bag`` joined by commas), keyed by prefix and local name (DJI's bare)."""
    # the packet in its x:xmpmeta wrapper, or bare (FLIR's Vue Pro writes an rdf:RDF alone)
    m = re.search(rb"<x:xmpmeta.*?</x:xmpmeta>", head, flags=re.S) or re.search(
        rb"<rdf:RDF.*?</rdf:RDF>", head, flags=re.S
    )
    if not m:
        return {}
    from defusedxml import ElementTree as SafeET

    if re.search(rb"<!(ENTITY|DOCTYPE)", head[: m.end()]):
        raise InputError("its XMP declares XML entities, which XMP never needs (not expanded, for safety)")
    try:
        root = SafeET.fromstring(m.group(0))
    except Exception:  # not well-formed (DJI's XT S declares its namespace twice): read leniently
        return _xmp_fields_leniently(m.group(0))

    def key(name: str) -> str | None:
        if not name.startswith("{"):
            return None
        ns, local = name[1:].split("}", 1)
        prefix = _prefix_of(ns)
        return None if prefix is None else prefix + local

    out: dict[str, str] = {}
    for el in root.iter():
        for name, value in el.attrib.items():
            k = key(name)
            if k is not None:
                out[k] = value
        k = key(el.tag)
        if k is None:
            continue
        if el.text and el.text.strip():
            out[k] = el.text.strip()
        else:
            items = [li.text.strip() for li in el.iter(RDF_LI) if li.text and li.text.strip()]
            if items:
                out[k] = ", ".join(items)
    return out


def _prefix_of(uri: str) -> str | None:
    prefix = XMP_NAMESPACES.get(uri)
    if prefix is None and "sensefly" in uri.lower():
        prefix = SENSEFLY
    return prefix


_XMLNS = re.compile(rb'xmlns:([\w.-]+)\s*=\s*"([^"]*)"')
_XMP_ATTR = re.compile(rb'([\w.-]+):([\w.-]+)\s*=\s*"([^"]*)"')
_XMP_ELEMENT = re.compile(rb"<([\w.-]+):([\w.-]+)>([^<]*)</\1:\2>")


def _xmp_fields_leniently(packet: bytes) -> dict[str, str]:
    """The fields of a packet an XML parser refuses (a namespace declared twice on one
    element): its ``prefix:Name="value"`` attributes and ``<prefix:Name>value</...>``
    elements, for the prefixes declared with a namespace of :data:`XMP_NAMESPACES`."""
    prefixes: dict[bytes, str] = {}
    for name, uri in _XMLNS.findall(packet):
        prefix = _prefix_of(uri.decode("utf-8", "replace"))
        if prefix is not None:
            prefixes[name] = prefix
    out: dict[str, str] = {}
    for rx in (_XMP_ATTR, _XMP_ELEMENT):
        for pre, local, value in rx.findall(packet):
            if pre in prefixes and value.strip():
                out[prefixes[pre] + local.decode("utf-8", "replace")] = value.decode("utf-8", "replace").strip()
    return out


def _float(fields: Mapping[str, str], key: str) -> float | None:
    """A field as a number: decimal (DJI writes "+1.00") or a rational ("0/100")."""
    text = str(fields.get(key, "")).replace("+", "").strip()
    try:
        if "/" in text:
            num, den = (float(v) for v in text.split("/", 1))
            return num / den if den else None
        return float(text)
    except ValueError:
        return None


def _gps(gps: Mapping[int, Any], name: str) -> tuple[float, float, float | None]:
    """The EXIF GPS latitude, longitude and altitude; an InputError for none, or one that
    cannot be a fix."""
    if 2 not in gps or 4 not in gps:
        raise InputError(f"{name}: no GPS position in its EXIF")
    try:
        lat, lon = _dms(gps[2], str(gps.get(1, "N")).strip("\x00 ")), _dms(gps[4], str(gps.get(3, "E")).strip("\x00 "))
    except (ValueError, TypeError, IndexError) as exc:
        raise InputError(f"{name}: its EXIF GPS position cannot be read: {exc}") from None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 360.0):
        raise InputError(f"{name}: its EXIF GPS position ({lat:g}, {lon:g}) is off the globe")
    if str(gps.get(9, "A")).strip("\x00 ").upper() == "V":
        raise InputError(f"{name}: its GPS status is void (no fix when it was taken)")
    if lat == 0.0 and lon == 0.0:
        raise InputError(f"{name}: its GPS position is 0, 0 (a receiver without a fix writes that)")
    gps_alt = _optional_ratio(gps, 6)
    if gps_alt is not None and gps.get(5, 0) in (1, b"\x01"):
        gps_alt = -gps_alt
    return lat, lon, gps_alt


def _time(sub: Mapping[int, Any], exif: Mapping[int, Any]) -> datetime | None:
    """DateTimeOriginal (else DateTime) with SubSecTimeOriginal."""
    when = sub.get(0x9003) or exif.get(0x0132)
    try:
        time = datetime.strptime(str(when).strip("\x00 "), "%Y:%m:%d %H:%M:%S") if when else None
    except ValueError:
        time = None
    subsec = str(sub.get(0x9291, "")).strip("\x00 ")
    if time is not None and subsec.isdigit():
        time = time.replace(microsecond=int(subsec[:6].ljust(6, "0")))
    return time


def read_photo(path: str | os.PathLike[str]) -> Photo:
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
        if "truncated" in str(exc).lower():
            raise InputError(f"{path.name}: its file is cut short (a truncated copy)") from None
        raise InputError(f"{path.name}: not a readable image ({exc})") from None
    if isinstance(packet, (tuple, list)):  # an UNDEFINED tag (MicaSense's): byte strings, or byte values
        if all(isinstance(v, int) for v in packet):
            packet = bytes(packet)
        else:
            packet = b"".join(v.encode("utf-8") if isinstance(v, str) else bytes(v) for v in packet)
    if isinstance(packet, str):
        packet = packet.encode("utf-8")
    if isinstance(packet, (bytes, bytearray)) and b"<rdf:RDF" in packet:
        head = bytes(packet)
    lat, lon, gps_alt = _gps(gps, path.name)
    time = _time(sub, exif)
    try:
        x = _xmp_fields(head)
    except InputError as exc:
        raise InputError(f"{path.name}: {exc}") from None
    yaw, pitch, roll, source = _attitude(x)
    sensefly = any(k.startswith(SENSEFLY) for k in x)
    # senseFly: AltitudeWGS84 above the ellipsoid (and so its EXIF GPS altitude), Height above
    # the take-off point
    abs_alt = _float(x, "AbsoluteAltitude") if not sensefly else _float(x, f"{SENSEFLY}AltitudeWGS84")
    rel_alt = _float(x, "RelativeAltitude") if not sensefly else _float(x, f"{SENSEFLY}Height")
    capture = x.get("MicaSense:CaptureId") or x.get("CaptureUUID") or x.get("Camera:CaptureUUID")
    w_px, h_px = _pixels(size)
    vx, vy = _float(x, "FlightXSpeed"), _float(x, "FlightYSpeed")
    return Photo(
        path=str(path),
        lon=lon,
        lat=lat,
        gps_alt_m=gps_alt,
        rel_alt_m=rel_alt,
        abs_alt_m=abs_alt,
        pitch_deg=pitch,
        roll_deg=roll,
        yaw_deg=yaw,
        flight_yaw_deg=_float(x, "FlightYawDegree"),
        time=time,
        exposure_s=_optional_ratio(sub, 0x829A),
        focal_mm=_optional_ratio(sub, 0x920A),
        make=str(exif.get(0x010F, "")).strip("\x00 "),
        model=str(exif.get(0x0110, "")).strip("\x00 "),
        aspect=_aspect(size),
        # DJI and senseFly write their altitude above the ellipsoid as the EXIF GPS altitude too
        gps_alt_datum="ellipsoid" if abs_alt is not None or sensefly else "geoid",
        band=x.get("Camera:BandName"),
        capture=str(capture) if capture else None,
        attitude_from=source,
        width_px=w_px,
        height_px=h_px,
        focal35_mm=_optional_ratio(sub, 0xA405) or None,
        speed_ms=math.hypot(vx, vy) if vx is not None and vy is not None else None,
    )


def _pixels(size: Iterable[Any]) -> tuple[int | None, int | None]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        return None, None
    return (w, h) if min(w, h) > 0 and max(w, h) >= FRAME_MIN_PX else (None, None)


def _attitude(x: Mapping[str, str]) -> tuple[float | None, float, float, str]:
    """(yaw, pitch, roll, source) in this module's convention: DJI's gimbal angles, else the
    Pix4D camera namespace's body attitude (:func:`from_body_attitude`), else nadir with no
    yaw."""
    pitch = _float(x, "GimbalPitchDegree")
    gimbal = [pitch, _float(x, "GimbalRollDegree"), _float(x, "GimbalYawDegree")]
    # every gimbal angle exactly nought is what DJI's Mini 2 and Mini 3 write: no attitude
    # recorded (a real gimbal's yaw is never 0.00 on every photo), not a camera at the horizon
    if pitch is not None and any(gimbal):
        return gimbal[2], pitch, gimbal[1] or 0.0, "gimbal"
    for prefix, names, source in (
        ("Camera:", ("Yaw", "Pitch", "Roll"), "camera"),
        # senseFly's eBee: the aircraft's attitude, its camera fixed looking down (the thermoMAP
        # writes Yaw/Pitch/Roll, the Canon compacts Heading/PitchAngle/RollAngle)
        (SENSEFLY, ("Yaw", "Pitch", "Roll"), "body"),
        (SENSEFLY, ("Heading", "PitchAngle", "RollAngle"), "body"),
    ):
        body = [_float(x, f"{prefix}{k}") for k in names]
        got = [v for v in body if v is not None]
        # all three exactly nought is what a camera writes with no attitude source (FLIR's Vue
        # Pro without its aircraft link): not a measurement
        if len(got) == len(body) and any(got):
            yaw, pitch, roll = (float(v) for v in from_body_attitude(*got))
            return yaw, pitch, roll, source
    if pitch is not None:  # all zero
        return None, -90.0, 0.0, "none"
    return _float(x, "GimbalYawDegree"), -90.0, _float(x, "GimbalRollDegree") or 0.0, "none"


def as_mounted(photos: Iterable[Photo], pitch_deg: float) -> list[Photo]:
    """The photos that record no attitude (``attitude_from`` "none": DJI's Mini 2 and 3, a
    fixed compact) at the camera's pitch as the user states it was mounted (-90: straight
    down, what the check assumes otherwise); the others as they are."""
    import dataclasses

    if pitch_deg == -90.0:
        return list(photos)
    return [
        dataclasses.replace(p, pitch_deg=float(pitch_deg), attitude_from="stated") if p.attitude_from == "none" else p
        for p in photos
    ]


def recorded_tangents(photos: Iterable[Photo], tan_width: float, tan_height: float) -> tuple[np.ndarray, np.ndarray]:
    """Each photo's half-angle tangents as the image was recorded: an image of another aspect
    than the sensor's (16:9 on a 4:3 sensor, 4:3 on a 3:2 one) is a centred crop that keeps
    the sensor's width or its height, whichever the aspect allows; unknown: the full sensor."""
    sensor = tan_width / tan_height
    aspect = np.array([p.aspect if p.aspect else sensor for p in photos], dtype=float)
    wider = aspect >= sensor
    tw = np.where(wider, tan_width, tan_height * aspect)
    th = np.where(wider, tan_width / aspect, tan_height)
    return tw, th


def screen(photos: Sequence[Photo], tan_width: float, tan_height: float) -> tuple[list[Photo], list[tuple[str, str]]]:
    """The photos a check can use, and the others with why, each by its file name: a copy of
    another photo (the same time, position and heights: ``DJI_0001 (1).JPG``), one taken at or
    below the take-off point (a RelativeAltitude of zero or less: on the ground, or a sign
    error), and one whose image sees the horizon (a gimbal-level test shot). Vectorised."""
    keep = np.ones(len(photos), dtype=bool)
    why: dict[int, str] = {}
    seen: dict[tuple[datetime, float, float, float | None, float | None, float | None], int] = {}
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
        rays = Aim(yaw, [p.pitch_deg for p in photos], [p.roll_deg for p in photos], tan_width, tan_height).border(2)
        for i in np.flatnonzero(sees_sky(rays)).tolist():
            why.setdefault(i, f"its image sees the horizon (gimbal pitch {photos[i].pitch_deg:.0f} deg): no footprint")
    keep[list(why)] = False
    dropped = [(Path(photos[i].path).name, why[i]) for i in sorted(why)]
    return [p for p, k in zip(photos, keep) if k], dropped


def one_band_per_capture(photos: Sequence[Photo]) -> tuple[list[Photo], list[str]]:
    """A multispectral rig writes one image per band of each capture (MicaSense five TIFFs,
    Parrot's Sequoia four): counted apart, one capture would be several photos. The bands of
    a capture share its capture id (``MicaSense:CaptureId``, DJI's and the Sequoia's ``CaptureUUID``), else its
    time to the microsecond and its position; one band is kept per capture, the band of the
    first capture's first image (by file name), and the rest are said in one sentence.
    Photos of no band, or of several (an RGB image: "Red, Green, Blue"), pass unchanged."""
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, p in enumerate(photos):
        if p.band and "," not in p.band:
            key = ("id", p.capture) if p.capture else ("at", p.time, round(p.lat, 6), round(p.lon, 6))
            groups.setdefault(key, []).append(i)
    if not groups or all(len(g) == 1 for g in groups.values()):
        return list(photos), []
    order = sorted(groups.values(), key=lambda g: min(photos[i].path for i in g))
    first = min(order[0], key=lambda i: photos[i].path)
    band = photos[first].band
    drop: set[int] = set()
    for g in order:
        keep = min(g, key=lambda i: (photos[i].band != band, photos[i].path))
        drop.update(i for i in g if i != keep)
    bands = sorted({b for g in order for i in g if (b := photos[i].band)})
    note = (
        f"{sum(len(g) for g in order)} images are {len(order)} multispectral captures of {len(bands)} bands "
        f"({', '.join(str(b) for b in bands)}): one band a capture is checked, the {band} band"
    )
    return [p for i, p in enumerate(photos) if i not in drop], [note]


#: The files a photo folder is searched for (any case).
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".tif", ".tiff", ".dng")


def read_photos(folder: str | os.PathLike[str]) -> tuple[list[Photo], list[tuple[str, str]]]:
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
    from . import hooks

    photos: list[Photo] = []
    skipped: list[tuple[str, str]] = []
    for f in files:
        hooks.checkpoint("reading the photos", counts=False)
        try:
            photo = read_photo(f)
        except InputError as exc:
            skipped.append((f.name, str(exc).split(": ", 1)[-1]))
            continue
        damage = image_damage(f)
        if damage is not None:
            skipped.append((f.name, damage))
            continue
        photos.append(photo)
    if not photos:
        raise InputError(f"none of the {len(files)} photos in {folder} can be checked: {why_each(skipped)}")
    return photos, skipped


def why_each(skipped: list[tuple[str, str]], shown: int = 3) -> str:
    """Each reason, with the files it holds for (a few named, the rest counted)."""
    by: dict[str, list[str]] = {}
    for name, why in skipped:
        by.setdefault(why, []).append(name)
    parts = []
    for why, names in sorted(by.items(), key=lambda kv: -len(kv[1])):
        more = f" and {len(names) - shown} more" if len(names) > shown else ""
        parts.append(f"{why} ({', '.join(names[:shown])}{more})")
    return "; ".join(parts)


#: How much of a photo's image data is sampled for a blank (zeroed) one, and the share of
#: zero bytes above which it is: compressed data holds few (a JPEG's stuffed 0xFF00 pairs).
DAMAGE_SAMPLE_BYTES = 256 * 1024
BLANK_SHARE = 0.98


def image_damage(path: str | os.PathLike[str]) -> str | None:
    """Why a photo's image cannot be what was seen, or None: a JPEG cut short (no end-of-image
    marker in its last bytes) or a TIFF whose strips or tiles run past the file's end, and
    image data that is all zeros (a failed copy). The structure is checked, not the pixels
    decoded: a few reads a photo, so a folder of thousands stays quick."""
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(4)
        if head[:2] == b"\xff\xd8":
            return _jpeg_damage(fh, size)
        if head in (b"II*\x00", b"MM\x00*"):
            return _tiff_damage(path, fh, size)
    return None


def _jpeg_damage(fh: BinaryIO, size: int) -> str | None:
    pos = 2
    while True:  # the markers up to the start of scan
        fh.seek(pos)
        marker = fh.read(4)
        if len(marker) < 4 or marker[0] != 0xFF:
            return "its JPEG structure is broken (no start of scan)"
        if marker[1] == 0xDA:
            start = pos + 2 + int.from_bytes(marker[2:4], "big")
            break
        pos += 2 + int.from_bytes(marker[2:4], "big")
    fh.seek(start)
    sample = fh.read(min(DAMAGE_SAMPLE_BYTES, max(0, size - start - 2)))
    end = sample.find(b"\xff\xd9")  # a small image's data ends within the sample: padding after it is not
    sample = sample[:end] if end >= 0 else sample
    if sample and sample.count(0) > BLANK_SHARE * len(sample):
        return "its image data is blank (all zeros: a failed copy)"
    fh.seek(max(start, size - 65536))
    if b"\xff\xd9" not in fh.read():
        # no end-of-image marker: cut short, or a camera that writes none (DJI's XT S):
        # decoded (at an eighth of its size) to tell
        return _jpeg_decode_damage(fh.name)
    return None


def _jpeg_decode_damage(path: str) -> str | None:
    from PIL import Image

    try:
        with Image.open(path) as im:
            im.draft("L", (max(1, im.width // 8), max(1, im.height // 8)))
            im.load()
    except Exception:
        return "its JPEG is cut short (its image data ends early: a truncated copy)"
    return None


def _tiff_damage(path: Path, fh: BinaryIO, size: int) -> str | None:
    from PIL import Image

    try:
        with Image.open(path) as im:
            tags = getattr(im, "tag_v2", {})  # a TIFF's tags
            offsets = tags.get(273) or tags.get(324)
            counts = tags.get(279) or tags.get(325)
    except Exception:
        return None  # read_photo has read it: not ours to judge further
    if not offsets or not counts:
        return None
    offsets, counts = np.atleast_1d(offsets).astype(np.int64), np.atleast_1d(counts).astype(np.int64)
    if int((offsets + counts).max()) > size:
        return "its TIFF is cut short (its image data runs past the end of the file: a truncated copy)"
    fh.seek(int(offsets[0]))
    sample = fh.read(int(min(DAMAGE_SAMPLE_BYTES, counts.sum())))
    if sample and sample.count(0) > BLANK_SHARE * len(sample):
        return "its image data is blank (all zeros: a failed copy)"
    return None
