"""Vertex counts: a detailed no-fly zone or area outline must not cost minutes.

Plans, in one run, the same areas with few and with many vertices and prints the times and
their ratios (the machine's load slows both sides alike):

- a 400 x 300 m area with a round no-fly zone of 64 and of 1000 vertices (test camera, 25 m);
- a 6 km² wavy disc outlined with 500 and with 50,000 vertices (DJI Phantom 4 RTK, GSD 2 cm).

An earlier hunt for wrong plans measured 165 s for the 1000-vertex zone and 292 s for the
50k-vertex area; the goal is under 5 s each.

    python bench/bench_vertices.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import area_from_metres, imaging_setup, rotated_rect


def timed(fn, repeat=3):
    best = float("inf")
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def wavy_disc(vertices: int):
    ang = np.linspace(0, 2 * np.pi, vertices, endpoint=False)
    r = 1400 + 30 * np.sin(ang * 200) if vertices >= 2000 else 1400 + 0 * ang
    return shapely.Polygon(np.column_stack([r * np.cos(ang), r * np.sin(ang)]))


def main() -> int:
    area = area_from_metres(rotated_rect(400, 300, 0))
    rows = []
    for nv in (64, 1000):
        zone = area.project(area_from_metres(shapely.Point(30, 20).buffer(60, quad_segs=nv // 4)).wgs84)
        t, p = timed(lambda zone=zone: plan_survey(area, imaging_setup(), PlanSettings(height_m=25, no_fly=zone)))
        rows.append((f"no-fly zone, {nv} vertices", t, p.images))
    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    setup = ImagingSetup(cam, 8.8, epoch_s=2.5)
    for nv in (500, 50_000):
        a = area_from_metres(wavy_disc(nv))
        t, p = timed(lambda a=a: plan_survey(a, setup, PlanSettings(gsd_m=0.02)), repeat=1 if nv > 1000 else 3)
        rows.append((f"6 km² outline, {nv} vertices", t, p.images))
    print(f"{'case':32s} {'s':>7s} {'images':>7s} {'ratio':>6s}")
    for i, (name, t, n) in enumerate(rows):
        base = rows[i - i % 2][1]
        print(f"{name:32s} {t:7.2f} {n:7d} {t / base:6.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
