"""``flightplan plan`` and ``flightplan report``: plan an area, print the summary, write the
outputs or the report."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..camera import DJI_AIRCRAFT
from ..choices import Airframe, AltFrame, Firmware, Format, TerrainMode
from ..errors import InputError
from ..export import FORMATS, parse_formats
from ..fields import render
from ..summary_text import as_flown_lines, summary_lines
from .args import Parser, add_area, add_field, add_height, add_imaging, load_area
from .args import setup_from_args as _setup

if TYPE_CHECKING:
    from ..area import SurveyArea
    from ..corridor import Corridor
    from ..export.common import MissionOptions
    from ..hooks import Progress as ProgressHook
    from ..model import FlightPlan

#: What ``plan --out`` writes when no --format is given.
DEFAULT_FORMATS = "kml,gpkg,csv"


def add_commands(sub: argparse._SubParsersAction[Parser]) -> None:
    """``plan`` and ``report``."""
    p = sub.add_parser("plan", help="plan a survey area: strips, camera stations, outputs")
    _add_plan_args(p)
    o = p.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print the summary as JSON")
    o.add_argument("--out", metavar="DIR", help="write outputs into DIR")
    o.add_argument("--format", help=f"outputs: any of {','.join(FORMATS)} or all (default {DEFAULT_FORMATS})")
    o.add_argument(
        "--crs", choices=("utm", "wgs84"), default="utm", help="GeoPackage CRS (default the plan's UTM zone)"
    )
    o.add_argument(
        "--alt-frame",
        choices=AltFrame.words(),
        default="home",
        help=".plan and WPL altitudes: relative to home (frame 3, default), AMSL (frame 0, needs --dem) "
        "or above the terrain (frame 10 for ArduPilot; for PX4 computed from --dem)",
    )
    o.add_argument(
        "--gpkg-frame",
        choices=AltFrame.words(),
        help="GeoPackage Z: above home, AMSL (needs --dem) or above the terrain "
        "(default: AMSL with --dem, else above home)",
    )
    o.add_argument(
        "--firmware",
        choices=Firmware.words(),
        default="px4",
        help=".plan autopilot: px4 (default) or ardupilot (QGroundControl's firmwareType)",
    )
    o.add_argument(
        "--qgc-survey",
        action="store_true",
        help="write the .plan's photo lines as QGroundControl's editable Survey item",
    )
    o.add_argument(
        "--drone", choices=tuple(DJI_AIRCRAFT), help="DJI aircraft of the WPML mission (default: the camera's only one)"
    )
    add_field(o, "home_alt_m", metavar="M")
    o.add_argument(
        "--footprints",
        default="auto",
        metavar="all|none|N",
        help="KML footprints: all, none, or every Nth (default: all up to 5000, thinned beyond)",
    )
    p.set_defaults(func=cmd_plan)

    r = sub.add_parser("report", help="the survey report: HTML and PDF with map, tables and plots")
    _add_plan_args(r)
    r.add_argument("--out", metavar="DIR", required=True, help="write NAME_report.html and NAME_report.pdf here")
    r.set_defaults(func=cmd_report)


def _add_plan_args(p: argparse.ArgumentParser) -> None:
    add_area(p)
    add_imaging(p, auto_side=True)
    add_height(p)
    f = p.add_argument_group("flight")
    add_field(f, "azimuth_deg")
    add_field(f, "crosshatch", action="store_true", help="add a second pass at 90 degrees")
    for name in ("max_speed_ms", "min_speed_ms", "turn_s", "turnaround_m"):
        add_field(f, name)
    add_field(f, "position_error_m", metavar="M")
    add_field(f, "home_lonlat", metavar="LAT,LON", help="take-off point")
    add_field(f, "endurance_min")
    add_field(f, "reserve")
    add_field(f, "no_fly", metavar="FILE", help="polygons the flight path must never enter")
    add_field(f, "stay_inside", action="store_true")
    add_field(f, "outside_weight", metavar="W")
    add_field(f, "dense_ends", action=argparse.BooleanOptionalAction, default=None)
    add_field(f, "height_warning_m")
    w = p.add_argument_group("wind")
    add_field(
        w,
        "wind",
        metavar="SPEED@FROM",
        help="the day's wind: m/s, and the direction it blows from in degrees from true north or as a compass "
        "point (8@270, 8@W); the plan's ground speeds, flight times and batteries follow it",
    )
    add_field(
        w,
        "airframe",
        choices=Airframe.words(),
        default=Airframe.MULTIROTOR.value,
        help="how the aircraft flies: a multirotor holds its ground speed in the wind and its camera on the track "
        "(turned to it where the long side lies along the strip), a fixed wing holds its airspeed, crabs, and flies "
        "its track with the camera as mounted; its missions are a fixed wing's (default multirotor)",
    )
    add_field(w, "max_wind_ms")
    add_field(w, "max_airspeed_ms")
    gc = p.add_argument_group("ground control")
    add_field(gc, "gcps", metavar="auto|N|FILE")
    add_field(gc, "checkpoints", metavar="N")
    add_field(gc, "gcp_images", metavar="N")
    add_field(gc, "gcp_strips", metavar="N")
    c = p.add_argument_group("corridor")
    add_field(
        c,
        "corridor_width_m",
        metavar="M",
        help="map a corridor this wide about a centreline: AREA is then a line (KML path, GeoJSON, "
        "GeoPackage or Shapefile line layer), or give --centreline",
    )
    c.add_argument(
        "--centreline", metavar="LAT,LON;LAT,LON;...", help="with --corridor-width: the centreline's points, in order"
    )
    t = p.add_argument_group("terrain")
    t.add_argument("--dem", metavar="FILE", help="GeoTIFF DEM (any CRS): heights above the real ground")
    t.add_argument(
        "--terrain",
        choices=TerrainMode.words(),
        default="strip",
        help="with --dem: one altitude a strip (default) or follow the terrain along each strip",
    )
    add_field(t, "terrain_tolerance_m")
    add_field(t, "max_climb_ms")


def build_plan(args: argparse.Namespace, progress: Callable[[str, str], None] | None = None) -> FlightPlan:
    from ..area import read_no_fly
    from ..coords import parse_point
    from ..plan import PlanSettings, plan_survey
    from ..wind import parse_wind

    corridor = None
    if args.corridor_width is not None:
        area, corridor = load_corridor(args)
    elif args.centreline is not None:
        raise InputError("--centreline is a corridor's: give its width with --corridor-width M")
    else:
        area = load_area(args)
    if progress:
        progress("layout", f"area read: {area.area_m2 / 1e4:,.2f} ha, EPSG:{area.utm_epsg}")
    setup = _setup(args)
    no_fly = read_no_fly(args.no_fly, area) if args.no_fly else None
    dem = None
    if args.dem:
        from ..terrain import Dem, margin_for

        gsd = args.gsd / 100.0 if args.gsd is not None else None
        margin = margin_for(setup, args.height, gsd, args.turnaround or 0.0)
        dem = Dem.open(args.dem, area.utm, area.utm_epsg, margin_m=margin)
    settings = PlanSettings(
        height_m=args.height,
        gsd_m=args.gsd / 100.0 if args.gsd is not None else None,
        azimuth_deg=args.azimuth,
        crosshatch=args.crosshatch,
        max_speed_ms=args.max_speed,
        min_speed_ms=args.min_speed,
        turn_s=args.turn_time,
        turnaround_m=args.turnaround,
        home_lonlat=parse_point(args.home) if args.home else None,
        endurance_min=args.endurance_min,
        reserve=args.reserve / 100.0,
        no_fly=no_fly,
        stay_inside=args.stay_inside,
        outside_weight=args.outside_weight,
        # QGroundControl's survey item holds one trigger distance: its plans keep the lattice's
        dense_ends=not getattr(args, "qgc_survey", False) if args.dense_ends is None else args.dense_ends,
        height_warning_m=args.height_warning,
        dem=dem,
        terrain=args.terrain,
        terrain_tolerance_m=args.terrain_tolerance,
        max_climb_ms=args.max_climb,
        long_side=args.long_side,
        corridor=corridor,
        position_error_m=args.position_error,
        wind=parse_wind(args.wind) if args.wind is not None else None,
        airframe=args.airframe,
        max_wind_ms=args.max_wind,
        max_airspeed_ms=args.max_airspeed,
    )
    plan = plan_survey(area, setup, settings, progress=progress.hook() if isinstance(progress, Progress) else None)
    if getattr(args, "gcps", None):
        plan = with_ground_control(plan, args)
    return plan


def whole(name: str, value: float) -> int:
    """A count the user typed, as a whole number (2.5 photos is a typing error)."""
    if value != int(value):
        raise InputError(f"⟦{name}⟧ is a count: give a whole number, got {value:g}")
    return int(value)


def with_ground_control(plan: FlightPlan, args: argparse.Namespace) -> FlightPlan:
    """The plan with its ground control placed by ``--gcps`` and its rules."""
    from ..area_files import read_points
    from ..ground_control import Rules, parse_gcps, place

    count, path = parse_gcps(args.gcps)
    rules = Rules(
        count,
        None if args.checkpoints is None else whole("checkpoints", args.checkpoints),
        whole("gcp_images", args.gcp_images),
        whole("gcp_strips", args.gcp_strips),
    )
    cands = None
    if path is not None:
        lon, lat, _ = read_points(path)
        x, y = plan.area.xy(lon, lat)
        cands = np.column_stack([x, y])
    return dataclasses.replace(plan, ground_control=place(plan, rules, cands))


def load_corridor(args: argparse.Namespace) -> tuple[SurveyArea, Corridor]:
    """The corridor's area and legs from --corridor-width and its centreline (AREA as a line
    file, or --centreline)."""
    from ..corridor import corridor_area, parse_points, read_centreline

    if args.corners is not None:
        raise InputError("--corners draws an area; a corridor takes its centreline: a line file or --centreline")
    if (args.area is None) == (args.centreline is None):
        raise InputError(
            "give the corridor's centreline as a line file (AREA) or as --centreline LAT,LON;LAT,LON;..., "
            "not both or neither"
        )
    if args.centreline is not None:
        notes: tuple[str, ...] = ()
        line, name, source = parse_points(args.centreline), "corridor", "--centreline"
    else:
        line, name, notes = read_centreline(args.area, layer=args.layer, feature=args.feature)
        source = str(args.area)
    return corridor_area(
        line, args.corridor_width, name, source, utm_epsg=args.utm_epsg, max_area_km2=args.max_area_km2, notes=notes
    )


def format_summary(plan: FlightPlan) -> str:
    return "\n".join(summary_lines(plan))


class Progress:
    """Stages of a long run on stderr (rich), only when stderr is a terminal."""

    def __init__(self) -> None:
        self.console = None
        if sys.stderr.isatty():
            from rich.console import Console

            self.console = Console(stderr=True)

    def __call__(self, stage: str, detail: str = "") -> None:
        if self.console is not None:
            self.console.log(f"[bold]{stage}[/bold] {detail}")

    def hook(self) -> ProgressHook | None:
        """The library's progress hook (stage, done, total), or None off a terminal."""
        if self.console is None:
            return None
        return lambda stage, done, total: self(stage, f"({done} of about {total})")


def _mission(args: argparse.Namespace, plan: FlightPlan) -> MissionOptions:
    from ..export.common import MissionOptions

    if args.home_alt is not None and plan.home_ground_m is not None:
        raise InputError(
            "--home-alt is for plans without --dem: the DEM gives the take-off point's elevation "
            f"({plan.home_ground_m:.1f} m); leave --home-alt out"
        )
    return MissionOptions(
        drone=args.drone,
        firmware=args.firmware,
        home_alt_m=args.home_alt,
        qgc_survey=args.qgc_survey,
        alt_frame=args.alt_frame,
    )


def _checked_args(args: argparse.Namespace) -> tuple[list[Format], list[str]]:
    """The formats (checked before the work, with or without --out), and the options given
    that only --out uses."""
    given = args.format
    args.format = given or DEFAULT_FORMATS
    formats = parse_formats(args.format)
    if args.out is not None and not args.out.strip():
        raise InputError("--out needs a folder name; give --out DIR or leave it out")
    if args.terrain == TerrainMode.FOLLOW and args.dem is None:
        raise InputError("--terrain follow follows the ground of a DEM: give --dem FILE, or leave --terrain out")
    unused = [w for w, on in (("--format", given is not None), ("--qgc-survey", args.qgc_survey)) if on]
    return formats, unused


def cmd_plan(args: argparse.Namespace) -> int:
    from ..export import (
        check_footprint_step,
        every_format,
        mission_formats,
        mission_warnings,
        other_plans_files,
        write_outputs,
    )
    from ..export.common import LayerOptions

    formats, unused = _checked_args(args)
    check_footprint_step(None, args.footprints)
    progress = Progress()
    progress("reading", args.area or "corners")
    plan = build_plan(args, progress)
    progress("footprints", f"{plan.images:,} stations on {plan.strips} strips, coverage checked")
    written: list[Path] = []
    notes: list[str] = []
    warned: list[str] = []
    if args.out:
        mission = _mission(args, plan)
        formats, notes = mission_formats(plan, formats, mission.drone, every=every_format(args.format))
        progress("writing", f"{len(formats)} format(s) into {args.out}")
        written = write_outputs(
            plan,
            args.out,
            formats,
            LayerOptions(crs=args.crs, footprints=args.footprints, gpkg_frame=args.gpkg_frame),
            mission,
        )
        warned = mission_warnings(plan, formats, mission)
        older = other_plans_files(args.out, plan.area.name, formats)
        if older:
            names = ", ".join(p.name for p in older[:6]) + (", ..." if len(older) > 6 else "")
            notes.append(
                f"{args.out} also holds mission files of an earlier plan of this area that may not match this one: "
                f"{names}; remove them, or write their formats again"
            )
    flown = []
    if written:
        from ..flown import as_flown_by_format

        progress("as flown", "the missions flown as their targets fly them")
        flown = as_flown_by_format(plan, written)
    if args.json:
        summary = plan.summary()
        out = summary.to_dict()
        out["warnings"] = list(summary.warnings) + [render(w) for w in warned]
        if plan.ground_control is not None:
            out["ground_control"] = [dataclasses.asdict(p) for p in plan.ground_control.points]
            out["ground_control_problems"] = list(plan.ground_control.problems)
        if written:
            out["outputs"] = [str(w) for w in written]
            out["as_flown"] = [dataclasses.asdict(r) for r in flown]
        print(json.dumps(out, indent=2))
    else:
        print(format_summary(plan))
        for line in as_flown_lines(flown):
            print(line)
        for w in written:
            print(f"wrote {w}")
        if (Format.KML in formats or Format.KMZ in formats) and written:
            step = check_footprint_step(plan, args.footprints)
            if step == 0:
                print("KML footprints left out (--footprints none); the GeoPackage has them all")
            elif step > 1:
                print(
                    f"KML footprints thinned to every {step}th of {plan.images:,} to keep Google Earth usable "
                    "(--footprints all writes them all; the GeoPackage has them all)"
                )
    for said in (*plan.warnings, *warned):
        print(f"flightplan: warning: {render(said)}", file=sys.stderr)
    if not args.out and unused:
        notes.append(f"{' and '.join(unused)} without --out: no file was written; give --out DIR")
    for n in notes:
        print(f"flightplan: note: {render(n)}", file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from ..errors import require
    from ..report import write_report

    require("matplotlib", "report", "the survey report")  # before the planning, not after it

    if not args.out.strip():
        raise InputError("--out needs a folder name for the report")
    progress = Progress()
    progress("reading", args.area or "corners")
    plan = build_plan(args, progress)
    progress("writing", "report (map, tables, plots)")
    for f in write_report(plan, args.out):
        print(f"wrote {f}")
    for w in plan.warnings:
        print(f"flightplan: warning: {render(w)}", file=sys.stderr)
    return 0
