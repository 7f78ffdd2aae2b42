"""``flightplan georef``: the direct georeferencing error budget, or what a target needs."""

from __future__ import annotations

import argparse
import json

from .args import METRES, POSITIVE_MM, Parser, number_type, triple_type
from .args import setup_from_args as _setup


def add_command(sub: argparse._SubParsersAction[Parser]) -> None:
    g = sub.add_parser("georef", help="direct georeferencing error budget")
    g.add_argument("--height", type=METRES, required=True, help="flying height above ground (m)")
    g.add_argument("--speed", type=number_type("speed (m/s)", 0, 100), required=True, help="ground speed (m/s)")
    g.add_argument(
        "--gnss-h",
        type=number_type("GNSS horizontal sigma (m)", 0, 1000),
        required=True,
        help="GNSS horizontal sigma (m)",
    )
    g.add_argument(
        "--gnss-v", type=number_type("GNSS vertical sigma (m)", 0, 1000), required=True, help="GNSS vertical sigma (m)"
    )
    g.add_argument("--roll-pitch-deg", type=number_type("roll/pitch sigma (deg)", 0, 45), default=0.0)
    g.add_argument("--yaw-deg", type=number_type("yaw sigma (deg)", 0, 45), default=0.0)
    g.add_argument(
        "--sync-ms", type=number_type("sync error (ms)", 0, 60_000), default=0.0, help="camera/GNSS time offset (ms)"
    )
    g.add_argument("--lever-arm", type=triple_type, help="camera-to-antenna vector X,Y,Z in the body frame (m)")
    g.add_argument(
        "--roll-deg", type=number_type("roll (deg)", -180, 180), default=0.0, help="attitude for the lever arm"
    )
    g.add_argument("--pitch-deg", type=number_type("pitch (deg)", -90, 90), default=0.0)
    g.add_argument("--heading-deg", type=number_type("heading (deg)", -360, 360), default=0.0)
    g.add_argument(
        "--target",
        type=number_type("target accuracy (m)", 0, 1000, low_open=True),
        help="inverse: what attitude and sync a horizontal target (m) needs",
    )
    g.add_argument("--camera", help="camera, for the footprint (yaw term)")
    g.add_argument("--focal", type=POSITIVE_MM)
    g.add_argument("--json", action="store_true")
    g.set_defaults(func=cmd_georef, forward=80.0, side=60.0, epoch=2.0, long_side="along", pixel_error=0.5)


def cmd_georef(args: argparse.Namespace) -> int:
    from .. import georef

    corner = None
    if args.camera:
        setup = _setup(args)
        corner = float(setup.at(args.height).footprint_diagonal_half_m)
    if args.target is not None:
        req = georef.requirement(args.target, args.height, args.speed, args.gnss_h, corner)
        if args.json:
            print(json.dumps(req.to_dict(), indent=2))
        else:
            print(
                f"For {req.target_m:g} m horizontal at {args.height:g} m and {args.speed:g} m/s with "
                f"{args.gnss_h:g} m GNSS, each remaining term may take {req.share_m:.3f} m:"
            )
            print(f"  roll/pitch sigma  <= {req.roll_pitch_deg:.4f} deg")
            if req.yaw_deg is not None:
                print(f"  yaw sigma         <= {req.yaw_deg:.4f} deg (at the image corner, {corner:.1f} m from nadir)")
            if req.sync_ms is not None:
                print(f"  time sync         <= {req.sync_ms:.2f} ms")
        return 0
    b = georef.budget(
        args.height,
        args.speed,
        args.gnss_h,
        args.gnss_v,
        args.roll_pitch_deg,
        args.yaw_deg,
        args.sync_ms / 1000.0,
        corner,
    )
    lever = None
    if args.lever_arm is not None:
        import numpy as np

        lever = georef.camera_centre_from_antenna(
            np.zeros(3), args.lever_arm, args.roll_deg, args.pitch_deg, args.heading_deg
        )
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
