"""``flightplan options``: the WADE_flight2014 options table for an area."""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING, TypedDict

from ..errors import InputError
from .args import METRES, STEP, Parser, add_area, add_imaging, count_type, load_area, size_type
from .args import setup_from_args as _setup

if TYPE_CHECKING:
    from ..area import SurveyArea


def add_command(sub: argparse._SubParsersAction[Parser]) -> None:
    o = sub.add_parser("options", help="the WADE_flight2014 options table for an area")
    a = o.add_argument_group("the area (one of --size, --area, --corners)")
    a.add_argument("--size", type=size_type, help="Dx x Dy in metres, e.g. 100x60")
    add_area(a, positional=False)
    a.add_argument("--home", metavar="LAT,LON", help="home point (decimal degrees or DMS): its distance to the area")
    add_imaging(o)
    o.add_argument("--min-height", type=METRES, required=True, help="lowest flying height in m")
    o.add_argument("--step", type=STEP, default=5.0, help="height step in m (default 5)")
    o.add_argument("--count", type=count_type, default=8, help="number of heights (default 8)")
    o.add_argument("--json", action="store_true", help="machine-readable output")
    o.add_argument("--csv", metavar="FILE", help="also write the table as CSV")
    o.add_argument("--plot", metavar="FILE.png", help="draw GSD and accuracy against height (thesis figs. 23, 25)")
    o.set_defaults(func=cmd_options)


def _options_extent(args: argparse.Namespace) -> tuple[float | None, float | None, SurveyArea | None]:
    """Dx, Dy (m) for the options table, and the area when one was given."""
    given = [x for x in (args.size, args.area, args.corners) if x is not None]
    if len(given) != 1:
        raise InputError("flightplan options: give exactly one of --size DXxDY, --area FILE or --corners NW;NE;SE;SW")
    if args.size is not None:
        return args.size[0], args.size[1], None
    return None, None, load_area(args)


class _Home(TypedDict):
    home_lonlat: list[float]
    home_to_centre_m: float


def cmd_options(args: argparse.Namespace) -> int:
    from ..options import flight_options, format_table, write_csv

    setup = _setup(args)
    dx, dy, area = _options_extent(args)
    home: _Home | None = None
    if args.home is not None:
        if area is None:
            raise InputError("--home needs a located area: give --corners or --area instead of --size")
        from ..coords import parse_point

        lon, lat = parse_point(args.home)
        hx, hy = area.xy([lon], [lat])
        c = area.utm.centroid
        home = {"home_lonlat": [lon, lat], "home_to_centre_m": round(float(math.hypot(hx[0] - c.x, hy[0] - c.y)), 1)}
    if area is not None:
        from ..plan import area_options

        table = area_options(area, setup, args.min_height, args.step, args.count)
    else:
        assert dx is not None and dy is not None  # --size, when no area was given
        table = flight_options(setup, dx, dy, args.min_height, args.step, args.count)
    if args.csv:
        write_csv(table, args.csv)
    if args.plot:
        from ..report import write_height_plot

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
