"""Scale benchmark: plan and write a ~100 km² concave area with holes, against the I/O floor.

Prints, for the full area and for 1/4 and 1/16 of it: stations, the time to plan as the
command line does by default (both sensor sides planned, the faster kept: layout,
footprints, summary, coverage), the time to write the GeoPackage (stations, footprints,
lines), the floor (pyogrio alone writing the same number of points and polygons), the
ratios end-to-end / floor and plan / floor, the KMZ time and its ratio to the GeoPackage's,
the share of the area that keeps the overlap promise, and the peak memory. All ratios
are measured in the same run, so a busy machine slows both sides.

    python bench/bench_scale.py            # full size and the two fractions
    python bench/bench_scale.py --smoke    # the smallest size only (CI)
    python bench/bench_scale.py --scale 6  # about 660 km², 1.6 million stations
"""

from __future__ import annotations

import argparse
import math
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
from pyproj import Transformer

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import Camera
from flightplan_gis.export import gpkg, kml
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey

EPSG = 32633
ORIGIN = (500000.0, 5000000.0)
CAMERA = Camera("Full frame 35 mm", 35.9, 24.0, 8192, 5460, (35.0,), "benchmark")


def site(scale: float):
    """A concave site with holes: a 12.5 km x 10 km block with a bay cut in, minus 3 lakes,
    about 100 km² at scale 1; lengths scale with sqrt(scale)."""
    k = math.sqrt(scale)
    outer = shapely.Polygon(
        [(0, 0), (12500, 0), (12500, 10000), (7000, 10000), (7000, 4500), (5200, 4500), (5200, 10000), (0, 10000)]
    )
    outer = shapely.affinity.scale(outer, k, k, origin=(0, 0))
    lakes = [
        shapely.Point(2500 * k, 3000 * k).buffer(600 * k, quad_segs=8),
        shapely.Point(9800 * k, 6500 * k).buffer(800 * k, quad_segs=8),
        shapely.box(2000 * k, 7000 * k, 3500 * k, 8000 * k),
    ]
    g = outer.difference(shapely.union_all(lakes))
    inv = Transformer.from_crs(EPSG, 4326, always_xy=True)
    lonlat = shapely.transform(g, lambda xy: np.column_stack(inv.transform(xy[:, 0] + ORIGIN[0], xy[:, 1] + ORIGIN[1])))
    return SurveyArea.from_geometry(lonlat, name="bench")


def floor_write(n: int, path: Path, epsg: int) -> float:
    """pyogrio alone writing n points (with attributes) and n polygons: the I/O floor."""
    import geopandas as gpd
    import pyogrio

    rng = np.random.default_rng(0)
    x = rng.uniform(0, 1e4, n) + ORIGIN[0]
    y = rng.uniform(0, 1e4, n) + ORIGIN[1]
    attrs = {k: rng.uniform(0, 1, n) for k in ("lon", "lat", "height_agl_m", "alt_rel_home_m", "heading_deg", "gsd_cm")}
    attrs.update({k: np.arange(n, dtype="int32") for k in ("seq", "strip", "flight")})
    t0 = time.perf_counter()
    pts = gpd.GeoDataFrame(attrs, geometry=shapely.points(x, y, np.full(n, 100.0)), crs=epsg)
    corners = np.stack(
        [np.column_stack([x + dx, y + dy]) for dx, dy in ((-40, -30), (40, -30), (40, 30), (-40, 30))], axis=1
    )
    polys = gpd.GeoDataFrame({"seq": np.arange(n, dtype="int32")}, geometry=shapely.polygons(corners), crs=epsg)
    pyogrio.write_dataframe(pts, path, layer="camera_stations", driver="GPKG")
    pyogrio.write_dataframe(polys, path, layer="footprints", driver="GPKG")
    return time.perf_counter() - t0


def run(scale: float, tmp: Path) -> dict:
    area = site(scale)
    setup = ImagingSetup(CAMERA, 35.0, forward=0.80, side=0.70, epoch_s=1.0)
    t0 = time.perf_counter()
    plan = plan_survey(area, setup, PlanSettings(height_m=100.0, max_speed_ms=15.0, long_side="auto"))
    t_plan = time.perf_counter() - t0
    t0 = time.perf_counter()
    gpkg.write(plan, tmp / f"plan_{scale}.gpkg")
    t_gpkg = time.perf_counter() - t0
    t_floor = floor_write(plan.images, tmp / f"floor_{scale}.gpkg", plan.area.utm_epsg)
    t0 = time.perf_counter()
    kml.write(plan, tmp / f"plan_{scale}.kmz", footprint_step=max(1, -(-plan.images // 5000)), kmz=True)
    t_kmz = time.perf_counter() - t0
    return dict(
        scale=scale,
        area_km2=area.area_m2 / 1e6,
        stations=plan.images,
        plan=t_plan,
        gpkg=t_gpkg,
        floor=t_floor,
        kmz=t_kmz,
        promised=plan.coverage.promised,
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--smoke", action="store_true", help="the smallest size only")
    ap.add_argument("--scale", type=float, action="append", help="these sizes only (6: about 1.6 M stations)")
    args = ap.parse_args()
    scales = [1 / 16] if args.smoke else (args.scale or [1 / 16, 1 / 4, 1.0])
    print(
        f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
        f"{__import__('os').cpu_count()} cores"
    )
    print(
        f"{'scale':>6} {'km²':>7} {'stations':>9} {'plan s':>7} {'gpkg s':>7} {'floor s':>7} "
        f"{'e2e/floor':>9} {'plan/floor':>10} {'kmz s':>6} {'kmz/gpkg':>8} {'promised':>8}"
    )
    with tempfile.TemporaryDirectory() as d:
        for s in scales:
            r = run(s, Path(d))
            e2e = (r["plan"] + r["gpkg"]) / r["floor"]
            print(
                f"{s:6.4g} {r['area_km2']:7.1f} {r['stations']:9d} {r['plan']:7.2f} {r['gpkg']:7.2f} "
                f"{r['floor']:7.2f} {e2e:9.2f} {r['plan'] / r['floor']:10.2f} {r['kmz']:6.2f} "
                f"{r['kmz'] / r['gpkg']:8.2f} {r['promised']:8.4f}"
            )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory: {peak:.0f} MB")


if __name__ == "__main__":
    main()
