"""``flightplan compare``: several cameras and lenses side by side for one area."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import TYPE_CHECKING, TypedDict

from ..errors import InputError
from .args import Parser, add_area, add_field, add_height, add_imaging, load_area
from .args import camera_db as _camera_db

if TYPE_CHECKING:
    from ..area import SurveyArea
    from ..imaging import ImagingSetup
    from ..model import PlanSettings


def add_command(sub: argparse._SubParsersAction[Parser]) -> None:
    c = sub.add_parser("compare", help="several cameras and lenses side by side for one area")
    add_area(c)
    c.add_argument(
        "--setup",
        action="append",
        required=True,
        metavar="CAMERA@FOCAL",
        help='a camera and lens, e.g. "Sony SLT-A99@20"; repeat for each choice',
    )
    add_height(c)
    add_imaging(c, camera=False, auto_side=True)
    add_field(c, "outside_weight", metavar="W")
    c.add_argument("--json", action="store_true")
    c.add_argument("--plot", metavar="FILE.png", help="draw the comparison as a bar chart")
    c.set_defaults(func=cmd_compare)


def parse_setup(text: str) -> tuple[str, float | None]:
    """``CAMERA@FOCAL`` (or ``CAMERA`` for a fixed lens) -> (name, focal or None)."""
    name, _, focal = text.rpartition("@") if "@" in text else (text, "", "")
    if not name.strip():
        raise InputError(f'--setup {text!r}: write CAMERA@FOCAL, e.g. "Sony SLT-A99@20"')
    if focal:
        try:
            return name.strip(), float(focal)
        except ValueError:
            raise InputError(f"--setup {text!r}: the focal length after @ must be millimetres") from None
    return name.strip(), None


class CompareRow(TypedDict):
    """One setup's plan in numbers (:func:`compare_rows`)."""

    setup: str
    camera: str
    focal_mm: float
    height_m: float
    images: int
    strips: int
    flight_time_min: float
    gsd_mm: float
    sigma_xy_mm: float
    sigma_z_mm: float


def compare_rows(
    area: SurveyArea, setups: Sequence[tuple[str, ImagingSetup]], settings: PlanSettings
) -> list[CompareRow]:
    from ..plan import plan_survey

    rows: list[CompareRow] = []
    for label, setup in setups:
        p = plan_survey(area, setup, settings)
        s = p.summary()
        rows.append(
            {
                "setup": label,
                "camera": setup.camera.name,
                "focal_mm": setup.focal_mm,
                "height_m": s.height_m,
                "images": s.images,
                "strips": s.strips,
                "flight_time_min": s.flight_time_min,
                "gsd_mm": s.gsd_cm * 10,
                "sigma_xy_mm": s.sigma_xy_mm,
                "sigma_z_mm": s.sigma_z_mm,
            }
        )
    return rows


def cmd_compare(args: argparse.Namespace) -> int:
    from ..imaging import ImagingSetup
    from ..plan import PlanSettings

    area = load_area(args)
    db = _camera_db(args)
    setups: list[tuple[str, ImagingSetup]] = []
    for text in args.setup:
        name, focal = parse_setup(text)
        cam = db.get(name)
        f = cam.resolve_focal(focal)
        setups.append(
            (
                f"{cam.name} {f:g} mm",
                ImagingSetup(
                    cam,
                    f,
                    forward=args.forward / 100,
                    side=args.side / 100,
                    epoch_s=args.epoch if args.epoch is not None else cam.default_interval_s,
                    pixel_error=args.pixel_error,
                ),
            )
        )
    settings = PlanSettings(
        height_m=args.height,
        gsd_m=args.gsd / 100 if args.gsd is not None else None,
        long_side=args.long_side,
        outside_weight=args.outside_weight,
    )
    rows = compare_rows(area, setups, settings)
    if args.plot:
        from pathlib import Path

        from ..atomic import staged
        from ..report_figures import compare_chart, png_bytes

        with staged([Path(args.plot)]) as (tmp,):
            tmp.write_bytes(png_bytes(compare_chart(rows)))
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    head = ("Setup", "Height (m)", "Images", "Strips", "Time (min)", "GSD (mm)", "σxy (mm)", "σz (mm)")
    table = [head] + [
        (
            r["setup"],
            f"{r['height_m']:.1f}",
            str(r["images"]),
            str(r["strips"]),
            f"{r['flight_time_min']:.1f}",
            f"{r['gsd_mm']:.1f}",
            f"{r['sigma_xy_mm']:.1f}",
            f"{r['sigma_z_mm']:.1f}",
        )
        for r in rows
    ]
    widths = [max(len(t[i]) for t in table) for i in range(len(head))]
    for t in table:
        print("  ".join(x.ljust(widths[0]) if i == 0 else x.rjust(widths[i]) for i, x in enumerate(t)))
    if args.plot:
        print(f"wrote {args.plot}")
    return 0
