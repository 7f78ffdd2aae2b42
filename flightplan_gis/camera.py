"""Cameras and lenses: the camera database and the user's own camera files.

The database is a TOML file shipped in the package (``data/cameras.toml``). Users add
cameras in a file of their own with the same layout, given with ``--cameras FILE`` or
kept at ``$XDG_CONFIG_HOME/flightplan_gis/cameras.toml`` (``~/.config/...`` by default),
as the thesis's "load camera" button does. A user's entry with the name of a shipped
camera replaces it.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import CameraError, InputError

#: Diagonal of the 35 mm full frame (36 x 24 mm), for the crop factor.
DEFAULT_INTERVAL_S = 2.0  # s between exposures (Wade 2014, the options table's)
#: A focal length given for a fixed-lens camera may differ from its lens by this share (an
#: EXIF rounding, a lens figure quoted to another digit), no more.
FIXED_LENS_TOLERANCE = 0.05
FULL_FRAME_DIAGONAL_MM = math.hypot(36.0, 24.0)

_REQUIRED: dict[str, type | tuple[type, ...]] = {
    "name": str,
    "sensor_width_mm": (int, float),
    "sensor_height_mm": (int, float),
    "image_width_px": int,
    "image_height_px": int,
    "focal_mm": list,
    "source": str,
}
_OPTIONAL: dict[str, type | tuple[type, ...]] = {
    "min_interval_s": (int, float),
    "weight_g": (int, float),
    "endurance_min": (int, float),
    "position_error_m": (int, float),
    "max_wind_ms": (int, float),
}
_TEXTS = {"exif_model": list}  # EXIF Model values of the camera's photos
_DJI = {"dji_payload": list, "dji_aircraft": list, "dji_fly": list}

#: The DJI aircraft whose DJI Pilot 2 flies WPML missions: key -> (name, droneEnumValue,
#: droneSubEnumValue), from DJI's Cloud API documentation (DJI WPML common elements and
#: the product type enumeration, github.com/dji-sdk/Cloud-API-Doc).
DJI_AIRCRAFT = {
    "m3e": ("DJI Mavic 3 Enterprise", 77, 0),
    "m3m": ("DJI Mavic 3 Multispectral", 77, 2),
    "m30": ("DJI Matrice 30", 67, 0),
    "m30t": ("DJI Matrice 30T", 67, 1),
    "m300": ("DJI Matrice 300 RTK", 60, 0),
    "m350": ("DJI Matrice 350 RTK", 89, 0),
}


@dataclass(frozen=True)
class Camera:
    """A camera body and the lenses it is used with.

    The sensor's width (``sensor_width_mm``, ``image_width_px``) is its long side: the
    thesis's x direction (Wade 2014, eq. 7 and 11).
    """

    name: str
    sensor_width_mm: float
    sensor_height_mm: float
    image_width_px: int
    image_height_px: int
    focal_mm: tuple[float, ...]
    source: str
    min_interval_s: float | None = None
    weight_g: float | None = None
    #: DJI WPML: the payload's (payloadEnumValue, payloadSubEnumValue) and the aircraft
    #: (keys of DJI_AIRCRAFT) that carry it; empty for cameras DJI Pilot 2 does not fly
    dji_payload: tuple[int, int] | None = None
    dji_aircraft: tuple[str, ...] = ()
    #: DJI Fly (the consumer app): the aircraft's (droneEnumValue, droneSubEnumValue) as DJI Fly
    #: writes them in its own missions; None for cameras DJI Fly does not fly
    dji_fly: tuple[int, int] | None = None
    #: the EXIF ``Model`` values its photos carry (how ``flightplan check`` knows the camera)
    exif_model: tuple[str, ...] = ()
    #: a camera built into its aircraft: the aircraft's rated flight time on one battery (min),
    #: which splits a plan into flights when no endurance is given
    endurance_min: float | None = None
    #: a camera built into its aircraft: how far from where it is sent the aircraft holds its
    #: position (m, the maker's horizontal hovering accuracy); None: a standalone GNSS's
    position_error_m: float | None = None
    #: a camera built into its aircraft: the strongest wind the aircraft is rated to fly in
    #: (m/s, the maker's maximum wind speed resistance); a plan in a stronger one is refused
    max_wind_ms: float | None = None

    @property
    def pixel_pitch_mm(self) -> float:
        """Size of one pixel on the sensor (mm), sensor width over image width."""
        return self.sensor_width_mm / self.image_width_px

    @property
    def crop_factor(self) -> float:
        """Full-frame diagonal over this sensor's diagonal."""
        return FULL_FRAME_DIAGONAL_MM / math.hypot(self.sensor_width_mm, self.sensor_height_mm)

    def equivalent_focal_mm(self, focal_mm: float) -> float:
        """35 mm-equivalent focal length of a lens on this body."""
        return focal_mm * self.crop_factor

    @property
    def default_interval_s(self) -> float:
        """The trigger interval to plan with when none is given: 2 s (the thesis's), or the
        camera's own shortest interval where that is longer."""
        return max(DEFAULT_INTERVAL_S, self.min_interval_s or 0.0)

    @property
    def fixed_lens(self) -> bool:
        """One lens in the database: a fixed lens (a body takes several, listed)."""
        return len(self.focal_mm) == 1

    def resolve_focal(self, focal_mm: float | None) -> float:
        """The focal length to plan with: the given one, or the fixed lens's."""
        if focal_mm is None:
            if self.fixed_lens:
                return float(self.focal_mm[0])
            lenses = ", ".join(f"{f:g}" for f in self.focal_mm)
            raise InputError(f"{self.name} takes interchangeable lenses: give ⟦focal_mm⟧ (common lenses: {lenses} mm)")
        if not (isinstance(focal_mm, (int, float)) and math.isfinite(focal_mm) and focal_mm > 0):
            raise InputError(f"focal length must be a positive number of millimetres, got {focal_mm!r}")
        fixed = float(self.focal_mm[0])
        if self.fixed_lens and abs(focal_mm - fixed) > FIXED_LENS_TOLERANCE * fixed:
            equivalent = fixed * self.crop_factor
            why = " (that is its 35 mm-equivalent)" if abs(focal_mm - equivalent) <= 0.1 * equivalent else ""
            raise InputError(
                f"the {self.name} has a fixed {fixed:g} mm lens, not {focal_mm:g} mm{why}: leave ⟦focal_mm⟧ out "
                "(or give a camera file with that lens)"
            )
        return float(focal_mm)

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "sensor_width_mm": self.sensor_width_mm,
            "sensor_height_mm": self.sensor_height_mm,
            "image_width_px": self.image_width_px,
            "image_height_px": self.image_height_px,
            "focal_mm": list(self.focal_mm),
            "min_interval_s": self.min_interval_s,
            "weight_g": self.weight_g,
            "dji_payload": list(self.dji_payload) if self.dji_payload else None,
            "dji_aircraft": list(self.dji_aircraft),
            "dji_fly": list(self.dji_fly) if self.dji_fly else None,
            "exif_model": list(self.exif_model),
            "endurance_min": self.endurance_min,
            "position_error_m": self.position_error_m,
            "max_wind_ms": self.max_wind_ms,
            "crop_factor": round(self.crop_factor, 3),
            "equivalent_focal_mm": [round(self.equivalent_focal_mm(f), 1) for f in self.focal_mm],
            "source": self.source,
        }


#: A camera file's [[camera]] table: its values are whatever the file holds (tomllib types them Any)
_Table = dict[str, Any]

#: What real survey cameras have: sensors from 1 to 100 mm, images from 100 to 100,000 pixels.
_RANGES = {
    "sensor_width_mm": (1.0, 100.0),
    "sensor_height_mm": (1.0, 100.0),
    "image_width_px": (100, 100_000),
    "image_height_px": (100, 100_000),
}


def _check_exif_models(raw: _Table, where: str, label: str) -> None:
    models = raw.get("exif_model", [])
    if (
        not isinstance(models, list)
        or (not models and "exif_model" in raw)
        or any(not isinstance(m, str) or not m.strip() for m in models)
    ):
        raise CameraError(
            f"{where}: camera {label!r} field 'exif_model' must be a list of EXIF Model names, got {models!r}"
        )


#: how far a camera's pixels may be from square: the shipped cameras' published sensor and
#: image sizes agree to 1.7 % (the Phantom 4's); a 16:9 image size on a 3:2 sensor is 19 % off
SQUARE_PIXEL_TOLERANCE = 0.03


def _check_square_pixels(raw: _Table, where: str, label: str) -> None:
    """The sensor and the image must have one aspect: the planner takes one pixel size for both
    sides, and a mismatch gives one side a ground pixel several times the printed one."""
    pitch_w = raw["sensor_width_mm"] / raw["image_width_px"] * 1000
    pitch_h = raw["sensor_height_mm"] / raw["image_height_px"] * 1000
    if abs(pitch_w / pitch_h - 1) > SQUARE_PIXEL_TOLERANCE:
        raise CameraError(
            f"{where}: camera {label!r}: its pixels would be {pitch_w:.2f} x {pitch_h:.2f} µm, not square; the "
            "sensor (mm) and the image (px) must have the same aspect: for an image that uses part of the "
            "sensor (16:9 on a 4:3 sensor), give the size of that part"
        )


def _check_entry(raw: object, where: str, index: int) -> Camera:
    if not isinstance(raw, dict):
        raise CameraError(f"{where}: camera entry {index} is not a table; write it as [[camera]]")
    name_field = raw.get("name")
    label: str = name_field if isinstance(name_field, str) else f"entry {index}"
    for key, kind in _REQUIRED.items():
        if key not in raw:
            raise CameraError(f"{where}: camera {label!r} has no field {key!r}; add it")
        value = raw[key]
        if isinstance(value, bool) or not isinstance(value, kind):
            raise CameraError(f"{where}: camera {label!r} field {key!r} has the wrong type ({value!r})")
    for key, kind in _OPTIONAL.items():
        if key in raw and (isinstance(raw[key], bool) or not isinstance(raw[key], kind)):
            raise CameraError(f"{where}: camera {label!r} field {key!r} must be a number, got {raw[key]!r}")
    _check_dji(raw, where, label)
    _check_exif_models(raw, where, label)
    unknown = set(raw) - set(_REQUIRED) - set(_OPTIONAL) - set(_DJI) - set(_TEXTS)
    if unknown:
        raise CameraError(f"{where}: camera {label!r} has unknown field(s) {', '.join(sorted(unknown))}")
    name = raw["name"].strip()
    if not name:
        raise CameraError(f"{where}: camera entry {index} field 'name' is empty")
    for key, (lo, hi) in _RANGES.items():
        if not lo <= raw[key] <= hi:  # NaN and inf fail too
            raise CameraError(f"{where}: camera {label!r} field {key!r} must be {lo:g} to {hi:g}, got {raw[key]!r}")
    focals = raw["focal_mm"]
    if not focals or any(
        isinstance(f, bool) or not isinstance(f, (int, float)) or not 1.0 <= f <= 2000.0 for f in focals
    ):
        raise CameraError(f"{where}: camera {label!r} field 'focal_mm' must be a list of 1 to 2000 millimetres")
    for key in _OPTIONAL:
        if key in raw and not 0 < raw[key] < 1e6:
            raise CameraError(f"{where}: camera {label!r} field {key!r} must be a positive number, got {raw[key]!r}")
    if raw["sensor_height_mm"] > raw["sensor_width_mm"] or raw["image_height_px"] > raw["image_width_px"]:
        raise CameraError(
            f"{where}: camera {label!r}: width is the sensor's long side; swap the width and height fields"
        )
    _check_square_pixels(raw, where, label)
    return Camera(
        name=name,
        sensor_width_mm=float(raw["sensor_width_mm"]),
        sensor_height_mm=float(raw["sensor_height_mm"]),
        image_width_px=int(raw["image_width_px"]),
        image_height_px=int(raw["image_height_px"]),
        focal_mm=tuple(float(f) for f in focals),
        source=raw["source"],
        min_interval_s=float(raw["min_interval_s"]) if "min_interval_s" in raw else None,
        weight_g=float(raw["weight_g"]) if "weight_g" in raw else None,
        dji_payload=tuple(raw["dji_payload"]) if "dji_payload" in raw else None,
        dji_aircraft=tuple(raw.get("dji_aircraft", ())),
        dji_fly=tuple(raw["dji_fly"]) if "dji_fly" in raw else None,
        exif_model=tuple(m.strip() for m in raw.get("exif_model", [])),
        endurance_min=float(raw["endurance_min"]) if "endurance_min" in raw else None,
        position_error_m=float(raw["position_error_m"]) if "position_error_m" in raw else None,
        max_wind_ms=float(raw["max_wind_ms"]) if "max_wind_ms" in raw else None,
    )


def _check_dji(raw: _Table, where: str, label: str) -> None:
    """``dji_payload = [type, sub_type]`` and ``dji_aircraft = ["m300", ...]`` come together."""
    fly = raw.get("dji_fly")
    if fly is not None and (
        not isinstance(fly, list)
        or len(fly) != 2
        or any(isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 1_000_000 for v in fly)
    ):
        raise CameraError(f"{where}: camera {label!r} field 'dji_fly' must be [droneEnumValue, droneSubEnumValue]")
    if ("dji_payload" in raw) != ("dji_aircraft" in raw):
        raise CameraError(f"{where}: camera {label!r}: give dji_payload and dji_aircraft together, or neither")
    if "dji_payload" not in raw:
        return
    pay, craft = raw["dji_payload"], raw["dji_aircraft"]
    if (
        not isinstance(pay, list)
        or len(pay) != 2
        or any(isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 1_000_000 for v in pay)
    ):
        raise CameraError(
            f"{where}: camera {label!r} field 'dji_payload' must be [payloadEnumValue, payloadSubEnumValue]"
        )
    bad = [c for c in craft if c not in DJI_AIRCRAFT] if isinstance(craft, list) else [craft]
    if bad or not craft:
        raise CameraError(
            f"{where}: camera {label!r} field 'dji_aircraft' must list some of "
            f"{', '.join(DJI_AIRCRAFT)}, got {bad or craft!r}"
        )


def parse_cameras(text: str, where: str) -> list[Camera]:
    """Parse a camera file's text; ``where`` names it in error messages."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CameraError(f"{where}: not valid TOML ({exc})") from None
    entries = doc.get("camera")
    if not isinstance(entries, list) or not entries:
        raise CameraError(f"{where}: no cameras; write each as a [[camera]] table")
    cameras = [_check_entry(raw, where, i + 1) for i, raw in enumerate(entries)]
    seen: set[str] = set()
    for cam in cameras:
        key = cam.name.casefold()
        if key in seen:
            raise CameraError(f"{where}: camera {cam.name!r} is listed twice")
        seen.add(key)
    return cameras


def load_camera_file(path: str | os.PathLike[str]) -> list[Camera]:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CameraError(f"camera file {path} does not exist") from None
    except UnicodeDecodeError:
        raise CameraError(f"camera file {path} is not UTF-8 text; save it as UTF-8") from None
    except OSError as exc:
        raise CameraError(f"camera file {path} cannot be read: {exc.strerror}") from None
    return parse_cameras(text, str(path))


def user_camera_file() -> Path:
    """The per-user camera file's location (it need not exist)."""
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "flightplan_gis" / "cameras.toml"


class CameraDatabase:
    """The shipped cameras plus the user's, looked up by name (case-insensitive)."""

    def __init__(self, cameras: list[Camera]):
        self._by_key: dict[str, Camera] = {}
        for cam in cameras:
            self._by_key[cam.name.casefold()] = cam

    @classmethod
    def load(
        cls, extra_files: list[str | os.PathLike[str]] | None = None, use_user_file: bool = True
    ) -> CameraDatabase:
        shipped = resources.files("flightplan_gis").joinpath("data/cameras.toml").read_text(encoding="utf-8")
        cameras = parse_cameras(shipped, "flightplan_gis/data/cameras.toml")
        files: list[Path] = []
        if use_user_file and user_camera_file().is_file():
            files.append(user_camera_file())
        files.extend(Path(f) for f in extra_files or [])
        for f in files:
            cameras.extend(load_camera_file(f))
        return cls(cameras)

    def __iter__(self) -> Iterator[Camera]:
        return iter(sorted(self._by_key.values(), key=lambda c: c.name.casefold()))

    def __len__(self) -> int:
        return len(self._by_key)

    def names(self) -> list[str]:
        return [c.name for c in self]

    def identify(self, make: str, model: str) -> Camera | None:
        """The camera whose photos carry this EXIF make and model: by its ``exif_model``
        names, else by its name being the make and model together; None when none is."""
        key = model.strip().casefold()
        if not key:
            return None
        for cam in self:
            if key in (m.casefold() for m in cam.exif_model):
                return cam
        whole = f"{make.strip()} {model.strip()}".casefold()
        return self._by_key.get(whole) or self._by_key.get(key)

    def get(self, name: str) -> Camera:
        cam = self._by_key.get(name.strip().casefold())
        if cam is not None:
            return cam
        keys = list(self._by_key)
        import difflib  # only for the message: a tenth of the start-up of a plan otherwise

        close = difflib.get_close_matches(name.strip().casefold(), keys, n=3, cutoff=0.4)
        if not close:
            close = [k for k in keys if name.strip().casefold() in k][:3]
        hint = (
            "did you mean " + ", ".join(repr(self._by_key[k].name) for k in close) + "?"
            if close
            else "`flightplan cameras` lists them"
        )
        raise CameraError(f"unknown camera {name!r}: {hint}")
