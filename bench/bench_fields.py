"""Ordinary fields end to end: ``flightplan plan --json`` on fields of at most 50 ha, against
the 1 s goal and the import floor.

For each field (the four sample areas, and the named and random concave areas of
``bench/quality.py``: DJI Phantom 4 RTK, GSD 2 cm, 80/60 %, both sensor sides planned and the
faster kept, as the command line does by default) it prints the least CPU time (user +
system) of the whole command as a child process, from start-up to the JSON written, over a
few runs; the least CPU time of ``python -c "import numpy, shapely, pyproj"`` (the floor any
planner on these libraries starts from); and their ratio. With ``--against REV`` the same
command is run, in turn with this tree's, from a git worktree of that commit, and the ratio
now / before printed: the runs alternate, so a machine slowing down slows both alike.

    python bench/bench_fields.py                    # this tree
    python bench/bench_fields.py --against HEAD~1   # and the previous commit, run by run
    python bench/bench_fields.py --repeat 5         # the least of 5 runs each (default 3)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from quality import areas, random_areas  # noqa: E402

#: The goal: an ordinary field planned end to end in under this many CPU seconds.
GOAL_S = 1.0
#: Fields up to this area (ha) are ordinary.
MOST_HA = 50.0

# as a user runs it: with compiled bytecode (the first run writes it)
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
FLOOR = [sys.executable, "-c", "import numpy, shapely, pyproj"]


def cpu_s(cmd: list[str], cwd: Path) -> float:
    """The CPU time (user + system, seconds) of ``cmd`` run as a child process in ``cwd``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, check=True, capture_output=True, env=ENV, cwd=cwd)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def plan_cmd(area_file: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "flightplan_gis.cli",
        "plan",
        str(area_file),
        "--camera",
        "DJI Phantom 4 RTK",
        "--epoch",
        "2.5",
        "--gsd",
        "2",
        "--json",
    ]


def fields(tmp: Path) -> list[tuple[str, Path, float]]:
    """(name, area file, hectares) of every field of at most :data:`MOST_HA`: the sample
    areas as they are, the test shapes written as GeoJSON."""
    out = []
    for name, area in areas() + random_areas(10):
        ha = float(area.utm.area) / area.scale_factor**2 / 1e4
        if ha > MOST_HA or name.startswith("rectangle 1000x100 at 3") or name.startswith("rectangle 1000x100 at 4"):
            continue  # the rectangle once: its turned copies plan alike
        sample = [p for p in (ROOT / "sample_areas").glob(f"{name}.*") if p.suffix in (".kml", ".geojson")]
        if sample:
            out.append((name, sorted(sample)[0], ha))
            continue
        rings = []
        for ring in [area.utm.exterior, *area.utm.interiors]:
            xy = np.asarray(ring.coords)
            rings.append(np.column_stack(area.lonlat(xy[:, 0], xy[:, 1])).tolist())
        path = tmp / f"{len(out):02d}.geojson"
        path.write_text(json.dumps({"type": "Polygon", "coordinates": rings}))
        out.append((name, path, ha))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", metavar="REV", help="also run a git worktree of this commit, in turn")
    ap.add_argument("--repeat", type=int, default=3, metavar="N", help="the least of N runs each (default 3)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        tree = None
        if args.against:
            tree = tmp / "before"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(tree), args.against])
        try:
            return _measured(fields(tmp), tree, args.repeat)
        finally:
            if tree is not None:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=True)


def _measured(todo: list[tuple[str, Path, float]], tree: Path | None, repeat: int) -> int:
    trees = [ROOT] + ([tree] if tree is not None else [])
    for t in trees:  # each tree's bytecode written before any run is timed
        cpu_s(plan_cmd(todo[0][1]), t)
    head = f"{'field':26s} {'ha':>5s} {'CPU s':>6s} {'floor s':>7s} {'÷ floor':>7s} {'÷ goal':>6s}"
    print(head + (f" {'before s':>8s} {'now ÷ before':>12s}" if tree is not None else ""))
    over = 0
    now_all = before_all = 0.0
    for name, path, ha in todo:
        least = [float("inf")] * (len(trees) + 1)
        for _ in range(repeat):
            for i, t in enumerate(trees):
                least[i] = min(least[i], cpu_s(plan_cmd(path), t))
            least[-1] = min(least[-1], cpu_s(FLOOR, ROOT))
        now, floor = least[0], least[-1]
        over += now > GOAL_S
        now_all += now
        row = f"{name[:26]:26s} {ha:5.1f} {now:6.2f} {floor:7.2f} {now / floor:7.2f} {now / GOAL_S:6.2f}"
        if tree is not None:
            before_all += least[1]
            row += f" {least[1]:8.2f} {now / least[1]:12.2f}"
        print(row, flush=True)
    tail = f"{len(todo)} fields, {over} over the {GOAL_S:g} s goal; {now_all:.1f} s in all"
    print(tail + (f" against {before_all:.1f} s before ({now_all / before_all:.2f})" if tree is not None else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
