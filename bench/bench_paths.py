"""Superlinear paths: inputs a peer plans in seconds must not take minutes.

Prints, measured in one run, each case beside its baseline and the ratio:

- a 10 km² disc outlined with 100,000 vertices against its 10-vertex twin (goal <= 2x);
- 100 km² with 1000 ponds against the same square without them (goal <= 3x);
- ordering 2000 cells of photo lines against 200, nearest entry first (a linear order gives
  about 10x; the goal is 2000 cells in under 0.5 s), and the search that shortens the order's
  hops on the 200 against the nearest-first order alone;
- the battery split of a 4 km² plan into many flights against one flight;
- the start-up of a small `flightplan plan --json` against `python -c "import numpy,
  shapely, pyproj"` (goal under 0.4 s);
- the CPU time of `flightplan plan --json` on a 40 ha field against that import's (goal
  <= 1.5x);
- the survey report of the paddock sample (time only).

DJI Phantom 4 RTK, GSD 2 cm, 80/60 %. Times are the best of a few runs.

    python bench/bench_paths.py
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
from flightplan_gis.planning import layout as lay
from flightplan_gis.planning import line_order as ordering
from tests.helpers import area_from_metres


def best(fn, repeat=3):
    t_best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        t_best = min(t_best, time.perf_counter() - t)
    return t_best, out


def disc(vertices: int, area_m2: float = 10e6):
    r = np.sqrt(area_m2 / np.pi)
    a = np.linspace(0, 2 * np.pi, vertices, endpoint=False)
    return shapely.Polygon(np.column_stack([r * np.cos(a), r * np.sin(a)]))


def ponds(count: int, side: float = 10_000.0):
    rng = np.random.default_rng(1)
    c = rng.uniform(-side / 2 + 300, side / 2 - 300, (count, 2))
    water = shapely.union_all([shapely.Point(x, y).buffer(25, quad_segs=4) for x, y in c])
    outer = shapely.box(-side / 2, -side / 2, side / 2, side / 2)
    return shapely.Polygon(outer.exterior.coords, [p.exterior.coords for p in shapely.get_parts(water)])


def staggered_segments(cells: int):
    """Photo lines on 10 per strip, each overlapping two of the next strip's: no two join
    one-to-one, so every line is a cell of its own."""
    segs = []
    strips = cells // 10
    for k in range(strips):
        shift = 50.0 if k % 2 else 0.0
        for i in range(10):
            u0 = i * 100.0 + shift
            segs.append(lay.Segment(k + 1, k * 30.0, u0, u0 + 60.0, 0, 0))
    return segs


def _ordering() -> list[tuple[str, float, float]]:
    """The nearest-first order of 2000 cells against 200, and the search after it on the 200."""
    small, big = staggered_segments(200), staggered_segments(2000)
    assert len(ordering._cells(big)) == 2000
    base, _ = best(lambda: ordering.nearest_first(small, (0.0, 0.0)))
    t, _ = best(lambda: ordering.nearest_first(big, (0.0, 0.0)))
    searched, _ = best(lambda: ordering.order_segments(small, (0.0, 0.0)))
    return [
        ("segment order, 2000 vs 200 cells", t, base),
        ("order search + nearest first vs nearest, 200", searched, base),
    ]


def main() -> int:
    cam = CameraDatabase.load(use_user_file=False).get("DJI Phantom 4 RTK")
    setup = ImagingSetup(cam, 8.8, epoch_s=2.5)
    # one flight: the Phantom's rated 30 min would split these areas, or refuse the far parts
    # of 100 km² from one take-off point; the battery split is timed on its own below
    one_flight = 600.0
    gsd = PlanSettings(gsd_m=0.02, endurance_min=one_flight)
    rows = []

    def plan_of(geom, settings=gsd):
        area = area_from_metres(geom)
        return lambda: plan_survey(area, setup, settings)

    base, _ = best(plan_of(disc(10)))
    t, _ = best(plan_of(disc(100_000)))
    rows.append(("10 km² disc, 100k vs 10 vertices", t, base))
    base, _ = best(plan_of(shapely.box(-5000, -5000, 5000, 5000)), repeat=1)
    t, _ = best(plan_of(ponds(1000)), repeat=1)
    rows.append(("100 km², 1000 ponds vs none", t, base))
    rows += _ordering()
    field = area_from_metres(shapely.box(-1000, -1000, 1000, 1000))
    home = tuple(float(v[0]) for v in field.lonlat([500000.0], [5000000.0]))
    field40 = area_from_metres(shapely.box(0, 0, 800, 500))  # 40 ha
    base, one = best(
        lambda: plan_survey(field, setup, PlanSettings(gsd_m=0.02, home_lonlat=home, endurance_min=one_flight)),
        repeat=1,
    )
    t, many = best(
        lambda: plan_survey(field, setup, PlanSettings(gsd_m=0.02, home_lonlat=home, endurance_min=8)), repeat=1
    )
    rows.append((f"4 km², {len(many.flights)} flights vs {len(one.flights)}", t, base))
    import os
    import subprocess
    import tempfile

    # as a user runs it: with compiled bytecode (the first run writes it)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}

    def start(cmd):
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        return lambda: subprocess.run(cmd, check=True, capture_output=True, env=env)

    root = Path(__file__).resolve().parent.parent
    base, _ = best(start([sys.executable, "-c", "import numpy, shapely, pyproj"]), repeat=5)
    t, _ = best(
        start(
            [
                sys.executable,
                "-m",
                "flightplan_gis.cli",
                "plan",
                str(root / "sample_areas/football_field.kml"),
                "--camera",
                "Canon EOS 6D",
                "--focal",
                "24",
                "--height",
                "30",
                "--json",
            ]
        ),
        repeat=5,
    )
    rows.append(("start-up: plan --json vs import floor", t, base))

    def cpu_pair(cmd, floor, repeat=9):
        """The least CPU time (user + system) of ``cmd`` and of ``floor`` as child processes,
        seconds, the two run in turn so that a machine slowing down slows both alike."""
        import resource

        def once(c):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(c, check=True, capture_output=True, env=env)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

        subprocess.run(cmd, check=True, capture_output=True, env=env)  # compiles the bytecode
        least = [float("inf"), float("inf")]
        for _ in range(repeat):
            least = [min(least[0], once(cmd)), min(least[1], once(floor))]
        return least[0], least[1]

    with tempfile.TemporaryDirectory() as d:
        import json

        ring = np.column_stack(field40.lonlat(*np.asarray(field40.utm.exterior.coords).T)).tolist()
        area_file = Path(d) / "field_40ha.geojson"
        area_file.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
        from bench_fields import FLOOR, plan_cmd  # this directory's: the fields' command, as they run it

        plan_cpu, floor_cpu = cpu_pair(plan_cmd(area_file), FLOOR)
    rows.append(("40 ha: plan CPU vs import CPU", plan_cpu, floor_cpu))
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.report import write_report

    paddock = plan_survey(SurveyArea.read(root / "sample_areas/paddock_with_dam.kml"), setup, gsd)
    with tempfile.TemporaryDirectory() as d:
        t, _ = best(lambda: write_report(paddock, d), repeat=2)
    rows.append(("report (HTML + PDF), paddock", t, t))
    print(f"{'case':40s} {'s':>7s} {'base s':>7s} {'ratio':>6s}")
    for name, t, b in rows:
        print(f"{name:40s} {t:7.3f} {b:7.3f} {t / b:6.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
