"""The ``flightplan plan`` command: plan an area and write the outputs."""

from __future__ import annotations

import json
import sys


from .errors import InputError
from .export import FORMATS, parse_formats


def add_plan_commands(sub) -> None:
    from .cli import METRES, _add_imaging, _number

    p = sub.add_parser("plan", help="plan a survey area: strips, camera stations, outputs")
    p.add_argument("area", nargs="?", metavar="AREA", help="area file: KML, KMZ, GeoJSON, GeoPackage, Shapefile")
    p.add_argument("--corners", metavar="NW;NE;SE;SW", help="the area as four corners instead of a file")
    p.add_argument("--layer", help="layer of the area file")
    p.add_argument("--feature", help="plan one feature of the file, by name (default: the union of all)")
    p.add_argument("--repair", action="store_true", help="repair an invalid (self-intersecting) polygon")
    p.add_argument("--max-area-km2", type=_number("area limit (km²)", 0, low_open=True), default=1000.0)
    _add_imaging(p)
    h = p.add_mutually_exclusive_group(required=True)
    h.add_argument("--height", type=METRES, help="flying height above ground (m)")
    h.add_argument("--gsd", type=_number("ground pixel size (cm)", 0, low_open=True), help="target GSD (cm)")
    f = p.add_argument_group("flight")
    f.add_argument("--azimuth", type=_number("azimuth (deg)", -360, 360), help="strip direction from true north (deg); default: the best")
    f.add_argument("--crosshatch", action="store_true", help="add a second pass at 90 degrees")
    f.add_argument("--max-speed", type=_number("survey speed (m/s)", 0, 40, low_open=True), default=15.0,
                   help="the aircraft's top survey speed (m/s, default 15)")
    f.add_argument("--turn-time", type=_number("turn time (s)", 0), default=6.0, help="seconds lost in each turn (default 6)")
    f.add_argument("--home", metavar="LAT,LON", help="take-off point")
    f.add_argument("--endurance-min", type=_number("endurance (min)", 0, low_open=True),
                   help="battery endurance (min): split the plan into flights")
    f.add_argument("--reserve", type=_number("reserve (%)", 0, 90), default=20.0, help="battery reserve in %% (default 20)")
    f.add_argument("--no-fly", metavar="FILE", help="polygons the flight path must never enter")
    f.add_argument("--height-warning", type=METRES, default=120.0, help="warn above this height (m, default 120)")
    t = p.add_argument_group("terrain")
    t.add_argument("--dem", metavar="FILE", help="GeoTIFF DEM (any CRS): heights above the real ground")
    t.add_argument("--terrain", choices=("strip", "follow"), default="strip",
                   help="with --dem: one altitude a strip (default) or follow the terrain along each strip")
    t.add_argument("--terrain-tolerance", type=_number("terrain tolerance (m)", 0, low_open=True), default=5.0,
                   help="follow mode: height above ground stays within this many metres (default 5)")
    t.add_argument("--max-climb", type=_number("climb rate (m/s)", 0, low_open=True), default=3.0,
                   help="follow mode: the aircraft's climb rate (m/s, default 3)")
    o = p.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print the summary as JSON")
    o.add_argument("--out", metavar="DIR", help="write outputs into DIR")
    o.add_argument("--format", default="kml,gpkg,csv", help=f"outputs: any of {','.join(FORMATS)} or all (default kml,gpkg,csv)")
    o.add_argument("--crs", choices=("utm", "wgs84"), default="utm", help="GeoPackage CRS (default the plan's UTM zone)")
    o.add_argument("--alt-frame", choices=("home", "amsl", "terrain"), default="home",
                   help=".plan and WPL altitudes: relative to home (frame 3, default), AMSL (frame 0, needs --dem) "
                        "or terrain (frame 10)")
    o.add_argument("--footprints", default="auto", metavar="all|none|N",
                   help="KML footprints: all, none, or every Nth (default: all up to 5000, thinned beyond)")
    p.set_defaults(func=cmd_plan)


def load_area(args):
    from .area import SurveyArea

    if (args.area is None) == (args.corners is None):
        raise InputError("give the area as a file (AREA) or as --corners NW;NE;SE;SW, not both or neither")
    if args.corners is not None:
        return SurveyArea.from_corners(args.corners, repair=args.repair, max_area_km2=args.max_area_km2)
    return SurveyArea.read(args.area, layer=args.layer, feature=args.feature, repair=args.repair,
                           max_area_km2=args.max_area_km2)


def build_plan(args):
    from .area import read_no_fly
    from .cli import _setup
    from .coords import parse_point
    from .plan import PlanSettings, plan_survey

    area = load_area(args)
    setup = _setup(args)
    no_fly = read_no_fly(args.no_fly, area) if args.no_fly else None
    dem = None
    if args.dem:
        from .terrain import Dem

        dem = Dem.open(args.dem, area.utm, area.utm_epsg)
    settings = PlanSettings(
        height_m=args.height,
        gsd_m=args.gsd / 100.0 if args.gsd is not None else None,
        azimuth_deg=args.azimuth,
        crosshatch=args.crosshatch,
        max_speed_ms=args.max_speed,
        turn_s=args.turn_time,
        home_lonlat=parse_point(args.home) if args.home else None,
        endurance_min=args.endurance_min,
        reserve=args.reserve / 100.0,
        no_fly=no_fly,
        height_warning_m=args.height_warning,
        dem=dem,
        terrain=args.terrain,
        terrain_tolerance_m=args.terrain_tolerance,
        max_climb_ms=args.max_climb,
    )
    return plan_survey(area, setup, settings)


def format_summary(plan) -> str:
    s = plan.summary()
    cov = s["coverage"]
    lines = [
        f"Survey area   {s['area_name']}: {s['area_m2']:,.0f} m² ({s['area_m2'] / 1e4:.2f} ha), UTM EPSG:{s['utm_epsg']}",
        f"Camera        {s['camera']}, {s['focal_mm']:g} mm, long side {s['long_side']} the strip",
        f"Height        {s['height_m']:.1f} m above ground; GSD {s['gsd_cm']:.2f} cm"
        + (f" ({s['gsd_cm_min']:.2f} to {s['gsd_cm_max']:.2f} cm over the terrain, "
           f"{s['gsd_within_10pct'] * 100:.0f} % of the stations within 10 %; terrain mode {s['terrain']})"
           if s["terrain"] else ""),
        f"Footprint     {s['footprint_along_m']:.1f} m along x {s['footprint_across_m']:.1f} m across; "
        f"base {s['base_m']:.2f} m, strip spacing {s['line_spacing_m']:.2f} m",
        f"Strips        {s['strips']} at azimuth {s['azimuth_deg']:.1f}° (true north)"
        + (" with a crosshatch pass" if s["crosshatch"] else ""),
        f"Images        {s['images']} planned (Wade 2014 eq. 8 estimate: {s['images_thesis']})",
        f"Accuracy      σxy {s['sigma_xy_mm']:.1f} mm, σz {s['sigma_z_mm']:.1f} mm (neighbouring pair; "
        f"{s['sigma_z_all_rays_mm']:.1f} mm with all rays along the strip)",
        f"Speed         {s['speed_ms']:.2f} m/s (trigger interval allows {s['max_speed_ms']:.2f} m/s); "
        f"shutter 1/{1 / s['shutter_s']:.0f} s or faster",
        f"Flight        {s['path_length_m'] / 1000:.2f} km, {s['flight_time_min']:.1f} min in {s['flights']} flight(s)",
        f"Coverage      {cov['seen_1'] * 100:.1f} % of the area in ≥1 image, {cov['seen_2'] * 100:.1f} % in ≥2",
    ]
    for note in s["notes"]:
        lines.append(f"Note          {note}")
    for w in s["warnings"]:
        lines.append(f"Warning       {w}")
    return "\n".join(lines)


def cmd_plan(args) -> int:
    from .export import _footprint_step, write_outputs

    formats = parse_formats(args.format)  # checked before the work, with or without --out
    _footprint_step(None, args.footprints)
    plan = build_plan(args)
    written = []
    if args.out:
        written = write_outputs(plan, args.out, formats, crs=args.crs, footprints=args.footprints,
                                alt_frame=args.alt_frame)
    if args.json:
        out = plan.summary()
        if written:
            out["outputs"] = [str(w) for w in written]
        print(json.dumps(out, indent=2))
    else:
        print(format_summary(plan))
        for w in written:
            print(f"wrote {w}")
    for w in plan.warnings:
        print(f"flightplan: warning: {w}", file=sys.stderr)
    return 0
