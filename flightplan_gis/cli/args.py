"""What every command shares: the parser whose errors are one line, the argument types
(each says what was wrong), and the option groups defined once (camera and overlaps, the
flying height, the survey area) with the code that turns them into library objects."""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn

from ..errors import InputError
from ..fields import FIELDS

if TYPE_CHECKING:
    from ..area import SurveyArea
    from ..camera import CameraDatabase
    from ..imaging import ImagingSetup

EXIT_USAGE = 2


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (what was wrong, how to get help)."""

    def error(self, message: str) -> NoReturn:
        raise InputError(f"{self.prog}: {message} (see {self.prog} --help)")


# --- argument types: each says what was wrong in one line ------------------------------------


def number_type(
    kind: str, low: float | None = None, high: float | None = None, low_open: bool = False
) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{kind} must be finite, got {text!r}")
        too_low = low is not None and (v < low or (low_open and v <= low))
        too_high = high is not None and v > high
        if (too_low or too_high) and low is not None and high is not None:
            op = "above" if low_open else "from"
            raise argparse.ArgumentTypeError(f"{kind} must be {op} {low:g} to {high:g}, got {text}")
        if too_low:
            raise argparse.ArgumentTypeError(f"{kind} must be {'>' if low_open else '>='} {low:g}, got {text}")
        if too_high:
            raise argparse.ArgumentTypeError(f"{kind} must be <= {high:g}, got {text}")
        return v

    parse.__name__ = kind
    return parse


def count_type(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if not 1 <= v <= 100:
        raise argparse.ArgumentTypeError(f"must be from 1 to 100, got {v}")
    return v


def size_type(text: str) -> tuple[float, float]:
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*[xX×*]\s*(\d+(?:\.\d+)?)\s*", text)
    if not m or float(m.group(1)) <= 0 or float(m.group(2)) <= 0:
        raise argparse.ArgumentTypeError(f"size must be DXxDY in metres, e.g. 100x60, got {text!r}")
    return float(m.group(1)), float(m.group(2))


def triple_type(text: str) -> tuple[float, float, float]:
    try:
        parts = [float(p) for p in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not all(math.isfinite(p) for p in parts):
        raise argparse.ArgumentTypeError(f"lever arm must be X,Y,Z in metres, got {text!r}")
    return parts[0], parts[1], parts[2]


def field_type(name: str) -> Callable[[str], float]:
    """The argument type of the field ``name`` (:mod:`..fields`): a number in its range."""
    f = FIELDS[name]
    parse = number_type(f.kind, f.low, f.high)
    if f.unit != "%":
        return parse

    def percent(text: str) -> float:
        v = parse(text)
        if 0 < v < 1:  # 0.2 meant 20 %, not a fifth of a percent
            raise argparse.ArgumentTypeError(
                f"{f.kind} {text} looks like a fraction: it is in percent (write {v * 100:g} for {v * 100:g} %)"
            )
        return v

    percent.__name__ = f.kind
    return percent


def add_field(group: argparse._ActionsContainer, name: str, **kw: Any) -> argparse.Action:
    """The option of the field ``name``: its flag, and for a number its range, its unit as
    the metavar and its default in the help. ``kw`` as ``add_argument``'s."""
    f = FIELDS[name]
    if f.low is not None:
        kw.setdefault("type", field_type(name))
        kw.setdefault("metavar", {"%": "PCT"}.get(f.unit, f.unit.upper() or "N"))
        if f.default is not None:
            kw.setdefault("default", f.default)
    default = kw.get("default")
    text = kw.pop("help", f.help)
    if f.low is not None and default is not None:
        text += f" (default {default:g})"
    return group.add_argument(f.flag, help=text.replace("%", "%%"), **kw)


POSITIVE_MM = field_type("focal_mm")
_OVERLAP = number_type("overlap (%)", FIELDS["forward"].low, FIELDS["forward"].high)


def PERCENT(text: str) -> float:  # noqa: N802 - an argparse type, named like the others
    """An overlap in percent; a value in (0, 1] looks like a fraction and is refused."""
    v = _OVERLAP(text)
    if 0 < v <= 1:
        raise argparse.ArgumentTypeError(
            f"overlap {text} looks like a fraction: overlaps are in percent (write {v * 100:g} for {v * 100:g} %)"
        )
    return v


PERCENT.__name__ = "overlap (%)"
SECONDS = field_type("epoch_s")
METRES = field_type("height_m")
STEP = number_type("height step (m)", 0.1, FIELDS["height_m"].high)


# --- option groups -----------------------------------------------------------------------------


def add_imaging(p: argparse.ArgumentParser, camera: bool = True, auto_side: bool = False) -> None:
    g = p.add_argument_group("camera and overlaps")
    if camera:
        add_field(g, "camera", required=True, help="camera name from `flightplan cameras`")
        add_field(g, "focal_mm")
    add_field(g, "forward", type=PERCENT)
    add_field(g, "side", type=PERCENT)
    add_field(g, "epoch_s")
    if auto_side:
        g.add_argument(
            "--long-side",
            choices=("auto", "along", "across"),
            default="auto",
            help="sensor side along the strip: auto (the faster plan, default), along (the thesis's) or across",
        )
    else:
        g.add_argument(
            "--long-side",
            choices=("along", "across"),
            default="along",
            help="sensor side along the strip: along (the thesis's, default) or across",
        )
    add_field(g, "pixel_error")


def add_height(p: argparse._ActionsContainer) -> None:
    h = p.add_mutually_exclusive_group(required=True)
    add_field(h, "height_m")
    add_field(h, "gsd_m")


def add_area(p: argparse._ActionsContainer, positional: bool = True) -> None:
    """The survey area's options, the same for every command that reads an area: the file
    (``AREA``, or ``--area FILE`` where the command takes other kinds of area too) or its
    corners, and how it is read."""
    if positional:
        p.add_argument("area", nargs="?", metavar="AREA", help="area file: KML, KMZ, GeoJSON, GeoPackage, Shapefile")
    else:
        p.add_argument("--area", metavar="FILE", help="survey area file (KML, KMZ, GeoJSON, GeoPackage, Shapefile)")
    p.add_argument("--corners", metavar="NW;NE;SE;SW", help="four corners, each LAT,LON in decimal degrees or DMS")
    p.add_argument("--layer", help="layer of the area file")
    p.add_argument("--feature", help="one feature of the file, by name (default: the union of all)")
    p.add_argument(
        "--repair", action="store_true", help="repair an invalid polygon (never adds area, never drops a hole)"
    )
    p.add_argument("--max-area-km2", type=number_type("area limit (km²)", 0, 1e6, low_open=True), default=1000.0)
    p.add_argument(
        "--utm-epsg",
        type=int,
        metavar="EPSG",
        help="plan in this WGS84 UTM zone (326xx/327xx; default: the zone of the area's centroid)",
    )


def load_area(args: argparse.Namespace) -> SurveyArea:
    from ..area import SurveyArea

    if (args.area is None) == (args.corners is None):
        what = "--area FILE" if getattr(args, "command", "") in ("check", "options") else "a file (AREA)"
        raise InputError(f"give the area as {what} or as --corners NW;NE;SE;SW, not both or neither")
    if args.corners is not None:
        return SurveyArea.from_corners(
            args.corners, repair=args.repair, max_area_km2=args.max_area_km2, utm_epsg=args.utm_epsg
        )
    return SurveyArea.read(
        args.area,
        layer=args.layer,
        feature=args.feature,
        repair=args.repair,
        max_area_km2=args.max_area_km2,
        utm_epsg=args.utm_epsg,
    )


def camera_db(args: argparse.Namespace) -> CameraDatabase:
    from ..camera import CameraDatabase

    return CameraDatabase.load(extra_files=args.cameras)


def setup_from_args(args: argparse.Namespace, db: CameraDatabase | None = None) -> ImagingSetup:
    from ..imaging import ImagingSetup

    db = db or camera_db(args)
    cam = db.get(args.camera)
    return ImagingSetup(
        camera=cam,
        focal_mm=cam.resolve_focal(args.focal),
        forward=args.forward / 100.0,
        side=args.side / 100.0,
        epoch_s=args.epoch if args.epoch is not None else cam.default_interval_s,
        long_side="along" if args.long_side == "auto" else args.long_side,
        pixel_error=args.pixel_error,
    )
