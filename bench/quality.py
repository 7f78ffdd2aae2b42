"""Plan quality: the overlap promise and what it costs, on the samples and on test shapes.

For each area (DJI Phantom 4 RTK, GSD 2 cm, 80 % forward, 60 % side): strips, images, the
fewest images that keep the promise on the strips chosen, the lower bound for the area
(``flightplan_gis.planning.image_bound``: any plan of parallel strips) and the images' ratio to it, path
length and its ratio to the path's lower bound (``flightplan_gis.planning.path_bound``: any
plan of these strips, from home and back), the length flown outside the area (a leg within a
centimetre of its edge on it) and its share
of the path, the farthest the path goes out of the area's outline against half a footprint
(along the strips), and
``promised`` — the share of the area that keeps the promise (5 images of one strip, seen
from 2 strips), counted independently from the plan's footprint polygons at about 40,000
points by ``tests/independent.py`` (no planner code), and ``short m²``, the ground that does
not keep it counted exactly there (each face of the arrangement the footprints' edges cut
the area into counted once: ``tests.independent.shortfall``). The "before" columns are read from
``bench/quality_before.json``, recorded with ``--record`` on the commit before the promise
work (4875f2e), or measured on another commit (``--against``, in a worktree of it, by its
own copy of this script); the "after" columns are measured in this run.

    python bench/quality.py                   # the table, before and after (and 10 random concave areas)
    python bench/quality.py --against HEAD~1  # the same against the previous commit
    python bench/quality.py --stay-inside     # the same with the path kept inside each area
    python bench/quality.py --no-dense-ends   # the same with the lines' ends on the lattice
    python bench/quality.py --outside-weight 0  # the azimuth and sensor side chosen by flight time alone
    python bench/quality.py --record FILE     # write this run's rows as JSON
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import shapely
from shapely.geometry import Polygon

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from flightplan_gis.area import SurveyArea  # noqa: E402
from flightplan_gis.camera import CameraDatabase  # noqa: E402
from flightplan_gis.errors import FlightPlanError  # noqa: E402
from flightplan_gis.imaging import ImagingSetup  # noqa: E402
from flightplan_gis.plan import PlanSettings, plan_survey  # noqa: E402
from tests.helpers import area_from_metres, rotated_rect  # noqa: E402
from tests.independent import length_outside, promise_share, shortfall  # noqa: E402

#: A leg within this of the area's edge (m) is on it, not outside, as the planner counts it.
ON_EDGE_M = 0.01


def l_shape():
    return Polygon([(0, 0), (600, 0), (600, 200), (200, 200), (200, 450), (0, 450)])


def comb():
    """A 600 m x 400 m comb: a 100 m spine and five 60 m teeth 300 m long, 120 m apart."""
    pts = [
        (0, 0),
        (600, 0),
        (600, 400),
        (540, 400),
        (540, 100),
        (420, 100),
        (420, 400),
        (360, 400),
        (360, 100),
        (240, 100),
        (240, 400),
        (180, 400),
        (180, 100),
        (60, 100),
        (60, 400),
        (0, 400),
    ]
    return Polygon(pts)


def pond():
    outer = shapely.box(0, 0, 500, 350)
    return Polygon(outer.exterior.coords, [shapely.Point(260, 170).buffer(70, quad_segs=8).exterior.coords])


def areas():
    out = []
    for name in ("football_field", "paddock_with_dam", "quarry_l_shape", "hill_site"):
        ext = ".kml" if (ROOT / "sample_areas" / f"{name}.kml").exists() else ".geojson"
        out.append((name, SurveyArea.read(ROOT / "sample_areas" / f"{name}{ext}")))
    for deg in (0, 30, 45):
        out.append((f"rectangle 1000x100 at {deg}°", area_from_metres(rotated_rect(1000, 100, deg))))
    out.append(("L shape 600x450", area_from_metres(l_shape())))
    out.append(("comb 600x400", area_from_metres(comb())))
    out.append(("500x350 with a pond", area_from_metres(pond())))
    return out


def random_areas(n: int):
    """``n`` random concave areas (seeded, the same every run): star polygons of 6 to 11
    corners 150 to 450 m from their centre."""
    import math

    import numpy as np

    out = []
    for seed in range(n):
        rng = np.random.default_rng(1000 + seed)
        k = int(rng.integers(6, 12))
        ang = np.sort(rng.uniform(0, 2 * math.pi, k))
        r = rng.uniform(150, 450, k)
        poly = shapely.Polygon(np.column_stack([r * np.cos(ang), r * np.sin(ang)])).buffer(0)
        out.append((f"random concave {seed + 1} ({poly.area / 1e4:.0f} ha)", area_from_metres(poly, f"random{seed}")))
    return out


def farthest_out(lines, outline) -> float:
    """The farthest (m) a point of the flight lines lies out of ``outline`` (holes filled)."""
    pts = shapely.points(shapely.get_coordinates(shapely.segmentize(shapely.MultiLineString(lines), 1.0)))
    return float(shapely.distance(pts, outline).max()) if len(pts) else 0.0


def filled(area):
    """The area's outline: its holes filled."""
    parts = getattr(area, "geoms", [area])
    return shapely.union_all([shapely.Polygon(p.exterior) for p in parts])


def measure(
    area, setup, stay_inside: bool = False, dense_ends: bool = True, outside_weight: float | None = None
) -> dict:
    weight = {} if outside_weight is None else {"outside_weight": outside_weight}
    p = plan_survey(area, setup, PlanSettings(gsd_m=0.02, stay_inside=stay_inside, dense_ends=dense_ends, **weight))
    fps = p.footprints()
    npass = getattr(p.stations, "pass_", None)
    passes = npass if npass is not None else (p.stations.strip > 10**9)
    share, _ = promise_share(area.utm, fps, p.stations.strip, passes, setup.forward, setup.side)
    short_m2, _ = shortfall(area.utm, fps, p.stations.strip, passes, setup.forward, setup.side)
    lines = [shapely.LineString(f.path) for f in p.flights]
    s = p.summary()
    return {
        "strips": p.strips,
        "images": p.images,
        "lower_bound": s.images_own_bands,
        "promise_bound": s.images_promise_bound,
        "path_km": round(p.path_length_m / 1000, 3),
        "path_bound_km": None if s.path_promise_bound_m is None else round(s.path_promise_bound_m / 1000, 3),
        "outside_km": round(length_outside(lines, area.utm, ON_EDGE_M) / 1000, 3),
        "farthest_out_m": round(farthest_out(lines, filled(area.utm)) / area.scale_factor, 1),
        "half_footprint_m": round(0.5 * float(p.figures.footprint_along_m), 1),
        "promised": round(share, 4),
        "short_m2": round(short_m2 / area.scale_factor**2, 2),
        "long_side": s.long_side,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", metavar="FILE", help="write this run's rows as JSON")
    ap.add_argument(
        "--stay-inside",
        action="store_true",
        help="plan with --stay-inside (the before columns stay the recorded ones; holes count as outside)",
    )
    ap.add_argument(
        "--no-dense-ends",
        dest="dense_ends",
        action="store_false",
        help="plan with --no-dense-ends: the lines' ends on the lattice (the before columns as they are)",
    )
    ap.add_argument(
        "--outside-weight",
        type=float,
        metavar="W",
        help="plan with --outside-weight W (default: the planner's; the before columns as they are)",
    )
    ap.add_argument("--against", metavar="REV", help="the before columns measured on this commit (a git revision)")
    ap.add_argument("--random", type=int, default=10, metavar="N", help="random concave areas to add (default 10)")
    args = ap.parse_args(argv)
    db = CameraDatabase.load(use_user_file=False)
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    rows = {}
    for name, area in areas() + random_areas(args.random):
        try:
            rows[name] = measure(area, setup, args.stay_inside, args.dense_ends, args.outside_weight)
        except FlightPlanError as exc:  # an area that cannot be flown inside (pieces apart, too small)
            print(f"{name}: {exc}", file=sys.stderr)
    if args.record:
        Path(args.record).write_text(json.dumps(rows, indent=2) + "\n")
        return 0
    if args.against:
        before = measured_at(args.against, args)
        print(f"before: {args.against}; after: this tree")
    else:
        before_file = Path(__file__).with_name("quality_before.json")
        before = json.loads(before_file.read_text()) if before_file.exists() else {}
    head = (
        "area",
        "strips",
        "images",
        "own bands",
        "promise bound",
        "images ÷ bound",
        "path km",
        "path ÷ bound",
        "outside km",
        "outside %",
        "farthest out m",
        "½ footprint m",
        "promised %",
        "short m²",
    )
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name, r in rows.items():
        b = before.get(name, {})

        def pair(key, fmt="{}", scale=1.0, b=b, r=r):
            old = b.get(key)
            new = r[key]
            o = fmt.format(old * scale if scale != 1 else old) if old is not None else "–"
            return f"{o} → {fmt.format(new * scale if scale != 1 else new)}"

        least, bound = r["lower_bound"], r["promise_bound"]
        ratio = f"{r['images'] / bound:.2f}" if bound else "–"
        outside = f"{100 * r['outside_km'] / r['path_km']:.0f}" if r["path_km"] else "–"
        path_bound = r.get("path_bound_km")
        path_ratio = f"{r['path_km'] / path_bound:.2f}" if path_bound else "–"
        print(
            f"| {name} | {pair('strips')} | {pair('images')} | {least} | {bound} | {ratio} | "
            f"{pair('path_km', '{:.2f}')} | {path_ratio} | {pair('outside_km', '{:.2f}')} | {outside} | "
            f"{pair('farthest_out_m', '{:.0f}')} | {r['half_footprint_m']:.0f} | {pair('promised', '{:.1f}', 100)} | "
            f"{pair('short_m2', '{:.2f}')} |"
        )

    def median(names):
        shares = sorted(rows[n]["outside_km"] / rows[n]["path_km"] for n in names if rows[n]["path_km"])
        return 0.5 * (shares[(len(shares) - 1) // 2] + shares[len(shares) // 2]) if shares else None

    everything = median(rows)
    if everything is not None:
        print(f"\nmedian share of the path outside the area: {100 * everything:.1f} %", end="")
        named = median([n for n in rows if not n.startswith("random")])
        drawn = median([n for n in rows if n.startswith("random")])
        parts = [f"{what} {100 * m:.1f} %" for what, m in (("named areas", named), ("random", drawn)) if m is not None]
        print(f" ({', '.join(parts)})" if drawn is not None else "")
    far = [r["farthest_out_m"] / r["half_footprint_m"] for r in rows.values() if r.get("half_footprint_m")]
    if far:
        print(f"farthest point out of the outline: at most {max(far):.2f} of half a footprint")
    return 0


def measured_at(rev: str, args: argparse.Namespace) -> dict:
    """The rows another commit's planner gives, measured by that commit's own copy of this
    script in a temporary git worktree (its columns as it has them)."""
    with tempfile.TemporaryDirectory() as tmp:
        tree, out = Path(tmp) / "tree", Path(tmp) / "rows.json"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(tree), rev], check=True)
        try:
            cmd = [sys.executable, str(tree / "bench" / "quality.py"), "--record", str(out)]
            if "--random" in (tree / "bench" / "quality.py").read_text():
                cmd += ["--random", str(args.random)]
            cmd += ["--stay-inside"] if args.stay_inside else []
            subprocess.run(cmd, cwd=tree, check=True)
            return json.loads(out.read_text())
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=True)


if __name__ == "__main__":
    sys.exit(main())
