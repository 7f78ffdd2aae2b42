"""The promise in the cameras' line of sight, checked by an independent counter (tests/los.py,
its own code, none of the planner's) on a real DSM with buildings.

The DSM is a 2 m surface model of blocks in Alexandria, Virginia (USA), NAD83 / UTM 18N,
from the opengeos/data repository (elevation/dsm.tif, MIT licence; see
tests/data/dsm/SOURCE.md for its provenance and what is known of its provider). Over it the
planner counts the promise on what its cameras see: a cell in an image's frame counts only
where the DSM between it and the camera never rises above the ray; it says the share that
keeps the promise in the frames but not in sight as ``hidden``. The counter counts the same
from the plan's GeoPackage, both with and without occlusion, and both must agree within
0.1 percentage point. The planner's footprints are counted as they are drawn
(``--position-error 0``), so both count the same frames.

A synthetic box building checks the counter's line of sight itself against its exact shadow.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.transform import from_origin

from tests import los

DATA = Path(__file__).parent / "data" / "dsm"
DSM = DATA / "alexandria_va.tif"
AREA = DATA / "alexandria_va_area.geojson"
ROOT = Path(__file__).resolve().parents[1]
#: 0.1 percentage point, as a share of the area
POINT = 0.001
#: at this height the buildings hide a visible share of the area (half a percent or so)
HEIGHT_M = 60


@pytest.fixture(scope="module")
def counted(tmp_path_factory):
    """The plan over the DSM (the CLI, in a subprocess), its JSON, and the counter's count."""
    out = tmp_path_factory.mktemp("los")
    args = [
        sys.executable,
        "-m",
        "flightplan_gis",
        "plan",
        str(AREA),
        "--dem",
        str(DSM),
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        str(HEIGHT_M),
        "--position-error",
        "0",
        "--out",
        str(out),
        "--format",
        "gpkg",
        "--json",
    ]
    run = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    plan = json.loads(run.stdout)
    cov = plan["coverage"]
    (gpkg,) = out.glob("*.gpkg")
    count = los.count(gpkg, DSM, AREA, forward=cov.get("forward_images", 5), side=cov.get("side_strips", 2))
    return plan, count


@pytest.mark.slow
def test_the_planner_s_promise_in_sight_is_the_counter_s(counted):
    plan, count = counted
    cov = plan["coverage"]
    assert cov["on_ground"], cov
    assert abs(cov["promised"] - count.promised_sight) <= POINT, (
        f"planner {cov['promised']:.6f}, counter {count.promised_sight:.6f} in sight "
        f"({count.promised_frames:.6f} in the frames)"
    )


@pytest.mark.slow
def test_the_planner_s_hidden_share_is_the_counter_s(counted):
    plan, count = counted
    hidden = plan["coverage"].get("hidden")
    assert hidden is not None, "the DSM's buildings hide ground the frames hold: the plan says how much"
    assert abs(hidden - count.hidden) <= POINT, f"planner {hidden:.6f}, counter {count.hidden:.6f}"


@pytest.mark.slow
def test_the_buildings_hide_ground_the_frames_hold(counted):
    """The control: occlusion is not vacuous on this DSM, the counter's promise in sight is
    below its promise in the frames, by a share the tolerance would notice."""
    _, count = counted
    assert count.pairs_hidden > 0
    assert count.promised_sight < count.promised_frames
    assert count.hidden > 2 * POINT, count.hidden


# ------------------------------------------------------------------ the counter's own sight

GROUND_M, ROOF_M = 10.0, 40.0
BOX = (100.0, 110.0, 100.0, 110.0)  # the building's footprint, metres from the DSM's corner
CAMERA = (70.0, 105.0, 80.0)  # west of it, 70 m above the ground


def box_dsm(path: Path) -> los.Surface:
    """Flat ground with one box building, 1 m cells, in WGS84 / UTM 18N."""
    n = 200
    gx, gy = np.meshgrid(np.arange(n) + 0.5, n - (np.arange(n) + 0.5))
    x0, x1, y0, y1 = BOX
    z = np.where((gx > x0) & (gx < x1) & (gy > y0) & (gy < y1), ROOF_M, GROUND_M).astype("float32")
    profile = dict(driver="GTiff", width=n, height=n, count=1, dtype="float32", crs="EPSG:32618", nodata=-9999.0)
    with rasterio.open(path, "w", transform=from_origin(0.0, float(n), 1.0, 1.0), **profile) as dst:
        dst.write(z, 1)
    return los.Surface(path)


def entry(cx, cy, grow: float):
    """Where the segment from each ground point (cx, cy) to the camera enters the box grown by
    ``grow`` (a share of the way, NaN where it misses it): the slabs' intersection."""
    sx, sy, _ = CAMERA
    x0, x1, y0, y1 = BOX
    lo, hi = np.zeros_like(cx), np.ones_like(cx)
    for p, d, a, b in ((cx, sx - cx, x0 - grow, x1 + grow), (cy, sy - cy, y0 - grow, y1 + grow)):
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (a - p) / d, (b - p) / d
        inside = (p >= a) & (p <= b)
        t0 = np.where(d == 0, np.where(inside, -np.inf, np.inf), t0)
        t1 = np.where(d == 0, np.where(inside, np.inf, -np.inf), t1)
        lo, hi = np.maximum(lo, np.minimum(t0, t1)), np.minimum(hi, np.maximum(t0, t1))
    return np.where(lo <= hi, lo, np.nan)


def test_a_box_building_s_shadow_is_exact(tmp_path):
    """Ground cells east of a 30 m box, seen from a camera west of it: hidden where the ray
    passes below the roof over the box as its cells' centres span it (the bilinear surface is
    the roof's height there), seen where it misses the box grown by half a cell (the surface
    is the ground's there) or passes above the roof; the cells between, on the walls' ramps,
    are left out. Both sets are large, and the counter puts every cell in its own."""
    dsm = box_dsm(tmp_path / "box.tif")
    gx, gy = np.meshgrid(np.arange(112.5, 160.0, 1.0), np.arange(80.5, 130.0, 1.0))
    cx, cy = gx.ravel(), gy.ravel()
    cz = dsm(cx, cy)
    assert np.all(cz == GROUND_M)
    sx, sy, sz = CAMERA
    rise = sz - GROUND_M

    def ray_at(t):
        return GROUND_M + rise * t

    inner, outer = entry(cx, cy, -0.5), entry(cx, cy, 0.5)
    hidden = np.isfinite(inner) & (ray_at(np.nan_to_num(inner, nan=1.0)) < ROOF_M - los.TOLERANCE_M - 1e-6)
    visible = np.isnan(outer) | (ray_at(np.nan_to_num(outer, nan=0.0)) > ROOF_M)
    assert hidden.sum() > 200 and visible.sum() > 1000 and not (hidden & visible).any()
    st = los.Stations(np.array([sx]), np.array([sy]), np.array([sz]), np.array([90.0]), np.array([1]), np.array([1]))
    cells = los.Cells(cx, cy, cz, 1.0)
    pair = np.arange(len(cx))
    seen = los.seen(st, cells, dsm, np.zeros(len(cx), dtype=np.int64), pair)
    assert not seen[hidden].any(), np.column_stack([cx, cy])[hidden & seen][:5]
    assert seen[visible].all(), np.column_stack([cx, cy])[visible & ~seen][:5]
