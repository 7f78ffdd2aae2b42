"""The cost of planning over a fine DSM, against the flat plan of the same area.

Writes a synthetic 0.5 m DSM GeoTIFF (40 m of fractal relief with blocks of buildings 6 to
24 m tall and round trees 8 to 15 m tall on it, WGS84 / UTM 33N, float32) over a 2 km²
area rotated 12°, and plans it with the command line (``flightplan plan AREA --dem DSM``,
a DJI Mavic 3 Enterprise at 60 m, the default strip terrain mode, the promise counted in
the cameras' sight), then plans the same area without ``--dem`` (flat ground). Each plan
runs in its own process, forked from a small launcher; its wall time and peak memory (its
``ru_maxrss``, read by ``os.wait4``) are printed beside the flat plan's, and their ratios,
measured in the same run: a busy machine slows both alike. No time is asserted.

    python bench/bench_dsm_cost.py              # 2 km², 0.5 m cells
    python bench/bench_dsm_cost.py --quick      # 0.1 km² (a smoke run)
    python bench/bench_dsm_cost.py --scale 0.25 # a quarter of the area
    python bench/bench_dsm_cost.py --res 1.0    # the same area on 1 m cells
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.helpers import EPSG, ORIGIN, fractal_relief, rotated_rect  # noqa: E402

#: the full area (m²), its sides' ratio and its rotation
AREA_M2 = 2.0e6
ASPECT = 1.28
TURN_DEG = 12.0
#: the DSM reaches this far past the area's box (m): past the plan's own margin
MARGIN_M = 320.0
CAMERA = "DJI Mavic 3 Enterprise"
HEIGHT_M = 60.0


def write_area(path: Path, scale: float) -> tuple[float, float, float, float]:
    """The area as GeoJSON (WGS84), and its box in UTM metres about ORIGIN."""
    from pyproj import Transformer

    w = math.sqrt(AREA_M2 * scale * ASPECT)
    poly = rotated_rect(w, w / ASPECT, TURN_DEG)
    inv = Transformer.from_crs(EPSG, 4326, always_xy=True)
    xy = np.asarray(poly.exterior.coords)
    lon, lat = inv.transform(xy[:, 0] + ORIGIN[0], xy[:, 1] + ORIGIN[1])
    feature = {
        "type": "Feature",
        "properties": {"name": "dsm_site"},
        "geometry": {"type": "Polygon", "coordinates": [np.column_stack([lon, lat]).tolist()]},
    }
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [feature]}))
    return poly.bounds


def write_dsm(path: Path, bounds, res: float, seed: int = 7) -> tuple[int, int]:
    """A DSM of relief, buildings and trees over ``bounds`` (metres about ORIGIN) grown by
    MARGIN_M, ``res`` m cells; its width and height in cells."""
    import rasterio
    from rasterio.transform import from_origin

    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = bounds
    x0, y0, x1, y1 = x0 - MARGIN_M, y0 - MARGIN_M, x1 + MARGIN_M, y1 + MARGIN_M
    w, h = math.ceil((x1 - x0) / res), math.ceil((y1 - y0) / res)
    # the relief: a 512 x 512 fractal spread over the DSM, bilinear between its nodes
    n = 512
    relief = fractal_relief(n, relief=40.0, seed=seed) + 120.0
    fx = np.arange(w) * (n - 1) / max(w - 1, 1)
    fy = np.arange(h) * (n - 1) / max(h - 1, 1)
    ix, iy = np.minimum(fx.astype(int), n - 2), np.minimum(fy.astype(int), n - 2)
    tx, ty = (fx - ix)[None, :], (fy - iy)[:, None]
    z = np.empty((h, w), dtype="float32")
    for r in range(0, h, 512):  # by rows of blocks, float32 throughout
        sl = slice(r, min(h, r + 512))
        a, b = iy[sl], ty[sl]
        top = relief[a][:, ix] * (1 - tx) + relief[a][:, ix + 1] * tx
        bottom = relief[a + 1][:, ix] * (1 - tx) + relief[a + 1][:, ix + 1] * tx
        z[sl] = top * (1 - b) + bottom * b
    # blocks of buildings: a street grid of 60 m blocks, up to four buildings a block
    block = int(60 / res)
    for br in range(0, h - block, block):
        for bc in range(0, w - block, block):
            if rng.random() < 0.35:  # a park or a field
                continue
            for _ in range(rng.integers(1, 5)):
                bw, bh = (rng.uniform(8, 24, 2) / res).astype(int)
                r0 = br + rng.integers(int(6 / res), max(int(6 / res) + 1, block - bh - int(6 / res)))
                c0 = bc + rng.integers(int(6 / res), max(int(6 / res) + 1, block - bw - int(6 / res)))
                roof = z[r0 : r0 + bh, c0 : c0 + bw]
                roof[...] = float(roof.max()) + rng.uniform(6, 24)
    # trees: round crowns of 2 to 5 m, domed
    trees = int(w * h * res * res / 400)
    for _ in range(trees):
        rad = rng.uniform(2, 5) / res
        cr, cc = rng.integers(0, h), rng.integers(0, w)
        k = int(math.ceil(rad))
        r0, r1, c0, c1 = max(0, cr - k), min(h, cr + k + 1), max(0, cc - k), min(w, cc + k + 1)
        dy, dx = np.ogrid[r0 - cr : r1 - cr, c0 - cc : c1 - cc]
        d = np.hypot(dx, dy) / rad
        top = z[cr, cc] + rng.uniform(8, 15)
        crown = np.where(d < 1, top - (top - z[cr, cc]) * d**2 * 0.6, -np.inf).astype("float32")
        np.maximum(z[r0:r1, c0:c1], crown, out=z[r0:r1, c0:c1])
    profile = dict(
        driver="GTiff",
        width=w,
        height=h,
        count=1,
        dtype="float32",
        crs=f"EPSG:{EPSG}",
        nodata=-9999.0,
        tiled=True,
        blockxsize=256,
        blockysize=256,
        compress="deflate",
    )
    transform = from_origin(ORIGIN[0] + x0, ORIGIN[1] + y1, res, res)
    with rasterio.open(path, "w", transform=transform, **profile) as dst:
        dst.write(z, 1)
        dst.update_tags(1)
        dst.set_band_unit(1, "m")
    return w, h


#: runs the plan and reports its own child's peak memory: a child forked from a large process
#: starts with that process's resident size as its peak, so the plan is forked from this
#: small launcher, not from the benchmark holding the DSM it wrote
LAUNCHER = (
    "import os, subprocess, sys, time\n"
    "t = time.perf_counter()\n"
    "p = subprocess.Popen(sys.argv[1:])\n"
    "_, status, usage = os.wait4(p.pid, 0)\n"
    "wall = time.perf_counter() - t\n"
    "sys.stderr.write(f'\\nLAUNCHED {os.waitstatus_to_exitcode(status)} {wall} {usage.ru_maxrss}\\n')\n"
)


def run_plan(area: Path, dem: Path | None) -> tuple[float, float, dict]:
    """One plan from the command line in its own process: wall time (s), peak memory (MB,
    its ``ru_maxrss``) and its JSON."""
    args = [sys.executable, "-m", "flightplan_gis", "plan", str(area), "--camera", CAMERA]
    args += ["--height", str(HEIGHT_M), "--json"]
    if dem is not None:
        args += ["--dem", str(dem)]
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        subprocess.run([sys.executable, "-c", LAUNCHER, *args], stdout=out, stderr=err, cwd=ROOT, check=False)
        out.seek(0)
        err.seek(0)
        said = err.read().decode()
        code, wall, rss = said.rsplit("LAUNCHED ", 1)[1].split()
        if int(code):
            raise SystemExit(f"plan failed ({code}): {said[-2000:]}")
        plan = json.loads(out.read())
    # ru_maxrss is in KiB on Linux, bytes on macOS
    mb = int(rss) / (1024 * 1024 if sys.platform == "darwin" else 1024)
    return float(wall), mb, plan


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="share of the 2 km² area (default 1)")
    ap.add_argument("--quick", action="store_true", help="a 0.1 km² smoke run (--scale 0.05)")
    ap.add_argument("--res", type=float, default=0.5, help="the DSM's cell (m, default 0.5)")
    ap.add_argument("--keep", type=Path, help="write the area and the DSM into this folder and keep them")
    args = ap.parse_args()
    scale = 0.05 if args.quick else args.scale
    print(f"machine: {platform.machine()}, CPython {platform.python_version()}, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        area, dsm = folder / "dsm_site.geojson", folder / "dsm_site.tif"
        bounds = write_area(area, scale)
        t = time.perf_counter()
        w, h = write_dsm(dsm, bounds, args.res)
        print(
            f"DSM: {w} x {h} cells of {args.res:g} m ({w * h / 1e6:.1f} M cells, "
            f"{dsm.stat().st_size / 1e6:.0f} MB on disk), written in {time.perf_counter() - t:.1f} s"
        )
        flat_s, flat_mb, flat = run_plan(area, None)
        dsm_s, dsm_mb, over = run_plan(area, dsm)
    km2 = AREA_M2 * scale / 1e6
    print(f"{'plan':6} {'km²':>5} {'images':>7} {'s':>7} {'peak MB':>8} {'promised':>9} {'hidden':>7}")
    for name, s, mb, p in (("flat", flat_s, flat_mb, flat), ("DSM", dsm_s, dsm_mb, over)):
        cov = p["coverage"]
        hidden = cov.get("hidden")
        hid = f"{hidden * 100:.2f} %" if hidden else "-"
        print(f"{name:6} {km2:5.2f} {p['images']:7d} {s:7.1f} {mb:8.0f} {cov['promised']:9.4f} {hid:>7}")
    print(f"DSM / flat: time {dsm_s / flat_s:.1f}x, peak memory {dsm_mb / flat_mb:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
