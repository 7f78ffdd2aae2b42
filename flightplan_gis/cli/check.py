"""``flightplan check``: a folder of flown photos against the overlap promise; the gaps, why,
and a plan that flies them again."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError
from ..export import FORMATS, every_format, mission_formats, parse_formats
from ..fields import render
from .args import METRES, PERCENT, POSITIVE_MM, Parser, add_area, add_field, camera_db, load_area, number_type

if TYPE_CHECKING:
    import numpy as np

    from ..area import SurveyArea
    from ..check.verdict import CheckResult
    from ..choices import Format
    from ..ground_control import Found
    from ..imaging import ImagingSetup
    from ..model import FlightPlan, PlanSettings
    from ..photos import Photo
    from ..plan_file import WrittenPlan
    from ..terrain import Dem

    #: per planned strip: (strip, stations planned, stations with a photo taken)
    PerStrip = list[tuple[int, int, int]]

#: ``check --exit-code``: the exit status when the promise has gaps (as ``git diff --exit-code``)
GAPS_FOUND = 1


def add_command(sub: argparse._SubParsersAction[Parser]) -> None:
    c = sub.add_parser("check", help="check a flight's photos against the overlap promise: gaps, causes, reflight")
    c.add_argument("photos", metavar="PHOTOS_DIR", help="folder of the flight's photos (JPEG, TIFF, DNG)")
    add_area(c, positional=False)
    c.add_argument(
        "--plan",
        metavar="PLAN.gpkg",
        help="the plan's GeoPackage: its camera, height and overlaps, and the planned-versus-taken count per strip",
    )
    g = c.add_argument_group("camera and plan (default: from --plan, else the photos' EXIF)")
    g.add_argument("--camera", help="camera name from `flightplan cameras` (default: the photos' EXIF make and model)")
    g.add_argument("--focal", type=POSITIVE_MM, help="lens focal length in mm (default: the photos' EXIF)")
    g.add_argument(
        "--height", type=METRES, help="planned height above ground (m; default: the plan's, else the photos' median)"
    )
    g.add_argument("--forward", type=PERCENT, help="planned forward overlap in %% (default: the plan's, else 80)")
    g.add_argument("--side", type=PERCENT, help="planned side overlap in %% (default: the plan's, else 60)")
    add_field(g, "mount_pitch_deg")
    g.add_argument(
        "--crosshatch",
        action="store_true",
        help="the flight had a second pass at 90 degrees: keep the promise in each (default: the plan's)",
    )
    t = c.add_argument_group("ground")
    t.add_argument(
        "--dem",
        metavar="FILE",
        help="GeoTIFF DEM: project the footprints onto it (default: level ground at the take-off point)",
    )
    t.add_argument(
        "--home",
        metavar="LAT,LON",
        help="take-off point: its ground on the DEM places the photos; the reflight starts there",
    )
    t.add_argument(
        "--home-alt",
        type=number_type("home elevation (m)", -500, 9000),
        metavar="M",
        help="take-off point's ground elevation (m), in the DEM's heights (above sea level without a DEM)",
    )
    gc = c.add_argument_group("ground control")
    gc.add_argument(
        "--gcps",
        metavar="FILE",
        help="the surveyed ground control points and checkpoints (a plan's _gcps.csv, a CSV with lon and lat "
        "columns, or a points file): which photos see each, and which are seen by too few",
    )
    add_field(gc, "gcp_images", metavar="N")
    add_field(gc, "gcp_strips", metavar="N")
    o = c.add_argument_group("output")
    o.add_argument(
        "--out", metavar="DIR", help="write check.gpkg, check.kml and check_report.html (and the reflight) into DIR"
    )
    o.add_argument("--reflight", action="store_true", help="also plan a flight over the gaps alone (needs --out)")
    o.add_argument(
        "--exit-code",
        action="store_true",
        help=f"exit with {GAPS_FOUND} when the promise has gaps (0 when it is kept everywhere; 2 is bad input)",
    )
    o.add_argument(
        "--format",
        default="kml,gpkg,csv",
        help=f"reflight outputs: any of {','.join(FORMATS)} or all (default kml,gpkg,csv)",
    )
    o.add_argument("--json", action="store_true", help="print the verdict as JSON")
    c.set_defaults(func=cmd_check)


def _setup(
    args: argparse.Namespace, photos: Sequence[Photo], plan: WrittenPlan | None
) -> tuple[ImagingSetup, tuple[str, ...]]:
    """The camera (--camera, the plan's, else the photos' EXIF), lens and overlaps, as the
    photos were taken (:func:`..check.as_taken`), and what was changed from the plan's."""
    from ..check import as_taken, camera_of, focal_of
    from ..imaging import ImagingSetup

    db = camera_db(args)
    cam = db.get(args.camera) if args.camera else db.get(plan.summary.camera) if plan else camera_of(db, photos)
    focal = (
        cam.resolve_focal(args.focal)
        if args.focal
        else (cam.resolve_focal(plan.summary.focal_mm) if plan else focal_of(cam, photos))
    )
    notes: tuple[str, ...] = ()
    if not args.camera and not args.focal:
        cam, focal, notes = as_taken(db, photos, cam, focal, "the plan" if plan else "the database")
    forward = args.forward if args.forward is not None else plan.summary.forward_overlap_pct if plan else 80.0
    side = args.side if args.side is not None else plan.summary.side_overlap_pct if plan else 60.0
    long_side = plan.summary.long_side if plan else "along"
    # the check has no use for a planned interval (the photos' times say what was flown): the
    # plan's, else the camera's own default, never one below the camera's minimum
    epoch = plan.summary.epoch_s if plan and plan.summary.epoch_s is not None else cam.default_interval_s
    return ImagingSetup(
        camera=cam, focal_mm=focal, forward=forward / 100.0, side=side / 100.0, epoch_s=epoch, long_side=long_side
    ), notes


def _home_ground(args: argparse.Namespace, area: SurveyArea, dem: Dem | None) -> float | None:
    """The take-off point's ground elevation: --home-alt, else --home sampled on the DEM
    (without a DEM --home only starts the reflight)."""
    if args.home_alt is not None:
        given: float = args.home_alt
        return given
    if args.home and dem is not None:
        from ..coords import parse_point

        lon, lat = parse_point(args.home)
        x, y = area.xy([lon], [lat])
        return float(dem.sample_checked(x, y, area.utm_epsg, "take-off point")[0])
    return None


def _planned_height(args: argparse.Namespace, plan: WrittenPlan | None) -> tuple[float | None, str]:
    if args.height is not None:
        return args.height, "--height"
    if plan:
        return plan.summary.height_m, "the plan"
    return None, "the photos' median"


def _reflight_terrain(args: argparse.Namespace, plan: WrittenPlan | None, dem: Dem | None) -> str | None:
    """The reflight's terrain mode: the plan's over its DEM (which --dem must give again), or
    strip mode over a --dem without a plan; None for flat ground."""
    terrain = (plan.summary.terrain or None) if plan else None
    if terrain and dem is None:
        raise InputError(
            f"the plan flew over a DEM ({terrain} mode): give the same --dem for the reflight, or leave --reflight out"
        )
    if terrain is None and dem is not None and not plan:
        return "strip"
    return terrain


def _reflight_settings(
    args: argparse.Namespace,
    plan: WrittenPlan | None,
    dem: Dem | None,
    terrain: str | None,
    setup: ImagingSetup,
    height: float,
    crosshatch: bool,
) -> PlanSettings:
    """The reflight's settings: the plan's height, sensor side, crosshatch, terrain and weight
    on the path outside, from --home or the plan's take-off point."""
    from ..coords import parse_point
    from ..plan import PlanSettings

    home = None
    if args.home:
        home = parse_point(args.home)
    elif plan and plan.summary.home_lonlat:
        hlon, hlat = plan.summary.home_lonlat
        home = (float(hlon), float(hlat))
    settings = PlanSettings(
        height_m=height,
        long_side=setup.long_side,
        crosshatch=crosshatch,
        home_lonlat=home,
        dem=dem if terrain else None,
        terrain=terrain or "strip",
    )
    if plan is not None and plan.summary.outside_weight is not None:  # a plan written before it was: the default
        settings = dataclasses.replace(settings, outside_weight=plan.summary.outside_weight)
    return settings


def run_check(
    args: argparse.Namespace,
) -> tuple[
    CheckResult,
    SurveyArea,
    list[tuple[str, str]],
    ImagingSetup,
    tuple[float, str],
    PerStrip | None,
    list[Path],
    FlightPlan | None,
]:
    """Read, check and (with --out) write: the result, the area, the skipped files, the
    setup, the planned height and its source, planned-versus-taken, the files, the reflight."""
    from ..check import check_photos, planned_vs_taken
    from ..errors import require
    from ..photos import as_mounted, read_photos
    from ..plan_file import read_plan

    require("PIL", "photos", "the photo check")  # before any work, with the extra to install
    if getattr(args, "out", None):
        require("matplotlib", "photos", "the check's report")

    if args.reflight and not args.out:
        raise InputError("--reflight writes a plan: give --out DIR too")
    formats = parse_formats(args.format)
    if args.area is None and args.corners is None and args.plan:
        args.area = args.plan  # the plan's GeoPackage holds its survey_area
    area = load_area(args)
    plan = read_plan(args.plan) if args.plan else None
    photos, skipped = read_photos(args.photos)
    photos = as_mounted(photos, args.mount_pitch)
    setup, taken = _setup(args, photos, plan)
    dem = None
    if args.dem:
        from ..terrain import Dem, margin_for

        # as far as the highest photo's footprint reaches (a fixed 200 m let the rays of photos
        # flown high run off the DEM, where the ground is taken as the one below the camera)
        highest = max([p.rel_alt_m for p in photos if p.rel_alt_m is not None and p.rel_alt_m > 0] or [0.0])
        reach = max(args.height or 0.0, highest)
        dem = Dem.open(args.dem, area.utm, area.utm_epsg, margin_m=margin_for(setup, reach or None))
    home = _home_ground(args, area, dem)
    height, height_from = _planned_height(args, plan)
    terrain = _reflight_terrain(args, plan, dem) if args.reflight else None
    crosshatch = args.crosshatch or bool(plan and plan.summary.crosshatch)
    result = check_photos(photos, area, setup, height, dem=dem, home_ground_m=home, crosshatch=crosshatch)
    if taken:
        result = dataclasses.replace(result, warnings=tuple(taken) + result.warnings)
    skipped = list(skipped) + list(result.dropped)  # the copies, the shots on the ground, the level ones
    height = result.planned_height_m
    per_strip = None
    if plan:
        x, y = area.xy(plan.lon, plan.lat)
        per_strip = planned_vs_taken(result, x, y, plan.strip, float(setup.at(height).base_m))
    settings = _reflight_settings(args, plan, dem, terrain, setup, height, crosshatch) if args.reflight else None
    written, again = (
        _write(args, result, area, skipped, settings, setup, formats, per_strip) if args.out else ([], None)
    )
    return result, area, skipped, setup, (height, height_from), per_strip, written, again


def _write(
    args: argparse.Namespace,
    result: CheckResult,
    area: SurveyArea,
    skipped: list[tuple[str, str]],
    settings: PlanSettings | None,
    setup: ImagingSetup,
    formats: list[Format],
    per_strip: PerStrip | None,
) -> tuple[list[Path], FlightPlan | None]:
    from ..atomic import staged
    from ..check import reflight_area
    from ..check.layers import layers, summary, write_kml
    from ..check.report import render_html
    from ..export import write_outputs
    from ..export.gpkg import write_layers
    from ..plan import plan_survey

    out = Path(args.out)
    finals = [out / "check.gpkg", out / "check.kml", out / "check_report.html"]
    written: list[Path] = list(finals)
    again: FlightPlan | None = None
    with staged(finals) as (gpkg, kml, report):
        write_layers(layers(result, area, skipped), gpkg)
        write_kml(result, area, kml)
        if args.reflight:
            gaps = reflight_area(result, area)
            if gaps is not None:
                assert settings is not None  # made with --reflight
                again = plan_survey(gaps, setup, settings)
        report.write_text(
            render_html(result, area, summary(result, area, skipped), skipped, per_strip, again), encoding="utf-8"
        )
        if again is not None:
            formats, notes = mission_formats(again, formats, None, every=every_format(args.format))
            for note in notes:
                print(f"flightplan: note: reflight: {note}", file=sys.stderr)
            written += write_outputs(again, out, formats)
    return written, again


def format_verdict(
    result: CheckResult,
    area: SurveyArea,
    skipped: Sequence[tuple[str, str]],
    setup: ImagingSetup,
    height: tuple[float, str],
    per_strip: PerStrip | None,
    again: FlightPlan | None = None,
) -> str:
    from ..check.faults import Fault
    from ..check.layers import summary

    s = summary(result, area, skipped)
    rule = result.rules()
    h, h_from = height
    lines = [
        f"Survey area   {area.name}: {s['area_m2']:,.0f} m² ({s['area_m2'] / 1e4:.2f} ha), UTM EPSG:{area.utm_epsg}",
        f"Camera        {setup.camera.name}, {setup.focal_mm:g} mm; planned {h:.1f} m above ground ({h_from}), "
        f"GSD {s['planned_gsd_cm']:.2f} cm",
        f"Heights       {s['heights']}",
        f"Photos        {s['photos']} read, {s['skipped']} skipped, {s['usable']} usable, "
        f"{s['outside_area']} outside the area, {s['strips']} strips flown",
        f"Flagged       {s['too_high']} too high ({rule[Fault.TOO_HIGH]}), {s['tilted']} tilted "
        f"({rule[Fault.TILTED]}), {s['blurred']} blurred ({rule[Fault.BLURRED]})",
        f"GSD           median {s['gsd_cm_median']:.2f} cm, worst {s['gsd_cm_max']:.2f} cm "
        f"(planned {s['planned_gsd_cm']:.2f}); blur worst {s['blur_px_max']:.2f} px",
        f"Promise       {s['forward_images']} photos of one strip and {s['side_strips']} strips: kept on "
        f"{s['promised_pct']:.2f} % of the area",
    ]
    if result.gaps:
        by = ", ".join(f"{c} {m:,.0f} m²" for c, m in s["gap_m2_by_cause"].items())
        lines.append(f"Gaps          {s['gaps']}, {s['gap_m2']:,.0f} m²: {by}")
    else:
        lines.append("Gaps          none")
    if per_strip:
        short = [(st, n, t) for st, n, t in per_strip if t < n]
        lines.append(
            f"Plan          {sum(n for _, n, _ in per_strip)} stations planned, "
            f"{sum(t for _, _, t in per_strip)} taken; "
            + (
                "every strip complete"
                if not short
                else "short: " + ", ".join(f"strip {st} {t}/{n}" for st, n, t in short)
            )
        )
    if again is not None:
        lines.append(
            f"Reflight      {again.images} images on {again.strips} strips over the gaps, "
            f"{again.flight_time_s / 60:.1f} min, promise kept on {100 * again.coverage.promised:.1f} % of them"
        )
    return "\n".join(lines)


def _points_found(
    args: argparse.Namespace,
    points: tuple[np.ndarray, np.ndarray, list[str]] | None,
    result: CheckResult,
    area: SurveyArea,
) -> list[Found] | None:
    """The surveyed points of ``--gcps`` (``points``: their lon, lat and names) in the photos
    (None without them)."""
    if points is None:
        return None
    from ..ground_control import found_in_photos

    lon, lat, names = points
    x, y = area.xy(lon, lat)
    from .plan import whole

    return found_in_photos(
        result, x, y, names, whole("gcp_images", args.gcp_images), whole("gcp_strips", args.gcp_strips)
    )


def cmd_check(args: argparse.Namespace) -> int:
    points = None
    if getattr(args, "gcps", None):
        from ..area_files import read_points

        points = read_points(args.gcps)  # read before the photos: a bad file is said at once
    result, area, skipped, setup, height, per_strip, written, again = run_check(args)
    found = _points_found(args, points, result, area)
    if args.json:
        from ..check.layers import summary

        out: dict[str, object] = dict(summary(result, area, skipped))  # and more keys below
        out["gap_polygons"] = [{"cause": g.cause, "area_m2": round(g.area_m2, 1)} for g in result.gaps]
        if per_strip:
            out["per_strip"] = [{"strip": s, "planned": n, "taken": t} for s, n, t in per_strip]
        out["skipped_files"] = [{"file": f, "why": w} for f, w in skipped]
        out["warnings"] = [render(w) for w in result.warnings]
        out["outputs"] = [str(w) for w in written]
        if found is not None:
            out["ground_control"] = [
                {"name": f.name, "photos": list(f.photos), "strips": f.strips, "too_few": f.too_few} for f in found
            ]
        if again is not None:
            out["reflight"] = {
                "images": again.images,
                "strips": again.strips,
                "flight_time_min": round(again.flight_time_s / 60, 2),
                "promised_pct": round(100 * again.coverage.promised, 2),
            }
        print(json.dumps(out, indent=2))
    else:
        print(format_verdict(result, area, skipped, setup, height, per_strip, again))
        if found is not None:
            from ..ground_control import found_lines

            for line in found_lines(found, int(args.gcp_images), int(args.gcp_strips)):
                print(line)
        for w in written:
            print(f"wrote {w}")
    for f, why in skipped:
        print(f"flightplan: warning: skipped {f}: {why}", file=sys.stderr)
    for said in result.warnings:
        print(f"flightplan: warning: {render(said)}", file=sys.stderr)
    for gcp in found or []:
        if gcp.too_few:
            print(
                f"flightplan: warning: point {gcp.name} is in {len(gcp.photos)} photos from {gcp.strips} strip(s), "
                f"fewer than the {int(args.gcp_images)} photos from {int(args.gcp_strips)} strips the rules ask",
                file=sys.stderr,
            )
    if args.reflight and not result.gaps:
        print("flightplan: note: no gaps, no reflight to plan", file=sys.stderr)
    return GAPS_FOUND if args.exit_code and result.gaps else 0
