"""``flightplan cameras``: the camera database, or one camera."""

from __future__ import annotations

import argparse
import json

from ..errors import InputError
from .args import Parser
from .args import camera_db as _camera_db


def add_command(sub: argparse._SubParsersAction[Parser]) -> None:
    c = sub.add_parser("cameras", help="list the camera database, or show one camera")
    c.add_argument("action", nargs="?", choices=("list", "show"), help="list (default) or show NAME")
    c.add_argument("name", nargs="*", help="camera name for show")
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.set_defaults(func=cmd_cameras)


def cmd_cameras(args: argparse.Namespace) -> int:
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
        print(
            "  lenses          "
            + ", ".join(f"{f:g} mm ({cam.equivalent_focal_mm(f):.0f} mm equiv.)" for f in cam.focal_mm)
            + f" [{lens}]"
        )
        print("  min interval    " + (f"{cam.min_interval_s:g} s" if cam.min_interval_s else "not known"))
        print("  weight          " + (f"{cam.weight_g:g} g" if cam.weight_g else "not known"))
        if cam.dji_payload:
            from ..camera import DJI_AIRCRAFT

            print(
                "  DJI WPML        "
                + ", ".join(f"{DJI_AIRCRAFT[c][0]} (--drone {c})" for c in cam.dji_aircraft)
                + f"; payload {cam.dji_payload[0]}/{cam.dji_payload[1]}"
            )
        print(f"  source          {cam.source}")
        return 0
    if args.action not in (None, "list"):
        raise InputError(f"flightplan cameras: unknown action {args.action!r}; use `list` or `show NAME`")
    cams = list(db)
    if args.json:
        keys = (
            "name",
            "sensor_width_mm",
            "sensor_height_mm",
            "image_width_px",
            "image_height_px",
            "focal_mm",
            "min_interval_s",
            "weight_g",
            "source",
        )
        print(json.dumps([{k: c.to_dict()[k] for k in keys} for c in cams], indent=2))
        return 0
    rows = [("Camera", "Sensor (mm)", "Image (px)", "Crop", "Lenses (mm)", "Min interval (s)")]
    for c in cams:
        rows.append(
            (
                c.name,
                f"{c.sensor_width_mm:g} x {c.sensor_height_mm:g}",
                f"{c.image_width_px} x {c.image_height_px}",
                f"{c.crop_factor:.2f}",
                ", ".join(f"{f:g}" for f in c.focal_mm),
                f"{c.min_interval_s:g}" if c.min_interval_s else "-",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())
    return 0
