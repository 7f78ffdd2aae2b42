"""Plan quality: the overlap promise and what it costs, on the samples and on test shapes.

For each area (DJI Phantom 4 RTK, GSD 2 cm, 80 % forward, 60 % side): strips, images, the
fewest images that keep the promise on the strips chosen, the lower bound for the area
(``flightplan_gis.planning.image_bound``: any plan of parallel strips) and the images' ratio to it, path
length and its ratio to the path's lower bound (``flightplan_gis.planning.path_bound``: any
plan of these strips, from home and back), the length flown outside the area and its share
of the path, and
``promised`` — the share of the area that keeps the promise (5 images of one strip, seen
from 2 strips), counted independently from the plan's footprint polygons at about 40,000
points by ``tests/independent.py`` (no planner code). The "before" columns are read from
``bench/quality_before.json``, recorded with ``--record`` on the commit before the promise
work (4875f2e); the "after" columns are measured in this run.

    python bench/quality.py                 # the table, before and after
    python bench/quality.py --stay-inside   # the same with the path kept inside each area
    python bench/quality.py --dense-ends    # the same with the lines' ends drawn in (--dense-ends)
    python bench/quality.py --record FILE   # write this run's rows as JSON
"""

from __future__ import annotations

import argparse
import json
import sys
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
from tests.independent import length_outside, promise_share  # noqa: E402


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


def measure(area, setup, stay_inside: bool = False, dense_ends: bool = False) -> dict:
    p = plan_survey(area, setup, PlanSettings(gsd_m=0.02, stay_inside=stay_inside, dense_ends=dense_ends))
    fps = p.footprints()
    npass = getattr(p.stations, "pass_", None)
    passes = npass if npass is not None else (p.stations.strip > 10**9)
    share, _ = promise_share(area.utm, fps, p.stations.strip, passes, setup.forward, setup.side)
    lines = [shapely.LineString(f.path) for f in p.flights]
    s = p.summary()
    return {
        "strips": p.strips,
        "images": p.images,
        "lower_bound": s.images_own_bands,
        "promise_bound": s.images_promise_bound,
        "path_km": round(p.path_length_m / 1000, 3),
        "path_bound_km": None if s.path_promise_bound_m is None else round(s.path_promise_bound_m / 1000, 3),
        "outside_km": round(length_outside(lines, area.utm) / 1000, 3),
        "promised": round(share, 4),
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
        "--dense-ends",
        action="store_true",
        help="plan with --dense-ends (the before columns stay the recorded ones)",
    )
    args = ap.parse_args(argv)
    db = CameraDatabase.load(use_user_file=False)
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    rows = {}
    for name, area in areas():
        try:
            rows[name] = measure(area, setup, args.stay_inside, args.dense_ends)
        except FlightPlanError as exc:  # an area that cannot be flown inside (pieces apart, too small)
            print(f"{name}: {exc}", file=sys.stderr)
    if args.record:
        Path(args.record).write_text(json.dumps(rows, indent=2) + "\n")
        return 0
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
        "promised %",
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
            f"{pair('promised', '{:.1f}', 100)} |"
        )
    shares = sorted(r["outside_km"] / r["path_km"] for r in rows.values() if r["path_km"])
    if shares:
        mid = 0.5 * (shares[(len(shares) - 1) // 2] + shares[len(shares) // 2])
        print(f"\nmedian share of the path outside the area: {100 * mid:.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
