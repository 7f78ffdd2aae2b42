"""The ``flightplan`` command: parse, call the library, print.

Every user error is one line on stderr and exit code 2, with no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys

from . import __version__
from .errors import FlightPlanError, InputError

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (what was wrong, how to get help)."""

    def error(self, message):  # noqa: D401 - argparse API
        raise InputError(f"{self.prog}: {message} (see {self.prog} --help)")


# --- argument types: each says what was wrong in one line ------------------------------------


def _number(kind: str, low=None, high=None, low_open=False):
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


def _count(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if not 1 <= v <= 100:
        raise argparse.ArgumentTypeError(f"must be from 1 to 100, got {v}")
    return v


def _size(text: str) -> tuple[float, float]:
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*[xX×*]\s*(\d+(?:\.\d+)?)\s*", text)
    if not m or float(m.group(1)) <= 0 or float(m.group(2)) <= 0:
        raise argparse.ArgumentTypeError(f"size must be DXxDY in metres, e.g. 100x60, got {text!r}")
    return float(m.group(1)), float(m.group(2))


def _triple(text: str) -> tuple[float, float, float]:
    try:
        parts = [float(p) for p in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not all(math.isfinite(p) for p in parts):
        raise argparse.ArgumentTypeError(f"lever arm must be X,Y,Z in metres, got {text!r}")
    return tuple(parts)


POSITIVE_MM = _number("focal length (mm)", 1, 2000)
PERCENT = _number("overlap (%)", 0, 95)
SECONDS = _number("trigger interval (s)", 0.1, 3600)
METRES = _number("height (m)", 1, 1500)
STEP = _number("height step (m)", 0.1, 1500)


def _add_imaging(p: argparse.ArgumentParser, epoch_default: float | None = 2.0, camera: bool = True,
                 auto_side: bool = False) -> None:
    g = p.add_argument_group("camera and overlaps")
    if camera:
        g.add_argument("--camera", required=True, help="camera name from `flightplan cameras`")
        g.add_argument("--focal", type=POSITIVE_MM, help="lens focal length in mm (optional for fixed-lens cameras)")
    g.add_argument("--forward", type=PERCENT, default=80.0, help="forward overlap in %% (default 80)")
    g.add_argument("--side", type=PERCENT, default=60.0, help="side overlap in %% (default 60)")
    g.add_argument("--epoch", type=SECONDS, default=epoch_default, help="seconds between exposures (default 2)")
    if auto_side:
        g.add_argument(
            "--long-side", choices=("auto", "along", "across"), default="auto",
            help="sensor side along the strip: auto (the faster plan, default), along (the thesis's) or across",
        )
    else:
        g.add_argument(
            "--long-side", choices=("along", "across"), default="along",
            help="sensor side along the strip: along (the thesis's, default) or across",
        )
    g.add_argument("--pixel-error", type=_number("pixel error (px)", 0, low_open=True), default=0.5,
                   help="image measurement sigma in pixels (default 0.5)")


def _camera_db(args):
    from .camera import CameraDatabase

    return CameraDatabase.load(extra_files=args.cameras)


def _setup(args, db=None):
    from .setup import ImagingSetup

    db = db or _camera_db(args)
    cam = db.get(args.camera)
    return ImagingSetup(
        camera=cam,
        focal_mm=cam.resolve_focal(args.focal),
        forward=args.forward / 100.0,
        side=args.side / 100.0,
        epoch_s=args.epoch,
        long_side="along" if args.long_side == "auto" else args.long_side,
        pixel_error=args.pixel_error,
    )


# --- commands -------------------------------------------------------------------------------


def cmd_cameras(args) -> int:
    db = _camera_db(args)
    if args.action == "show":
        if not args.name:
            raise InputError("flightplan cameras show NAME: give the camera's name")
        cam = db.get(" ".join(args.name))
        d = cam.to_dict()
        if args.json:
            print(json.dumps(d, indent=2))
            return 0
        lens = "fixed lens" if cam.fixed_lens else "interchangeable lenses"
        print(f"{cam.name}")
        print(f"  sensor          {cam.sensor_width_mm:g} x {cam.sensor_height_mm:g} mm")
        print(f"  image           {cam.image_width_px} x {cam.image_height_px} px")
        print(f"  pixel pitch     {cam.pixel_pitch_mm * 1000:.2f} µm")
        print(f"  crop factor     {cam.crop_factor:.2f}")
        print("  lenses          " + ", ".join(
            f"{f:g} mm ({cam.equivalent_focal_mm(f):.0f} mm equiv.)" for f in cam.focal_mm) + f" [{lens}]")
        print("  min interval    " + (f"{cam.min_interval_s:g} s" if cam.min_interval_s else "not known"))
        print("  weight          " + (f"{cam.weight_g:g} g" if cam.weight_g else "not known"))
        if cam.dji_payload:
            from .camera import DJI_AIRCRAFT

            print("  DJI WPML        " + ", ".join(f"{DJI_AIRCRAFT[c][0]} (--drone {c})" for c in cam.dji_aircraft)
                  + f"; payload {cam.dji_payload[0]}/{cam.dji_payload[1]}")
        print(f"  source          {cam.source}")
        return 0
    if args.action not in (None, "list"):
        raise InputError(f"flightplan cameras: unknown action {args.action!r}; use `list` or `show NAME`")
    cams = list(db)
    if args.json:
        keys = ("name", "sensor_width_mm", "sensor_height_mm", "image_width_px", "image_height_px",
                "focal_mm", "min_interval_s", "weight_g", "source")
        print(json.dumps([{k: c.to_dict()[k] for k in keys} for c in cams], indent=2))
        return 0
    rows = [("Camera", "Sensor (mm)", "Image (px)", "Crop", "Lenses (mm)", "Min interval (s)")]
    for c in cams:
        rows.append((
            c.name, f"{c.sensor_width_mm:g} x {c.sensor_height_mm:g}", f"{c.image_width_px} x {c.image_height_px}",
            f"{c.crop_factor:.2f}", ", ".join(f"{f:g}" for f in c.focal_mm),
            f"{c.min_interval_s:g}" if c.min_interval_s else "-",
        ))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())
    return 0


def _options_extent(args):
    """Dx, Dy (m) for the options table, and the area when one was given."""
    given = [x for x in (args.size, args.area, args.corners) if x is not None]
    if len(given) != 1:
        raise InputError("flightplan options: give exactly one of --size DXxDY, --area FILE or --corners NW;NE;SE;SW")
    if args.size is not None:
        return args.size[0], args.size[1], None
    from .area import SurveyArea

    if args.area is not None:
        area = SurveyArea.read(args.area, layer=args.layer, feature=args.feature)
    else:
        area = SurveyArea.from_corners(args.corners)
    return None, None, area


def cmd_options(args) -> int:
    from .options import flight_options, format_table, write_csv

    setup = _setup(args)
    dx, dy, area = _options_extent(args)
    home = None
    if args.home is not None:
        if area is None:
            raise InputError("--home needs a located area: give --corners or --area instead of --size")
        from .coords import parse_point

        lon, lat = parse_point(args.home)
        hx, hy = area.xy([lon], [lat])
        c = area.utm.centroid
        home = {"home_lonlat": [lon, lat], "home_to_centre_m": round(float(math.hypot(hx[0] - c.x, hy[0] - c.y)), 1)}
    if area is not None:
        from .plan import area_options

        table = area_options(area, setup, args.min_height, args.step, args.count)
    else:
        table = flight_options(setup, dx, dy, args.min_height, args.step, args.count)
    if args.csv:
        write_csv(table, args.csv)
    if args.plot:
        from .report import write_height_plot

        write_height_plot(setup, args.min_height, args.plot)
    if args.json:
        d = table.to_dict()
        if area is not None:
            d.update(utm_epsg=area.utm_epsg, area_m2=round(area.area_m2, 1))
        d.update(home or {})
        print(json.dumps(d, indent=2))
    else:
        print(format_table(table))
        if home:
            lon, lat = home["home_lonlat"]
            print(f"Home point {lat:.6f}, {lon:.6f}: {home['home_to_centre_m']:.0f} m from the area's centre.")
    return 0


def cmd_georef(args) -> int:
    from . import georef

    corner = None
    if args.camera:
        setup = _setup(args)
        corner = float(setup.at(args.height).footprint_diagonal_half_m)
    if args.target is not None:
        req = georef.requirement(args.target, args.height, args.speed, args.gnss_h, corner)
        if args.json:
            print(json.dumps(req.to_dict(), indent=2))
        else:
            print(f"For {req.target_m:g} m horizontal at {args.height:g} m and {args.speed:g} m/s with "
                  f"{args.gnss_h:g} m GNSS, each remaining term may take {req.share_m:.3f} m:")
            print(f"  roll/pitch sigma  <= {req.roll_pitch_deg:.4f} deg")
            if req.yaw_deg is not None:
                print(f"  yaw sigma         <= {req.yaw_deg:.4f} deg (at the image corner, {corner:.1f} m from nadir)")
            if req.sync_ms is not None:
                print(f"  time sync         <= {req.sync_ms:.2f} ms")
        return 0
    b = georef.budget(args.height, args.speed, args.gnss_h, args.gnss_v, args.roll_pitch_deg, args.yaw_deg,
                      args.sync_ms / 1000.0, corner)
    lever = None
    if args.lever_arm is not None:
        import numpy as np

        lever = georef.camera_centre_from_antenna(np.zeros(3), args.lever_arm, args.roll_deg, args.pitch_deg,
                                                  args.heading_deg)
    if args.json:
        d = b.to_dict()
        out = {k: d[k] for k in ("position_m", "tilt_m", "yaw_m", "sync_m", "horizontal_m", "vertical_m")}
        out.update(position_v_m=b.position_v_m, tilt_v_m=b.tilt_v_m, corner_distance_m=b.corner_distance_m)
        if lever is not None:
            out["camera_offset_ned_m"] = [float(x) for x in lever]
        print(json.dumps(out, indent=2))
        return 0
    print(f"Direct georeferencing budget at {args.height:g} m above ground, {args.speed:g} m/s (1 sigma, metres)")
    rows = [
        ("GNSS position", b.position_h_m, b.position_v_m),
        (f"tilt (roll/pitch {args.roll_pitch_deg:g} deg)", b.tilt_m, b.tilt_v_m),
        (f"yaw ({args.yaw_deg:g} deg, image corner)", b.yaw_m, 0.0),
        (f"sync ({args.sync_ms:g} ms)", b.sync_m, 0.0),
        ("combined", b.horizontal_m, b.vertical_m),
    ]
    print(f"  {'term':34s} {'horizontal':>10s} {'vertical':>9s}")
    for name, h, v in rows:
        print(f"  {name:34s} {h:10.3f} {v:9.3f}")
    if corner is None:
        print("  (no camera given: yaw and the vertical tilt term need the footprint; add --camera)")
    if lever is not None:
        n, e, d = lever
        print(f"  lever arm: camera centre = antenna + ({n:+.3f} N, {e:+.3f} E, {d:+.3f} D) m")
    return 0


# --- the parser -----------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="flightplan", description="Photogrammetric flight planning for UAV surveys.")
    p.add_argument("--version", action="version", version=f"flightplan {__version__}")
    p.add_argument("--cameras", action="append", metavar="FILE", help="extra camera file (TOML); repeatable")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    c = sub.add_parser("cameras", help="list the camera database, or show one camera")
    c.add_argument("action", nargs="?", choices=("list", "show"), help="list (default) or show NAME")
    c.add_argument("name", nargs="*", help="camera name for show")
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.set_defaults(func=cmd_cameras)

    o = sub.add_parser("options", help="the WADE_flight2014 options table for an area")
    a = o.add_argument_group("the area (one of)")
    a.add_argument("--size", type=_size, help="Dx x Dy in metres, e.g. 100x60")
    a.add_argument("--area", metavar="FILE", help="survey area file (KML, KMZ, GeoJSON, GeoPackage, Shapefile)")
    a.add_argument("--corners", metavar="NW;NE;SE;SW", help="four corners, each LAT,LON in decimal degrees or DMS")
    a.add_argument("--layer", help="layer of the area file")
    a.add_argument("--feature", help="feature of the area file, by name")
    a.add_argument("--home", metavar="LAT,LON", help="home point (decimal degrees or DMS): its distance to the area")
    _add_imaging(o)
    o.add_argument("--min-height", type=METRES, required=True, help="lowest flying height in m")
    o.add_argument("--step", type=STEP, default=5.0, help="height step in m (default 5)")
    o.add_argument("--count", type=_count, default=8, help="number of heights (default 8)")
    o.add_argument("--json", action="store_true", help="machine-readable output")
    o.add_argument("--csv", metavar="FILE", help="also write the table as CSV")
    o.add_argument("--plot", metavar="FILE.png", help="draw GSD and accuracy against height (thesis figs. 23, 25)")
    o.set_defaults(func=cmd_options)

    g = sub.add_parser("georef", help="direct georeferencing error budget")
    g.add_argument("--height", type=METRES, required=True, help="flying height above ground (m)")
    g.add_argument("--speed", type=_number("speed (m/s)", 0, 100), required=True, help="ground speed (m/s)")
    g.add_argument("--gnss-h", type=_number("GNSS horizontal sigma (m)", 0, 1000), required=True,
                   help="GNSS horizontal sigma (m)")
    g.add_argument("--gnss-v", type=_number("GNSS vertical sigma (m)", 0, 1000), required=True,
                   help="GNSS vertical sigma (m)")
    g.add_argument("--roll-pitch-deg", type=_number("roll/pitch sigma (deg)", 0, 45), default=0.0)
    g.add_argument("--yaw-deg", type=_number("yaw sigma (deg)", 0, 45), default=0.0)
    g.add_argument("--sync-ms", type=_number("sync error (ms)", 0, 60_000), default=0.0, help="camera/GNSS time offset (ms)")
    g.add_argument("--lever-arm", type=_triple, help="camera-to-antenna vector X,Y,Z in the body frame (m)")
    g.add_argument("--roll-deg", type=_number("roll (deg)", -180, 180), default=0.0, help="attitude for the lever arm")
    g.add_argument("--pitch-deg", type=_number("pitch (deg)", -90, 90), default=0.0)
    g.add_argument("--heading-deg", type=_number("heading (deg)", -360, 360), default=0.0)
    g.add_argument("--target", type=_number("target accuracy (m)", 0, 1000, low_open=True),
                   help="inverse: what attitude and sync a horizontal target (m) needs")
    g.add_argument("--camera", help="camera, for the footprint (yaw term)")
    g.add_argument("--focal", type=POSITIVE_MM)
    g.add_argument("--json", action="store_true")
    g.set_defaults(func=cmd_georef, forward=80.0, side=60.0, epoch=2.0, long_side="along", pixel_error=0.5)

    from .cli_plan import add_plan_commands

    add_plan_commands(sub)
    return p


#: Options whose values are coordinates that may start with a minus sign (southern or
#: western hemispheres): "--home -32.9,151.7" is read as "--home=-32.9,151.7".
_COORD_OPTIONS = ("--corners", "--home")


def _join_negative_values(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _COORD_OPTIONS and i + 1 < len(argv) and re.match(r"^-\d", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _terminate(signum, frame):
    raise KeyboardInterrupt  # unwinds through the staged outputs, which remove their temporary files


def main(argv=None) -> int:
    import signal

    parser = build_parser()
    if argv is None:  # the command itself, not a caller's main(argv)
        signal.signal(signal.SIGTERM, _terminate)
    try:
        argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
        args = parser.parse_args(argv)
        if getattr(args, "command", None) is None:
            parser.print_help()
            return EXIT_USAGE
        return args.func(args) or 0
    except FlightPlanError as exc:
        print(f"flightplan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # a full disk, a vanished folder: the run wrote nothing
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"flightplan: error: cannot write{where}: {exc.strerror or exc}; nothing was written", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("flightplan: interrupted; no output was written", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
